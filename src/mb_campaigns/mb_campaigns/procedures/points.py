"""The point kinds the procedures are made of: how each is driven on the session, and what it gives.

A point of a campaign file names its kind (``procedure:``) and its settings:

``impulse``
    rotor at rest; ``pre_s`` of quiet record; hammer (``hammer``: peak force, duration, body height,
    direction); ``record_s`` of free decay. The damping_estimator's result is the point's.
``runout``
    rotor reset to ``start`` at the point's speed; ``settle_s``; ``record_revolutions`` whole revolutions. The
    runout_analyzer's record over them is the point's.
``friction``
    the same, for ``plateau_s``; the friction_analyzer's curve after the last point is the campaign's.
``run-up``
    from ``from_hz``, a speed ramp of ``ramp_hz_per_s`` to ``to_hz``; the runout_analyzer's short records on the
    way give the 1X amplitude against speed.

Beside the drivers: the results.json entries of runout records and friction curves, their lines of the printed
summary, and the report's runout table and figures, which the procedures built on these kinds share.
"""

from __future__ import annotations

import numpy as np

from mb_analysis.runout import runout_figures
from mb_campaigns.report import figures
from mb_campaigns.report.page import LASER, TACHOMETER, has_window, window_of
from mb_campaigns.report.values import number_or_none, row
from mb_campaigns.runner import PointResult, message_to_dict
from mb_rig_common.stamps import stamp_s
from mb_sim.params import PARAMS

UM = 1e6

#: The dissertation's RRO of the Chapter 2 motor at 60.5 Hz: (quantity, value, unit, where it is given).
RRO_SIM = ("RRO at 60.5 Hz (dissertation's simulation)", 56.0, "um pk-pk", "Fig. 2-12")
RRO_MEASURED = ("RRO at 60.5 Hz (dissertation's measurement)", 60.0, "um pk-pk", "section 2.4")


# --- driving the points on a RigSession ---------------------------------------------------------------------------
def _begin(session, point: dict) -> tuple[dict, str]:
    """Set the point's parameters (``set:``) on the rotor_sim; its settings and label."""
    settings = dict(point.get('set') or {})
    if settings:
        session.set(**{k: float(v) for k, v in settings.items()})
    return settings, point.get('label', point['procedure'])


def drive_impulse(runner, session, point: dict, params: dict, preset: str, run_label: str) -> PointResult:
    """A hammer test at rest: the damping_estimator's result of the free decay after the hit."""
    settings, label = _begin(session, point)
    session.reset()
    session.run(float(runner.setting(point, 'pre_s', 0.2)))
    hammer = runner.setting(point, 'hammer', {}) or {}
    t_hit = session.hammer(**hammer)
    record = float(runner.setting(point, 'record_s', 3.0))
    session.run(record + 0.05)
    found = session.wait_for_results('damping', t_hit)
    result = message_to_dict(found[-1]) if found else None
    result = result and {**result, 'impulse_time_s': t_hit}
    return PointResult(label, point['procedure'], {**settings, 'preset': preset, 'run': run_label, **hammer},
                       t_hit, t_hit + record, result)


def _steady_record(runner, session, point: dict) -> tuple[float, float]:
    """Reset and settle; the start of the analyzers' record and the margin past its end [s]."""
    t0 = session.t
    settle = float(runner.setting(point, 'settle_s', 2.0))
    seen = len(session.events)
    session.reset()
    session.run(settle)
    # the analyzers start their record settle_s after the last RESET / SPEED_REACHED, which comes at the end of
    # the first block after the reset: count from there, not from the reset
    restarts = [stamp_s(e.header.stamp) for e in session.events[seen:]
                if e.type in (session.RigEvent.RESET, session.RigEvent.SPEED_REACHED)]
    return max(restarts, default=t0) + settle, 0.05 + session.node_params.get('block_duration_s', 0.01)


def drive_runout(runner, session, point: dict, params: dict, preset: str, run_label: str) -> PointResult:
    """A steady record of whole revolutions: the runout_analyzer's first complete record in it."""
    settings, label = _begin(session, point)
    record_start, margin = _steady_record(runner, session, point)
    speed = float(settings.get('speed_hz', params['speed_hz']))
    length = int(runner.setting(point, 'record_revolutions', 30)) / max(speed, 1e-9)
    session.run(record_start + length * 1.02 + margin - session.t)
    found = session.wait_for_results('runout', record_start, lambda m: m.status == 0)
    return PointResult(label, point['procedure'], {**settings, 'preset': preset, 'run': run_label},
                       record_start, session.t, message_to_dict(found[0]) if found else None)


def drive_friction(runner, session, point: dict, params: dict, preset: str, run_label: str) -> PointResult:
    """A speed plateau: the friction_analyzer's curve after it (of this run's friction points)."""
    settings, label = _begin(session, point)
    if not session.friction_started:
        # the curve is of this campaign's friction points only, not of plateaus met on other procedures
        session.clear('/friction_analyzer')
        session.friction_started = True
    record_start, margin = _steady_record(runner, session, point)
    plateau = float(runner.setting(point, 'plateau_s', 1.0))
    session.run(record_start + plateau + margin - session.t)
    found = session.wait_for_results('friction', record_start)[-1:]
    return PointResult(label, point['procedure'], {**settings, 'preset': preset, 'run': run_label},
                       record_start, session.t, message_to_dict(found[0]) if found else None)


def drive_run_up(runner, session, point: dict, params: dict, preset: str, run_label: str) -> PointResult:
    """A speed ramp; every short record of the runout analyzer on the way is a point of the curve."""
    settings, label = _begin(session, point)
    settle = float(runner.setting(point, 'settle_s', 2.0))
    from_hz, to_hz = float(runner.setting(point, 'from_hz')), float(runner.setting(point, 'to_hz'))
    ramp = float(runner.setting(point, 'ramp_hz_per_s'))
    session.set(speed_hz=from_hz)
    session.reset()
    session.run(settle)
    session.set(speed_ramp_hz_per_s=ramp)
    session.set(speed_hz=to_hz)
    t_ramp = session.t
    session.run(abs(to_hz - from_hz) / ramp + 0.1)
    session.set(speed_ramp_hz_per_s=0.0)
    stream = [message_to_dict(m) for m in session.results_between('runout', t_ramp, session.t) if m.status == 0]
    return PointResult(label, point['procedure'], {**settings, 'from_hz': from_hz, 'to_hz': to_hz,
                                                   'ramp_hz_per_s': ramp, 'preset': preset, 'run': run_label},
                       t_ramp, session.t, None, stream)


def simulated_seconds(runner, point: dict, params: dict) -> float:
    """The simulated time a point of any kind asks for [s] (what its driver above runs, margins aside)."""
    kind = point['procedure']
    setting = runner.setting
    if kind == 'impulse':
        return float(setting(point, 'pre_s', 0.2)) + float(setting(point, 'record_s', 3.0)) + 0.05
    settle = float(setting(point, 'settle_s', 2.0))
    if kind == 'runout':
        speed = float((point.get('set') or {}).get('speed_hz', params['speed_hz']))
        return settle + 1.02 * int(setting(point, 'record_revolutions', 30)) / max(speed, 1e-9) + 0.2
    if kind == 'friction':
        return settle + float(setting(point, 'plateau_s', 1.0)) + 0.2
    ramp = max(abs(float(setting(point, 'ramp_hz_per_s', 1.0))), 1e-9)
    return settle + abs(float(setting(point, 'to_hz', 0.0)) - float(setting(point, 'from_hz', 0.0))) / ramp + 0.1


# --- results.json -------------------------------------------------------------------------------------------------
def of_kind(runner, kind: str) -> list[PointResult]:
    """The runner's points of one kind, in order."""
    return [p for p in runner.points if p.procedure == kind]


def params_by_run(runner) -> dict:
    """The parameters of each run, by run label."""
    return {s['label']: s['params'] for s in runner.sessions}


def point_params(runner, point) -> dict:
    """The parameters a point ran with: its run's, with the point's own ``set:`` values."""
    params = dict(params_by_run(runner)[point.settings['run']])
    params.update({k: float(v) for k, v in point.settings.items() if k in PARAMS})
    return params


def runout_entry(result: dict) -> dict:
    """The runout_analyzer's RunoutHarmonics as the CLI's keys (um; RRO pk-pk, harmonics 0-pk radial)."""
    orders = result['orders']
    radial = dict(zip(orders, result['amplitude_radial_0pk_m']))
    return {
        'rro_um': result['rro_pkpk_m'] * UM, 'rro_x_um': result['rro_x_pkpk_m'] * UM,
        'rro_y_um': result['rro_y_pkpk_m'] * UM,
        'harmonics_um': {f'{k}X': radial[k] * UM for k in orders},
        'harmonics_x_um': {f'{k}X': a * UM for k, a in zip(orders, result['amplitude_x_0pk_m'])},
        'harmonics_y_um': {f'{k}X': a * UM for k, a in zip(orders, result['amplitude_y_0pk_m'])},
        'phases_x_deg': {f'{k}X': p for k, p in zip(orders, result['phase_x_deg'])},
        'speed_rpm': result['speed_hz'] * 60.0, 'revolutions': result['revolutions'],
        'amplitude_kind': 'rro_*: pk-pk over whole revolutions; harmonics_*: 0-pk',
    }


def runout_entries(runner) -> list[dict]:
    """One entry per runout point: its record, label, window, speed and unbalance."""
    runs = params_by_run(runner)
    entries = []
    for p in of_kind(runner, 'runout'):
        params = runs[p.settings['run']]
        entry = runout_entry(p.result) if p.result else {'rro_um': None, 'status': (
            f"touchdown at {p.touchdown['time_s']:.4f} s ({p.touchdown['plane']} bearing)" if p.touchdown
            else 'no complete record')}
        entry.update({'label': p.label, 't_start_s': p.t_start_s, 't_end_s': p.t_end_s,
                      'speed_rpm': p.settings.get('speed_hz', params['speed_hz']) * 60.0,
                      'U_kg_m': p.settings.get('U', params['U'])})
        entries.append(entry)
    return entries


def runout_results(runner) -> dict:
    """``results.runout`` of a campaign that is not a sweep.

    Its first point, with every point under ``points`` when there are more.
    """
    entries = runout_entries(runner)
    return entries[0] if len(entries) == 1 else {**entries[0], 'points': entries}


def friction_results(runner) -> dict:
    """``results.friction``: the curve of the first run holding friction points.

    A comparison campaign has one curve per run; the others are the procedure's to report.
    """
    frictions = of_kind(runner, 'friction')
    first_run = frictions[0].settings.get('run')
    last = [p for p in frictions if p.settings.get('run') == first_run][-1].result or {}
    ok = last.get('status') == 0
    return {
        'speeds_rpm': last.get('speeds_rpm', []), 'torques_nm': last.get('torques_nm', []),
        'torque_std_err_nm': last.get('torque_std_err_nm', []),
        'slope_nm_per_rpm': last.get('slope_nm_per_rpm') if ok else None,
        'intercept_nm': last.get('intercept_nm') if ok else None,
        'slope_uncertainty': last.get('slope_uncertainty'), 'intercept_uncertainty': last.get('intercept_uncertainty'),
        'reference': {'name': last.get('reference_name'), 'slope_nm_per_rpm': last.get('reference_slope_nm_per_rpm'),
                      'intercept_nm': last.get('reference_intercept_nm'),
                      'speed_rpm': last.get('reference_speed_rpm')},
        'ratio_to_reference': last.get('ratio_to_reference'), 'status': last.get('status_text')}


# --- the printed summary ------------------------------------------------------------------------------------------
def runout_summary(results: dict) -> list[tuple[str, str]]:
    """One line per runout point of ``results.runout``."""
    ro = results.get('runout')
    rows = []
    for p in (ro.get('points', [ro]) if ro else []):
        if p.get('rro_um') is None:
            rows.append((f"runout {p.get('label', '')}", p.get('status', 'no result')))
            continue
        unbalance = f", U {p['U_kg_m']:.2g} kg m" if p.get('U_kg_m') is not None else ''
        rows.append((f"runout {p.get('label', '')} ({p['speed_rpm']:.0f} rpm{unbalance})",
                     f"RRO {p['rro_um']:.1f} um pk-pk (x {p['rro_x_um']:.1f}, y {p['rro_y_um']:.1f}); "
                     f"1X {p['harmonics_um']['1X']:.2f}, 2X {p['harmonics_um']['2X']:.3f}, "
                     f"3X {p['harmonics_um']['3X']:.3f} um 0-pk"))
    return rows


def friction_summary(results: dict) -> list[tuple[str, str]]:
    """The torque points and the fitted line of ``results.friction``."""
    fr = results.get('friction')
    if not fr or fr.get('slope_nm_per_rpm') is None:
        return []
    pts = ', '.join(f'{s:.0f} rpm {t:.3e}' for s, t in zip(fr['speeds_rpm'], fr['torques_nm']))
    return [('friction torque [N m]', pts),
            ('friction line', f"{fr['slope_nm_per_rpm']:.3e} N m/rpm x rpm + {fr['intercept_nm']:.3e} N m"
             + (f"; {fr['ratio_to_reference']:.3f} x the ball-bearing motor at 3840 rpm"
                if fr.get('ratio_to_reference') is not None else ''))]


# --- the report ---------------------------------------------------------------------------------------------------
def runout_points_of(page) -> list[dict]:
    """The points of ``results.runout`` (the object itself when it has none); [] with a note when missing."""
    runout = page.results.get("runout")
    if not isinstance(runout, dict):
        page.note("results.json has no runout results")
        return [{}]
    return [p for p in runout.get("points", []) or [] if isinstance(p, dict)] or [runout]


def runout_table(page, points: list[dict]) -> None:
    """One row per runout point: speed, unbalance, RRO pk-pk, 1X-3X 0-pk, window and status."""
    headers = ["point", "speed [rpm]", "U [kg m]", "RRO [um pk-pk]", "RRO_x [um pk-pk]", "RRO_y [um pk-pk]",
               "1X [um 0-pk]", "2X [um 0-pk]", "3X [um 0-pk]", "window [s]", "status"]
    rows = [[p.get("label"), p.get("speed_rpm"), p.get("U_kg_m"), p.get("rro_um"), p.get("rro_x_um"),
             p.get("rro_y_um"), *((p.get("harmonics_um") or {}).get(k) for k in ("1X", "2X", "3X")),
             f"{p['t_start_s']:.3f}-{p['t_end_s']:.3f}" if has_window(p) else None, p.get("status")]
            for p in points]
    page.table(headers, rows)


def point_label(point: dict) -> str:
    """A runout point's label, else its speed and unbalance."""
    return str(point.get("label") or f"{point.get('speed_rpm', '?')} rpm, U = {point.get('U_kg_m', '?')} kg m")


def point_window(page, point: dict, index: int) -> dict | None:
    """The window of the ``index``-th runout point: its own times over the campaign's window of its label."""
    window = window_of(page.data.get("windows") or [], point.get("label"), None, index, ("runout", "record", "steady"))
    if has_window(point):
        window = {**(window or {}), **point}
    return window


def analyse_runout(page, path, window: dict, label: str, speed_hz: float | None):
    """The runout analysis of the recorded laser target in one window: (result, times), or None with a note."""
    laser = page.stream(path, LASER, f"{label} runout")
    if laser is None:
        return None
    t0, t1 = float(window["t_start_s"]), float(window["t_end_s"])
    times, channels = laser.window(t0, t1)
    if "x" not in channels or "y" not in channels or times.size < 16:
        page.note(f"{label}: the laser holds {times.size} samples in the window {t0:.3f}-{t1:.3f} s; "
                  "no runout figures")
        return None
    tach = page.recording(path).streams.get(TACHOMETER)
    angle = None
    if tach is not None and "angle" in tach.channels:
        tach_t, tach_c = tach.window(t0 - 1.0 / tach.sample_rate_hz, t1 + 1.0 / tach.sample_rate_hz)
        good = np.isfinite(tach_c["angle"])
        if good.sum() >= 2:
            # where the shaft angle is known only (a keyphasor gives it from its first edge to its last)
            known = (times >= tach_t[good][0]) & (times <= tach_t[good][-1])
            times, channels = times[known], {k: v[known] for k, v in channels.items()}
            angle = np.interp(times, tach_t[good], tach_c["angle"][good])
    if angle is None:
        page.note(f"{label}: no tachometer angle in the window; the order spectrum assumes a constant "
                  f"{speed_hz} Hz")
    result = runout_figures(channels["x"], channels["y"], laser.sample_rate_hz,
                            speed_hz=None if angle is not None else speed_hz, shaft_angle=angle,
                            gaps=int(np.isnan(channels["x"]).any()))
    if not result.ok:
        page.note(f"{label}: runout analysis of the window {t0:.3f}-{t1:.3f} s: {result.status_text}")
        return None
    return result, times


def runout_figures_at(page, result, times, window: dict, label: str, tag: str) -> None:
    """Time trace, orbit, 3-D trajectory and order spectrum of the laser target in one window."""
    t0, t1 = float(window["t_start_s"]), float(window["t_end_s"])
    caption = f"{label}: laser target, window {t0:.3f}-{t1:.3f} s, {result.revolutions} whole revolutions"
    page.figure(f"{tag}_time_orbit", f"{caption}: X and Y against time, and the orbit",
                lambda p: figures.runout_time_orbit_figure(result, p, title=f"{label}: laser target"))
    n = result.x.size
    page.figure(f"{tag}_trajectory", f"{caption}: 3-D trajectory (X, Y against time)",
                lambda p: figures.trajectory_figure(times[:n], result.x, result.y, p,
                                                    title=f"{label}: trajectory of the laser target"))
    page.figure(f"{tag}_orders", f"{caption}: order spectrum of the radial displacement, orders marked",
                lambda p: figures.order_spectrum_figure(result, p, title=f"{label}: order spectrum"))


def runout_point_figures(page, points: list[dict], tag: str) -> dict:
    """Runout figures of each point, in its own window of its own run's recording; the analyses by label."""
    analysed = {}
    for i, point in enumerate(points):
        label = point_label(point)
        window = point_window(page, point, i)
        if window is None:
            page.note(f"runout point {label}: no window in results.json; no runout figures")
            continue
        speed = number_or_none(point.get("speed_rpm"))
        found = analyse_runout(page, page.recording_of(window), window, label,
                               speed / 60.0 if speed else page.params.get("speed_hz"))
        if found is not None:
            runout_figures_at(page, *found, window, label, tag if len(points) == 1 else f"{tag}_{i + 1}")
            analysed[label] = found[0]
    return analysed


def runout_section(page, title: str = "Runout at the laser target", anchor: str | None = None) -> dict:
    """The runout table and each point's figures under one heading; the analyses by label."""
    page.section(title, anchor)
    points = runout_points_of(page)
    runout_table(page, points)
    return runout_point_figures(page, points, "runout")


# --- reported values ----------------------------------------------------------------------------------------------
def runout_values(runout: dict, params: dict) -> list[dict]:
    """The RRO of ``results.runout`` beside the dissertation's 56 um simulated and 60 um measured at 60.5 Hz."""
    speed = number_or_none(params.get("speed_hz"))
    harmonics = runout.get("harmonics_um") or {}
    parts = ", ".join(f"{k} {number_or_none(v):.3g}" for k, v in harmonics.items() if number_or_none(v) is not None)
    note = f"rig at {speed:g} Hz" if speed is not None else "rig speed unknown"
    if parts:
        note += f"; rig harmonics (0-pk radial, um): {parts}; the dissertation's RRO is dominated by 1X"
    rro = runout.get("rro_um")
    rro = rro if not isinstance(rro, list) else None
    return [row(RRO_SIM, rro, note), row(RRO_MEASURED, rro, note)]
