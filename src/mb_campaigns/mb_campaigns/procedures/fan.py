"""Chapter 6: the mobile fan motor M4 at its rated 6360 rpm.

With its axial preload and the 6X / 12X axial force harmonics of its unbalanced magnetic pull (Tables 6-1, 6-2
report the vibration harmonics).

The report shows the laser's runout and order spectrum, and the load cell's axial force: its mean beside the
preload, and its spectrum at 6X and 12X where the load cell's sample rate reaches them (else at their aliases).

Then the housing vibration as Chapter 6 measured it (:mod:`mb_campaigns.base_vibration`: the accelerometer on the
base, radial from the bearing and pivot forces, axial from the pivot force on the thrust plate): for the graph
point, and on the model alone for the four motors of Tables 6-1 and 6-2, M1P / M1 and M4P / M4 (the campaign file's
``motors:``, the magnetic sheet on or off as the preload and the 6X / 12X axial ripple), beside the dissertation's
1X radial and axial harmonics, their ratio, the axial pk-pk and the M4 / M4P 1X axial ratio.
"""

from __future__ import annotations

import numpy as np

from mb_campaigns import base_vibration
from mb_campaigns.procedures import points
from mb_campaigns.report import figures
from mb_campaigns.report.page import LOAD_CELL
from mb_campaigns.report.values import number_or_none, row

POINTS = {'runout': points.drive_runout}

#: The orders of the axial force ripple and the parameters that set them.
AXIAL_ORDERS = ((6, "axial_6x"), (12, "axial_12x"))


#: Chapter 6, Tables 6-1 and 6-2 and Fig. 6-8: (1X radial, 1X axial, axial pk-pk, 6X axial, 12X axial) [mG].
CH6_TABLES_MG = {
    "M1P": {"radial_1x": 6.279, "axial_1x": 3.051, "axial_pkpk": 11.0},
    "M1": {"radial_1x": 6.255, "axial_1x": 4.041, "axial_pkpk": 15.0},
    "M4P": {"radial_1x": 5.986, "axial_1x": 9.083, "axial_pkpk": 38.0, "axial_6x": 3.382, "axial_12x": 0.879},
    "M4": {"radial_1x": 6.266, "axial_1x": 3.680, "axial_pkpk": 21.0, "axial_6x": 0.074, "axial_12x": 2.352},
}
#: Chapter 6: M4's 1X axial over M4P's (Table 6-2: 3.680 / 9.083) and the axial / radial 1X ratio of Table 6-1.
M4_M4P_RATIO = ("1X axial vibration of M4 / M4P (preload on / off)", 41.0, "%",
                "Chapter 6, 6.4 and Table 6-2 (3.680 / 9.083 mG)")
AXIAL_RADIAL = ("1X axial / 1X radial vibration of the fan motors M1-M3", 70.0, "%",
                "Chapter 6, Table 6-1: between 65 and 75 %")


def motor_comparison(campaign: dict, runner) -> dict:
    """The base vibration of each motor of the campaign file's ``motors:`` on the model alone, beside Ch. 6."""
    settings = runner.settings_block('base_vibration')
    duration = float(settings.get('duration_s', 0.5))
    base = next(iter(points.params_by_run(runner).values()))
    motors = {}
    for label, motor in (campaign.get('motors') or {}).items():
        found = base_vibration.measure({**base, **{k: float(v) for k, v in (motor.get('set') or {}).items()}},
                                       duration_s=duration)
        motors[label] = {'sheet': bool(motor.get('sheet')), 'set': motor.get('set') or {},
                         'base_vibration': found, 'dissertation_mg': CH6_TABLES_MG.get(label)}
    out = {'motors': motors}
    if {'M4', 'M4P'} <= set(motors):
        out['m4_m4p_axial_1x_pct'] = (100.0 * motors['M4']['base_vibration']['axial']['1x_0pk_mg']
                                      / motors['M4P']['base_vibration']['axial']['1x_0pk_mg'])
        out['dissertation_m4_m4p_axial_1x_pct'] = M4_M4P_RATIO[1]
    return out


def results(campaign: dict, runner) -> dict:
    """``runout``: the record at the rated speed, with its ``base_vibration``; ``fan``: the four motors."""
    runout = points.runout_results(runner)
    settings = runner.settings_block('base_vibration')
    entries = runout.get('points') or [runout]
    for entry, point in zip(entries, [p for p in runner.points if p.procedure == 'runout']):
        entry['base_vibration'] = base_vibration.measure(points.point_params(runner, point),
                                                         duration_s=float(settings.get('duration_s', 0.5)))
    return {'runout': runout, 'fan': motor_comparison(campaign, runner)}


def _line(b: dict) -> str:
    r, a = b['radial'], b['axial']
    return (f"radial 1X {r['1x_0pk_mg']:.3f} mG 0-pk; axial 1X {a['1x_0pk_mg']:.3f}, 6X {a['6x_0pk_mg']:.3f}, "
            f"12X {a['12x_0pk_mg']:.3f} mG 0-pk, {a['pkpk_mg']:.2f} mG pk-pk")


def summary_rows(results: dict) -> list[tuple[str, str]]:
    """The runout line, the point's base vibration, each motor's beside Tables 6-1 / 6-2, the M4 / M4P ratio."""
    rows = points.runout_summary(results)
    ro = results.get('runout') or {}
    for p in ro.get('points', [ro]):
        if p.get('base_vibration'):
            rows.append((f"base vibration {p.get('label', '')} (M {p['base_vibration']['base_mass_kg']:g} kg)",
                         _line(p['base_vibration'])))
    fan = results.get('fan') or {}
    for label, motor in (fan.get('motors') or {}).items():
        b, d = motor['base_vibration'], motor.get('dissertation_mg') or {}
        reference = (f" (dissertation radial 1X {d['radial_1x']:g}, axial 1X {d['axial_1x']:g}, axial "
                     f"{d['axial_pkpk']:g} mG pk-pk" + (f", 6X {d['axial_6x']:g}, 12X {d['axial_12x']:g}" if 'axial_6x'
                                                       in d else '') + ')') if d else ''
        rows.append((f"fan {label} ({'sheet' if motor['sheet'] else 'no sheet'}, pivot load "
                     f"{b['pivot_load_n'] * 1e3:.1f} mN on the pivot)", _line(b) + reference))
        if b.get('axial_to_radial_1x_pct') is not None:
            rows.append((f"fan {label} axial / radial 1X", f"{b['axial_to_radial_1x_pct']:.1f} % (dissertation "
                         f"{100.0 * d['axial_1x'] / d['radial_1x']:.0f} %)" if d else ''))
    if fan.get('m4_m4p_axial_1x_pct') is not None:
        rows.append(('fan M4 / M4P axial 1X', f"{fan['m4_m4p_axial_1x_pct']:.1f} % (dissertation "
                     f"{M4_M4P_RATIO[1]:g} %)"))
    return rows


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
    _base_section(page)


_AXIAL_NOTE = ("rig: the axial 1X on the pivot comes only from the unbalance force turning with the tilted rotor; in "
               "a synchronous circular whirl the tilt turns with the unbalance, so that part is constant and the "
               "1X is second order, under the accelerometer's floor; the pivot is a penalty spring whose stiffness "
               "does not depend on the preload, so no sheet on or off loosens the shaft")


def _base_section(page) -> None:
    page.section("Fan motors: vibration of the base, radial and axial (Tables 6-1, 6-2, Fig. 6-8)", "fan-base")
    fan = page.results.get("fan") or {}
    motors = fan.get("motors") or {}
    if not motors:
        page.note("results.json has no fan motors")
        return
    rows = []
    for label, motor in motors.items():
        b, d = motor["base_vibration"], motor.get("dissertation_mg") or {}
        for name, rig, ref in (("radial 1X [mG 0-pk]", b["radial"]["1x_0pk_mg"], d.get("radial_1x")),
                               ("axial 1X [mG 0-pk]", b["axial"]["1x_0pk_mg"], d.get("axial_1x")),
                               ("axial / radial 1X [%]", b.get("axial_to_radial_1x_pct"),
                                100.0 * d["axial_1x"] / d["radial_1x"] if d else None),
                               ("axial [mG pk-pk]", b["axial"]["pkpk_mg"], d.get("axial_pkpk")),
                               ("axial 6X [mG 0-pk]", b["axial"]["6x_0pk_mg"], d.get("axial_6x")),
                               ("axial 12X [mG 0-pk]", b["axial"]["12x_0pk_mg"], d.get("axial_12x")),
                               ("axial 6X, rigid housing [mG 0-pk]", b["axial_rigid"]["6x_0pk_mg"], None)):
            rows.append([label, name, rig, ref, (rig - ref) / ref if rig is not None and ref else None])
    rows.append(["M4 / M4P", "axial 1X [%]", fan.get("m4_m4p_axial_1x_pct"), M4_M4P_RATIO[1], None])
    page.table(["motor", "quantity", "rig", "dissertation", "relative difference"], rows, name="fan_base")
    page.text("Accelerometer on the base (mb_campaigns.base_vibration): radial from the bearing and pivot forces, "
              "axial from the pivot force on the thrust plate, over the assumed base mass; preload and 6X / 12X "
              "ripple of each motor from the campaign file. " + _AXIAL_NOTE + ". The 6X / 12X follow the FEM "
              "ripple through the plate; on one rigid housing the stator's reaction would cancel them (row 'rigid "
              "housing'). Radial 1X: U wz^2 with the assumed U and base mass.")


def reported_values(results: dict, params: dict) -> list[dict]:
    """The RRO, and the Chapter 6 base figures: axial / radial 1X, the M4 / M4P ratio, M4's 1X and pk-pk."""
    rows = points.runout_values(results.get("runout") or {}, params)
    fan = results.get("fan") or {}
    motors = fan.get("motors") or {}
    m4 = (motors.get("M4") or {}).get("base_vibration") or {}
    rows.append(row(AXIAL_RADIAL, m4.get("axial_to_radial_1x_pct"), "rig: motor M4. " + _AXIAL_NOTE))
    rows.append(row(M4_M4P_RATIO, fan.get("m4_m4p_axial_1x_pct"), "rig: both 1X under the accelerometer's floor"))
    for label in ("M1P", "M1", "M4P", "M4"):
        b, d = (motors.get(label) or {}).get("base_vibration") or {}, CH6_TABLES_MG[label]
        rows.append(row((f"{label}: 1X radial base vibration", d["radial_1x"], "mG 0-pk", "Chapter 6, Tables 6-1/6-2"),
                        (b.get("radial") or {}).get("1x_0pk_mg"), "rig: U wz^2 over the assumed base mass"))
        rows.append(row((f"{label}: axial base vibration", d["axial_pkpk"], "mG pk-pk", "Chapter 6, Fig. 6-8"),
                        (b.get("axial") or {}).get("pkpk_mg"), "rig: 6X / 12X ripple and the instrument's noise"))
    return rows
