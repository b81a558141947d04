"""Figures of the bench on the ROS graph: rotor_sim with the six instruments (one ``instruments`` process) on a
private domain, each figure beside a baseline measured in the same run.

- ``ros_fast_rtf``: rotor seconds per wall second in fast (lock-step) mode, paced with the instruments and with a
  consumer here that takes every instrument block; baseline the pure model (``RotorSimulation.advance`` at the
  same truth rate and block size, no ROS).
- ``ros_fast_dropped_samples``: samples missing anywhere in that run (gaps in ``first_index`` on every instrument
  topic, plus the truth gaps the instruments report on ``/rig/progress``).
- ``ros_realtime_rtf``: rotor seconds (``/clock``) per steady-clock second in realtime mode; baseline the
  commanded ``real_time_factor``.
- ``ros_realtime_dropped_samples``: as in fast mode, over the realtime run.
- ``ros_realtime_cpu_percent``: CPU time of the rotor_sim and instruments processes over the realtime span
  (``/proc/<pid>/stat`` utime + stime), 100 % = one core.
- ``replay_rtf``: a short fast run recorded by the recorder, replayed as fast as the consumers allow.
"""
from __future__ import annotations

import importlib.util
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PRESET = ROOT / 'src' / 'mb_sim' / 'config' / 'wang2005.yaml'
ANALYSIS_NODES = ('damping_estimator', 'runout_analyzer', 'friction_analyzer')


def _figure(name, value, unit, baseline_name=None, baseline_value=None, **extra) -> dict:
    ratio = value / baseline_value if baseline_value else None
    return {'name': name, 'value': value, 'unit': unit, 'baseline_name': baseline_name,
            'baseline_value': baseline_value, 'ratio': ratio, **extra}


def _log(text: str) -> None:
    print(f'bench: {text}', file=sys.stderr, flush=True)


def _harness():
    """A RosHarness (tests/harness.py) on a private, localhost-only domain."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    sys.path.insert(0, str(ROOT / 'tests'))
    from harness import RosHarness, next_domain_id
    return RosHarness(next_domain_id())


class SensorConsumer:
    """Takes every block of the instrument topics on the harness node, counts the samples missing in each
    stream, and reports on ``/rig/progress`` (as the harness's name) the time up to which every stream it has
    heard from has arrived, so that a fast-mode run paced with it never outruns it. It also keeps the truth gaps
    the instruments themselves report."""

    def __init__(self, ros, topics, instrument_nodes=()):
        from mb_interfaces.msg import Progress, SampleBlock
        from mb_sensors.models import TruthStreamTracker
        from mb_sim.progress import BLOCK_QOS, ProgressReporter
        from harness import RELIABLE_DEEP
        self.ros = ros
        self.trackers = {topic: TruthStreamTracker() for topic in topics}
        self.end_s = {topic: None for topic in topics}
        self.blocks = {topic: 0 for topic in topics}
        self.missing = {topic: 0 for topic in topics}
        self.first_arrival = None  # (steady s, simulated start s of that block)
        self.reported_dropped: dict[str, int] = {n: 0 for n in instrument_nodes}
        self.reported_end_s: dict[str, float] = {}
        self.reporter = ProgressReporter(ros.node)
        for topic in topics:
            self.reporter.watch(ros.node.create_subscription(SampleBlock, topic,
                                                             lambda m, t=topic: self._on_block(t, m), BLOCK_QOS))
        ros.node.create_subscription(Progress, '/rig/progress', self._on_progress, RELIABLE_DEEP)

    def _on_block(self, topic: str, msg) -> None:
        start_s = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        if self.first_arrival is None:
            self.first_arrival = (time.monotonic(), start_s)
        check = self.trackers[topic].observe(msg.first_index, msg.samples_per_channel)
        if check.kind == 'gap':
            self.missing[topic] += check.missing
        elif check.kind == 'first':
            self.missing[topic] += msg.first_index  # the samples before the first block never arrived
        self.blocks[topic] += 1
        self.end_s[topic] = start_s + msg.samples_per_channel / msg.sample_rate_hz
        reached_ns = round(min(e for e in self.end_s.values() if e is not None) * 1e9)
        self.reporter.update(reached_ns, sum(self.blocks.values()), sum(self.missing.values()))

    def _on_progress(self, msg) -> None:
        self.reported_end_s[msg.node] = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        if msg.node in self.reported_dropped:
            self.reported_dropped[msg.node] = max(self.reported_dropped[msg.node], msg.dropped_samples)

    def reached(self, t_s: float) -> bool:
        """Every stream has arrived up to ``t_s`` (half a truth sample of slack for rounding)."""
        return all(e is not None and e >= t_s - 5e-5 for e in self.end_s.values())

    @property
    def dropped_samples(self) -> int:
        return sum(self.missing.values()) + sum(self.reported_dropped.values())


def _instrument_names():
    from mb_sensors.models import INSTRUMENTS
    return list(INSTRUMENTS)


def _start_graph(ros, mode: str, extra_paced=(), **sim_params):
    """instruments (one process) and rotor_sim on wang2005, gated on (fast: paced with) the instruments, the
    consumer and ``extra_paced``. Returns (consumer, rotor_sim process, instruments process)."""
    names = _instrument_names()
    consumer = SensorConsumer(ros, [f'/sensors/{n}' for n in names], [f'/{n}' for n in names])
    instruments = ros.start('mb_sensors', 'instruments', params={'use_sim_time': True})
    paced = [f'/{n}' for n in names] + [ros.name] + list(extra_paced)
    params = {'mode': mode, 'start': 'spinning', 'pace_with': '[' + ','.join(paced) + ']', **sim_params}
    sim = ros.start('mb_sim', 'rotor_sim', params=params, params_file=PRESET)
    return consumer, sim, instruments


def model_rtf_same_blocks(rotor_s: float, truth_rate_hz: float = 1e4, block_s: float = 0.01) -> float:
    """Rotor-s per wall-s of RotorSimulation.advance alone on wang2005, in rotor_sim's blocks (no ROS)."""
    from mb_sim.model import RotorSimulation
    from mb_sim.params import resolve_params
    sim = RotorSimulation(resolve_params('wang2005'), start='spinning')
    block = max(1, round(block_s * truth_rate_hz))
    sim.advance(block, truth_rate_hz)  # compile / warm up
    blocks = max(1, round(rotor_s * truth_rate_hz / block))
    wall = time.perf_counter()
    for _ in range(blocks):
        sim.advance(block, truth_rate_hz)
    return blocks * block / truth_rate_hz / (time.perf_counter() - wall)


def fast_figures(rotor_s: float = 20.0, block_s: float = 0.2, window_s: float = 1.0,
                 timeout_s: float | None = None) -> list[dict]:
    """``ros_fast_rtf`` and ``ros_fast_dropped_samples`` over ``rotor_s`` of rotor time in fast mode, in truth
    blocks of ``block_s`` with ``window_s`` of simulated time allowed ahead of the slowest consumer."""
    baseline = model_rtf_same_blocks(min(rotor_s, 10.0), block_s=block_s)
    ros = _harness()
    try:
        consumer, _, _ = _start_graph(ros, 'fast', run_until_s=rotor_s, block_duration_s=block_s,
                                   pace_window_s=window_s)
        last_log = [time.monotonic()]

        def done():
            if time.monotonic() - last_log[0] > 5 and consumer.first_arrival:
                last_log[0] = time.monotonic()
                reached = min((e for e in consumer.end_s.values() if e is not None), default=0.0)
                _log(f'ros_fast: {reached:.1f} of {rotor_s:g} rotor s')
            return consumer.reached(rotor_s)
        ros.spin_until(done, timeout_s or 120 + 10 * rotor_s, f'{rotor_s:g} s of rotor time on every instrument topic')
        wall_end = time.monotonic()
    finally:
        ros.close()
    wall_start, sim_start = consumer.first_arrival
    rtf = (rotor_s - sim_start) / (wall_end - wall_start)
    note = (f'{rotor_s:g} rotor s, wang2005 spinning, truth 10 kHz in blocks of {block_s:g} s (pace window '
            f'{window_s:g} s), six instruments at default rates in one process, paced with them and with a '
            f'consumer of every instrument block')
    return [_figure('ros_fast_rtf', rtf, 'rotor-s/wall-s', 'model RotorSimulation.advance, same blocks, no ROS',
                    baseline, note=note),
            _figure('ros_fast_dropped_samples', consumer.dropped_samples, 'samples', note=note,
                    blocks_received=sum(consumer.blocks.values()), missing_by_topic=consumer.missing)]


def _cpu_seconds(pids) -> float:
    """utime + stime of the processes so far [s]."""
    total = 0
    for pid in pids:
        fields = Path(f'/proc/{pid}/stat').read_text().rpartition(')')[2].split()
        total += int(fields[11]) + int(fields[12])  # utime, stime: fields 14 and 15 of stat(5)
    return total / os.sysconf('SC_CLK_TCK')


def realtime_figures(wall_s: float = 60.0, real_time_factor: float = 1.0) -> list[dict]:
    """``ros_realtime_rtf``, ``ros_realtime_dropped_samples`` and ``ros_realtime_cpu_percent`` over ``wall_s``
    of steady time, measured from the first ``/clock`` after the first instrument block."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    ros = _harness()
    try:
        clocks: list[tuple[float, float]] = []
        ros.node.create_subscription(
            Clock, '/clock', lambda m: clocks.append((time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9)),
            QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        consumer, sim, instruments = _start_graph(ros, 'realtime', real_time_factor=real_time_factor)
        ros.spin_until(lambda: consumer.first_arrival is not None and clocks and clocks[-1][0] > consumer.first_arrival[0],
                       120, 'the first instrument block and /clock')
        first = clocks[-1]
        pids = [sim.pid, instruments.pid]
        cpu_start = _cpu_seconds(pids)
        _log(f'ros_realtime: measuring {wall_s:g} s of wall time')
        ros.spin_until(lambda: clocks[-1][0] - first[0] >= wall_s, wall_s + 60, f'{wall_s:g} s of realtime run')
        last = clocks[-1]
        cpu = _cpu_seconds(pids) - cpu_start
        cpu_wall = time.monotonic() - first[0]
        # let the streams catch up with the last /clock, so what is missing is lost, not late
        ros.spin_until(lambda: consumer.reached(last[1] - 0.05), 30, 'the instrument blocks up to the last /clock')
    finally:
        ros.close()
    rtf = (last[1] - first[1]) / (last[0] - first[0])
    note = (f'{wall_s:g} s wall, wang2005 spinning, realtime mode, six instruments at default rates in one process'
            f' and a consumer of every instrument block')
    return [_figure('ros_realtime_rtf', rtf, 'rotor-s/wall-s', 'commanded real_time_factor', real_time_factor,
                    note=note),
            _figure('ros_realtime_dropped_samples', consumer.dropped_samples, 'samples', note=note,
                    blocks_received=sum(consumer.blocks.values()), missing_by_topic=consumer.missing),
            _figure('ros_realtime_cpu_percent', 100.0 * cpu / cpu_wall, '% of one core', note=note + '; '
                    'rotor_sim + instruments processes, utime + stime', cpu_s=cpu, wall_s=cpu_wall,
                    cores=os.cpu_count())]


def replay_figure(rotor_s: float = 3.0) -> dict:
    """``replay_rtf``: record ``rotor_s`` of a fast run (instrument topics), then replay it as fast as its
    consumers allow: the analysis nodes when the rig has them, and a consumer of every instrument block."""
    folder = Path(tempfile.mkdtemp(prefix='mb_rig_bench_replay_'))
    names = _instrument_names()
    topics = [f'/sensors/{n}' for n in names]
    try:
        ros = _harness()
        try:
            consumer, _, _ = _start_graph(ros, 'fast', extra_paced=['/recorder'], run_until_s=rotor_s)
            ros.start('mb_analysis', 'recorder', params={'use_sim_time': True, 'output': str(folder / 'bag'),
                                                           'topics': '[' + ','.join(topics) + ']'})
            ros.spin_until(lambda: consumer.reported_end_s.get('/recorder', 0.0) >= rotor_s - 5e-5, 300,
                           f'the recorder to write {rotor_s:g} s')
        finally:
            ros.close()  # SIGINT: the recorder closes the bag
        analysis = list(ANALYSIS_NODES) if importlib.util.find_spec('mb_analysis.nodes') else []
        into = ', '.join(analysis + ['a consumer of every instrument block'])
        try:
            figure, dropped = _replay_into(folder / 'bag', topics, analysis)
        except TimeoutError as error:
            if not analysis:
                raise
            figure, dropped = _replay_into(folder / 'bag', topics, [])
            into = f'a consumer of every instrument block (paced with the analysis nodes it timed out: {error})'
        if not analysis:
            into += ' (the analysis nodes are not in this version of the rig)'
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    figure['note'] = f'{rotor_s:g} rotor s of the six instrument topics, recorded in fast mode, replayed into {into}'
    figure['dropped_samples'] = dropped
    return figure


def _replay_into(recording: Path, topics, analysis) -> tuple[dict, int]:
    """Replay ``recording`` as fast as the named analysis nodes and a consumer of ``topics`` allow; returns the
    replay_rtf figure and the samples the consumer found missing."""
    from bench.recording_bench import replay_rtf
    ros = _harness()
    try:
        for name in analysis:
            ros.start('mb_analysis', name, params={'use_sim_time': True})
        consumer = SensorConsumer(ros, topics)
        figure = replay_rtf(recording, [f'/{n}' for n in analysis] + [ros.name], context=ros.context,
                            spin_with=ros.executor)
    finally:
        ros.close()
    return figure, consumer.dropped_samples
