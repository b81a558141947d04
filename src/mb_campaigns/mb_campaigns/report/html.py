"""The campaign report: ``run_dir/report.html`` with its PNG figures in ``run_dir/figures/``.

:func:`build_report` reads ``results.json`` and the recording(s) a campaign wrote, re-runs the analyses on the
recorded instrument signals inside the procedure's windows only to draw them (the numbers in the tables are the
campaign's), and writes one self-contained HTML page (inline style, figures referenced relatively). A missing
topic, window or key gives a note in the report, never an exception.
"""

from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np

from mb_analysis.damping import log_decrement
from mb_analysis.friction import fit_friction_curve
from mb_analysis.runout import runout_figures
from mb_campaigns.report import figures
from mb_campaigns.report.records import Recording, Stream, load_recording
from mb_campaigns.report.values import (
    CH5_VIBRATION_MG,
    DISSERTATION,
    RRO_BY_SPEED,
    RRO_BY_UNBALANCE,
    number_or_none,
    reported_values,
)

__all__ = ["build_report"]

ACCELEROMETER = "/sensors/accelerometer"
LASER = "/sensors/laser_displacement"
TACHOMETER = "/sensors/tachometer"
TORQUE_METER = "/sensors/torque_meter"
HAMMER = "/sensors/hammer_force"
BLOCK_TOPICS = {ACCELEROMETER, LASER, TACHOMETER, TORQUE_METER, HAMMER}

#: Record after an impulse used when the campaign gave no window for it [s].
FALLBACK_DECAY_S = 2.0

CAMPBELL_MAX_RPM = 7000.0

_STYLE = """
body { font-family: sans-serif; margin: 2em; max-width: 1200px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }
th { background: #eee; }
td.num { text-align: right; font-family: monospace; }
tr.assumed td { background: #fff4d6; }
.note { background: #fdecea; border-left: 4px solid #c0392b; padding: 0.3em 0.8em; margin: 0.3em 0; }
figure { margin: 1em 0; } figcaption { font-size: 0.9em; color: #444; }
img { max-width: 100%; border: 1px solid #ddd; }
"""


def _esc(value) -> str:
    return html.escape(str(value))


def _plain(value) -> str:
    number = number_or_none(value)
    return f"{number:.4g}" if number is not None else str(value)


def _has_window(item: dict) -> bool:
    """True when ``item`` gives a start and an end time."""
    return number_or_none(item.get("t_start_s")) is not None and number_or_none(item.get("t_end_s")) is not None


def _fmt(value) -> str:
    """Numbers to 4 significant figures, None as a dash, other things as text."""
    if value is None:
        return "&mdash;"
    if isinstance(value, bool):
        return _esc(value)
    number = number_or_none(value)
    if number is not None:
        return f"{number:.4g}"
    if isinstance(value, dict):
        return _esc(", ".join(f"{k} {_plain(v)}" for k, v in value.items()))
    if isinstance(value, (list, tuple)):
        return _esc(", ".join(_plain(v) for v in value))
    return _esc(value)


def _table(headers: list[str], rows: list[list], row_classes: list[str] | None = None) -> str:
    head = "".join(f"<th>{_esc(h)}</th>" for h in headers)
    body = []
    for i, row in enumerate(rows):
        cls = f' class="{row_classes[i]}"' if row_classes and row_classes[i] else ""
        cells = "".join(f'<td class="num">{_fmt(c)}</td>' if number_or_none(c) is not None else f"<td>{_fmt(c)}</td>"
                        for c in row)
        body.append(f"<tr{cls}>{cells}</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


class _Report:
    """Sections, figures and notes gathered while the report is built."""

    def __init__(self, run_dir: Path):
        self.run_dir = run_dir
        self.figure_dir = run_dir / "figures"
        self.parts: list[str] = []
        self.notes: list[str] = []
        self.figures: list[Path] = []

    def section(self, title: str) -> None:
        self.parts.append(f"<h2>{_esc(title)}</h2>")

    def text(self, text: str) -> None:
        self.parts.append(f"<p>{_esc(text)}</p>")

    def raw(self, markup: str) -> None:
        self.parts.append(markup)

    def note(self, text: str) -> None:
        self.notes.append(text)
        self.parts.append(f'<p class="note">{_esc(text)}</p>')

    def figure(self, name: str, caption: str, draw) -> None:
        """Draw a figure with ``draw(path)``; a failure becomes a note, not an exception."""
        path = self.figure_dir / f"{name}.png"
        try:
            draw(path)
        except Exception as error:  # noqa: BLE001 - a figure that cannot be drawn must not lose the report
            self.note(f"figure {name} not drawn: {type(error).__name__}: {error}")
            return
        self.figures.append(path)
        self.parts.append(f'<figure><img src="figures/{_esc(path.name)}" alt="{_esc(caption)}">'
                          f"<figcaption>{_esc(caption)}</figcaption></figure>")


class _Recordings:
    """Recordings loaded once each, by path (relative paths are taken from the run folder)."""

    def __init__(self, run_dir: Path, report: _Report):
        self.run_dir = run_dir
        self.report = report
        self.loaded: dict[str, Recording] = {}

    def get(self, path) -> Recording | None:
        if not path:
            return None
        candidate = Path(path)
        if not candidate.is_absolute() and not candidate.exists():
            candidate = self.run_dir / candidate
        key = str(candidate)
        if key not in self.loaded:
            recording = load_recording(candidate, BLOCK_TOPICS)
            for note in recording.notes:
                self.report.note(note)
            self.loaded[key] = recording
        return self.loaded[key]

    def stream(self, path, topic: str, purpose: str) -> Stream | None:
        recording = self.get(path)
        if recording is None:
            self.report.note(f"{purpose}: no recording named in results.json")
            return None
        stream = recording.streams.get(topic)
        if stream is None:
            self.report.note(f"{purpose}: topic {topic} is not in the recording {path}")
        return stream


def _load_results(run_dir: Path, report: _Report) -> dict:
    path = run_dir / "results.json"
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as error:
        report.note(f"results.json not readable ({error}); the report shows what the recording gives")
        return {}
    if not isinstance(data, dict):
        report.note("results.json does not hold an object")
        return {}
    return data


def _model_params(data: dict, report: _Report) -> dict:
    """Every parameter for the model (the run's values over the defaults)."""
    from mb_sim.params import default_params

    params = default_params()
    given = data.get("params")
    if not isinstance(given, dict) or not given:
        report.note("results.json gives no parameters: the wang2005 defaults are shown and used for the "
                    "linearised model")
        return params
    params.update({k: float(v) for k, v in given.items() if number_or_none(v) is not None})
    return params


def _window_of(windows: list[dict], label: str | None, time_s: float | None, index: int, kinds: tuple):
    """The window of a procedure step, or None.

    Looked for by label (exact, then contained in the window's label), then as the window of one of ``kinds``
    (a kind containing one of them) that starts nearest before ``time_s`` and holds it, then as the
    ``index``-th window of those kinds. When no window has one of the kinds, every window is a candidate.
    """
    usable = [w for w in windows if isinstance(w, dict) and _has_window(w)]
    candidates = [w for w in usable if any(k in str(w.get("kind", "")) for k in kinds)] or usable
    if label:
        for window in usable:
            if window.get("label") == label:
                return window
        for window in candidates:
            if label in str(window.get("label", "")):
                return window
    if time_s is not None:
        holding = [w for w in candidates if w["t_start_s"] - 0.5 <= time_s < w["t_end_s"]]
        if holding:
            return min(holding, key=lambda w: abs(w["t_start_s"] - time_s))
    return candidates[index] if index < len(candidates) else None


def _recording_of(data: dict, item: dict | None = None):
    """The recording of a procedure step: its own, else its run's (the bag folder), else the campaign's first."""
    item = item or {}
    if item.get("recording"):
        return item["recording"]
    for run in data.get("runs") or []:
        if isinstance(run, dict) and run.get("label") == item.get("run", run.get("label")) and run.get("recordings"):
            files = run["recordings"]
            return str(Path(files[0]).parent) if len(files) > 1 else files[0]
    return data.get("recording")


# -- campaign sections ---------------------------------------------------------------------------------------------

def _impulse_section(report: _Report, recordings: _Recordings, data: dict, params: dict) -> None:
    damping = (data.get("results") or {}).get("damping")
    report.section("Impulse tests: free decay and log decrement")
    if not isinstance(damping, dict):
        report.note("results.json has no damping results")
        return
    cases = [c for c in damping.get("cases", []) or [] if isinstance(c, dict)] or [damping]
    headers = ["case", "preset", "mu [-]", "zeta [-]", "fn [Hz]", "fd [Hz]", "delta [-]", "k [N/m]",
               "c [N s/m]", "status", "linear model pivot", "linear fn [Hz]", "linear zeta [-]"]
    rows = []
    for case in cases:
        linear = case.get("linear") or {}
        rows.append([case.get("label", "main"), case.get("preset", data.get("preset")), case.get("mu"),
                     case.get("zeta"), case.get("fn_hz"), case.get("fd_hz"), case.get("delta"),
                     case.get("k_n_per_m"), case.get("c_ns_per_m"), case.get("status"), linear.get("pivot"),
                     linear.get("fn_hz"), linear.get("zeta")])
    report.raw(_table(headers, rows))
    windows = data.get("windows") or []
    for i, case in enumerate(cases):
        label = str(case.get("label", f"case {i + 1}"))
        impulse_s = number_or_none(case.get("impulse_time_s"))
        window = _window_of(windows, label, impulse_s, i, ("decay", "impulse"))
        if window is None and impulse_s is not None:
            window = {"t_start_s": impulse_s, "t_end_s": impulse_s + FALLBACK_DECAY_S}
            report.note(f"{label}: no window in results.json; the {FALLBACK_DECAY_S:g} s after the impulse "
                        f"at {impulse_s:.3f} s are shown")
        if window is None:
            report.note(f"{label}: no decay window and no impulse time in results.json; no decay figure")
            continue
        accel = recordings.stream(_recording_of(data, {**window, **case}), ACCELEROMETER, f"{label} decay")
        if accel is None:
            continue
        t0, t1 = float(window["t_start_s"]), float(window["t_end_s"])
        times, channels = accel.window(t0, t1)
        x = channels.get("x")
        if x is None or x.size < 16:
            report.note(f"{label}: the accelerometer holds {0 if x is None else x.size} samples of channel x "
                        f"in the window {t0:.3f}-{t1:.3f} s; no decay figure")
            continue
        result = log_decrement(x, accel.sample_rate_hz, mass_kg=params.get("m"))
        tag = f"impulse_{i + 1}"
        summary = (f"zeta {result.zeta:.4f}, fn {result.fn_hz:.2f} Hz from {result.peaks_used} peaks"
                   if result.ok else f"log decrement: {result.status_text}")
        report.figure(f"{tag}_decay", f"{label}: accelerometer X after the impulse, window {t0:.3f}-{t1:.3f} s "
                      f"of simulated time; the peaks used by the log decrement are marked ({summary})",
                      lambda p: figures.decay_figure(result, p, title=f"{label}: free decay", t_offset_s=t0))
        freqs, amplitude = figures.amplitude_spectrum(x, accel.sample_rate_hz)
        linear = case.get("linear") or {}
        marks = {"log decrement fn": result.fn_hz if result.ok else None,
                 f"linear model fn ({linear.get('pivot', '?')} pivot)": number_or_none(linear.get("fn_hz"))}
        report.figure(f"{tag}_spectrum", f"{label}: amplitude spectrum of the accelerometer X decay",
                      lambda p: figures.spectrum_figure(
                          freqs, amplitude, p, title=f"{label}: spectrum of the decay",
                          ylabel="acceleration X amplitude 0-pk [m/s^2] (Hann)", marks=marks, f_max_hz=100.0))


def _runout_at(report: _Report, recordings: _Recordings, path, window: dict, label: str, tag: str,
               speed_hz: float | None) -> None:
    """Time trace, orbit, 3-D trajectory and order spectrum of the laser target in one window."""
    laser = recordings.stream(path, LASER, f"{label} runout")
    if laser is None:
        return
    t0, t1 = float(window["t_start_s"]), float(window["t_end_s"])
    times, channels = laser.window(t0, t1)
    if "x" not in channels or "y" not in channels or times.size < 16:
        report.note(f"{label}: the laser holds {times.size} samples in the window {t0:.3f}-{t1:.3f} s; "
                    "no runout figures")
        return
    tach = recordings.get(path).streams.get(TACHOMETER)
    angle = None
    if tach is not None and "angle" in tach.channels:
        tach_t, tach_c = tach.window(t0 - 1.0 / tach.sample_rate_hz, t1 + 1.0 / tach.sample_rate_hz)
        good = np.isfinite(tach_c["angle"])
        if good.sum() >= 2:
            angle = np.interp(times, tach_t[good], tach_c["angle"][good])
    if angle is None:
        report.note(f"{label}: no tachometer angle in the window; the order spectrum assumes a constant "
                    f"{speed_hz} Hz")
    result = runout_figures(channels["x"], channels["y"], laser.sample_rate_hz,
                            speed_hz=None if angle is not None else speed_hz, shaft_angle=angle,
                            gaps=int(np.isnan(channels["x"]).any()))
    if not result.ok:
        report.note(f"{label}: runout analysis of the window {t0:.3f}-{t1:.3f} s: {result.status_text}")
        return
    caption = f"{label}: laser target, window {t0:.3f}-{t1:.3f} s, {result.revolutions} whole revolutions"
    report.figure(f"{tag}_time_orbit", f"{caption}: X and Y against time, and the orbit",
                  lambda p: figures.runout_time_orbit_figure(result, p, title=f"{label}: laser target"))
    n = result.x.size
    report.figure(f"{tag}_trajectory", f"{caption}: 3-D trajectory (X, Y against time)",
                  lambda p: figures.trajectory_figure(times[:n], result.x, result.y, p,
                                                      title=f"{label}: trajectory of the laser target"))
    report.figure(f"{tag}_orders", f"{caption}: order spectrum of the radial displacement, orders marked",
                  lambda p: figures.order_spectrum_figure(result, p, title=f"{label}: order spectrum"))


def _runout_results_table(report: _Report, runout: dict) -> None:
    harmonics = runout.get("harmonics_um") or {}
    rows = [["RRO (root-sum-square of X and Y)", runout.get("rro_um"), "um pk-pk"],
            ["RRO_x", runout.get("rro_x_um"), "um pk-pk"], ["RRO_y", runout.get("rro_y_um"), "um pk-pk"]]
    rows += [[f"{order} radial amplitude", value, "um 0-pk"] for order, value in harmonics.items()]
    report.raw(_table(["quantity", "value", "unit"], rows))


def _runout_table(report: _Report, points: list[dict]) -> None:
    headers = ["point", "speed [rpm]", "U [kg m]", "RRO [um pk-pk]", "RRO_x [um pk-pk]", "RRO_y [um pk-pk]",
               "1X [um 0-pk]", "2X [um 0-pk]", "3X [um 0-pk]", "window [s]", "status"]
    rows = [[p.get("label"), p.get("speed_rpm"), p.get("U_kg_m"), p.get("rro_um"), p.get("rro_x_um"),
             p.get("rro_y_um"), *((p.get("harmonics_um") or {}).get(k) for k in ("1X", "2X", "3X")),
             f"{p['t_start_s']:.3f}-{p['t_end_s']:.3f}" if _has_window(p) else None, p.get("status")]
            for p in points]
    report.raw(_table(headers, rows))


def _runout_points(report: _Report, recordings: _Recordings, data: dict, params: dict, points: list[dict],
                   tag: str) -> None:
    """Runout figures of each point, in its own window of its own run's recording."""
    windows = data.get("windows") or []
    for i, point in enumerate(points):
        label = str(point.get("label") or f"{point.get('speed_rpm', '?')} rpm, U = {point.get('U_kg_m', '?')} kg m")
        window = _window_of(windows, point.get("label"), None, i, ("runout", "record", "steady"))
        if _has_window(point):
            window = {**(window or {}), **point}
        if window is None:
            report.note(f"runout point {label}: no window in results.json; no runout figures")
            continue
        speed = number_or_none(point.get("speed_rpm"))
        _runout_at(report, recordings, _recording_of(data, window), window, label,
                   tag if len(points) == 1 else f"{tag}_{i + 1}",
                   speed / 60.0 if speed else params.get("speed_hz"))


def _runout_section(report: _Report, recordings: _Recordings, data: dict, params: dict) -> None:
    report.section("Runout at the laser target")
    runout = (data.get("results") or {}).get("runout")
    if not isinstance(runout, dict):
        report.note("results.json has no runout results")
        runout = {}
    points = [p for p in runout.get("points", []) or [] if isinstance(p, dict)] or [runout]
    _runout_table(report, points)
    _runout_points(report, recordings, data, params, points, "runout")


def _sweep_section(report: _Report, recordings: _Recordings, data: dict, params: dict, swept: str) -> None:
    by_speed = swept == "speed_rpm"
    report.section("Runout against speed" if by_speed else "Runout against unbalance")
    runout = (data.get("results") or {}).get("runout")
    if not isinstance(runout, dict):
        report.note("results.json has no runout results")
        return
    points = [p for p in runout.get("points", []) or [] if isinstance(p, dict)]
    if not points:
        values = runout.get("speeds_rpm" if by_speed else "U_kg_m") or []
        points = [{swept: v, "rro_um": r} for v, r in zip(values, runout.get("rro_um") or [])]
    _runout_table(report, points)
    plotted = [p for p in points
               if number_or_none(p.get(swept)) is not None and number_or_none(p.get("rro_um")) is not None]
    if plotted:
        def column(key):
            values = [number_or_none(p.get(key)) for p in plotted]
            return None if any(v is None for v in values) else values

        ones = [number_or_none((p.get("harmonics_um") or {}).get("1X")) for p in plotted]
        report.figure(
            "sweep_rro", "RRO (pk-pk) at each sweep point beside the dissertation's "
            + ("Fig. 2-13" if by_speed else "Fig. 2-15"),
            lambda p: figures.sweep_figure(
                column(swept), column("rro_um"), p, rro_x_um=column("rro_x_um"), rro_y_um=column("rro_y_um"),
                harmonics_1x_um=None if None in ones else ones,
                xlabel="spin speed [rpm]" if by_speed else "unbalance U [kg m]",
                title="RRO against speed" if by_speed else "RRO against unbalance (3000 rpm)",
                reference=RRO_BY_SPEED if by_speed else RRO_BY_UNBALANCE))
    else:
        report.note("no sweep point with both the swept value and an RRO; no sweep figure")
    _runout_points(report, recordings, data, params, points, "point")


def _friction_section(report: _Report, data: dict) -> None:
    report.section("Friction torque against speed")
    friction = (data.get("results") or {}).get("friction")
    if not isinstance(friction, dict):
        report.note("results.json has no friction results")
        return
    speeds, torques = friction.get("speeds_rpm") or [], friction.get("torques_nm") or []
    report.raw(_table(["speed [rpm]", "friction torque (mean) [N m]"], [list(r) for r in zip(speeds, torques)]))
    reference = friction.get("reference") or {}
    report.raw(_table(["quantity", "value", "unit"], [
        ["slope", friction.get("slope_nm_per_rpm"), "N m/rpm"], ["intercept", friction.get("intercept_nm"), "N m"],
        ["ratio to the ball-bearing reference", friction.get("ratio_to_reference"), "-"],
        *[[f"reference {k}", v, ""] for k, v in reference.items()]]))
    if len(speeds) < 2 or len(speeds) != len(torques):
        report.note("fewer than two friction points; no friction figure")
        return
    curve = fit_friction_curve(speeds, torques)
    report.figure("friction", "drive torque against speed with the least-squares line and the ball-bearing "
                  "reference of Fig. 2-16 (4.209e-4 N m at 3840 rpm, line through the origin assumed)",
                  lambda p: figures.friction_figure(curve, p, title="friction torque against speed"))


def _motor_section(report: _Report, data: dict) -> None:
    report.section("MMB motor beside the micro ball-bearing motor (Chapter 5)")
    comparison = (data.get("results") or {}).get("motors")
    if not isinstance(comparison, dict) or not comparison.get("motors"):
        report.note("results.json has no motor comparison")
        return
    motors = comparison["motors"]
    rows = []
    for label, motor in motors.items():
        h = motor.get("housing_vibration") or {}
        rows.append([label, motor.get("preset"), h.get("pkpk_mg"), h.get("zero_pk_1x_mg"), h.get("rms_mg"),
                     motor.get("dissertation_vibration_pkpk_mg"), h.get("force_1x_0pk_n"), motor.get("rro_um")])
    report.raw(_table(["motor", "preset", "housing pk-pk [mG]", "housing 1X 0-pk [mG]", "housing RMS [mG]",
                       "dissertation pk-pk [mG]", "force on the stator 1X 0-pk [N]", "RRO pk-pk [um]"], rows))
    lower = comparison.get("lower_pct") or {}
    report.raw(_table(["MMB vs MBB, % lower", "rig", "dissertation"], [
        ["pk-pk", lower.get("pkpk"), comparison.get("dissertation_lower_pct")], ["1X 0-pk", lower.get("zero_pk_1x"), None],
        ["RMS", lower.get("rms"), None]]))
    report.text("Housing vibration: the force the bearing planes and the pivot put on the stator, F_unbalance - "
                "m a_cm, over the assumed housing + table mass (mb_sim.model.housing). Both motors carry the same "
                "unbalance and run below their first critical speed, so both pass on about U wz^2: the rig does "
                "not show the dissertation's 21 % lower vibration of the MMB motor (a source the rig does not "
                "model, such as ball-bearing waviness or ball-pass excitation, or a different unbalance of the "
                "rebuilt rotor, would be needed).")
    friction_rows = []
    for label, motor in motors.items():
        f = motor.get("friction") or {}
        for speed, torque, model in zip(f.get("speeds_rpm", []), f.get("torques_nm", []), f.get("model_torque_nm", [])):
            friction_rows.append([label, speed, torque, model])
    report.raw(_table(["motor", "speed [rpm]", "friction torque loss, torque meter [N m]", "model [N m]"],
                      friction_rows))
    report.figure("motors", "friction torque loss against speed of both motors (rig points through the torque "
                  "meter, model lines; dashed: the dissertation's 'under 1.93e-4 N m' for the MMB motor) and their "
                  "housing vibration beside the dissertation's pk-pk (Fig. 5-10)",
                  lambda p: figures.motor_comparison_figure(motors, p, title="MMB and MBB motors at 1850 rpm",
                                                            friction_limit_nm=DISSERTATION["mmb_friction_max"][1],
                                                            reported_pkpk_mg=CH5_VIBRATION_MG))


def _run_up_section(report: _Report, recordings: _Recordings, data: dict, critical_rpm: list) -> None:
    report.section("Run-up through the critical speed")
    run_up = (data.get("results") or {}).get("run_up")
    if not isinstance(run_up, dict):
        report.note("results.json has no run-up results")
        return
    linear = run_up.get("linear_critical_speeds_rpm") or critical_rpm
    report.raw(_table(["quantity", "value", "unit"], [
        ["speed of the 1X amplitude peak", run_up.get("peak_speed_rpm"), "rpm"],
        ["linear critical speeds (sliding pivot)", linear, "rpm"]]))
    speeds, amplitude = run_up.get("speeds_rpm") or [], run_up.get("amplitude_1x_um") or []
    if len(speeds) >= 2 and len(speeds) == len(amplitude):
        report.figure("run_up_1x", "1X radial amplitude (0-pk) of the laser target against speed, the measured "
                      "peak and the linear critical speeds marked",
                      lambda p: figures.run_up_figure(speeds, amplitude, p, title="run-up: 1X amplitude",
                                                      peak_rpm=number_or_none(run_up.get("peak_speed_rpm")),
                                                      critical_rpm=[s for s in linear if number_or_none(s) is not None],
                                                      reference_rpm=1305.0))
    else:
        report.note("the run-up results hold no 1X amplitude curve; no run-up figure")
    window = _window_of(data.get("windows") or [], None, None, 0, ("run-up", "run_up", "ramp"))
    recording = recordings.get(_recording_of(data, window))
    laser = recording.streams.get(LASER) if recording else None
    if laser is not None:
        times, channels = laser.window(window["t_start_s"], window["t_end_s"]) if window else (
            laser.times_s, laser.channels)
        step = max(1, times.size // 20000)
        if times.size:
            report.figure("run_up_trajectory", "3-D trajectory of the laser target during the run-up",
                          lambda p: figures.trajectory_figure(times[::step], channels["x"][::step],
                                                              channels["y"][::step], p,
                                                              title="run-up: trajectory of the laser target"))


def _campbell_section(report: _Report, params: dict) -> list:
    """The Campbell diagram and critical speeds of the linearised model; returns the critical speeds [rpm]."""
    from mb_sim.linear import campbell

    report.section("Linearised model: Campbell diagram")
    try:
        result = campbell(params, np.linspace(0.0, CAMPBELL_MAX_RPM / 60.0, 141))
    except ValueError as error:
        report.note(f"linearised model not evaluated: {error}")
        return []
    critical = [60.0 * s for s in result.critical_speeds_hz]
    report.raw(_table(["quantity", "value", "unit"], [
        ["critical speeds (forward, sliding pivot)", critical or None, "rpm"],
        ["dissertation's first critical speed", 1305.0, "rpm"]]))
    speed_hz = number_or_none(params.get("speed_hz"))
    report.figure("campbell", f"Campbell diagram over 0-{CAMPBELL_MAX_RPM:.0f} rpm with the 1X line "
                  "(sliding pivot); red dots: critical speeds",
                  lambda p: figures.campbell_figure(result, p, title="Campbell diagram",
                                                    operating_rpm=speed_hz * 60.0 if speed_hz else None))
    return critical


def _timeline_section(report: _Report, recordings: _Recordings, data: dict) -> None:
    """One overview figure per run of the campaign (each run has its own recording and time axis)."""
    runs = [r for r in data.get("runs") or [] if isinstance(r, dict) and r.get("recordings")] or [{}]
    for i, run in enumerate(runs):
        name = run.get("label", "")
        recording = recordings.get(_recording_of(data, {"run": name} if name else None))
        if recording is None or not recording.streams:
            report.note(f"run {name}: no instrument stream could be read from the recording; no overview")
            continue
        panels = []
        for topic, ylabel, scale in ((ACCELEROMETER, "acceleration, inst. [m/s^2]", 1.0),
                                     (LASER, "laser, inst. [um]", 1e6),
                                     (TACHOMETER, "speed [rpm]", 60.0), (TORQUE_METER, "drive torque [N m]", 1.0),
                                     (HAMMER, "hammer, inst. [N]", 1.0)):
            stream = recording.streams.get(topic)
            if stream is not None:
                channels = {k: v * scale for k, v in stream.channels.items()
                            if not (topic == TACHOMETER and k != "speed")}
                panels.append((ylabel, stream.times_s, channels))
        windows = [w for w in data.get("windows") or []
                   if isinstance(w, dict) and _has_window(w) and w.get("run", name) == name]
        title = f"record overview, run {name}" if name else "record overview"
        report.figure("timeline" if len(runs) == 1 else f"timeline_{i + 1}",
                      f"{title}: instrument signals over simulated time (instantaneous values), the analysis "
                      "windows shaded, rig events as vertical lines",
                      lambda p: figures.timeline_figure(panels, windows, recording.events, p, title=title))


# -- tables --------------------------------------------------------------------------------------------------------

def _reported_table(rows: list[dict]) -> str:
    table_rows = [[r.get("quantity"), r.get("rig"), r.get("dissertation"), r.get("unit"),
                   None if r.get("relative_difference") is None else 100.0 * r["relative_difference"],
                   r.get("note")] for r in rows]
    return _table(["quantity", "rig", "dissertation", "unit", "(rig - dissertation) / dissertation [%]", "note"],
                  table_rows)


def _parameter_table(data: dict, params: dict) -> str:
    from mb_sim.params import PARAMS

    given = data.get("params") if isinstance(data.get("params"), dict) and data.get("params") else params
    assumed = set(data.get("assumed") or [])
    rows, classes = [], []
    for name, value in given.items():
        spec = PARAMS.get(name)
        flagged = name in assumed or bool(spec and spec.assumed)
        rows.append([name, value, spec.unit if spec else "?", spec.source if spec else "not in the parameter table",
                     "ASSUMED" if flagged else "", spec.description if spec else ""])
        classes.append("assumed" if flagged else "")
    return _table(["parameter", "value", "unit", "source", "assumed", "description"], rows, classes)


def _windows_table(data: dict) -> str:
    rows = [[w.get("label"), w.get("kind"), w.get("t_start_s"), w.get("t_end_s")]
            for w in data.get("windows") or [] if isinstance(w, dict)]
    return _table(["step", "kind", "start [s]", "end [s]"], rows)


def build_report(run_dir) -> Path:
    """Write ``run_dir/report.html`` and its figures (``run_dir/figures/*.png``) for one campaign run.

    Parameters
    ----------
    run_dir : str or Path
        The run folder holding ``results.json`` (and, where it names relative paths, the recordings).

    Returns
    -------
    Path
        The report file.
    """
    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    report = _Report(run_dir)
    data = _load_results(run_dir, report)
    recordings = _Recordings(run_dir, report)
    params = _model_params(data, report)
    campaign = str(data.get("campaign", "unknown"))
    results = data.get("results") if isinstance(data.get("results"), dict) else {}

    body_start = len(report.parts)
    if campaign == "impulse":
        _impulse_section(report, recordings, data, params)
    elif campaign == "runout":
        _runout_section(report, recordings, data, params)
    elif campaign == "speed-sweep":
        _sweep_section(report, recordings, data, params, "speed_rpm")
    elif campaign == "unbalance-sweep":
        _sweep_section(report, recordings, data, params, "U_kg_m")
    elif campaign == "friction":
        _friction_section(report, data)
    elif campaign == "mmb":
        _runout_section(report, recordings, data, params)
        _motor_section(report, data)
    elif campaign != "run-up":
        report.note(f"campaign {campaign!r} is not one the report knows; only the common parts are shown")
    critical = _campbell_section(report, params)
    if campaign == "run-up":
        _run_up_section(report, recordings, data, critical)
    if data.get("recording"):
        report.section("Record overview")
        _timeline_section(report, recordings, data)
    else:
        report.note("results.json names no recording; no figures from recorded signals")
    sections = report.parts[body_start:]

    summary = _table(["item", "value"], [
        ["campaign", campaign], ["preset", data.get("preset")], ["presets", data.get("presets")],
        ["started", data.get("started")], ["wall time [s]", data.get("wall_s")],
        ["recordings", data.get("recordings") or data.get("recording")],
        ["dropped samples", data.get("dropped_samples")]])
    rows = reported_values(campaign, results, params)
    page = [f"<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>mb-rig {_esc(campaign)} report</title>"
            f"<style>{_STYLE}</style></head><body>",
            f"<h1>mb-rig campaign report: {_esc(campaign)}</h1>", summary,
            "<h2>Notes</h2>" + ("".join(f'<p class="note">{_esc(n)}</p>' for n in report.notes)
                                if report.notes else "<p>none</p>"),
            "<h2>Reported values: rig beside the dissertation</h2>",
            "<p>The dissertation's figures disagree with each other in places (64 um at 3000 rpm in Fig. 2-13, "
            "40.2 um at the same speed in Fig. 2-15); the rig does not tune itself to any of them.</p>",
            _reported_table(rows), *sections,
            "<h2>Procedure windows (simulated time)</h2>", _windows_table(data),
            "<h2>Parameters used</h2><p>Rows marked ASSUMED are values the dissertation does not give.</p>",
            _parameter_table(data, params), "</body></html>"]
    path = run_dir / "report.html"
    path.write_text("\n".join(page))
    return path
