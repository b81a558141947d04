"""Recorder figures for ``./rig bench``.

Recorder figures for ``./rig bench``: sustained recording rate of the recorder process with nothing lost, beside the
rate of writing the same bytes with mcap's writer directly, in the same run (``replay_rtf`` is in ``ros_bench``).
"""
from __future__ import annotations

import array
import shutil
import tempfile
import time
from pathlib import Path

from bench.ros_bench import _figure, _harness  # _harness: a RosHarness on a private, localhost-only domain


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


def recorder_figures(count: int = 20000, window_blocks: int = 800, samples: int = 100,
                     timeout_s: float = 120.0) -> list[dict]:
    """``recorder_msgs_per_s`` and ``recorder_mb_per_s``.

    The recorder as a campaign runs it (``ros2 run mb_recording recorder``, its own process) on a private domain;
    a source here publishes ``count`` serialized SampleBlocks of ``samples`` x 2 channels as fast as the
    recorder's ``/rig/progress`` lets it run ahead by ``window_blocks``. The recorder reports at most every 20 ms
    (``ProgressReporter``), so the window caps the rate at ``window_blocks`` per 20 ms: 800 (under the recorder's
    reader depth of 1000, ``RELIABLE_DEPTH``, and the source's writer depth) leaves the recorder the limit.
    Rate: from the first block published to the recorder's report of the last; the figure counts only when the
    closed bag holds every block, with no gap. Baseline: the same bytes through mcap's writer alone, in this process.
    """
    from mb_interfaces.msg import Progress, SampleBlock
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from mb_recording.cdr import read_sample_block_span
    from mb_recording.reader import read_recording
    from mb_recording.recorder import RELIABLE_DEPTH
    from mb_rig_common.stamps import stamp_ns

    if window_blocks >= RELIABLE_DEPTH:
        raise ValueError(f"window_blocks={window_blocks}: below the recorder's reader depth {RELIABLE_DEPTH}")
    blocks = _blocks(count, samples)
    folder = Path(tempfile.mkdtemp(prefix="mb_rig_bench_"))
    try:  # the two files (35 MB each at the default count) go with the folder
        base_msgs, base_mb = _direct_write_rate(blocks, folder)
        ros = _harness()
        try:
            reports = ros.subscribe(Progress, "/rig/progress")
            publisher = ros.node.create_publisher(SampleBlock, "/bench/block", QoSProfile(
                depth=RELIABLE_DEPTH, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST))
            recorder = ros.start("mb_recording", "recorder", params={"output": str(folder / "bag"),
                                                                      "topics": "[/bench/block]"})
            ros.spin_until(lambda: publisher.get_subscription_count() >= 1, 60, "the recorder's subscription")
            reached = [0]

            def heard() -> int:
                while reports:
                    report = reports.pop()
                    if report.node == "/recorder":
                        reached[0] = max(reached[0], stamp_ns(report.header.stamp))
                return reached[0]
            window_ns = window_blocks * samples * 100_000
            start = time.perf_counter()
            for data, end_ns in blocks:
                while end_ns - heard() > window_ns:
                    ros.executor.spin_once(timeout_sec=0.001)
                publisher.publish(data)
            final = blocks[-1][1]
            ros.spin_until(lambda: heard() >= final, timeout_s, "the recorder to write the last block")
            wall = time.perf_counter() - start
            status = ros.stop(recorder, timeout=30.0)  # SIGINT: the recorder closes the bag
        finally:
            ros.close()
        spans = [read_sample_block_span(m.data) for m in read_recording(folder / "bag") if m.topic == "/bench/block"]
        indices = [span.first_index for span in spans]
        lost = count - len(spans) + sum(1 for a, b in zip(indices, indices[1:]) if b != a + samples)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    if status != 0:
        raise RuntimeError(f"the recorder exited {status}")
    total_mb = sum(len(d) for d, _ in blocks) / 1e6
    msgs = count / wall if lost == 0 else 0.0
    mb = total_mb / wall if lost == 0 else 0.0
    note = (f"{count} blocks of {samples} samples x 2 channels ({len(blocks[0][0])} bytes), published here, "
            f"recorded by the recorder's own process; value 0 if a block is lost")
    return [_figure("recorder_msgs_per_s", msgs, "msg/s", "mcap_writer_direct_msgs_per_s", base_msgs, note=note),
            _figure("recorder_mb_per_s", mb, "MB/s", "mcap_writer_direct_mb_per_s", base_mb, note=note)]


if __name__ == "__main__":
    import json
    print(json.dumps(recorder_figures(), indent=1))
