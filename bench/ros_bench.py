"""Figures of the bench on the ROS graph.

Figures of the bench on the ROS graph: rotor_sim with the six instruments (one ``instruments`` process) on a private
domain, each figure beside a baseline measured in the same run.

- ``ros_fast_rtf``: rotor seconds per wall second in fast (lock-step) mode, paced with the instruments and with a
  consumer here that takes every instrument block; baseline the pure model (``RotorSimulation.advance`` at the
  same truth rate and block size, no ROS). Beside it ``model_and_instruments_rtf``: the model and the six
  instrument chains on its blocks in one process, no ROS (the computing alone).
- ``ros_fast_dropped_samples``: samples missing anywhere in that run (gaps in ``first_index`` on every instrument
  topic, plus the truth gaps the instruments report on ``/rig/progress``).
- ``ros_realtime_rtf``: rotor seconds (``/clock``) per steady-clock second in realtime mode; baseline the
  commanded ``real_time_factor``.
- ``ros_realtime_dropped_samples``: as in fast mode, over the realtime run.
- ``ros_realtime_cpu_percent``: CPU time of the rotor_sim and instruments processes over the realtime span
  (``/proc/<pid>/stat`` utime + stime), 100 % = one core; baseline the same message pattern (blocks of rotor_sim's
  realtime size, the same messages per block, the same process layout) on bare rclpy nodes that do no work
  (:mod:`bench.bare_ros`), measured after it: the floor of what ROS itself costs for those messages.
- ``replay_rtf``: a fast run recorded by the recorder, replayed as ``./rig analyze`` replays (its own process,
  lock-stepped on the analysis nodes and a consumer of every block), nothing lost; baseline the same file read
  with the rig's MCAP reader alone. Beside it ``bare_consumers_rtf``: the same replay into bare nodes of the same
  names and inputs that do no work (:mod:`bench.bare_ros`), what the replay and ROS alone allow; and the CPU of
  each process per rotor-s, with the limits they set: the analyses' process alone, its CPU per rotor-s shared
  perfectly over every core, reaches at most ``analyses_limit_rtf``, and the replay into the do-nothing consumers
  at most ``plumbing_limit_rtf``.
"""
from __future__ import annotations

import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from mb_rig_common.topics import ANALYSIS_INPUTS

ROOT = Path(__file__).resolve().parent.parent
#: The issue's targets: ros_fast_rtf / its baseline, ros_realtime_cpu_percent [% of one core], replay_rtf / its
#: baseline; no sample dropped in either mode.
FAST_TARGET = 1.0 / 3.0
REALTIME_CPU_TARGET = 25.0
REPLAY_TARGET = 0.25
PRESET = ROOT / 'src' / 'mb_sim' / 'config' / 'wang2005.yaml'
ANALYSES = tuple(ANALYSIS_INPUTS)  # the analysis nodes, by name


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
    """Consumer of every instrument block on the harness node.

    Takes every block of the instrument topics on the harness node, counts the samples missing in each stream, and
    reports on ``/rig/progress`` (as the harness's name) the time up to which every stream it has heard from has
    arrived, so that a fast-mode run paced with it never outruns it. It also keeps the truth gaps the instruments
    themselves report.

    The blocks are taken raw and only their span is read (``mb_recording.cdr.SpanReader``: stamp, first index,
    length, rate), not deserialised: the consumer is the bench's meter, and on two cores what it spends the rig
    has not (deserialising every block cost 0.4 of a core at 30 rotor-s/s in fast mode).
    """

    def __init__(self, ros, topics, instrument_nodes=()):
        from harness import RELIABLE_DEEP
        from mb_interfaces.msg import Progress, SampleBlock

        from mb_recording.cdr import SpanReader
        from mb_rig_common.progress import ProgressReporter
        from mb_rig_common.qos import BLOCK_QOS, QUIET_SUBSCRIPTION
        from mb_sensors.models import TruthStreamTracker
        self.ros = ros
        self.trackers = {topic: TruthStreamTracker() for topic in topics}
        self.spans = {topic: SpanReader() for topic in topics}
        self.end_s = {topic: None for topic in topics}
        self.blocks = {topic: 0 for topic in topics}
        self.missing = {topic: 0 for topic in topics}
        self.first_arrival = None  # (steady s, simulated start s of that block)
        self.reported_dropped: dict[str, int] = {n: 0 for n in instrument_nodes}
        self.reported_end_s: dict[str, float] = {}
        self.reporter = ProgressReporter(ros.node)
        for topic in topics:
            self.reporter.watch(ros.node.create_subscription(
                SampleBlock, topic, lambda m, t=topic: self._on_block(t, m), BLOCK_QOS, raw=True,
                event_callbacks=QUIET_SUBSCRIPTION))
        ros.node.create_subscription(Progress, '/rig/progress', self._on_progress, RELIABLE_DEEP,
                                     event_callbacks=QUIET_SUBSCRIPTION)

    def _on_block(self, topic: str, data: bytes) -> None:
        stamp_ns, rate, first_index, samples = self.spans[topic].read(data)
        start_s = stamp_ns * 1e-9
        if self.first_arrival is None:
            self.first_arrival = (time.monotonic(), start_s)
        check = self.trackers[topic].observe(first_index, samples)
        if check.kind == 'gap':
            self.missing[topic] += check.missing
        elif check.kind == 'first':
            self.missing[topic] += first_index  # the samples before the first block never arrived
        self.blocks[topic] += 1
        self.end_s[topic] = start_s + samples / rate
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
    """Start the instruments and rotor_sim on wang2005.

    Instruments (one process) and rotor_sim on wang2005, gated on (fast: paced with) the instruments, the consumer and
    ``extra_paced``. Returns (consumer, rotor_sim process, instruments process).
    """
    names = _instrument_names()
    consumer = SensorConsumer(ros, [f'/sensors/{n}' for n in names], [f'/{n}' for n in names])
    instruments = ros.start('mb_sensors', 'instruments', params={'use_sim_time': True})
    paced = [f'/{n}' for n in names] + [ros.name] + list(extra_paced)
    params = {'mode': mode, 'start': 'spinning', 'pace_with': '[' + ','.join(paced) + ']', **sim_params}
    sim = ros.start('mb_sim', 'rotor_sim', params=params, params_file=PRESET)
    return consumer, sim, instruments


def _blocks_rtf(make_step, rotor_s: float, truth_rate_hz: float, block_s: float) -> float:
    """Rotor-s per wall-s of ``step(block)``, one truth block of ``block`` samples a call, no ROS.

    ``step = make_step(sim)`` on a fresh ``RotorSimulation`` of wang2005 spinning; it is called once to compile /
    warm up before the timing.
    """
    from mb_sim.params import resolve_params
    from mb_sim.simulation import RotorSimulation
    run = make_step(RotorSimulation(resolve_params('wang2005'), start='spinning'))
    block = max(1, round(block_s * truth_rate_hz))
    run(block)  # compile / warm up
    blocks = max(1, round(rotor_s * truth_rate_hz / block))
    wall = time.perf_counter()
    for _ in range(blocks):
        run(block)
    return blocks * block / truth_rate_hz / (time.perf_counter() - wall)


def model_rtf_same_blocks(rotor_s: float, truth_rate_hz: float = 2e4, block_s: float = 0.01) -> float:
    """Rotor-s per wall-s of RotorSimulation.advance alone on wang2005, rotor_sim's blocks and truth rate (no ROS)."""
    return _blocks_rtf(lambda sim: lambda block: sim.advance(block, truth_rate_hz), rotor_s, truth_rate_hz, block_s)


def model_and_instruments_rtf(rotor_s: float, truth_rate_hz: float = 2e4, block_s: float = 0.01) -> float:
    """Rotor-s per wall-s of the model and the six instrument chains on its blocks, one core, no ROS.

    ``RotorSimulation.advance`` as in :func:`model_rtf_same_blocks`, each truth block measured by every instrument of
    ``mb_sensors.models.INSTRUMENTS`` at its defaults (``InstrumentChain.process``, what the instruments process
    does with it): the computing the ROS path carries, without the messages.
    """
    from mb_sensors.models import INSTRUMENTS, InstrumentChain, InstrumentSettings
    from mb_sim.state import TRUTH_CHANNELS
    names = [name for name, _ in TRUTH_CHANNELS]
    chains = []
    for name, spec in INSTRUMENTS.items():
        chain = InstrumentChain(spec, InstrumentSettings.defaults(name), truth_rate_hz)
        chains.append((chain, [names.index(source) for source in chain.source_channels]))

    def make_step(sim):
        index = 0

        def step(block: int) -> None:
            nonlocal index
            truth = sim.advance(block, truth_rate_hz).as_array()
            for chain, rows in chains:
                chain.process(truth[rows], index)
            index += block
        return step
    return _blocks_rtf(make_step, rotor_s, truth_rate_hz, block_s)


#: The fast-mode run of ``ros_fast_rtf``: blocks and pacing window for throughput [s]. Every message costs the same
#: whatever its length and the pipeline (rotor_sim, instruments, consumer) keeps busy only with several blocks in
#: flight: 1 s blocks four deep (14 MB of truth, within the 16 MB shared-memory segment of mb_rig_common's Fast DDS
#: profiles). Beside it the same run in the campaigns' blocks and window (mb_campaigns.runner).
FAST_BLOCK_S = 1.0
FAST_WINDOW_S = 4.0


def _fast_run(rotor_s: float, block_s: float, window_s: float, timeout_s: float | None) -> tuple[float, SensorConsumer]:
    """Rotor-s per wall-s of one fast-mode run (from the first instrument block to the last), and its consumer."""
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
    return (rotor_s - sim_start) / (wall_end - wall_start), consumer


def fast_figures(rotor_s: float = 60.0, block_s: float = FAST_BLOCK_S, window_s: float = FAST_WINDOW_S,
                 timeout_s: float | None = None) -> list[dict]:
    """``ros_fast_rtf`` and ``ros_fast_dropped_samples``.

    ``ros_fast_rtf`` and ``ros_fast_dropped_samples`` over ``rotor_s`` of rotor time in fast mode, in truth blocks of
    ``block_s`` with ``window_s`` of simulated time allowed ahead of the slowest consumer; beside them
    ``campaign_blocks_rtf``, the same run in the campaigns' blocks and window, with its own baseline. The dropped
    samples are those of both runs.
    """
    from mb_campaigns.runner import BLOCK_DURATION_S, PACE_WINDOW_S
    baseline = model_rtf_same_blocks(min(rotor_s, 10.0), block_s=block_s)
    computing = model_and_instruments_rtf(min(rotor_s, 10.0), block_s=block_s)
    campaign_baseline = model_rtf_same_blocks(min(rotor_s, 10.0), block_s=BLOCK_DURATION_S)
    rtf, consumer = _fast_run(rotor_s, block_s, window_s, timeout_s)
    campaign_s = min(rotor_s, 20.0)
    campaign_rtf, campaign_consumer = _fast_run(campaign_s, BLOCK_DURATION_S, PACE_WINDOW_S, timeout_s)
    dropped = consumer.dropped_samples + campaign_consumer.dropped_samples
    note = (f'{rotor_s:g} rotor s, wang2005 spinning, truth 20 kHz in blocks of {block_s:g} s (pace window '
            f'{window_s:g} s), six instruments at default rates in one process, paced with them and with a '
            f'consumer of every instrument block; campaign_blocks_rtf: {campaign_s:g} rotor s in the campaigns\' '
            f'{BLOCK_DURATION_S:g} s blocks and {PACE_WINDOW_S:g} s window, beside the model in those blocks')
    return [_figure('ros_fast_rtf', rtf, 'rotor-s/wall-s', 'model RotorSimulation.advance, same blocks, no ROS',
                    baseline, note=note, model_and_instruments_rtf=computing,
                    model_and_instruments_ratio=computing / baseline, campaign_blocks_rtf=campaign_rtf,
                    campaign_blocks_ratio=campaign_rtf / campaign_baseline, target='ratio >= 1/3',
                    met=rtf >= FAST_TARGET * baseline),
            _figure('ros_fast_dropped_samples', dropped, 'samples', note=note, target='0', met=dropped == 0,
                    blocks_received=sum(consumer.blocks.values()),
                    missing_by_topic=consumer.missing, campaign_blocks_missing_by_topic=campaign_consumer.missing)]


def _cpu_seconds(pids) -> float:
    """Utime + stime of the processes so far [s]."""
    total = 0
    for pid in pids:
        fields = Path(f'/proc/{pid}/stat').read_text().rpartition(')')[2].split()
        total += int(fields[11]) + int(fields[12])  # utime, stime: fields 14 and 15 of stat(5)
    return total / os.sysconf('SC_CLK_TCK')


def _start_bare(ros, role: str, block_s: float) -> subprocess.Popen:
    """One role of :mod:`bench.bare_ros` in a process of its own, on the harness's domain."""
    from mb_rig_common.qos import with_dds_profiles
    return subprocess.Popen([sys.executable, '-m', 'bench.bare_ros', role, f'{block_s:g}'], cwd=ROOT,
                            env=with_dds_profiles(ros.env), stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)


def bare_pattern_cpu_percent(ros, block_s: float, wall_s: float) -> float:
    """CPU [% of one core] of the bare ``sim`` + ``instruments`` processes of :mod:`bench.bare_ros` over ``wall_s``."""
    from mb_campaigns.graph import stop_all
    procs = {role: _start_bare(ros, role, block_s) for role in ('sink', 'instruments', 'sim')}
    try:
        node = ros.node
        ros.spin_until(lambda: node.count_subscribers('/bare/truth') >= 1 and node.count_publishers('/bare/truth') >= 1
                       and node.count_subscribers('/bare/progress') >= 1, 60, 'the bare nodes on the graph')
        pids = [procs['sim'].pid, procs['instruments'].pid]
        start, cpu_start = time.monotonic(), _cpu_seconds(pids)
        ros.spin_until(lambda: time.monotonic() - start >= wall_s, wall_s + 30, f'{wall_s:g} s of the bare pattern')
        return 100.0 * (_cpu_seconds(pids) - cpu_start) / (time.monotonic() - start)
    finally:
        stop_all(list(procs.values()))


def realtime_figures(wall_s: float = 60.0, real_time_factor: float = 1.0, baseline_s: float = 20.0) -> list[dict]:
    """``ros_realtime_rtf``, ``ros_realtime_dropped_samples`` and ``ros_realtime_cpu_percent``.

    ``ros_realtime_rtf``, ``ros_realtime_dropped_samples`` and ``ros_realtime_cpu_percent`` over ``wall_s`` of steady
    time, measured from the first ``/clock`` after the first instrument block; the CPU's baseline (the bare message
    pattern, :func:`bare_pattern_cpu_percent`) over ``baseline_s`` after it.
    """
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock

    from mb_sim.node import REALTIME_BLOCK_S
    ros = _harness()
    try:
        clocks: list[tuple[float, float]] = []
        ros.node.create_subscription(
            Clock, '/clock', lambda m: clocks.append((time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9)),
            QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT))
        consumer, sim, instruments = _start_graph(ros, 'realtime', real_time_factor=real_time_factor)
        ros.spin_until(lambda: (consumer.first_arrival is not None and clocks
                                and clocks[-1][0] > consumer.first_arrival[0]),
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
    _log(f'ros_realtime: the bare message pattern for {baseline_s:g} s')
    ros = _harness()
    try:
        bare = bare_pattern_cpu_percent(ros, REALTIME_BLOCK_S, baseline_s)
    finally:
        ros.close()
    rtf = (last[1] - first[1]) / (last[0] - first[0])
    note = (f'{wall_s:g} s wall, wang2005 spinning, realtime mode in blocks of {REALTIME_BLOCK_S:g} s, six '
            f'instruments at default rates in one process and a consumer of every instrument block')
    return [_figure('ros_realtime_rtf', rtf, 'rotor-s/wall-s', 'commanded real_time_factor', real_time_factor,
                    note=note),
            _figure('ros_realtime_dropped_samples', consumer.dropped_samples, 'samples', note=note, target='0',
                    met=consumer.dropped_samples == 0, blocks_received=sum(consumer.blocks.values()),
                    missing_by_topic=consumer.missing),
            _figure('ros_realtime_cpu_percent', 100.0 * cpu / cpu_wall, '% of one core',
                    f'the same messages on bare rclpy nodes doing no work ({REALTIME_BLOCK_S:g} s blocks, '
                    f'{baseline_s:g} s)', bare, note=note + '; rotor_sim + instruments processes, utime + stime',
                    cpu_s=cpu, wall_s=cpu_wall, cores=os.cpu_count(), block_s=REALTIME_BLOCK_S,
                    target=f'value <= {REALTIME_CPU_TARGET:g}', met=100.0 * cpu / cpu_wall <= REALTIME_CPU_TARGET)]


def _recording_span(recording: Path, topics) -> tuple[dict, float, dict]:
    """Blocks per topic in the recording, the start of its first block and the end of each topic's last [s]."""
    from mb_interfaces.msg import SampleBlock
    from rclpy.serialization import deserialize_message

    from mb_recording.reader import read_recording
    counts, start, ends = {t: 0 for t in topics}, math.inf, {}
    for message in read_recording(recording):
        if message.topic in counts:
            block = deserialize_message(message.data, SampleBlock)
            t0 = block.header.stamp.sec + block.header.stamp.nanosec * 1e-9
            counts[message.topic] += 1
            start = min(start, t0)
            ends[message.topic] = max(ends.get(message.topic, -math.inf),
                                      t0 + block.samples_per_channel / block.sample_rate_hz)
    return counts, start, ends


def _read_alone_rtf(recording: Path, span_s: float, repeats: int = 3) -> float:
    """Rotor-s per wall-s of reading the recording with the rig's MCAP reader alone.

    Rotor-s per wall-s of reading every message of the recording with the rig's MCAP reader alone (what the replay node
    reads it with), no ROS; the best of ``repeats`` reads.
    """
    from mb_recording.reader import read_recording
    best = math.inf
    for _ in range(repeats):
        wall = time.perf_counter()
        nbytes = sum(len(message.data) for message in read_recording(recording))
        best = min(best, time.perf_counter() - wall)
    assert nbytes > 0
    return span_s / best


def _replay_rtf(ros, recording: Path, folder: Path, topics, final: float, bare: bool, timeout_s: float):
    """One lock-step replay of ``recording`` as ``./rig analyze`` replays it.

    Returns (rotor-s per wall-s, the consumer, the replay's log line, the CPU of each process [ms per rotor-s]).

    Into the three analysis nodes (one ``analyses`` process) or, with ``bare``, into the bare consumers of
    :mod:`bench.bare_ros` (nodes of the same names, inputs and progress reports, that do nothing), and into a
    consumer here of every instrument block; rotor-s from the first replayed block to the moment every paced node
    has processed the last, per wall-s.
    """
    import yaml

    from mb_campaigns.graph import stop_all
    analyses = [f'/{n}' for n in ANALYSES]
    consumer = SensorConsumer(ros, topics, analyses)
    if bare:
        consumers = bare_process = _start_bare(ros, 'analyses', 1.0)  # (the role takes no block length)
    else:
        consumers, bare_process = ros.start('mb_analysis', 'analyses', params={'use_sim_time': True}), None
    try:
        ros.spin_until(lambda: set(ANALYSES) <= set(ros.node.get_node_names()), 60, 'the analysis nodes')
        params_file = folder / 'replay.yaml'
        params_file.write_text(yaml.safe_dump({'replay': {'ros__parameters': {
            'recording': str(recording), 'rate': 0.0, 'pace_with': analyses + [ros.name], 'wait_for_matched': 1,
            'match_timeout': 60.0}}}))
        replay = ros.start('mb_recording', 'replay', params_file=params_file)
        pids = {'replay': replay.pid, 'consumers': consumers.pid, 'meter': os.getpid()}
        ended, cpu = [], {}

        def cpu_now() -> dict:
            return {role: _cpu_seconds([pid]) for role, pid in pids.items()}

        def processed() -> bool:
            if consumer.first_arrival is not None and 'first' not in cpu:
                cpu['first'] = cpu_now()
            if not ended and consumer.reached(final) and all(
                    consumer.reported_end_s.get(n, -1.0) >= final - 5e-5 for n in analyses):
                ended.append(time.monotonic())
                cpu['ended'] = cpu_now()
            return bool(ended) and replay.poll() is not None
        ros.spin_until(processed, timeout_s, f'every paced node to process the replay up to {final:g} s')
        if replay.returncode != 0:
            raise RuntimeError(f'the replay exited {replay.returncode}: {ros.log_of(replay)[-1500:]}')
    finally:
        if bare_process is not None:
            stop_all([bare_process])
    first_wall, first_start = consumer.first_arrival
    log = next((line.split('] ', 2)[-1] for line in ros.log_of(replay).splitlines() if 'replayed' in line), None)
    cpu_ms = {role: 1e3 * (cpu['ended'][role] - cpu['first'][role]) / (final - first_start) for role in pids}
    return (final - first_start) / (ended[0] - first_wall), consumer, log, cpu_ms


def replay_figure(rotor_s: float = 10.0, block_s: float | None = None, timeout_s: float = 300.0) -> dict:
    """``replay_rtf``: a fast run recorded, then replayed as ``./rig analyze`` replays.

    ``replay_rtf``: ``rotor_s`` of a fast run recorded (the six instrument topics, in the campaigns' blocks of
    ``block_s``), then replayed as ``./rig analyze`` replays: the replay node in its own process, lock-stepped on the
    three analysis nodes (one ``analyses`` process) and on a consumer here of every instrument block.

    Rotor seconds of the recording per wall second, from the first replayed block to the moment every paced node
    has processed the last; 0 when a sample is lost (gaps seen by the consumer or reported by the analysis nodes,
    or a block not received). Baseline: the same file read with the rig's MCAP reader alone, in the same run.
    Beside it, ``bare_consumers_rtf``: the same replay into consumers that do nothing (:mod:`bench.bare_ros`
    ``analyses``), the part of the figure that is the replay and ROS alone.
    """
    from mb_campaigns.runner import BLOCK_DURATION_S, PACE_WINDOW_S
    block_s = BLOCK_DURATION_S if block_s is None else block_s
    folder = Path(tempfile.mkdtemp(prefix='mb_rig_bench_replay_'))
    names = _instrument_names()
    topics = [f'/sensors/{n}' for n in names]
    try:
        ros = _harness()
        try:
            consumer, _, _ = _start_graph(ros, 'fast', extra_paced=['/recorder'], run_until_s=rotor_s,
                                          block_duration_s=block_s, pace_window_s=PACE_WINDOW_S)
            ros.start('mb_recording', 'recorder', params={'use_sim_time': True, 'output': str(folder / 'bag'),
                                                           'topics': '[' + ','.join(topics) + ']'})
            ros.spin_until(lambda: consumer.reported_end_s.get('/recorder', 0.0) >= rotor_s - 5e-5, timeout_s,
                           f'the recorder to write {rotor_s:g} s')
            recorded_rtf = (rotor_s - consumer.first_arrival[1]) / (time.monotonic() - consumer.first_arrival[0])
        finally:
            ros.close()  # SIGINT: the recorder closes the bag
        recording = folder / 'bag'
        counts, span_start, ends = _recording_span(recording, topics)
        span_end = max(ends.values())
        final = min(ends.values())  # what the replay waits for every paced node to reach before it ends
        baseline = _read_alone_rtf(recording, span_end - span_start)
        runs = {}
        for bare in (False, True):
            ros = _harness()
            try:
                runs[bare] = _replay_rtf(ros, recording, folder, topics, final, bare, timeout_s)
            finally:
                ros.close()
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    rtf, consumer, replay_log, cpu_ms = runs[False]
    bare_rtf, bare_consumer, _, bare_cpu_ms = runs[True]
    # the most any replay into these analyses reaches here: their process's CPU per rotor-s, were it shared
    # perfectly over every core with a replay and a meter that cost nothing
    # and the most the replay's plumbing reaches here: the replay's and the bare consumers' CPU per rotor-s, shared
    # the same way (no meter, no analysis)
    cores = os.cpu_count() or 1
    limit = 1e3 * cores / cpu_ms['consumers']
    plumbing_limit = 1e3 * cores / (bare_cpu_ms['replay'] + bare_cpu_ms['consumers'])
    missing_blocks = {t: counts[t] - consumer.blocks[t] for t in topics if consumer.blocks[t] != counts[t]}
    lost = consumer.dropped_samples + sum(abs(v) for v in missing_blocks.values())
    note = (f'{span_end - span_start:g} rotor s of the six instrument topics in blocks of {block_s:g} s, recorded in '
            f'fast mode, replayed (own process, rate 0, default window and block bound) into damping_estimator, '
            f'runout_analyzer, friction_analyzer (one process) and a consumer of every instrument block; value 0 if '
            f'a sample is lost; bare_consumers_rtf: the same into nodes of the same names and inputs that do nothing')
    value = rtf if lost == 0 else 0.0
    return _figure('replay_rtf', value, 'rotor-s/wall-s',
                   'the same file read with the rig\'s MCAP reader alone, no ROS', baseline, note=note,
                   target=f'ratio >= {REPLAY_TARGET:g}', met=value >= REPLAY_TARGET * baseline,
                   dropped_samples=consumer.dropped_samples, missing_blocks=missing_blocks,
                   blocks=sum(counts.values()), recorded_rtf=recorded_rtf, replay_log=replay_log,
                   bare_consumers_rtf=bare_rtf if bare_consumer.dropped_samples == 0 else 0.0,
                   bare_consumers_ratio=(bare_rtf if bare_consumer.dropped_samples == 0 else 0.0) / baseline,
                   cpu_ms_per_rotor_s=cpu_ms, bare_consumers_cpu_ms_per_rotor_s=bare_cpu_ms,
                   analyses_limit_rtf=limit, analyses_limit_ratio=limit / baseline,
                   plumbing_limit_rtf=plumbing_limit, plumbing_limit_ratio=plumbing_limit / baseline,
                   limit=(f'the analyses\' process alone takes {cpu_ms["consumers"]:.3g} ms of CPU per rotor-s: on '
                          f'{cores} cores at most {limit:.3g} rotor-s/s, ratio {limit / baseline:.3g}; the replay and '
                          f'consumers doing nothing, {plumbing_limit / baseline:.3g}'))
