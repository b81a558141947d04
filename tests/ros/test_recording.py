"""The recorder and replay on a live graph: independent readers decode every message, a killed recorder leaves a
readable file, a damaged recording replays with a warning, a bad output path fails clearly, and lock-step replay
loses nothing."""
import array
import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

import pytest
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from mb_recording.reader import read_recording
from mb_recording.recorder import Recorder
from mb_recording.replay import Replay
from mb_recording.schema import QosProfile
from mb_recording.writer import McapRecordingWriter, decode_rig_config

SRC = Path(__file__).resolve().parents[2] / "src" / "mb_recording"
RELIABLE = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def node_env(ros) -> dict:
    return dict(ros.env, PYTHONPATH=os.pathsep.join([str(SRC), ros.env.get("PYTHONPATH", "")]))


def module_process(ros, module: str, params: dict, **popen) -> subprocess.Popen:
    """``python -m module --ros-args -p ...`` in the test's domain."""
    cmd = [sys.executable, "-m", module, "--ros-args"]
    for key, value in params.items():
        cmd += ["-p", f"{key}:={value}"]
    proc = subprocess.Popen(cmd, env=node_env(ros), start_new_session=True, **popen)
    ros.processes.append((proc, Path("/dev/null")))
    return proc


@pytest.fixture
def nodes(ros):
    """Nodes made in the test's context and spun by its executor; destroyed at the end."""
    made = []

    def make(cls, **params):
        node = cls(context=ros.context, parameter_overrides=[Parameter(k, value=v) for k, v in params.items()])
        ros.executor.add_node(node)
        made.append(node)
        return node

    yield make
    for node in made:
        if isinstance(node, Recorder):
            node.finish()
        ros.executor.remove_node(node)
        node.destroy_node()


def sample_block(k: int, samples: int = 100):
    from mb_interfaces.msg import SampleBlock
    block = SampleBlock(sensor="laser_displacement", location="yoke_bush", sample_rate_hz=10_000.0,
                        first_index=k * samples, channel_names=["x", "y"], units=["m", "m"],
                        samples_per_channel=samples, resolution=[1e-9, 1e-9])
    start_ns = k * samples * 100_000
    block.header.stamp.sec, block.header.stamp.nanosec = divmod(start_ns, 1_000_000_000)
    block.header.frame_id = "stator"
    block.data = array.array("d", [1e-6 * (k + i / samples) for i in range(2 * samples)])
    return block


def test_independent_readers_decode_every_recorded_message(ros, nodes, tmp_path):
    from mb_interfaces.msg import RigEvent
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader
    from sensor_msgs.msg import Imu
    from std_msgs.msg import String

    count = 20
    made = {
        "/chatter": [String(data=f"hello {i}") for i in range(count)],
        "/imu": [Imu() for _ in range(count)],
        "/sensors/laser": [sample_block(k) for k in range(count)],
        "/rig/events": [RigEvent(type=RigEvent.IMPULSE_APPLIED, source="hammer", value=0.01 * i, value_unit="N s",
                                 keys=["plane"], values=["upper"]) for i in range(count)],
    }
    for i, imu in enumerate(made["/imu"]):
        imu.header.frame_id = "rotor"
        imu.header.stamp.sec = i
        imu.linear_acceleration.z = 9.81 + i
        imu.orientation_covariance[4] = 0.5 * i
    publishers = {topic: ros.node.create_publisher(type(msgs[0]), topic, RELIABLE) for topic, msgs in made.items()}
    recorder = nodes(Recorder, output=str(tmp_path / "bag"), topics=list(made),
                     config_json='{"preset": "wang2005", "params": {"m_kg": 1.2}}')
    ros.spin_until(lambda: all(p.get_subscription_count() for p in publishers.values()), 10, "recorder subscriptions")
    for i in range(count):
        for topic, msgs in made.items():
            publishers[topic].publish(msgs[i])
    def counts():
        return {t["topic_metadata"]["name"]: t["message_count"]
                for t in recorder.writer.bag_metadata()["topics_with_message_count"]}
    ros.spin_until(lambda: counts() == {t: count for t in made}, 10, "every message written")
    assert recorder.dropped_samples() == 0
    assert recorder.progress_stamp_ns() == count * 100 * 100_000  # end of the last block
    recorder.finish()

    # rosbags: reads the bag folder through metadata.yaml, decodes with the schemas in the file.
    with AnyReader([tmp_path / "bag"]) as reader:
        decoded = {}
        for connection, _, raw in reader.messages():
            decoded.setdefault(connection.topic, []).append(reader.deserialize(raw, connection.msgtype))
    assert [m.data for m in decoded["/chatter"]] == [m.data for m in made["/chatter"]]
    assert [m.linear_acceleration.z for m in decoded["/imu"]] == [m.linear_acceleration.z for m in made["/imu"]]
    assert [m.first_index for m in decoded["/sensors/laser"]] == [m.first_index for m in made["/sensors/laser"]]
    assert [list(m.data) for m in decoded["/sensors/laser"]] == [list(m.data) for m in made["/sensors/laser"]]
    assert [m.values for m in decoded["/rig/events"]] == [["upper"]] * count

    # mcap_ros2: builds its decoder from the ros2msg schema text alone.
    (path,) = sorted((tmp_path / "bag").glob("*.mcap"))
    with open(path, "rb") as handle:
        mcap_reader = make_reader(handle, decoder_factories=[DecoderFactory()])
        assert mcap_reader.get_header().profile == "ros2"
        got = {}
        for schema, channel, message, ros_msg in mcap_reader.iter_decoded_messages():
            got.setdefault(channel.topic, []).append((ros_msg, message))
            assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
            assert "reliability: reliable" in channel.metadata["offered_qos_profiles"]
    assert {t: len(v) for t, v in got.items()} == {t: count for t in made}
    assert [m.orientation_covariance[4] for m, _ in got["/imu"]] == [0.5 * i for i in range(count)]
    assert [m.header.frame_id for m, _ in got["/sensors/laser"]] == ["stator"] * count
    # publish_time is the header stamp; log_time the receive time.
    assert [rec.publish_time for _, rec in got["/imu"]] == [i * 1_000_000_000 for i in range(count)]
    assert [m.data for m, _ in got["/chatter"]] == [m.data for m in made["/chatter"]]


def test_sigkilled_recorder_leaves_a_readable_file(ros, tmp_path):
    from std_msgs.msg import String
    publisher = ros.node.create_publisher(String, "/chatter", RELIABLE)
    proc = module_process(ros, "mb_recording.recorder",
                          {"output": str(tmp_path / "bag"), "topics": "[/chatter]"})
    ros.spin_until(lambda: publisher.get_subscription_count() > 0, 20, "the recorder's subscription")
    path = tmp_path / "bag" / "bag_0.mcap"
    sent = 0

    def readable_messages():
        nonlocal sent
        publisher.publish(String(data=f"message {sent}"))
        sent += 1
        return sum(1 for _ in read_recording(path)) >= 10

    ros.spin_until(readable_messages, 20, "a flushed chunk in the recording")
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(5)
    reader = read_recording(path)
    messages = list(reader)
    assert messages and [deserialize_message(m.data, String).data for m in messages] == [
        f"message {i}" for i in range(len(messages))]
    assert not reader.damage.intact and "did not finish" in reader.damage.summary()
    assert not (tmp_path / "bag" / "metadata.yaml").exists()


def test_unwritable_output_is_a_clear_error(ros, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    proc = module_process(ros, "mb_recording.recorder", {"output": str(blocker / "bag")},
                          stderr=subprocess.PIPE, text=True)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 1
    assert str(blocker / "bag") in err and "cannot write recording" in err


def write_blocks(folder: Path, blocks: int, chunk_size: int = 20_000, samples: int = 100) -> dict:
    """A recording of SampleBlocks (``samples`` at 10 kHz each) on two topics and a String topic, written
    directly; returns counts."""
    from std_msgs.msg import String
    with McapRecordingWriter(folder, chunk_size=chunk_size) as writer:
        for topic in ("/sensors/laser", "/sensors/accel"):
            writer.add_topic(topic, "mb_interfaces/msg/SampleBlock", [QosProfile()])
        writer.add_topic("/notes", "std_msgs/msg/String", [QosProfile()])
        for k in range(blocks):
            block = sample_block(k, samples)
            stamp = k * samples * 100_000
            for topic in ("/sensors/laser", "/sensors/accel"):
                writer.write(topic, serialize_message(block), stamp, stamp)
            if k % 10 == 0:
                writer.write("/notes", serialize_message(String(data=f"note {k}")), stamp, stamp)
    return {"/sensors/laser": blocks, "/sensors/accel": blocks, "/notes": (blocks + 9) // 10}


def test_truncated_recording_replays_with_a_warning_naming_the_loss(ros, tmp_path):
    from mcap.reader import make_reader
    write_blocks(tmp_path / "bag", 200)
    path = tmp_path / "bag" / "bag_0.mcap"
    with open(path, "rb") as handle:
        last = max(make_reader(handle).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    path.write_bytes(path.read_bytes()[: last.chunk_start_offset + last.chunk_length // 2])
    (tmp_path / "bag" / "metadata.yaml").unlink()
    holds = sum(1 for _ in read_recording(path))
    proc = module_process(ros, "mb_recording.replay", {"recording": str(path), "rate": "0.0"},
                          stderr=subprocess.PIPE, text=True)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert f"replayed {holds} messages" in err
    warning = next(line for line in err.splitlines() if "is damaged" in line)
    assert "messages lost" in warning and "bytes unreadable" in warning and "s of log time" in warning


def test_lock_step_replay_publishes_every_message(ros, nodes, tmp_path):
    expected = write_blocks(tmp_path / "source", 300)
    recorder = nodes(Recorder, output=str(tmp_path / "copy"), topics=list(expected))
    replay = nodes(Replay, recording=str(tmp_path / "source"), rate=0.0, pace_with=["/recorder"], window=0.02)
    outcome = {}
    worker = threading.Thread(target=lambda: outcome.update(result=replay.run()), daemon=True)
    worker.start()
    ros.spin_until(lambda: not worker.is_alive(), 40, "the replay to finish")
    result = outcome["result"]
    assert result.published == expected
    counts = {t["topic_metadata"]["name"]: t["message_count"]
              for t in recorder.writer.bag_metadata()["topics_with_message_count"]}
    ros.spin_until(lambda: {t["topic_metadata"]["name"]: t["message_count"]
                            for t in recorder.writer.bag_metadata()["topics_with_message_count"]} == expected,
                   10, f"every replayed message recorded (have {counts})")
    assert recorder.dropped_samples() == 0
    recorder.finish()
    copied = [m.data for m in read_recording(tmp_path / "copy") if m.topic == "/sensors/laser"]
    original = [m.data for m in read_recording(tmp_path / "source") if m.topic == "/sensors/laser"]
    assert copied == original  # bytes untouched through replay and recording


def test_lock_step_replay_of_blocks_longer_than_the_window(ros, nodes, tmp_path):
    """Blocks of 0.1 s, a window of 0.02 s and two consumers that take one block topic each (the recorder the
    laser, the harness the accelerometer), as the analysis nodes do: the replay must not wait for a consumer to
    reach the end of a block of a topic it does not take before the topic it does take has started."""
    expected = write_blocks(tmp_path / "source", 30, samples=1000)
    recorder = nodes(Recorder, output=str(tmp_path / "copy"), topics=["/sensors/laser", "/notes"])
    accel = ros.subscribe_blocks("/sensors/accel")
    replay = nodes(Replay, recording=str(tmp_path / "source"), rate=0.0, pace_with=["/recorder", ros.name],
                   window=0.02, match_timeout=15.0)
    outcome = {}

    def run():
        try:
            outcome["result"] = replay.run()
        except Exception as error:  # noqa: BLE001 (reported by the assertion below)
            outcome["error"] = error
    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    ros.spin_until(lambda: not worker.is_alive(), 40, "the replay to finish")
    assert "error" not in outcome, outcome.get("error")
    assert outcome["result"].published == expected
    ros.spin_until(lambda: len(accel) == 30, 10, f"30 accelerometer blocks (have {len(accel)})")
    assert [b.first_index for b in accel] == [k * 1000 for k in range(30)]
    ros.spin_until(lambda: recorder.blocks_processed == 30, 10, "30 laser blocks recorded")
    assert recorder.dropped_samples() == 0


def test_lock_step_replay_sends_a_consumer_no_more_blocks_than_it_may_hold_unprocessed(ros, nodes, tmp_path):
    """max_outstanding_blocks, whatever the window: a paced consumer that says it has processed k blocks has been
    sent at most k + 6 (a consumer further behind than its subscription's history would lose blocks)."""
    from mb_interfaces.msg import Progress
    from std_msgs.msg import String

    from mb_rig_common.qos import BLOCK_QOS, PROGRESS_QOS
    from mb_rig_common.stamps import block_end_ns, set_stamp_ns
    expected = write_blocks(tmp_path / "source", 40)
    state = {"received": 0, "reported": 0, "most_ahead": 0, "end": {}}

    def on_block(topic, block):
        state["received"] += 1
        state["end"][topic] = block_end_ns(block)
        sent = sum(n for t, n in replay.result.published.items() if t != "/notes")
        state["most_ahead"] = max(state["most_ahead"], sent - state["reported"])
    for topic in ("/sensors/laser", "/sensors/accel"):
        ros.node.create_subscription(type(sample_block(0)), topic, lambda m, t=topic: on_block(t, m), BLOCK_QOS)
    ros.subscribe(String, "/notes")
    progress = ros.node.create_publisher(Progress, "/rig/progress", PROGRESS_QOS)

    def report():  # everything received so far is processed
        msg = Progress(node=ros.name, blocks_processed=state["received"])
        set_stamp_ns(msg.header.stamp, min(state["end"].values(), default=0))
        progress.publish(msg)
        state["reported"] = state["received"]
    replay = nodes(Replay, recording=str(tmp_path / "source"), rate=0.0, pace_with=[ros.name], window=1000.0,
                   max_outstanding_blocks=6, match_timeout=30.0)
    outcome = {}
    worker = threading.Thread(target=lambda: outcome.update(result=replay.run()), daemon=True)
    worker.start()

    def done() -> bool:
        if state["received"] - state["reported"] >= 6 or (state["received"] == 80 and state["reported"] < 80):
            report()
        return not worker.is_alive()
    report()  # ready
    ros.spin_until(done, 40, "the replay to finish")
    assert outcome["result"].published == expected
    assert state["received"] == 80 and state["most_ahead"] == 6


@pytest.mark.parametrize("name, value", [("window", "0.0"), ("max_outstanding_blocks", "0")])
def test_replay_refuses_a_pace_it_cannot_keep(ros, tmp_path, name, value):
    write_blocks(tmp_path / "bag", 2)
    proc = module_process(ros, "mb_recording.replay", {"recording": str(tmp_path / "bag"), "rate": "0.0",
                                                       "pace_with": f"[{ros.name}]", name: value},
                          stderr=subprocess.PIPE, text=True)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 2, err
    assert f"{name}={float(value) if name == 'window' else int(value)} is not allowed" in err


def test_recorder_health_counts_messages_and_bytes_and_warns_on_a_gap(ros, nodes, tmp_path):
    """The recorder on /diagnostics: messages and bytes as written (the records of what was published),
    the file, and a WARN naming the samples missing when a block stream has a gap."""
    from diagnostic_msgs.msg import DiagnosticArray
    arrays = ros.subscribe(DiagnosticArray, "/diagnostics")
    publisher = ros.node.create_publisher(type(sample_block(0)), "/sensors/laser", RELIABLE)
    recorder = nodes(Recorder, output=str(tmp_path / "bag"), topics=["/sensors/laser"])
    ros.spin_until(lambda: publisher.get_subscription_count(), 10, "the recorder's subscription")
    blocks = [sample_block(k) for k in (0, 1, 3)]  # block 2 (100 samples) lost
    for block in blocks:
        publisher.publish(block)
    ros.spin_until(lambda: recorder.blocks_processed == 3, 10, "three blocks recorded")

    def latest():
        mine = [s for a in arrays for s in a.status if s.name == "recorder: recorder"]
        return mine[-1] if mine else None
    ros.spin_until(lambda: latest() is not None and latest().level == b"\x01", 10, "a WARN from the recorder")
    values = {kv.key: kv.value for kv in latest().values}
    assert values["messages"] == "3" and values["dropped_samples"] == "100"
    payload = sum(len(serialize_message(b)) for b in blocks)
    assert payload < int(values["bytes"]) < payload + 3 * 100  # the message records: CDR bytes and a short header
    assert values["file"].startswith(str(tmp_path / "bag")) and values["files"] == "1"
    assert "100 samples missing" in latest().message


def test_stop_writes_the_messages_in_flight_before_closing(ros, tmp_path):
    """~/stop called right after a burst: every message of the burst is in the closed bag (the request is on another
    channel than the messages, and may overtake them), and the recorder exits 0."""
    from std_msgs.msg import String
    from std_srvs.srv import Trigger
    publisher = ros.node.create_publisher(String, "/chatter", RELIABLE)
    proc = module_process(ros, "mb_recording.recorder",
                          {"output": str(tmp_path / "bag"), "topics": "[/chatter]"})
    ros.spin_until(lambda: publisher.get_subscription_count() > 0, 20, "the recorder's subscription")
    client = ros.node.create_client(Trigger, "/recorder/stop")
    ros.wait_for_service(client, 60)
    for i in range(300):
        publisher.publish(String(data=f"message {i}"))
    client.call_async(Trigger.Request())
    ros.spin_until(lambda: proc.poll() is not None, 60, "the recorder's exit after ~/stop")
    assert proc.returncode == 0
    reader = read_recording(tmp_path / "bag")
    assert reader.damage.intact
    assert [deserialize_message(m.data, String).data for m in reader] == [f"message {i}" for i in range(300)]


def test_close_then_a_new_output_records_the_next_bag_with_every_topic(ros, tmp_path):
    """The warm graph's recorder: ~/close writes what is in flight and closes the bag (the reply comes once it is);
    until a new output is set nothing is recorded; a new output inside output_root opens the next bag with the
    topics already recorded, one outside it (or while a bag is open) is refused, naming it."""
    from rcl_interfaces.srv import SetParametersAtomically
    from std_msgs.msg import String
    from std_srvs.srv import Trigger
    publisher = ros.node.create_publisher(String, "/chatter", RELIABLE)
    proc = module_process(ros, "mb_recording.recorder", {"output": str(tmp_path / "a"), "topics": "[/chatter]"})
    ros.spin_until(lambda: publisher.get_subscription_count() > 0, 20, "the recorder's subscription")

    def call(client, request):
        ros.wait_for_service(client, 60)
        future = client.call_async(request)
        ros.spin_until(future.done, 30, f"a reply from {client.srv_name}")
        return future.result()

    def set_output(folder):
        request = SetParametersAtomically.Request(parameters=[
            Parameter("output", value=str(folder)).to_parameter_msg(),
            Parameter("config_json", value='{"run": "b"}').to_parameter_msg()])
        return call(ros.node.create_client(SetParametersAtomically, "/recorder/set_parameters_atomically"),
                    request).result

    close = ros.node.create_client(Trigger, "/recorder/close")
    assert "~/close it first" in set_output(tmp_path / "b").reason  # a bag is open
    for i in range(200):
        publisher.publish(String(data=f"a {i}"))
    assert call(close, Trigger.Request()).success  # right after the burst: the burst is in the bag
    first = read_recording(tmp_path / "a")
    assert first.damage.intact
    assert [deserialize_message(m.data, String).data for m in first] == [f"a {i}" for i in range(200)]
    for i in range(20):
        publisher.publish(String(data=f"between {i}"))
    assert publisher.wait_for_all_acked(rclpy_duration(10.0))  # the recorder has them, and writes none

    refused = set_output(Path("/tmp") / f"elsewhere_{os.getpid()}")
    assert not refused.successful and str(tmp_path) in refused.reason
    assert set_output(tmp_path / "b").successful
    for i in range(50):
        publisher.publish(String(data=f"b {i}"))
    call(ros.node.create_client(Trigger, "/recorder/stop"), Trigger.Request())
    ros.spin_until(lambda: proc.poll() is not None, 60, "the recorder's exit after ~/stop")
    assert proc.returncode == 0
    second = read_recording(tmp_path / "b")
    assert [deserialize_message(m.data, String).data for m in second] == [f"b {i}" for i in range(50)]
    assert second.damage.intact and "/chatter" in second.channels
    assert decode_rig_config(second.metadata["mb_rig"]) == {"run": "b"}
    assert not (Path("/tmp") / f"elsewhere_{os.getpid()}").exists()


def rclpy_duration(seconds: float):
    from rclpy.duration import Duration
    return Duration(seconds=seconds)
