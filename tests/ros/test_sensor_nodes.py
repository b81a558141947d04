"""Instrument nodes on the graph: synthetic truth blocks in, instrument blocks and progress out."""
import array

import numpy as np
from mb_interfaces.msg import Progress, SampleBlock
from numpy.testing import assert_allclose
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from mb_rig_common.qos import BLOCK_QOS as TRUTH_QOS  # noqa: E402 (the rig's block QoS)
from mb_rig_common.stamps import stamp_ns, to_time_msg
from mb_sensors.models import INSTRUMENTS, daq_decimation_taps
from mb_sim.state import TRUTH_CHANNELS

TRUTH_RATE = 20_000.0  # rotor_sim's default: twice the 10 kHz instruments' rate
BLOCK = 200  # 10 ms
TRUTH_NS = 50_000  # one truth sample
TRUTH_NAMES = [name for name, _ in TRUTH_CHANNELS]
# The test's readers of the instruments' blocks: transient-local as the rig's own readers are (BLOCK_QOS), so that a
# writer which matches this reader only after its first blocks (discovery is not symmetric) still delivers them,
# and deep enough for every block of a test.
OUTPUT_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=1000,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
WHIRL_HZ = 60.5
AMPLITUDE_M = 30e-6  # 0-pk


def truth_block(first_index: int) -> SampleBlock:
    """A truth block: a 60.5 Hz whirl on the laser target, 2.58 N on the pivot, zeros elsewhere.

    The channel order is shuffled against the documented list so that a node reading by position would fail.
    """
    names = TRUTH_NAMES[::-1]
    t = (first_index + np.arange(BLOCK)) / TRUTH_RATE
    data = np.zeros((len(names), BLOCK))
    data[names.index("laser_x")] = AMPLITUDE_M * np.sin(2 * np.pi * WHIRL_HZ * t)
    data[names.index("laser_y")] = AMPLITUDE_M * np.cos(2 * np.pi * WHIRL_HZ * t)
    data[names.index("pivot_normal_force")] = 2.58
    msg = SampleBlock()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(first_index * TRUTH_NS, 1_000_000_000)
    msg.header.frame_id = "stator"
    msg.sensor = "truth"
    msg.sample_rate_hz = TRUTH_RATE
    msg.first_index = first_index
    msg.channel_names = names
    msg.units = ["-"] * len(names)
    msg.samples_per_channel = BLOCK
    msg.data = array.array("d", data.tobytes())
    msg.resolution = array.array("d", [0.0] * len(names))
    return msg


def start_and_connect(ros, executable, output_topic):
    """Start the node, subscribe its outputs, and wait until it hears the truth publisher and we hear it."""
    truth = ros.node.create_publisher(SampleBlock, "/rig/truth", TRUTH_QOS)
    blocks = ros.subscribe(SampleBlock, output_topic, OUTPUT_QOS)
    progress = ros.subscribe(Progress, "/rig/progress")
    proc = ros.start("mb_sensors", "instruments", params={"use_sim_time": True})
    subscriptions = [s for s in ros.node.subscriptions if s.topic_name in (output_topic, "/rig/progress")]
    ros.spin_until(lambda: truth.get_subscription_count() >= 1
                   and all(s.get_publisher_count() >= 1 for s in subscriptions), 60, f"{executable} connected")
    return proc, truth, blocks, progress


def publish_lockstep(ros, truth, progress, first_indices, node_name, outputs):
    """Publish the blocks, never more than 50 ahead of what the node reports processed nor of the node's output
    blocks this test has received (one per truth block, less the DAQ filter's delay).

    The test is a consumer of the node's output, and the rig's pacing rule holds for every consumer: the output's
    writer keeps the last 200 blocks (BLOCK_QOS), and a block lost in transport is sent again only after the writer's
    next heartbeat (every 3 s) and the reader's answer. A node paced on its own progress alone can run more than 200
    blocks ahead of a reader stalled on one such block, and the block is then gone for good.
    """
    def processed():
        return max((p.blocks_processed for p in progress if p.node == node_name), default=0)
    for k, first_index in enumerate(first_indices):
        ros.spin_until(lambda: k - processed() < 50 and k - len(outputs) < 50, 30,
                       f"progress from {node_name} and its output")
        truth.publish(truth_block(first_index))
    ros.spin_until(lambda: processed() >= len(first_indices), 30, f"progress of all blocks from {node_name}")


def stamp(block):
    return block.header.stamp.sec * 10**9 + block.header.stamp.nanosec


def runs(blocks):
    """(first index, end index) of each stretch of consecutive instrument samples."""
    stretches = [[blocks[0].first_index, blocks[0].first_index + blocks[0].samples_per_channel]]
    for b in blocks[1:]:
        if b.first_index == stretches[-1][1]:
            stretches[-1][1] += b.samples_per_channel
        else:
            stretches.append([b.first_index, b.first_index + b.samples_per_channel])
    return [tuple(s) for s in stretches]


def concatenated(blocks, channel):
    index = list(blocks[0].channel_names).index(channel)
    return np.concatenate([np.frombuffer(b.data).reshape(len(b.channel_names), -1)[index] for b in blocks])


def test_laser_measures_the_whirl(ros):
    proc, truth, blocks, progress = start_and_connect(ros, "laser_displacement", "/sensors/laser_displacement")
    n_blocks = 400  # 4 s of truth
    rate = INSTRUMENTS["laser_displacement"].sample_rate_hz
    ratio = round(TRUTH_RATE / rate)
    # the samples whose DAQ filter window has arrived
    known = (n_blocks * BLOCK - 1 - (daq_decimation_taps(ratio).size - 1) // 2) // ratio + 1
    publish_lockstep(ros, truth, progress, [k * BLOCK for k in range(n_blocks)], "/laser_displacement", blocks)
    ros.spin_until(lambda: sum(b.samples_per_channel for b in blocks) >= known, 30, "all laser samples")

    first = blocks[0]
    assert (first.sensor, first.location, first.header.frame_id) == ("laser_displacement", "yoke_bush", "stator")
    assert list(first.channel_names) == ["x", "y"] and list(first.units) == ["m", "m"]
    assert first.sample_rate_hz == rate == TRUTH_RATE / 2
    assert_allclose(first.resolution, [0.5e-6, 0.5e-6])
    indices = [b.first_index for b in blocks]
    assert indices[0] == 0
    assert all(b.first_index == a.first_index + a.samples_per_channel for a, b in zip(blocks, blocks[1:]))
    for b in blocks[:5]:  # stamp = sim time of the first sample
        assert b.header.stamp.sec * 10**9 + b.header.stamp.nanosec == b.first_index * ratio * TRUTH_NS

    x = concatenated(blocks, "x")
    steady = x[2000:]  # after the filter's start-up
    spectrum = np.abs(np.fft.rfft(steady * np.hanning(steady.size), n=2**20))
    frequencies = np.fft.rfftfreq(2**20, 1 / rate)
    assert_allclose(frequencies[np.argmax(spectrum)], WHIRL_HZ, rtol=0.005)
    t = np.arange(steady.size) / rate
    basis = np.column_stack([np.sin(2 * np.pi * WHIRL_HZ * t), np.cos(2 * np.pi * WHIRL_HZ * t)])
    coefficients, *_ = np.linalg.lstsq(basis, steady, rcond=None)
    assert_allclose(np.hypot(*coefficients), AMPLITUDE_M, rtol=0.01)  # 0-pk amplitude preserved
    assert np.std(steady - basis @ coefficients) < 3 * 0.5e-6  # what is left is noise and quantisation

    mine = [p for p in progress if p.node == "/laser_displacement"]
    assert mine[-1].blocks_processed == n_blocks and mine[-1].dropped_samples == 0
    last = mine[-1].header.stamp
    assert last.sec * 10**9 + last.nanosec == n_blocks * BLOCK * TRUTH_NS  # end of the last truth block


def test_gap_and_reset_reach_the_output(ros):
    """A gap and a reset of the truth index reach the 1 kHz load cell's index; the DAQ filter's tail is flushed."""
    proc, truth, blocks, progress = start_and_connect(ros, "load_cell", "/sensors/load_cell")
    # 20 blocks, 7 blocks missing, 10 more, then the simulation restarts at 0 for 6 blocks
    indices = [k * BLOCK for k in range(20)] + [k * BLOCK for k in range(27, 37)] + [k * BLOCK for k in range(6)]
    publish_lockstep(ros, truth, progress, indices, "/load_cell", blocks)
    ratio = round(TRUTH_RATE / 1000.0)
    delay = (daq_decimation_taps(ratio).size - 1) // 2  # the filter's latency in truth samples
    after_reset = (6 * BLOCK - 1 - delay) // ratio + 1
    ros.spin_until(lambda: sum(b.samples_per_channel for b in blocks) >= 200 + 100 + after_reset, 30,
                   "load cell samples")

    assert blocks[0].sample_rate_hz == 1000.0
    # the gap of 700 truth samples is a gap of 70 load-cell samples: the samples before each discontinuity
    # come out of the filter when it is seen (the old chain had no filter delay, so each block gave 10 samples)
    assert runs(blocks) == [(0, 200), (270, 370), (0, after_reset)]
    assert all(stamp(b) == b.first_index * 1_000_000 for b in blocks)  # stamped at the instant represented
    mine = [p for p in progress if p.node == "/load_cell"]
    assert mine[-1].dropped_samples == 7 * BLOCK
    assert mine[-1].blocks_processed == len(indices)
    force = concatenated(blocks, "axial_force")
    assert_allclose(force, 2.58, atol=3e-3)  # filter restarted at the level, no step after the gap


def test_instrument_health_warns_of_a_gap(ros):
    """/diagnostics: the load cell reports its rate and, after a gap in the truth's indices, a WARN naming the
    samples missing (as its progress counts them)."""
    from diagnostic_msgs.msg import DiagnosticArray
    arrays = ros.subscribe(DiagnosticArray, "/diagnostics")
    proc, truth, blocks, progress = start_and_connect(ros, "load_cell", "/sensors/load_cell")
    indices = [k * BLOCK for k in range(5)] + [k * BLOCK for k in range(8, 12)]  # 3 blocks lost
    publish_lockstep(ros, truth, progress, indices, "/load_cell", blocks)

    def latest():
        mine = [s for a in arrays for s in a.status if s.name == "load_cell: instrument"]
        return mine[-1] if mine else None
    ros.spin_until(lambda: latest() is not None and latest().level == b"\x01", 20, "a WARN from the load cell")
    values = {kv.key: kv.value for kv in latest().values}
    assert values["dropped_samples"] == str(3 * BLOCK) and values["sample_rate_hz"] == "1000"
    assert f"{3 * BLOCK} truth samples missing" in latest().message


def test_parameter_change_is_validated(ros):
    proc, truth, blocks, progress = start_and_connect(ros, "laser_displacement", "/sensors/laser_displacement")
    client = ros.node.create_client(SetParameters, "/laser_displacement/set_parameters")

    def set_double(name, value):
        request = SetParameters.Request(parameters=[ParameterMsg(
            name=name, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))])
        return ros.call(client, request).results[0]

    publish_lockstep(ros, truth, progress, [0], "/laser_displacement", blocks)  # the node now knows the truth rate
    refused = set_double("sample_rate_hz", 3000.0)
    assert not refused.successful and "sample_rate_hz" in refused.reason and "integer" in refused.reason
    assert not set_double("noise_density", -1e-6).successful  # below the declared range
    assert set_double("sample_rate_hz", 2000.0).successful
    publish_lockstep(ros, truth, progress, [k * BLOCK for k in range(1, 5)], "/laser_displacement",
                     blocks)
    ros.spin_until(lambda: len(blocks) >= 3, 30, "blocks at the new rate")
    new_rate = [b for b in blocks if b.sample_rate_hz == 2000.0]
    # still tied to the truth index: the new chain began at truth index BLOCK
    assert new_rate[0].first_index == BLOCK * 2000.0 / TRUTH_RATE
    assert all(stamp(b) == b.first_index * 500_000 for b in new_rate)


def test_all_instruments_in_one_process(ros):
    topics = ["accelerometer", "laser_displacement", "torque_meter", "load_cell", "tachometer", "hammer_force"]
    truth = ros.node.create_publisher(SampleBlock, "/rig/truth", TRUTH_QOS)
    received = {name: ros.subscribe(SampleBlock, f"/sensors/{name}", OUTPUT_QOS) for name in topics}
    progress = ros.subscribe(Progress, "/rig/progress")
    ros.start("mb_sensors", "instruments", params={"use_sim_time": True})
    ros.spin_until(lambda: truth.get_subscription_count() >= 1
                   and all(s.get_publisher_count() >= 1 for s in ros.node.subscriptions), 60, "instruments up")
    for k in range(10):
        truth.publish(truth_block(k * BLOCK))
    def samples(name):
        return sum(b.samples_per_channel for b in received[name])

    # the tachometer (a counter) every sample at its rate; the analogue instruments the samples whose DAQ filter
    # window has arrived; then every node's progress for block 10
    def known(name):
        ratio = round(TRUTH_RATE / INSTRUMENTS[name].sample_rate_hz)
        if INSTRUMENTS[name].counter:
            return 10 * BLOCK // ratio
        return (10 * BLOCK - 1 - (daq_decimation_taps(ratio).size - 1) // 2) // ratio + 1

    expected = {name: known(name) for name in topics}
    ros.spin_until(lambda: all(samples(name) >= expected[name] for name in topics)
                   and {p.node for p in progress if p.blocks_processed == 10} == {f"/{n}" for n in topics},
                   30, "every instrument's samples and progress")
    assert {name: samples(name) for name in topics} == expected
    assert_allclose(concatenated(received["load_cell"], "axial_force"), 2.58, atol=3e-3)

    # one /clock subscription drives the six nodes' clocks: their /diagnostics come stamped with the sim time sent
    from diagnostic_msgs.msg import DiagnosticArray
    from rosgraph_msgs.msg import Clock
    diagnostics = ros.subscribe(DiagnosticArray, "/diagnostics")
    clock = ros.node.create_publisher(Clock, "/clock", QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    sim_ns = 123_456_000_000

    def on_sim_time():
        clock.publish(Clock(clock=to_time_msg(sim_ns * 1e-9)))
        return {a.status[0].hardware_id for a in diagnostics if stamp_ns(a.header.stamp) == sim_ns} == set(topics)
    ros.spin_until(on_sim_time, 30, "/diagnostics of every instrument stamped with the sim time sent")
    assert ros.node.count_subscribers("/clock") == 1


def test_a_run_finished_heard_before_the_runs_first_block_drains_that_run(ros):
    """On a warm graph the next run's RUN_STARTED and RUN_FINISHED can reach an instrument before that run's first
    truth block (events are taken first): the end is then the next run's, kept over the index reset, and its
    filter's tail comes out when that run's truth is measured, as it does for the first run."""
    from mb_interfaces.msg import RigEvent
    from rclpy.duration import Duration

    from mb_rig_common.qos import EVENT_QOS
    proc, truth, blocks, progress = start_and_connect(ros, "load_cell", "/sensors/load_cell")
    events = ros.node.create_publisher(RigEvent, "/rig/events", EVENT_QOS)
    ros.spin_until(lambda: events.get_subscription_count() >= 1, 60, "the instruments' event subscription")

    def event(kind, value):
        events.publish(RigEvent(type=kind, value=float(value), value_unit="s"))
        assert events.wait_for_all_acked(Duration(seconds=30.0))

    event(RigEvent.RUN_STARTED, 0.0)  # run 1: 0.1 s, its end announced after its blocks
    publish_lockstep(ros, truth, progress, [k * BLOCK for k in range(10)], "/load_cell", blocks)
    event(RigEvent.RUN_FINISHED, 10 * BLOCK / TRUTH_RATE)
    ros.spin_until(lambda: sum(b.samples_per_channel for b in blocks) >= 100, 30, "run 1 drained")
    event(RigEvent.RUN_STARTED, 0.0)  # run 2: 0.05 s, its end heard before any of its blocks
    event(RigEvent.RUN_FINISHED, 5 * BLOCK / TRUTH_RATE)
    publish_lockstep(ros, truth, progress, [k * BLOCK for k in range(5)], "/load_cell", blocks)
    ros.spin_until(lambda: sum(b.samples_per_channel for b in blocks) >= 150, 30, "run 2 drained")
    assert runs(blocks) == [(0, 100), (0, 50)]
    assert proc.poll() is None
