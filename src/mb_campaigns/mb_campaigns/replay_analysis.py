"""``./rig analyze``: replay a recording into fresh analysis nodes and compare with what the live nodes published.

The analysis nodes are started with the settings stored in the recording (its ``mb_rig`` metadata), the replay
node publishes the instrument topics and the rig's events with ``/clock`` in lock-step with them, and the results
they publish are set beside the live results recorded on ``/analysis/*``: the two must be equal.
"""
from __future__ import annotations

import json
import math
import tempfile
import time
from pathlib import Path

import yaml

from mb_campaigns.procedures.points import runout_entry
from mb_campaigns.runner import ANALYSES, CampaignError, CampaignFailure, GraphDriver, message_to_dict
from mb_rig_common import topics as rig_topics
from mb_rig_common.stamps import stamp_s

# What the analysis nodes consume by default; the rest of a recording is not replayed (the replay's own /clock is).
CONSUMED = tuple(dict.fromkeys(rig_topics.sensor(i) for inputs in rig_topics.ANALYSIS_INPUTS.values()
                               for i in inputs.values())) + (rig_topics.EVENTS,)
# the inputs (topic parameters) each analysis node needs before it reports progress (a recording without them, an
# import of bench data of some kinds only, does not pace the replay on that node)
REQUIRED = {'damping_estimator': ('input_topic',), 'runout_analyzer': ('input_topic', 'tachometer_topic'),
            'friction_analyzer': ('input_topic',)}
RESULT_TYPES = {'damping': 'mb_interfaces/msg/DampingEstimate', 'runout': 'mb_interfaces/msg/RunoutHarmonics',
                'friction': 'mb_interfaces/msg/FrictionCurve'}


def recorded_results(path: Path):
    """The live results recorded on /analysis/*, the rig configuration and the damage report of a recording."""
    import importlib

    from rclpy.serialization import deserialize_message

    from mb_recording.reader import read_recording
    classes = {}
    for key, type_name in RESULT_TYPES.items():
        pkg, _, name = type_name.split('/')
        classes[rig_topics.RESULTS[key]] = (key, getattr(importlib.import_module(f'{pkg}.msg'), name))
    reader = read_recording(path)
    live = {key: [] for key in RESULT_TYPES}
    topics = {}
    for message in reader:
        topics.setdefault(message.topic, message.schema_name)
        if message.topic in classes:
            key, cls = classes[message.topic]
            live[key].append(deserialize_message(message.data, cls))
    config = {k: json.loads(v) for k, v in reader.metadata.get('mb_rig', {}).items()}
    return live, config, reader.damage, topics


class ReplaySession(GraphDriver):
    """The three analysis nodes fed by a replay of a recording."""

    def __init__(self, run_dir: Path, recording: Path, analysis_params: dict, replayed: list[str],
                 env: dict | None = None):
        super().__init__(run_dir, 'analyze', env)
        self.recording, self.analysis_params, self.replayed = recording, analysis_params, replayed

    def start_nodes(self) -> None:
        self.start_analysis_nodes(self.analysis_params)
        self.wait_for_nodes(ANALYSES, 60)
        for name in ANALYSES:  # every input subscribed before a message is replayed
            self.spin_until(lambda n=name: bool(self._subscriptions_of(n)), 60, f'{name} subscriptions')
        self.paced = [f'/{n}' for n in ANALYSES
                      if all(rig_topics.sensor(rig_topics.ANALYSIS_INPUTS[n][p]) in self.replayed for p in REQUIRED[n])]
        params_file = self.run_dir / 'replay.yaml'
        exclude = '^(?!(' + '|'.join(t.replace('/', r'\/') for t in self.replayed) + ')$)'
        params_file.write_text(yaml.safe_dump({'replay': {'ros__parameters': {
            'recording': str(self.recording), 'rate': 0.0, 'pace_with': self.paced, 'exclude': exclude,
            'wait_for_matched': 1, 'match_timeout': 60.0,
            # each event after the blocks before it are processed, as the live runner waits between points
            'events_after_blocks': True}}}))
        self.replay = self.start('mb_recording', 'replay', params_file=params_file)

    def _subscriptions_of(self, name: str):
        from rclpy.node import NodeNameNonExistentError
        try:
            return self.node.get_subscriber_names_and_types_by_node(name, '/')
        except NodeNameNonExistentError:
            return []

    def wait_for_replay(self, timeout: float, expected: dict | None = None) -> float:
        """Spin until the replay ends (it waits for the analyses to process its last block); its wall time.

        ``expected`` (result key -> count, the live run's) bounds the wait for results still in flight: a
        result is a message on another topic than the progress that let the replay end.
        """
        started = time.monotonic()
        deadline = started + timeout
        while self.replay.poll() is None:
            if time.monotonic() > deadline:
                raise CampaignFailure(f'the replay did not finish within {timeout:g} s')
            self.executor.spin_once(timeout_sec=0.02)
        if self.replay.returncode != 0:
            raise CampaignFailure(f'the replay failed (exit {self.replay.returncode}):\n{self.log_tail("replay")}')
        wall = time.monotonic() - started
        # results are published before the progress that let the replay end; take what is still in flight
        final = {n: t for n, (t, _) in self.progress.items()}
        self.spin_until(lambda: all(self.progress.get(n, (-1.0, 0))[0] >= final.get(n, 0.0) for n in self.paced),
                        30, 'the last progress of the analyses', may_have_ended=('replay',))
        expected = expected or {}

        def all_in():
            return all(len(self.results[key]) >= count for key, count in expected.items())
        # a damaged recording may hold the data of fewer results than the live run had: wait a little only
        self.spin_until(all_in, 5.0, 'the results still in flight', may_have_ended=('replay',), required=False)
        return wall


def comparable(msg) -> dict:
    """A result without the fields that name where it came from."""
    d = message_to_dict(msg)
    d.pop('source_topic', None)
    return d


def same(a, b, rel: float = 1e-9) -> bool:
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k], rel) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(same(x, y, rel) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=rel, abs_tol=1e-15)
    return a == b


#: The result kind of each point kind.
POINT_RESULTS = {'impulse': 'damping', 'runout': 'runout', 'friction': 'friction'}


def _within(msg, window: dict) -> bool:
    return window['t_start_s'] - 1e-6 <= stamp_s(msg.header.stamp) <= window['t_end_s'] + 1e-3


def point_results(messages: dict, windows: list[dict]) -> list[dict]:
    """One entry per point of a recording that lists its points (an import), in order.

    Each with its label, kind and speed and the result of its kind made within its window (the first complete
    one; for a friction point the curve closed in it).
    """
    out = []
    for window in windows:
        key = POINT_RESULTS[window['kind']]
        mine = [m for m in messages[key] if _within(m, window)]
        ok = [m for m in mine if m.status == 0]
        entry = {k: window.get(k) for k in ('label', 'kind', 'speed_rpm', 't_start_s', 't_end_s')}
        if window.get('hammer'):
            entry['hammer'] = window['hammer']
        if window.get('set'):
            entry['set'] = window['set']
        chosen = (ok or mine or [None])[-1 if key == 'friction' else 0]
        result = message_to_dict(chosen) if chosen is not None else None
        entry['status'] = result['status_text'] if result else 'no result in the point\'s window'
        if window.get('impulse_time_s') is not None:
            entry['impulse_time_s'] = window['impulse_time_s']
        if result is not None and key == 'damping':
            entry.update({k: result.get(k) if result['status'] == 0 else None for k in (
                'zeta', 'zeta_uncertainty', 'fn_hz', 'fn_hz_uncertainty', 'k_n_per_m', 'c_ns_per_m', 'peaks_used')})
        elif result is not None and key == 'runout':
            entry.update(runout_entry(result) if result['status'] == 0 else {'rro_um': None})
            entry['speed_rpm'] = window.get('speed_rpm')
            if (window.get('set') or {}).get('U') is not None:
                entry['U_kg_m'] = float(window['set']['U'])
            if result['status'] == 0:
                entry['measured_speed_rpm'] = result['speed_hz'] * 60.0
        elif result is not None:
            entry.update({'speeds_rpm': result['speeds_rpm'], 'torques_nm': result['torques_nm'],
                          'torque_std_err_nm': result['torque_std_err_nm']})
        out.append(entry)
    return out


def summarise(messages: dict, windows: list[dict] | None = None) -> dict:
    """The results as the CLI's keys: the first OK damping estimate and runout record, the last friction curve.

    With the recording's points (``windows``), also one entry per point: ``points`` in order, and by kind
    ``damping.cases`` and ``runout.points`` (as a campaign's results hold them, ``runout.rro_um`` then one value
    per point).
    """
    out = {}
    damping = [message_to_dict(m) for m in messages['damping']]
    ok = [d for d in damping if d['status'] == 0]
    if damping:
        first = ok[0] if ok else damping[0]
        out['damping'] = {k: first.get(k) for k in ('zeta', 'fn_hz', 'k_n_per_m', 'c_ns_per_m', 'status_text')}
        out['damping']['estimates'] = damping
    runout = [message_to_dict(m) for m in messages['runout']]
    ok = [r for r in runout if r['status'] == 0]
    if runout:
        out['runout'] = {**(runout_entry(ok[0]) if ok else {'rro_um': None}), 'records': len(runout),
                         'records_ok': len(ok), 'all': [runout_entry(r) for r in ok]}
    friction = [message_to_dict(m) for m in messages['friction']]
    if friction:
        last = friction[-1]
        out['friction'] = {'speeds_rpm': last['speeds_rpm'], 'torques_nm': last['torques_nm'],
                           'slope_nm_per_rpm': last['slope_nm_per_rpm'] if last['status'] == 0 else None,
                           'intercept_nm': last['intercept_nm'] if last['status'] == 0 else None,
                           'status': last['status_text']}
    if windows:
        entries = point_results(messages, windows)
        out['points'] = entries
        cases = [e for e in entries if e['kind'] == 'impulse']
        if cases:
            out.setdefault('damping', {}).update({k: cases[0].get(k) for k in ('zeta', 'fn_hz', 'k_n_per_m',
                                                                                'c_ns_per_m')})
            out['damping']['cases'] = cases
        runouts = [e for e in entries if e['kind'] == 'runout']
        if runouts:
            out.setdefault('runout', {})
            out['runout'].update({'points': runouts, 'rro_um': [e.get('rro_um') for e in runouts],
                                  'speeds_rpm': [e.get('speed_rpm') for e in runouts]})
    return out


def replay_analysis_params(config: dict) -> dict:
    """The analysis settings of the live run.

    A recording made before the campaigns passed the modal mass gets the recorded rotor mass, as its live
    damping_estimator had.
    """
    params = {name: dict(values) for name, values in (config.get('analysis_params') or {}).items()}
    mass = (config.get('params') or {}).get('m')
    if mass is not None:
        params.setdefault('damping_estimator', {}).setdefault('mass_kg', float(mass))
    return params


def analyze_recording(path: Path, say=print, env: dict | None = None, work_dir: Path | None = None) -> dict:
    """Replay ``path`` into the analysis nodes; their results beside the live ones, and whether they are equal.

    The nodes' logs go to ``work_dir/logs`` (a temporary folder, removed afterwards, when not given).
    """
    live, config, damage, topics = recorded_results(path)
    say(f'{path}: {damage.summary()}; campaign {config.get("campaign", "?")}, run {config.get("run", "?")}')
    replayed = [t for t in CONSUMED if t in topics]
    for topic in replayed:  # a foreign type on a topic the analyses read would never match their subscriptions
        expected = 'mb_interfaces/msg/RigEvent' if topic == rig_topics.EVENTS else 'mb_interfaces/msg/SampleBlock'
        if topics[topic] != expected:
            raise CampaignError(f'{path}: {topic} holds {topics[topic]!r}; the analyses read {expected} there')
    if not any(t.startswith(rig_topics.SENSOR_PREFIX) for t in replayed):
        raise CampaignFailure(f'{path} holds none of the instrument topics {CONSUMED[:-1]}')
    with tempfile.TemporaryDirectory(prefix='rig_analyze_') as tmp:
        # each event waits for the blocks before it to be processed, as the live runner waits for the consumers
        # before it resets, hammers or changes the speed: an event that overtook the last blocks of a point (another
        # topic: DDS keeps no order between topics) ended that point's record early and lost its result
        with ReplaySession(Path(work_dir or tmp), path, replay_analysis_params(config), replayed, env) as session:
            expected = {key: len(messages) for key, messages in live.items()}
            for window in config.get('points') or []:  # an import: one result per point at least
                key = POINT_RESULTS[window['kind']]
                expected[key] = max(expected[key], sum(w['kind'] == window['kind'] for w in config['points']))
            wall = session.wait_for_replay(600.0, expected)
            replay_msgs = session.results
            dropped = session.dropped_samples
            span = max((stamp_s(m.header.stamp) for ms in replay_msgs.values() for m in ms), default=0.0)
    # None where neither the live run nor the replay made a result of that kind: nothing was compared
    equal = {key: same([comparable(m) for m in replay_msgs[key]], [comparable(m) for m in live[key]])
             if replay_msgs[key] or live[key] else None for key in RESULT_TYPES}
    return {'recording': str(path), 'config': {k: v for k, v in config.items() if k != 'params'},
            'params': config.get('params'), 'results': summarise(replay_msgs, config.get('points')),
            'live': summarise(live),
            'replay_equals_live': equal, 'dropped_samples': dropped, 'damage': damage.to_dict(),
            'wall_s': wall, 'replay_rtf': span / wall if wall > 0 else None}
