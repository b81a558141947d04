"""Faults injected in turn on the healthy rig, and whether the vibration monitor catches each.

The graph: rotor_sim, the instruments (the accelerometer on the base, with the campaign's ``accelerometer``
settings: its base on a mount, so that the mount can loosen), the ``vibration_monitor`` and the recorder. A
``learn`` point runs the healthy rig while the monitor learns its baseline; each ``fault`` point runs a healthy
stretch of ``healthy_s`` and then injects its fault through the target's ``~/inject_fault`` for
``fault_s`` (or the fault's own ``duration_s``). A fault is caught when the monitor raises an alarm of the
category the point expects (``vibration`` for the mechanical faults, ``sensor`` for the instrument ones) between
the onset and one window after the end; the latency is from the onset to that alarm. Every alarm on a healthy
stretch, past ``grace_s`` after the previous fault's end, is a false alarm. ``caught_by`` names the checks of the
expected category that fired first.
"""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import yaml

from mb_analysis.vibration_monitor import CATEGORIES, CheckStatus, MonitorSettings, replay
from mb_campaigns.report import figures
from mb_campaigns.report.page import ACCELEROMETER, TACHOMETER
from mb_campaigns.runner import INSTRUMENTS, PointResult, load_campaign
from mb_rig_common.stamps import stamp_s
from mb_sensors.models import BASE_MASS_KG

__all__ = ["POINTS", "results", "summary_rows", "report", "reported_values", "start_nodes", "trend_of"]

#: RigEvent.ALARM (mb_interfaces), the type of a monitor's alarm in the recording's events
ALARM_EVENT = 12


def start_nodes(session) -> None:
    """Instruments (the accelerometer on the base), the monitor, the recorder and rotor_sim paced with them."""
    instruments = session.run_dir / f'instruments_{session.label}.yaml'
    accelerometer = {'location': 'base', **_accelerometer_settings(session.config['campaign'])}
    instruments.write_text(yaml.safe_dump({name: {'ros__parameters': {
        'use_sim_time': True, **(accelerometer if name == 'accelerometer' else {})}} for name in INSTRUMENTS}))
    session.start('mb_sensors', 'instruments', params_file=instruments)
    monitor = session.run_dir / f'monitor_{session.label}.yaml'
    monitor.write_text(yaml.safe_dump({'vibration_monitor': {'ros__parameters': {
        'use_sim_time': True, **_monitor_settings(session.config['campaign'])}}}))
    session.start('mb_analysis', 'vibration_monitor', params_file=monitor)
    session.start_recorder()
    consumers = INSTRUMENTS + ('vibration_monitor', 'recorder')
    session.start_rotor_sim(consumers)
    session.wait_for_graph(consumers)


def _monitor_settings(campaign: str) -> dict:
    return dict((load_campaign(campaign).get('defaults') or {}).get('monitor') or {})


def _accelerometer_settings(campaign: str) -> dict:
    """The campaign's ``accelerometer`` block: ROS parameters of the accelerometer (floats where numbers)."""
    block = dict(load_campaign(campaign).get('accelerometer') or {})
    return {k: float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v for k, v in block.items()}


def _alarms(session, t0: float, t1: float) -> list:
    return [e for e in session.events if e.type == session.RigEvent.ALARM and t0 - 1e-6 <= stamp_s(e.header.stamp)
            < t1 - 1e-6]


def _detail(event, key: str) -> str:
    return dict(zip(event.keys, event.values)).get(key, '')


def _alarm_dicts(events) -> list[dict]:
    return [{'t_s': stamp_s(e.header.stamp), 'check': _detail(e, 'check'), 'category': _detail(e, 'category'),
             'text': _detail(e, 'text')} for e in events]


def drive_learn(runner, session, point: dict, params: dict, preset: str, run_label: str) -> PointResult:
    """The healthy rig while the monitor learns its baseline."""
    t0 = session.t
    session.run(float(runner.setting(point, 'learn_s', 3.0)))
    alarms = _alarm_dicts(_alarms(session, t0, session.t + 1e-3))
    return PointResult(point.get('label', 'baseline'), 'learn', {'preset': preset, 'run': run_label}, t0, session.t,
                       {'false_alarms': alarms})


def drive_fault(runner, session, point: dict, params: dict, preset: str, run_label: str) -> PointResult:
    """A healthy stretch, then the fault; caught or not, the latency and the false alarms of the stretch."""
    fault = dict(point['fault'])
    grace = float(runner.setting(point, 'grace_s', 1.0))
    t_healthy = session.t
    session.run(float(runner.setting(point, 'healthy_s', 3.0)))
    onset = session.t
    duration = float(fault.get('duration_s') or runner.setting(point, 'fault_s', 3.0))
    described = session.inject(fault['target'], fault['kind'], fault.get('magnitude', 0.0), start_s=onset,
                               ramp_s=fault.get('ramp_s', 0.0), duration_s=duration, options=fault.get('options'))
    window = float((runner.campaign.get('defaults') or {}).get('monitor', {}).get('window_s', 0.5))
    session.run(max(float(runner.setting(point, 'fault_s', 3.0)), duration + window))
    during = _alarms(session, onset, session.t + 1e-3)
    expected = [e for e in during if _detail(e, 'category') == point.get('expect', 'vibration')]
    first = min((stamp_s(e.header.stamp) for e in expected), default=None)
    caught_by = sorted({_detail(e, 'check') for e in expected if abs(stamp_s(e.header.stamp) - first) < 1e-6}) \
        if first is not None else []
    false_alarms = _alarm_dicts(_alarms(session, t_healthy + grace, onset))
    result = {'fault': fault, 'description': described, 'expect': point.get('expect', 'vibration'),
              'onset_s': onset, 'end_s': onset + duration, 'caught': first is not None,
              'latency_s': None if first is None else first - onset, 'caught_by': caught_by,
              'alarms': _alarm_dicts(during),
              'false_alarms': false_alarms}
    return PointResult(point.get('label', fault['kind']), 'fault', {'preset': preset, 'run': run_label, **fault},
                       t_healthy, session.t, result)


POINTS = {'learn': drive_learn, 'fault': drive_fault}


def results(campaign: dict, runner) -> dict:
    """``faults``: ``{name, caught, latency_s, ...}`` per fault; ``false_alarms``: their count on healthy stretches."""
    faults, false_alarms = [], []
    for p in runner.points:
        r = p.result or {}
        false_alarms += r.get('false_alarms', [])
        if p.procedure == 'fault':
            faults.append({'name': p.label, 'caught': bool(r.get('caught')), 'latency_s': r.get('latency_s'),
                           'expect': r.get('expect'), 'kind': (r.get('fault') or {}).get('kind'),
                           'target': (r.get('fault') or {}).get('target'), 'onset_s': r.get('onset_s'),
                           'end_s': r.get('end_s'), 'alarms': r.get('alarms', []),
                           'checks_fired': sorted({a['check'] for a in r.get('alarms', [])}),
                           'caught_by': r.get('caught_by', []),
                           'status': 'touchdown' if p.touchdown else ('ok' if p.result else 'no result')})
    return {'faults': faults, 'false_alarms': len(false_alarms), 'false_alarm_events': false_alarms,
            'monitor': dict((campaign.get('defaults') or {}).get('monitor') or {}),
            'accelerometer': {'location': 'base', **dict(campaign.get('accelerometer') or {})}}


def summary_rows(results: dict) -> list[tuple[str, str]]:
    """One line per fault: caught and the latency, and the false alarms."""
    rows = []
    for f in results.get('faults', []):
        caught = (f"caught in {f['latency_s']:.2f} s by {', '.join(f.get('caught_by') or []) or '?'}"
                  if f['caught'] else 'MISSED')
        rows.append((f"fault {f['name']}", f"{caught} ({f['expect']} alarm expected; fired: "
                     f"{', '.join(f['checks_fired']) or 'none'})"))
    rows.append(('false alarms on the healthy stretches', str(results.get('false_alarms', 0))))
    return rows


def report(page) -> None:
    """The faults table (onset, caught, latency, by which check), false alarms, trend figure and what is missed.

    The trend figure is the monitor's figures over the record with the injections and the detections.
    """
    page.section('Faults and the vibration monitor', 'faults')
    faults = page.results.get('faults')
    if not isinstance(faults, list):
        page.note('results.json has no faults results')
        return
    mount = page.results.get('accelerometer') or {}
    if mount.get('mount_stiffness'):
        k, c = float(mount['mount_stiffness']), float(mount.get('mount_damping', 0.0))
        mass = float(mount.get('base_mass', BASE_MASS_KG))
        page.text(f"The accelerometer on the base, the base ({mass:g} kg) on a mount of {k:g} N/m and {c:g} N s/m per "
                  f"axis (assumed: a base bolted to the bench, its mount resonance at "
                  f"{math.sqrt(k / mass) / (2 * math.pi):.1f} Hz with zeta {c / (2 * math.sqrt(k * mass)):.3f}, above "
                  f"the running speed), so that the mount can loosen (stator_loosening).")
    page.table(['#', 'fault', 'target', 'onset [s]', 'end [s]', 'expected', 'caught', 'latency [s]', 'caught by',
                'checks fired'],
               [[i + 1, f.get('name'), f.get('target'), f.get('onset_s'), f.get('end_s'), f.get('expect'),
                 f.get('caught'), f.get('latency_s'), ', '.join(f.get('caught_by') or []),
                 ', '.join(f.get('checks_fired') or [])] for i, f in enumerate(faults)], name='faults')
    events = page.results.get('false_alarm_events') or []
    (page.note if events else page.text)(
        f"False alarms on the healthy stretches: {page.results.get('false_alarms', 0)}"
        + ''.join(f"; {e['t_s']:.2f} s {e['check']}: {e['text']}" for e in events) + '.')
    _trend_section(page, faults)
    window = (page.results.get('monitor') or {}).get('window_s', 0.5)
    page.text(f'The latency counts from the onset to the end of the first window whose check fired (windows of '
              f'{window} s): a fault is seen one window late at best.')
    page.text(HOW)
    page.text(MISSES)


#: how the two faults the fixed 25 % limit and a one-sensor gain check missed are seen (a paragraph of the report)
HOW = (
    'A loss of bearing stiffness is seen by the 1X vector: above the 23.5 Hz critical speed the bearing force\'s 1X '
    'goes as U Omega^2 / (r^2 - 1), r = Omega / omega_n, so at 60.5 Hz (r^2 = 6.6) a 30 % loss of k (r^2 = 9.5) '
    'takes it down by a third and turns it by a few degrees; the pivot\'s friction force, as large and unchanged, '
    'carries the other half of the base force, and the base 1X moves by about 11 % in amplitude and 9 degrees in '
    'phase, a change vector of 18 % of it: outside the acceptance region (10 % of the baseline amplitude, the '
    'healthy scatter being a hundred times smaller), inside the fixed 25 % that the monitor had. A gain change of one '
    'accelerometer channel is seen by the axis balance, the X/Y ratio of the 1X amplitudes against the baseline\'s: '
    'the machine\'s orbit at the base is round (an isotropic rotor and mount), so a change of the machine alike in X '
    'and Y leaves the ratio, and a sensitivity change of one channel moves it by that change. A bearing plane that '
    'loses stiffness along one axis (30 % along Y in the lower plane) moves that ratio too (x1.06), and also turns '
    'the Y 1X against the X 1X by about 4 degrees, which a sensitivity change cannot do: the orbit check '
    '(vibration) catches it and tells it from a gain change. A rub at the touchdown ring (closed to 14 um all '
    'round) adds the contact forces to the bearing forces the base carries: the 1X vector leaves its region.')

#: what the monitor cannot see, and why (the closing note of the report)
MISSES = (
    'What the monitor misses, and why. (1) A gain change of both accelerometer channels alike: the axis balance '
    'does not move, and the 1X vector check reads it as a change of the machine; one biaxial accelerometer cannot '
    'tell a sensitivity from a transmissibility, a second transducer (a second accelerometer, the shaft\'s '
    'displacement) can. (2) A change of the machine in one direction only moves the axis balance, a sensor alarm, '
    'beside the orbit check; a base loosened along one axis, whose mount turns the phase of that axis too, reads '
    'the same, and a phase shift inside the chain of one channel (a failing cable) would read as the machine. '
    '(3) Changes inside the '
    'acceptance regions: a 1X change under the largest of 6 baseline scatters, 10 % of the baseline 1X and 2e-3 '
    'm/s^2 0-pk, a one-channel gain change under 5 %. The bearing-stiffness loss is caught with a margin of under 2: '
    'a loss of about 15 %, or a pivot with more friction, stays inside. (4) A loosened mount whose resonance stays '
    'far below the running speed: there the base is mass-controlled and its 1X hardly changes (the mount here sits '
    'above the running speed, and loosening brings its resonance towards it). (5) Anything the baseline holds '
    'already: it is learned from the first windows and taken as healthy. (6) The attribution is not clean both ways: '
    'the spikes check also fires on impulsive events of the machine (the worn pivot\'s friction), a sensor alarm for '
    'a mechanical fault, and during a sensor fault the vibration figures of that sensor fire too (a stuck channel '
    'drops its 1X), so a vibration alarm beside a sensor alarm is suspect. (7) A mode of the machine ringing right '
    'on a mains harmonic would read as mains pick-up (the rotor\'s forward conical whirl, 101.5 Hz at 3630 rpm, is '
    'told from the 100 Hz harmonic by its frequency only).')


def _trend_section(page, faults: list) -> None:
    """The monitor's figures over the record (the monitor's library on the recorded signals) and the faults."""
    path = page.recording_of({})
    accel = page.stream(path, ACCELEROMETER, 'monitor trend')
    tach = page.stream(path, TACHOMETER, 'monitor trend')
    if accel is None:
        return
    known = {f.name for f in fields(MonitorSettings)}
    settings = MonitorSettings(**{k: v for k, v in (page.results.get('monitor') or {}).items() if k in known})
    monitor, events = replay(accel.times_s, np.vstack([accel.channels['x'], accel.channels['y']]),
                             None if tach is None else tach.times_s,
                             None if tach is None else tach.channels.get('angle'), accel.sample_rate_hz, settings)
    if not monitor.results:
        page.note('monitor trend: the recording holds no whole window of the accelerometer')
        return
    trend = trend_of(monitor)
    # the node's alarms (its events in the recording) against the replay's: the same samples through the same
    # library must raise the same
    node = {(round(e['t_s'], 3), e['description'].split(':', 1)[0].removeprefix('alarm '))
            for e in page.recording(path).events if e['type'] == ALARM_EVENT}
    again = {(round(t, 3), name) for t, name, raised in events if raised}
    if node != again:
        page.note(f'monitor trend: the replay of the recording differs from the live monitor: alarms of the node not '
                  f'raised again {sorted(node - again)[:5]}, raised only in the replay {sorted(again - node)[:5]}')
    else:
        page.text(f'The replay of the recording raises the {len(node)} alarms the live monitor raised, at the same '
                  'window ends.')
    marks = [{'number': i + 1, 'onset_s': f['onset_s'], 'end_s': f['end_s'],
              'detected_s': None if f.get('latency_s') is None else f['onset_s'] + f['latency_s']}
             for i, f in enumerate(faults) if f.get('onset_s') is not None and f.get('end_s') is not None]
    page.figure('faults_monitor_trend', 'the vibration monitor over the campaign, one point per window of '
                f'{settings.window_s:g} s (its library run again on the recorded accelerometer and tachometer, '
                'cut as the node cuts them; its alarms checked against the node\'s): velocity RMS with the ISO '
                '20816-1 zone boundaries, 1X amplitude 0-pk beside the baseline, the 1X change vector against its '
                'acceptance radius, the axis balance against its limits, and the checks in alarm; black lines the '
                'injections (numbers as in the table), shaded the faults, red dashed the detections',
                lambda p: figures.monitor_trend_figure(trend, marks, p, title='vibration monitor: trends, faults '
                                                       'and detections'))


def trend_of(monitor) -> dict:
    """The monitor's figures per window as arrays for :func:`mb_campaigns.report.figures.monitor_trend_figure`."""
    results, baseline, settings = monitor.results, monitor.baseline, monitor.settings
    n = len(results)

    def figure_of(name: str, known) -> np.ndarray:
        out = np.full(n, np.nan)
        for i, r in enumerate(results):
            check = r.check(name)
            if check is not None and check.status in (CheckStatus.OK, CheckStatus.ALARM):
                out[i] = known(check)
        return out

    return {
        't_s': np.array([r.t_end_s for r in results]),
        'velocity_rms': np.array([r.velocity_rms for r in results]).T,
        'zone_limits': tuple(settings.zone_limits),
        'amplitude_1x': np.array([np.abs(r.vector_1x) if r.speed_hz else np.full(2, np.nan) for r in results]).T,
        'baseline_1x': None if baseline is None else np.abs(baseline['vector_1x']),
        'change_1x': figure_of('1X', lambda c: c.value),
        'limit_1x': figure_of('1X', lambda c: c.limit),
        'balance': figure_of('balance', lambda c: c.value),
        'balance_limit': figure_of('balance', lambda c: c.limit),
        'alarms': {name: np.array([bool(r.check(name) and r.check(name).alarm) for r in results])
                   for name in CATEGORIES},
        'categories': dict(CATEGORIES),
    }


def reported_values(results: dict, params: dict) -> list[dict]:
    """No dissertation figure to compare with."""
    return []

