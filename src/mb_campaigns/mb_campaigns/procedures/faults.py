"""Faults injected in turn on the healthy rig, and whether the vibration monitor catches each.

The graph: rotor_sim, the instruments (the accelerometer on the base), the ``vibration_monitor`` and the
recorder. A ``learn`` point runs the healthy rig while the monitor learns its baseline; each ``fault`` point runs a
healthy stretch of ``healthy_s`` and then injects its fault through the target's ``~/inject_fault`` for
``fault_s`` (or the fault's own ``duration_s``). A fault is caught when the monitor raises an alarm of the
category the point expects (``vibration`` for the mechanical faults, ``sensor`` for the instrument ones) between
the onset and one window after the end; the latency is from the onset to that alarm. Every alarm on a healthy
stretch, past ``grace_s`` after the previous fault's end, is a false alarm.
"""

from __future__ import annotations

import yaml

from mb_campaigns.runner import INSTRUMENTS, PointResult, load_campaign
from mb_rig_common.stamps import stamp_s

__all__ = ["POINTS", "results", "summary_rows", "report", "reported_values", "start_nodes"]


def start_nodes(session) -> None:
    """Instruments (the accelerometer on the base), the monitor, the recorder and rotor_sim paced with them."""
    instruments = session.run_dir / f'instruments_{session.label}.yaml'
    instruments.write_text(yaml.safe_dump({name: {'ros__parameters': {
        'use_sim_time': True, **({'location': 'base'} if name == 'accelerometer' else {})}} for name in INSTRUMENTS}))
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
    false_alarms = _alarm_dicts(_alarms(session, t_healthy + grace, onset))
    result = {'fault': fault, 'description': described, 'expect': point.get('expect', 'vibration'),
              'onset_s': onset, 'end_s': onset + duration, 'caught': first is not None,
              'latency_s': None if first is None else first - onset, 'alarms': _alarm_dicts(during),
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
                           'status': 'touchdown' if p.touchdown else ('ok' if p.result else 'no result')})
    return {'faults': faults, 'false_alarms': len(false_alarms), 'false_alarm_events': false_alarms,
            'monitor': dict((campaign.get('defaults') or {}).get('monitor') or {})}


def summary_rows(results: dict) -> list[tuple[str, str]]:
    """One line per fault: caught and the latency, and the false alarms."""
    rows = []
    for f in results.get('faults', []):
        caught = f"caught in {f['latency_s']:.2f} s" if f['caught'] else 'MISSED'
        rows.append((f"fault {f['name']}", f"{caught} ({f['expect']} alarm expected; fired: "
                     f"{', '.join(f['checks_fired']) or 'none'})"))
    rows.append(('false alarms on the healthy stretches', str(results.get('false_alarms', 0))))
    return rows


def report(page) -> None:
    """The table of faults: onset, caught, latency, the checks that fired; the false alarms."""
    page.section('Faults and the vibration monitor', 'faults')
    faults = page.results.get('faults')
    if not isinstance(faults, list):
        page.note('results.json has no faults results')
        return
    page.table(['fault', 'target', 'onset [s]', 'end [s]', 'expected', 'caught', 'latency [s]', 'checks fired'],
               [[f.get('name'), f.get('target'), f.get('onset_s'), f.get('end_s'), f.get('expect'), f.get('caught'),
                 f.get('latency_s'), ', '.join(f.get('checks_fired') or [])] for f in faults], name='faults')
    events = page.results.get('false_alarm_events') or []
    page.note(f"false alarms on the healthy stretches: {page.results.get('false_alarms', 0)}"
              + ''.join(f"; {e['t_s']:.2f} s {e['check']}: {e['text']}" for e in events))
    page.note('the latency counts from the onset to the end of the first window whose check fired (windows of '
              f"{(page.results.get('monitor') or {}).get('window_s', 0.5)} s): a fault is seen one window late at "
              'best. A gain change of the accelerometer shows as a change of the 1X vector, a vibration figure: '
              'from one accelerometer the monitor cannot tell it from a change of the machine.')


def reported_values(results: dict, params: dict) -> list[dict]:
    """No dissertation figure to compare with."""
    return []

