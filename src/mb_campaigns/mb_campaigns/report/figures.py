"""The report's figures, drawn with matplotlib's Agg canvas (no display, no pyplot state) into PNG files.

The analyses draw themselves (``DampingResult.plot_decay``, ``RunoutResult.plot_orbit``, ``FrictionCurve.
plot_friction``, ``CampbellResult.plot_campbell``...); this module lays those out on figures, adds what a
bearing engineer reads beside them (spectra, the 3-D trajectory, sweep curves with the dissertation's points) and
labels every amplitude axis with pk-pk, 0-pk or RMS.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import mpl_toolkits.mplot3d  # noqa: E402,F401 - registers the "3d" projection
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

__all__ = ["amplitude_spectrum", "decay_figure", "spectrum_figure", "runout_time_orbit_figure",
           "trajectory_figure", "order_spectrum_figure", "sweep_figure", "friction_figure", "motor_comparison_figure",
           "run_up_figure", "campbell_figure", "timeline_figure", "runout_comparison_figure", "order_bars_figure",
           "bode_figure", "mode_shapes_figure", "calibration_figure", "ellipses_figure",
           "monitor_trend_figure"]


def _figure(width: float = 8.0, height: float = 4.5) -> Figure:
    return Figure(figsize=(width, height), layout="constrained")


def _save(fig: Figure, path: Path) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    return path


def amplitude_spectrum(signal, sample_rate: float) -> tuple[np.ndarray, np.ndarray]:
    """One-sided amplitude spectrum, 0-pk, of a record (mean removed, Hann window, coherent gain corrected).

    A sinusoid ``A sin(2 pi f t)`` at a bin frequency shows as ``A``; NaN samples (gaps) are set to the mean.
    """
    x = np.asarray(signal, dtype=float)
    x = np.where(np.isfinite(x), x, np.nanmean(x) if np.isfinite(x).any() else 0.0)
    n = x.size
    if n < 2:
        return np.zeros(0), np.zeros(0)
    window = np.hanning(n)
    spectrum = np.fft.rfft((x - x.mean()) * window)
    amplitude = 2.0 * np.abs(spectrum) / window.sum()
    return np.fft.rfftfreq(n, 1.0 / sample_rate), amplitude


def decay_figure(result, path: Path, *, title: str, t_offset_s: float, unit: str = "m/s^2") -> Path:
    """Decay after an impulse with the log-decrement peaks and envelope (left), ln|peak| fit (right)."""
    fig = _figure(11.0, 4.5)
    decay, fit = fig.subplots(1, 2, width_ratios=(2, 1))
    result.plot_decay(decay)
    decay.set_ylabel(f"acceleration X [{unit}] (instantaneous)")
    decay.set_xlabel(f"time since {t_offset_s:.3f} s of simulated time [s]")
    result.plot_fit(fit)
    fit.set_xlabel(decay.get_xlabel())
    fit.set_ylabel(f"ln |peak acceleration 0-pk / ({unit})|")
    fig.suptitle(title)
    return _save(fig, path)


def spectrum_figure(freqs_hz, amplitude, path: Path, *, title: str, ylabel: str, marks: dict | None = None,
                    f_max_hz: float | None = None) -> Path:
    """Amplitude spectrum with labelled vertical marks (e.g. the identified and the linear-model frequency)."""
    fig = _figure()
    ax = fig.add_subplot()
    ax.plot(freqs_hz, amplitude, lw=0.8)
    for i, (label, frequency) in enumerate((marks or {}).items()):
        if frequency is not None:
            ax.axvline(frequency, color=f"C{i + 1}", ls="--", lw=0.8, label=f"{label}: {frequency:.2f} Hz")
    if f_max_hz:
        ax.set_xlim(0.0, f_max_hz)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    if marks:
        ax.legend(fontsize="small")
    return _save(fig, path)


def runout_time_orbit_figure(result, path: Path, *, title: str) -> Path:
    """Laser X and Y against time, and the orbit, over the whole revolutions analysed."""
    fig = _figure(11.0, 4.5)
    trace, orbit = fig.subplots(1, 2, width_ratios=(2, 1))
    result.plot_time(trace)
    trace.set_ylabel("laser displacement [um] (instantaneous)")
    result.plot_orbit(orbit)
    orbit.set_title(f"orbit, RRO {result.rro_pkpk * 1e6:.1f} um pk-pk")
    fig.suptitle(title)
    return _save(fig, path)


def trajectory_figure(times_s, x_m, y_m, path: Path, *, title: str) -> Path:
    """3-D trajectory of the laser target: X and Y [um] against time, as Fig. 2-13 draws it."""
    fig = _figure(7.0, 6.0)
    ax = fig.add_subplot(projection="3d")
    ax.plot(np.asarray(times_s), np.asarray(x_m) * 1e6, np.asarray(y_m) * 1e6, lw=0.6)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("X [um]")
    ax.set_zlabel("Y [um]")
    ax.set_title(title)
    return _save(fig, path)


def order_spectrum_figure(result, path: Path, *, title: str) -> Path:
    """Order spectrum of the radial displacement, the fitted orders marked, and the per-order X/Y amplitudes."""
    fig = _figure(11.0, 4.5)
    spectrum, bars = fig.subplots(1, 2)
    result.plot_spectrum(spectrum)
    if result.x_spectrum is not None:
        result.x_spectrum.plot_spectrum(bars, scale=1e6, unit="[um]")
        bars.set_title("X order fit (significant orders coloured)")
    fig.suptitle(title)
    return _save(fig, path)


def sweep_figure(values, rro_um, path: Path, *, xlabel: str, title: str, rro_x_um=None, rro_y_um=None,
                 harmonics_1x_um=None, reference=None) -> Path:
    """RRO pk-pk against the swept quantity, with X/Y parts, the 1X amplitude and the dissertation's points."""
    fig = _figure()
    ax = fig.add_subplot()
    ax.plot(values, rro_um, "o-", label="rig RRO (pk-pk, root-sum-square of X and Y)")
    if rro_x_um is not None:
        ax.plot(values, rro_x_um, "s--", ms=4, lw=0.8, label="rig RRO_x pk-pk")
    if rro_y_um is not None:
        ax.plot(values, rro_y_um, "^--", ms=4, lw=0.8, label="rig RRO_y pk-pk")
    if harmonics_1x_um is not None:
        ax.plot(values, harmonics_1x_um, "d:", ms=4, label="rig 1X radial amplitude 0-pk")
    if reference:
        ref_x, ref_y = zip(*reference)
        ax.plot(ref_x, ref_y, "k*", ms=10, label="dissertation RRO pk-pk")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("RRO pk-pk / 1X 0-pk [um]")
    ax.set_title(title)
    ax.legend(fontsize="small")
    return _save(fig, path)


def friction_figure(curve, path: Path, *, title: str) -> Path:
    """Friction torque against speed: the rig's points, its fitted line and the ball-bearing reference."""
    fig = _figure()
    ax = fig.add_subplot()
    curve.plot_friction(ax)
    ax.set_ylabel("friction torque (mean) [N m]")
    ax.set_title(title)
    return _save(fig, path)


def motor_comparison_figure(motors: dict, path: Path, *, title: str, friction_limit_nm=None,
                            reported_pkpk_mg=None) -> Path:
    """Two panels: friction torque loss against speed, and housing vibration, of each motor.

    Left: rig points and model line of each motor; right: pk-pk, 1X 0-pk and RMS beside the dissertation's pk-pk.
    """
    fig = _figure(11.0, 4.5)
    left, right = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    for label, motor in motors.items():
        f = motor["friction"]
        if f["speeds_rpm"]:
            line = left.plot(f["speeds_rpm"], f["torques_nm"], "o", label=f"{label} rig (torque meter)")[0]
            left.plot(f["speeds_rpm"], f["model_torque_nm"], "-", color=line.get_color(), label=f"{label} model")
    if friction_limit_nm is not None:
        left.axhline(friction_limit_nm, color="k", ls="--", label="dissertation: MMB under 1.93e-4 N m")
    left.set_yscale("log")
    left.set_xlabel("speed [rpm]")
    left.set_ylabel("friction torque loss [N m]")
    left.legend(fontsize=7)
    labels = list(motors)
    kinds = (("pkpk_mg", "rig pk-pk"), ("zero_pk_1x_mg", "rig 1X 0-pk"), ("rms_mg", "rig RMS"))
    width = 0.2
    for i, (key, name) in enumerate(kinds):
        right.bar([j + (i - 1.5) * width for j in range(len(labels))],
                  [motors[m]["housing_vibration"][key] for m in labels], width, label=name)
    if reported_pkpk_mg:
        right.bar([j + 1.5 * width for j in range(len(labels))], [reported_pkpk_mg.get(m, 0.0) for m in labels],
                  width, label="dissertation pk-pk", color="k")
    right.set_xticks(range(len(labels)), labels)
    right.set_yscale("log")
    right.set_ylabel("housing radial acceleration [mG]")
    right.legend(fontsize=7)
    fig.suptitle(title)
    return _save(fig, path)


def run_up_figure(speeds_rpm, amplitude_um, path: Path, *, title: str, peak_rpm=None,
                  critical_rpm=(), reference_rpm=None) -> Path:
    """1X amplitude against speed in the run-up, the measured peak and the linear critical speeds marked."""
    fig = _figure()
    ax = fig.add_subplot()
    ax.plot(speeds_rpm, amplitude_um, lw=0.9, label="rig 1X amplitude")
    if peak_rpm is not None:
        ax.axvline(peak_rpm, color="C1", lw=0.9, label=f"1X peak {peak_rpm:.0f} rpm")
    for i, speed in enumerate(critical_rpm):
        ax.axvline(speed, color="C2", ls="--", lw=0.9,
                   label=f"linear critical speed {speed:.0f} rpm" if i == 0 else None)
    if reference_rpm is not None:
        ax.axvline(reference_rpm, color="k", ls=":", lw=0.9, label=f"dissertation {reference_rpm:.0f} rpm")
    ax.set_xlabel("spin speed [rpm]")
    ax.set_ylabel("1X radial amplitude 0-pk [um]")
    ax.set_title(title)
    ax.legend(fontsize="small")
    return _save(fig, path)


def campbell_figure(result, path: Path, *, title: str, operating_rpm=None) -> Path:
    """Campbell diagram of the linearised model with the 1X line and the critical speeds."""
    fig = _figure()
    ax = fig.add_subplot()
    result.plot_campbell(ax)
    if operating_rpm is not None:
        ax.axvline(operating_rpm, color="0.6", ls="-.", lw=0.8, label=f"operating speed {operating_rpm:.0f} rpm")
        ax.legend(fontsize="small")
    ax.set_title(title)
    return _save(fig, path)


def timeline_figure(panels: list[tuple[str, np.ndarray, dict[str, np.ndarray]]], windows: list[dict],
                    events: list[dict], path: Path, *, title: str, max_points: int = 20000) -> Path:
    """Whole-record overview: one panel per instrument (``(ylabel, times, channels)``), windows shaded."""
    fig = _figure(11.0, 2.2 * len(panels) + 1.0)
    axes = np.atleast_1d(fig.subplots(len(panels), 1, sharex=True))
    for ax, (ylabel, times, channels) in zip(axes, panels):
        step = max(1, times.size // max_points)  # decimated for drawing only
        for name, values in channels.items():
            ax.plot(times[::step], values[::step], lw=0.6, label=name)
        for i, window in enumerate(windows):
            ax.axvspan(window["t_start_s"], window["t_end_s"], color=f"C{2 + i % 6}", alpha=0.15)
        for event in events:
            ax.axvline(event["t_s"], color="k", lw=0.4, alpha=0.5)
        ax.set_ylabel(ylabel)
        ax.legend(fontsize="x-small", loc="upper right")
    axes[-1].set_xlabel("simulated time [s] (shaded: analysis windows; lines: rig events)")
    fig.suptitle(title)
    return _save(fig, path)


def _order_bars(ax, groups: dict, ylabel: str, orders=("1X", "2X", "3X")) -> None:
    """Grouped bars: one group per order, one bar per entry of ``groups`` (label -> order -> value); log scale."""
    width = 0.8 / max(len(groups), 1)
    for i, (label, values) in enumerate(groups.items()):
        heights = [values.get(order) for order in orders]
        ax.bar([j + (i - (len(groups) - 1) / 2) * width for j in range(len(orders))],
               [h if h is not None and h > 0 else np.nan for h in heights], width, label=label)
    ax.set_xticks(range(len(orders)), orders)
    ax.set_yscale("log")
    ax.set_ylabel(ylabel)
    ax.legend(fontsize="small")


def runout_comparison_figure(analysed: dict, harmonics: dict, path: Path, *, title: str) -> Path:
    """The orbits of several runout records on one axes (left) and their 1X-3X radial amplitudes (right).

    ``analysed`` maps a label to its RunoutResult (the recorded laser target), ``harmonics`` a label to the
    analyzer's ``harmonics_um``.
    """
    fig = _figure(11.0, 4.5)
    orbit, bars = fig.subplots(1, 2)
    for label, result in analysed.items():
        orbit.plot(result.x * 1e6, result.y * 1e6, lw=0.7,
                   label=f"{label}: RRO {result.rro_pkpk * 1e6:.1f} um pk-pk")
    orbit.set_aspect("equal", adjustable="datalim")
    orbit.set_xlabel("X [um] (instantaneous)")
    orbit.set_ylabel("Y [um] (instantaneous)")
    orbit.legend(fontsize="small")
    orbit.set_title("orbits")
    _order_bars(bars, harmonics, "radial amplitude 0-pk [um]")
    bars.set_title("orders")
    fig.suptitle(title)
    return _save(fig, path)


def order_bars_figure(groups: dict, path: Path, *, title: str, ylabel: str) -> Path:
    """1X, 2X, 3X amplitudes of several sources side by side (``groups``: label -> order -> value)."""
    fig = _figure()
    ax = fig.add_subplot()
    _order_bars(ax, groups, ylabel)
    ax.set_title(title)
    return _save(fig, path)


def bode_figure(curves: dict, path: Path, *, title: str, points: dict | None = None, reference=None,
                critical_rpm=(), rated_rpm=None, amplitude: str = "rro") -> Path:
    """Unbalance response (Bode): amplitude (top) and phase lag (bottom) against speed.

    ``curves``: label -> :class:`mb_sim.rotordynamics.UnbalanceResponse` (solid, then dashed); ``points``: label ->
    ``(speeds_rpm, amplitudes_um, phase_lags_deg or None, marker)``; ``reference``: the dissertation's (rpm, um
    pk-pk) points. ``amplitude`` "rro" plots the 1X RRO pk-pk and the 1X 0-pk along X, "1x" the 0-pk only.
    """
    fig = _figure(9.0, 7.0)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    for i, (label, curve) in enumerate(curves.items()):
        rpm = curve.speeds_hz * 60.0
        style = "-" if i == 0 else "--"
        if amplitude == "rro":
            top.plot(rpm, curve.rro_pkpk_m * 1e6, style, color="C0", lw=1.2, label=f"model 1X RRO pk-pk, {label}")
        top.plot(rpm, curve.amplitude_x_0pk_m * 1e6, style, color="C1", lw=0.9, label=f"model 1X 0-pk (X), {label}")
        bottom.plot(rpm, curve.phase_lag_deg, style, color="C1", lw=0.9, label=label)
    for j, (label, (speeds, values, lags, marker)) in enumerate((points or {}).items()):
        top.plot(speeds, values, marker, ms=7, color=f"C{2 + j}", label=label)
        if lags is not None and any(v is not None for v in lags):
            bottom.plot(speeds, [np.nan if v is None else v for v in lags], marker, ms=7, color=f"C{2 + j}")
    if reference:
        ref_x, ref_y = zip(*reference)
        top.plot(ref_x, ref_y, "k*", ms=11, label="dissertation RRO pk-pk")
    for i, speed in enumerate(critical_rpm):
        for ax in (top, bottom):
            ax.axvline(speed, color="C3", ls=":", lw=1.0,
                       label=f"forward critical speed {speed:.0f} rpm" if i == 0 and ax is top else None)
    if rated_rpm is not None:
        for ax in (top, bottom):
            ax.axvline(rated_rpm, color="0.5", ls="-.", lw=0.9,
                       label=f"rated speed {rated_rpm:.0f} rpm" if ax is top else None)
    top.set_ylabel("1X RRO pk-pk / 1X 0-pk [um]" if amplitude == "rro" else "1X radial amplitude 0-pk [um]")
    top.set_title(title)
    top.legend(fontsize="x-small")
    bottom.set_ylabel("phase lag of X behind\nthe unbalance [deg]")
    bottom.set_ylim(0.0, 360.0)
    bottom.set_yticks([0, 90, 180, 270, 360])
    bottom.set_xlabel("spin speed [rpm]")
    return _save(fig, path)


def mode_shapes_figure(shapes: list, path: Path, *, title: str) -> Path:
    """Mode shapes as ROSS draws them: each station's whirl orbit along the rotor axis (height up).

    One panel per mode: the axis at one instant through the stations, a dot where each orbit starts and a cross
    a quarter period later (the whirl direction).
    """
    n = max(len(shapes), 1)
    fig = _figure(3.6 * n, 4.6)
    for i, shape in enumerate(shapes):
        ax = fig.add_subplot(1, n, i + 1, projection="3d")
        names = list(shape.stations)
        heights = np.array([shape.stations[name][0] * 1e3 for name in names])
        order = np.argsort(heights)
        now = [shape.orbit(name, 5) for name in names]
        for (x, y), z in zip((shape.orbit(name) for name in names), heights):
            ax.plot(x, y, np.full_like(x, z), lw=0.9, color="C0")
        ax.plot([now[k][0][0] for k in order], [now[k][1][0] for k in order], heights[order], "-", color="C3",
                lw=1.4)
        ax.plot([0.0, 0.0], [0.0, 0.0], [heights.min(), heights.max()], color="0.6", lw=0.6, ls="--")
        for k, name in enumerate(names):
            ax.plot([now[k][0][0]], [now[k][1][0]], [heights[k]], "o", color="C3", ms=3)
            ax.plot([now[k][0][1]], [now[k][1][1]], [heights[k]], "x", color="C2", ms=4)
            if i == 0:
                ax.text(1.15, 0.0, heights[k], name, fontsize=6)
        ax.set_xlim(-1.0, 1.0)
        ax.set_ylim(-1.0, 1.0)
        ax.set_xlabel("X", fontsize=7)
        ax.set_ylabel("Y", fontsize=7)
        ax.set_zlabel("height above CM [mm]", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.set_title(f"mode {i + 1}: {shape.frequency_hz:.2f} Hz, zeta {shape.zeta:.4f}\n{shape.whirl} "
                     f"{shape.kind}", fontsize=8)
    fig.suptitle(title)
    return _save(fig, path)


def calibration_figure(residuals: list[dict], names: dict, path: Path, *, title: str) -> Path:
    """Measured against model before and after a fit: one panel per quantity, one column per point.

    ``residuals``: rows of a calibration (``point``, ``quantity``, ``measured``, ``sigma``, ``model_before``,
    ``model``); ``names``: quantity -> axis label (amplitudes saying pk-pk).
    """
    kinds = list(dict.fromkeys(r["quantity"] for r in residuals))
    fig = _figure(4.2 * max(len(kinds), 1), 4.5)
    axes = np.atleast_1d(fig.subplots(1, max(len(kinds), 1)))
    for ax, kind in zip(axes, kinds):
        rows = [r for r in residuals if r["quantity"] == kind]
        at = np.arange(len(rows))

        def values(key, rows=rows):
            return [np.nan if r.get(key) is None else r[key] for r in rows]
        ax.errorbar(at, values("measured"), yerr=values("sigma"), fmt="ks", ms=6, capsize=4, label="measured (1-sigma)")
        ax.plot(at - 0.12, values("model_before"), "o", mfc="none", color="C0", ms=7, label="model before the fit")
        ax.plot(at + 0.12, values("model"), "o", color="C1", ms=7, label="model after the fit")
        ax.set_xticks(at, [r["point"] for r in rows], rotation=20, ha="right", fontsize=7)
        ax.set_ylabel(names.get(kind, kind))
        ax.legend(fontsize="x-small")
    fig.suptitle(title)
    return _save(fig, path)


def ellipses_figure(ellipses: list, one_sigma: list, starts: dict, units: dict, path: Path, *, title: str) -> Path:
    """Confidence ellipses of each pair of fitted parameters (one panel per pair), 1-sigma ones dashed.

    ``ellipses`` and ``one_sigma``: :class:`mb_campaigns.report.calibration.Ellipse` of the same pairs; ``starts``:
    the starting values (crosses, where they fall within three times the ellipse's extent).
    """
    n = max(len(ellipses), 1)
    columns = min(n, 3)
    rows = int(np.ceil(n / columns))
    fig = _figure(3.8 * columns, 3.6 * rows)
    axes = np.atleast_1d(fig.subplots(rows, columns)).ravel()
    for ax, ellipse, inner in zip(axes, ellipses, one_sigma):
        (a, b), (ca, cb) = ellipse.names, ellipse.center
        outline = ellipse.points()
        ax.plot(outline[0], outline[1], "-", color="C0", lw=1.2, label=f"{100 * ellipse.confidence:g} %")
        inside = inner.points()
        ax.plot(inside[0], inside[1], "--", color="C0", lw=0.9, label="1-sigma")
        ax.plot([ca], [cb], "o", color="C1", ms=5, label="fitted")
        span = np.ptp(outline, axis=1)
        sa, sb = starts.get(a), starts.get(b)
        if sa is not None and sb is not None and abs(sa - ca) <= 3 * span[0] and abs(sb - cb) <= 3 * span[1]:
            ax.plot([sa], [sb], "kx", ms=6, label="start")
        ax.set_xlabel(f"{a} [{units.get(a, '')}]")
        ax.set_ylabel(f"{b} [{units.get(b, '')}]")
        ax.set_title(f"{a}, {b}: correlation {ellipse.correlation:+.2f}", fontsize=9)
        ax.ticklabel_format(style="sci", scilimits=(-3, 4), useOffset=False)
        ax.legend(fontsize="x-small")
    for ax in axes[len(ellipses):]:
        ax.set_visible(False)
    fig.suptitle(title)
    return _save(fig, path)


def monitor_trend_figure(trend: dict, faults: list[dict], path: Path, *, title: str) -> Path:
    """The vibration monitor's figures over time, one point per window, with each fault's onset and detection.

    ``trend`` (arrays over the windows): ``t_s`` (window ends), ``velocity_rms`` (2, n) [m/s RMS], ``zone_limits``
    [m/s RMS], ``amplitude_1x`` (2, n) and ``baseline_1x`` (2,) [m/s^2 0-pk], ``change_1x`` and ``limit_1x``
    (n,) [m/s^2 0-pk] (NaN while learning), ``balance`` (the X/Y 1X ratio over the baseline's) and
    ``balance_limit`` (n,) [-] (the factor it may move by either way; NaN where not known),
    ``alarms`` {check: (n,) bool} and ``categories`` {check: category}. ``faults``: ``number``, ``onset_s``,
    ``end_s``, ``detected_s`` (None when missed).
    """
    fig = _figure(12.0, 12.0)
    axes = fig.subplots(5, 1, sharex=True, height_ratios=(1, 1, 1, 1, 1.2))
    t = np.asarray(trend["t_s"])
    vel, amp = np.asarray(trend["velocity_rms"]) * 1e3, np.asarray(trend["amplitude_1x"])
    vel = np.where(vel > 0, vel, np.nan)
    ax = axes[0]
    for axis, name in enumerate("XY"):
        ax.semilogy(t, vel[axis], ".-", lw=0.8, ms=3, label=f"velocity {name}, 10-1000 Hz")
    for limit, name in zip(trend["zone_limits"], ("A/B", "B/C", "C/D")):
        ax.axhline(limit * 1e3, color="0.5", ls=":", lw=0.8)
        ax.text(t[0] if t.size else 0.0, limit * 1e3, f" zone {name}", fontsize=7, va="bottom", color="0.4")
    known = vel[np.isfinite(vel) & (vel > 0)]
    if known.size:  # a dead channel reads 0: drawn at the bottom, not decades below
        ax.set_ylim(0.3 * np.percentile(known, 5), 1.5 * max(np.max(known), trend["zone_limits"][-1] * 1e3))
    ax.set_ylabel("velocity [mm/s RMS]")
    ax = axes[1]
    for axis, name in enumerate("XY"):
        ax.plot(t, amp[axis], ".-", lw=0.8, ms=3, color=f"C{axis}", label=f"1X {name}")
        if trend.get("baseline_1x") is not None:
            ax.axhline(trend["baseline_1x"][axis], color=f"C{axis}", ls="--", lw=0.8, label=f"baseline 1X {name}")
    ax.set_ylabel("1X [m/s^2 0-pk]")
    ax = axes[2]
    ax.plot(t, trend["change_1x"], ".-", lw=0.8, ms=3, color="C2", label="1X change |V - V0| (larger axis)")
    ax.plot(t, trend["limit_1x"], "--", lw=0.9, color="C3", label="acceptance radius")
    ax.set_yscale("log")
    ax.set_ylabel("1X change [m/s^2 0-pk]")
    ax = axes[3]
    ax.plot(t, trend["balance"], ".-", lw=0.8, ms=3, color="C4", label="X/Y 1X ratio over the baseline's")
    limit = np.asarray(trend["balance_limit"])
    ax.plot(t, limit, "--", lw=0.9, color="C3", label="limits")
    ax.plot(t, 1.0 / limit, "--", lw=0.9, color="C3")
    ax.set_ylabel("axis balance [-]")
    ax = axes[4]
    names = list(trend["alarms"])
    for row, name in enumerate(names):
        on = np.asarray(trend["alarms"][name], dtype=bool)
        sensor = trend["categories"].get(name) == "sensor"
        ax.plot(t[on], np.full(on.sum(), row), "s", ms=4, color="C1" if sensor else "C0")
    ax.set_yticks(range(len(names)), [f"{n} ({trend['categories'].get(n, '')})" for n in names], fontsize=7)
    ax.set_ylim(-0.7, len(names) - 0.3)
    ax.set_ylabel("check in alarm")
    for ax in axes:
        for f in faults:
            ax.axvline(f["onset_s"], color="k", lw=0.8, alpha=0.6)
            ax.axvspan(f["onset_s"], f["end_s"], color="0.85", alpha=0.4, lw=0)
            if f.get("detected_s") is not None:
                ax.axvline(f["detected_s"], color="C3", ls="--", lw=0.9, alpha=0.8)
    top = axes[0]
    for f in faults:
        top.text(f["onset_s"], 1.02, str(f["number"]), transform=top.get_xaxis_transform(), fontsize=8,
                 ha="center", va="bottom")
    for ax in axes[:4]:
        ax.legend(fontsize="x-small", loc="upper right")
    axes[-1].set_xlabel("simulated time [s] (one point per window, at its end; black: injection, shaded: the "
                        "fault, red dashed: its detection)")
    fig.suptitle(title)
    return _save(fig, path)
