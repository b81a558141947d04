"""Chapter 6: the mobile fan motor M4 at its rated 6360 rpm.

With its axial preload and the 6X / 12X axial force harmonics of its unbalanced magnetic pull (Tables 6-1, 6-2
report the vibration harmonics).

The report shows the laser's runout and order spectrum, and the load cell's axial force: its mean beside the
preload, and its spectrum at 6X and 12X where the load cell's sample rate reaches them (else at their aliases).
"""

from __future__ import annotations

import numpy as np

from mb_campaigns.procedures import points
from mb_campaigns.report import figures
from mb_campaigns.report.page import LOAD_CELL
from mb_campaigns.report.values import number_or_none

POINTS = {'runout': points.drive_runout}

#: The orders of the axial force ripple and the parameters that set them.
AXIAL_ORDERS = ((6, "axial_6x"), (12, "axial_12x"))


def results(campaign: dict, runner) -> dict:
    """``runout``: the record at the rated speed."""
    return {'runout': points.runout_results(runner)}


def summary_rows(results: dict) -> list[tuple[str, str]]:
    """The runout line."""
    return points.runout_summary(results)


def _amplitude_at(freqs, amplitude, frequency_hz: float) -> float | None:
    """The largest 0-pk amplitude within two bins of ``frequency_hz`` (None beyond the spectrum)."""
    if freqs.size < 2 or frequency_hz > freqs[-1]:
        return None
    near = np.abs(freqs - frequency_hz) <= 2.0 * (freqs[1] - freqs[0])
    return float(amplitude[near].max()) if near.any() else None


def _axial_force(page, point: dict, window: dict) -> None:
    """The load cell over the point's window: mean, the 6X / 12X lines it can resolve, and its spectrum."""
    load = page.stream(page.recording_of(window), LOAD_CELL, "axial force")
    if load is None:
        return
    times, channels = load.window(float(window["t_start_s"]), float(window["t_end_s"]))
    force = channels.get("axial_force")
    if force is None or force.size < 16:
        page.note(f"the load cell holds {0 if force is None else force.size} samples in the window; no axial "
                  "force figure")
        return
    speed_hz = (number_or_none(point.get("speed_rpm")) or 60.0 * page.params["speed_hz"]) / 60.0
    nyquist = load.sample_rate_hz / 2.0
    freqs, amplitude = figures.amplitude_spectrum(force, load.sample_rate_hz)
    rows = [["mean axial force (load cell = pivot normal force)", float(np.nanmean(force)), "N"],
            ["axial preload Fa + weight m g (model)", page.params["Fa"] + page.params["m"] * page.params["g"], "N"],
            ["load cell sample rate", load.sample_rate_hz, "Hz"]]
    marks = {}
    for order, name in AXIAL_ORDERS:
        frequency = order * speed_hz
        rows.append([f"{order}X axial force of the model ({name}, 0-pk)", page.params.get(name), "N"])
        if frequency < nyquist:
            marks[f"{order}X"] = frequency
            rows.append([f"{order}X at {frequency:.0f} Hz, load cell (0-pk)",
                         _amplitude_at(freqs, amplitude, frequency), "N"])
        else:
            alias = abs(frequency - round(frequency / load.sample_rate_hz) * load.sample_rate_hz)
            marks[f"{order}X alias"] = alias
            rows.append([f"{order}X at {frequency:.0f} Hz, load cell", f"above its Nyquist frequency "
                         f"{nyquist:.0f} Hz: not resolved", ""])
            rows.append([f"{order}X alias at {alias:.0f} Hz, load cell (0-pk, after its anti-alias filter)",
                         _amplitude_at(freqs, amplitude, alias), "N"])
    page.table(["quantity", "value", "unit"], rows)
    page.figure("fan_axial_force", f"amplitude spectrum (0-pk, Hann) of the load cell's axial force over the "
                f"runout window, up to its Nyquist frequency {nyquist:.0f} Hz; 6X and 12X marked where below it, "
                "else where their aliases fall",
                lambda p: figures.spectrum_figure(freqs, amplitude, p, title="fan motor: axial force (load cell)",
                                                  ylabel="axial force amplitude 0-pk [N] (Hann)", marks=marks,
                                                  f_max_hz=nyquist))


def report(page) -> None:
    """The runout with its order spectrum, and the axial force of the load cell."""
    page.section("Fan motor (Chapter 6): runout and axial force at the rated speed", "fan")
    found = points.runout_points_of(page)
    points.runout_table(page, found)
    points.runout_point_figures(page, found, "runout")
    page.section("Fan motor: axial force on the pivot (load cell)", "fan-axial")
    window = points.point_window(page, found[0], 0) if found else None
    if window is None:
        page.note("no runout window in results.json; no axial force figures")
        return
    _axial_force(page, found[0], window)


def reported_values(results: dict, params: dict) -> list[dict]:
    """The RRO beside the Chapter 2 motor's 56 um simulated and 60 um measured."""
    return points.runout_values(results.get("runout") or {}, params)
