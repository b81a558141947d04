"""A speed ramp through the first critical speed (1305 rpm in the dissertation): the 1X runout peaks near it."""

from __future__ import annotations

import math

from mb_campaigns.procedures import points
from mb_campaigns.report import figures
from mb_campaigns.report.page import LASER, window_of
from mb_campaigns.report.rotordynamics import bode_section
from mb_campaigns.report.values import number_or_none
from mb_sim import linear
from mb_sim.rotordynamics import half_power

POINTS = {'run-up': points.drive_run_up}


def results(campaign: dict, runner) -> dict:
    """``run_up``: the 1X amplitude against speed of the ramp, its peak and the linear critical speeds."""
    p = points.of_kind(runner, 'run-up')[0]
    stream = [points.runout_entry(r) for r in p.stream]
    speeds = [e['speed_rpm'] for e in stream]
    amps = [e['harmonics_um'].get('1X') for e in stream]
    peak = speeds[max(range(len(amps)), key=lambda i: amps[i])] if amps else None
    params = points.params_by_run(runner)[p.settings['run']]
    critical = [s * 60.0 for s in linear.critical_speeds(params, max_speed_hz=100.0)]
    measured = half_power([s / 60.0 for s in speeds], amps, near_hz=critical[0] / 60.0 if critical else None)
    return {'run_up': {'speeds_rpm': speeds, 'amplitude_1x_um': amps, 'peak_speed_rpm': peak,
                       'amplitude_kind': '0-pk radial 1X at the laser target',
                       'phases_x_deg': [e.get('phases_x_deg', {}).get('1X') for e in stream],
                       'linear_critical_speeds_rpm': critical,
                       'amplification_factor': measured.to_dict()}}


def summary_rows(results: dict) -> list[tuple[str, str]]:
    """The speed of the 1X peak beside the linear critical speeds."""
    ru = results.get('run_up')
    if not ru or ru.get('peak_speed_rpm') is None:
        return []
    return [('run-up', f"1X peak at {ru['peak_speed_rpm']:.0f} rpm; linear critical speeds "
             f"{', '.join(f'{s:.0f}' for s in ru['linear_critical_speeds_rpm'])} rpm")]


def report(page) -> None:
    """The 1X amplitude against speed with the peak and the critical speeds, and the trajectory of the ramp."""
    page.section("Run-up through the critical speed", "run-up")
    run_up = page.results.get("run_up")
    if not isinstance(run_up, dict):
        page.note("results.json has no run-up results")
        return
    critical = run_up.get("linear_critical_speeds_rpm") or page.critical_speeds_rpm()
    speeds, amplitude = run_up.get("speeds_rpm") or [], run_up.get("amplitude_1x_um") or []
    measured = run_up.get("amplification_factor")
    if not isinstance(measured, dict) and len(speeds) == len(amplitude) and len(speeds) >= 3:
        measured = half_power([number_or_none(s) / 60.0 for s in speeds], amplitude).to_dict()
    measured = measured if isinstance(measured, dict) else {}
    page.table(["quantity", "value", "unit"], [
        ["speed of the 1X amplitude peak", run_up.get("peak_speed_rpm"), "rpm"],
        ["linear critical speeds (sliding pivot)", critical, "rpm"],
        ["half-power speeds N_1, N_2 of the measured 1X", measured.get("half_power_speeds_rpm"), "rpm"],
        ["amplification factor of the measured 1X (half-power, API 684)", measured.get("amplification_factor"),
         "-"], ["its status", measured.get("status"), ""]])
    if len(speeds) >= 2 and len(speeds) == len(amplitude):
        page.figure("run_up_1x", "1X radial amplitude (0-pk) of the laser target against speed, the measured "
                    "peak and the linear critical speeds marked",
                    lambda p: figures.run_up_figure(speeds, amplitude, p, title="run-up: 1X amplitude",
                                                    peak_rpm=number_or_none(run_up.get("peak_speed_rpm")),
                                                    critical_rpm=[s for s in critical if number_or_none(s) is not None],
                                                    reference_rpm=1305.0))
        unbalance_deg = math.degrees(number_or_none(page.params.get("unbalance_phase")) or 0.0)
        phases = run_up.get("phases_x_deg") or [None] * len(speeds)
        entries = [{"speed_rpm": s, "amplitude_um": a,
                    "phase_lag_deg": None if number_or_none(ph) is None else (unbalance_deg - ph) % 360.0}
                   for s, a, ph in zip(speeds, amplitude, phases)]
        bode_section(page, max_rpm=1.1 * max(number_or_none(s) or 0.0 for s in speeds),
                     points={"rig 1X 0-pk, measured in the ramp": ("1x", entries)}, amplitude="1x",
                     name="run_up_bode", title="run-up: measured 1X beside the unbalance response")
    else:
        page.note("the run-up results hold no 1X amplitude curve; no run-up figure")
    window = window_of(page.data.get("windows") or [], None, None, 0, ("run-up", "run_up", "ramp"))
    recording = page.recording(page.recording_of(window))
    laser = recording.streams.get(LASER) if recording else None
    if laser is not None:
        times, channels = laser.window(window["t_start_s"], window["t_end_s"]) if window else (
            laser.times_s, laser.channels)
        step = max(1, times.size // 20000)
        if times.size:
            page.figure("run_up_trajectory", "3-D trajectory of the laser target during the run-up",
                        lambda p: figures.trajectory_figure(times[::step], channels["x"][::step],
                                                            channels["y"][::step], p,
                                                            title="run-up: trajectory of the laser target"))


def reported_values(results: dict, params: dict) -> list[dict]:
    """None of its own: the critical-speed rows every campaign has read the run-up."""
    return []
