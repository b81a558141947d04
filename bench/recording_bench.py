"""Recorder figures for ``./rig bench``.

Recorder figures for ``./rig bench``: sustained recording rate with nothing lost, beside the rate of writing the same
bytes with mcap's writer directly, in the same run (``replay_rtf`` is in ``ros_bench``).
"""
from __future__ import annotations

import array
import os
import tempfile
import threading
import time
from pathlib import Path


def _figure(name, value, unit, baseline_name=None, baseline_value=None) -> dict:
    ratio = value / baseline_value if baseline_value else None
    return {"name": name, "value": value, "unit": unit, "baseline_name": baseline_name,
            "baseline_value": baseline_value, "ratio": ratio}


def _blocks(count: int, samples: int = 100):
    """Serialized SampleBlocks of ``samples`` x 2 channels at 10 kHz, and each one's end time [ns]."""
    from mb_interfaces.msg import SampleBlock
    from rclpy.serialization import serialize_message
    out = []
    for k in range(count):
        block = SampleBlock(sensor="laser_displacement", location="yoke_bush", sample_rate_hz=10_000.0,
                            first_index=k * samples, channel_names=["x", "y"], units=["m", "m"],
                            samples_per_channel=samples, resolution=[0.0, 0.0])
        block.header.stamp.sec, block.header.stamp.nanosec = divmod(k * samples * 100_000, 1_000_000_000)
        block.data = array.array("d", [1e-6 * i for i in range(2 * samples)])
        out.append((serialize_message(block), (k + 1) * samples * 100_000))
    return out


def _direct_write_rate(blocks, folder: Path) -> tuple[float, float]:
    """Messages/s and MB/s of mcap's Writer taking the same bytes in-process (uncompressed, chunked)."""
    from mcap.writer import CompressionType, Writer

    from mb_recording.schema import message_definition
    start = time.perf_counter()
    with open(folder / "direct.mcap", "wb") as stream:
        writer = Writer(stream, compression=CompressionType.NONE, chunk_size=768 * 1024)
        writer.start(profile="ros2")
        schema = writer.register_schema("mb_interfaces/msg/SampleBlock", "ros2msg",
                                        message_definition("mb_interfaces/msg/SampleBlock").encode())
        channel = writer.register_channel("/sensors/laser", "cdr", schema)
        for data, end_ns in blocks:
            writer.add_message(channel, end_ns, data, end_ns)
        writer.finish()
    wall = time.perf_counter() - start
    total = sum(len(d) for d, _ in blocks)
    return len(blocks) / wall, total / wall / 1e6


def recorder_figures(count: int = 5000, window_blocks: int = 200) -> list[dict]:
    """``recorder_msgs_per_s`` and ``recorder_mb_per_s``.

    ``recorder_msgs_per_s`` and ``recorder_mb_per_s``: SampleBlocks published as fast as the recorder's
    ``/rig/progress`` lets a publisher run ahead by ``window_blocks``; the figure counts only when none is lost.
    """
    import rclpy
    from mb_interfaces.msg import Progress, SampleBlock
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from mb_recording.recorder import Recorder

    blocks = _blocks(count)
    folder = Path(tempfile.mkdtemp(prefix="mb_rig_bench_"))
    base_msgs, base_mb = _direct_write_rate(blocks, folder)
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    context = Context()
    rclpy.init(context=context, domain_id=200 + os.getpid() % 30)
    try:
        recorder = Recorder(context=context, parameter_overrides=[
            Parameter("output", value=str(folder / "bag")), Parameter("topics", value=["/bench/block"])])
        source = rclpy.create_node("bench_source", context=context)
        publisher = source.create_publisher(SampleBlock, "/bench/block",
                                            QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        reached = [0]
        source.create_subscription(Progress, "/rig/progress",
                                   lambda m: reached.__setitem__(0, m.header.stamp.sec * 10**9
                                                                 + m.header.stamp.nanosec),
                                   QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
        recorder_executor = SingleThreadedExecutor(context=context)
        recorder_executor.add_node(recorder)
        source_executor = SingleThreadedExecutor(context=context)
        source_executor.add_node(source)
        done = threading.Event()
        spinner = threading.Thread(target=lambda: [recorder_executor.spin_once(0.05) for _ in iter(done.is_set, True)])
        spinner.start()
        deadline = time.monotonic() + 20
        while publisher.get_subscription_count() == 0 and time.monotonic() < deadline:
            source_executor.spin_once(timeout_sec=0.01)
        window_ns = window_blocks * 100 * 100_000
        start = time.perf_counter()
        for data, end_ns in blocks:
            while end_ns - reached[0] > window_ns:
                source_executor.spin_once(timeout_sec=0.001)
            publisher.publish(data)
        final = blocks[-1][1]
        while reached[0] < final and time.monotonic() < deadline + 60:
            source_executor.spin_once(timeout_sec=0.001)
        wall = time.perf_counter() - start
        written = recorder.blocks_processed
        lost = count - written + recorder.dropped_samples()
        done.set()
        spinner.join()
        recorder.finish()
        recorder_executor.shutdown()
        source_executor.shutdown()
        recorder.destroy_node()
        source.destroy_node()
    finally:
        context.try_shutdown()
    total_mb = sum(len(d) for d, _ in blocks) / 1e6
    msgs = count / wall if lost == 0 else 0.0
    mb = total_mb / wall if lost == 0 else 0.0
    return [_figure("recorder_msgs_per_s", msgs, "msg/s", "mcap_writer_direct_msgs_per_s", base_msgs),
            _figure("recorder_mb_per_s", mb, "MB/s", "mcap_writer_direct_mb_per_s", base_mb)]


if __name__ == "__main__":
    import json
    print(json.dumps(recorder_figures(), indent=1))
