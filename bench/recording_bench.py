"""Recorder figures for ``./rig bench``.

Sustained recording rate of the recorder process with nothing lost, beside the rate of writing the same bytes with
mcap's writer directly, in the same run (``replay_rtf`` is in ``ros_bench``): on the six streams a campaign records
(the target's figure), and on one stream of small blocks, where the costs per message dominate.
"""
from __future__ import annotations

import array
import shutil
import tempfile
import time
from pathlib import Path

from bench.ros_bench import _figure, _harness  # _harness: a RosHarness on a private, localhost-only domain

#: recorder_mb_per_s at least this share of mcap's writer alone
RECORDER_TARGET = 0.25


def campaign_streams(block_s: float | None = None) -> list[tuple[str, float, tuple[str, ...], int]]:
    """(topic, rate [Hz], channel names, samples per block) of the six instruments as a campaign records them.

    From the instruments' defaults (``mb_sensors.models.INSTRUMENTS``) and the campaigns' block duration.
    """
    from mb_campaigns.runner import BLOCK_DURATION_S
    from mb_rig_common.topics import SENSOR_PREFIX
    from mb_sensors.models import INSTRUMENTS
    block_s = BLOCK_DURATION_S if block_s is None else block_s
    return [(SENSOR_PREFIX + name, d.sample_rate_hz, tuple(c.name for c in d.channels),
             int(round(d.sample_rate_hz * block_s))) for name, d in INSTRUMENTS.items()]


def small_stream(samples: int = 100) -> list[tuple[str, float, tuple[str, ...], int]]:
    """One stream of ``samples`` x 2 channels at 10 kHz: the per-message bound (1.7 kB a message at 100)."""
    return [("/bench/block", 10_000.0, ("x", "y"), samples)]


def _blocks(streams, steps: int):
    """Serialized SampleBlocks: ``steps`` blocks of each stream, in time order; (topic, bytes, end time [ns])."""
    from mb_interfaces.msg import SampleBlock
    from rclpy.serialization import serialize_message

    from mb_rig_common.stamps import set_stamp_ns, span_end_ns
    out = []
    for k in range(steps):
        for topic, rate, channels, samples in streams:
            block = SampleBlock(sensor=topic.rsplit("/", 1)[-1], location="bench", sample_rate_hz=rate,
                                first_index=k * samples, channel_names=list(channels), units=["1"] * len(channels),
                                samples_per_channel=samples, resolution=[0.0] * len(channels))
            start_ns = span_end_ns(0, k * samples, rate)
            set_stamp_ns(block.header.stamp, start_ns)
            block.data = array.array("d", [1e-6 * i for i in range(len(channels) * samples)])
            out.append((topic, serialize_message(block), span_end_ns(start_ns, samples, rate)))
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
        channels = {topic: writer.register_channel(topic, "cdr", schema)
                    for topic in dict.fromkeys(t for t, _, _ in blocks)}
        for topic, data, end_ns in blocks:
            writer.add_message(channels[topic], end_ns, data, end_ns)
        writer.finish()
    wall = time.perf_counter() - start
    (folder / "direct.mcap").unlink()  # its pages dropped, not written back to disk while the recorder runs
    total = sum(len(d) for _, d, _ in blocks)
    return len(blocks) / wall, total / wall / 1e6


def recorder_rate(streams, steps: int, window_steps: int, timeout_s: float = 120.0) -> dict:
    """The recorder's sustained rate on ``steps`` blocks of each stream, beside mcap's writer alone on the same bytes.

    The recorder as a campaign runs it (``ros2 run mb_recording recorder``, its own process) on a private domain;
    a source here publishes the blocks, one of each stream per step, as fast as the recorder's ``/rig/progress``
    (the slowest stream written) lets it run ahead by ``window_steps`` steps: under the recorder's reader depth
    (``RELIABLE_DEPTH``, per topic) and the source's writer depth, so that nothing can be lost to a full history.
    Rate: from the first block published to the recorder's report of the last; counted only when the closed bag
    holds every block of every stream, with no gap (else 0).

    Returns
    -------
    dict
        ``msgs_per_s``, ``mb_per_s``, ``direct_msgs_per_s``, ``direct_mb_per_s``, ``message_bytes`` (mean),
        ``messages``.
    """
    from mb_interfaces.msg import Progress, SampleBlock
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    from mb_recording.cdr import read_sample_block_span
    from mb_recording.reader import read_recording
    from mb_recording.recorder import RELIABLE_DEPTH
    from mb_rig_common.stamps import stamp_ns

    if window_steps >= RELIABLE_DEPTH:
        raise ValueError(f"window_steps={window_steps}: below the recorder's reader depth {RELIABLE_DEPTH}")
    blocks = _blocks(streams, steps)
    topics = [topic for topic, _, _, _ in streams]
    folder = Path(tempfile.mkdtemp(prefix="mb_rig_bench_"))
    try:  # the two files go with the folder
        base_msgs, base_mb = _direct_write_rate(blocks, folder)
        ros = _harness()
        try:
            reports = ros.subscribe(Progress, "/rig/progress")
            qos = QoSProfile(depth=RELIABLE_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                             history=HistoryPolicy.KEEP_LAST)
            publishers = {topic: ros.node.create_publisher(SampleBlock, topic, qos) for topic in topics}
            recorder = ros.start("mb_recording", "recorder", params={"output": str(folder / "bag"),
                                                                      "topics": "[" + ",".join(topics) + "]"})
            ros.spin_until(lambda: all(p.get_subscription_count() >= 1 for p in publishers.values()), 60,
                           "the recorder's subscriptions")
            reached = [0]

            def heard() -> int:
                while reports:
                    report = reports.pop()
                    if report.node == "/recorder":
                        reached[0] = max(reached[0], stamp_ns(report.header.stamp))
                return reached[0]
            step_ns = blocks[len(streams) - 1][2]  # every stream's block spans the same time
            window_ns = window_steps * step_ns
            start = time.perf_counter()
            for topic, data, end_ns in blocks:
                while end_ns - heard() > window_ns:
                    ros.executor.spin_once(timeout_sec=0.001)
                publishers[topic].publish(data)
            final = min(end for _, _, end in blocks[-len(streams):])
            ros.spin_until(lambda: heard() >= final, timeout_s, "the recorder to write the last block")
            wall = time.perf_counter() - start
            status = ros.stop(recorder, timeout=30.0)  # SIGINT: the recorder closes the bag
        finally:
            ros.close()
        lost = 0
        recorded = {topic: [] for topic in topics}
        for message in read_recording(folder / "bag"):
            if message.topic in recorded:
                recorded[message.topic].append(read_sample_block_span(message.data))
        for (topic, _, _, samples), spans in zip(streams, recorded.values()):
            indices = [span.first_index for span in spans]
            lost += steps - len(spans) + sum(1 for a, b in zip(indices, indices[1:]) if b != a + samples)
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    if status != 0:
        raise RuntimeError(f"the recorder exited {status}")
    total = sum(len(d) for _, d, _ in blocks)
    return {"msgs_per_s": len(blocks) / wall if lost == 0 else 0.0,
            "mb_per_s": total / 1e6 / wall if lost == 0 else 0.0,
            "direct_msgs_per_s": base_msgs, "direct_mb_per_s": base_mb,
            "message_bytes": total / len(blocks), "messages": len(blocks)}


def recorder_figures(steps: int = 2000, small_count: int = 20000) -> list[dict]:
    """``recorder_msgs_per_s`` and ``recorder_mb_per_s`` (the campaigns' six streams), and the small-block bound.

    ``recorder_mb_per_s``: ``steps`` blocks of each of the six instruments' streams in the campaigns' 0.1 s blocks
    (0.7-24 kB a message), what the recorder takes in every campaign. ``recorder_small_block_mb_per_s``:
    ``small_count`` blocks of 100 samples x 2 channels (1.7 kB), where the per-message costs (taking a message
    from rclpy, publishing it in the source) dominate.
    """
    campaign = recorder_rate(campaign_streams(), steps, window_steps=400)
    small = recorder_rate(small_stream(), small_count, window_steps=800)
    note = (f"{campaign['messages']} blocks of the six instruments' streams (the campaigns' 0.1 s blocks, "
            f"{campaign['message_bytes'] / 1e3:.1f} kB a message on average), published here, recorded by the "
            f"recorder's own process; value 0 if a block is lost")
    small_note = (f"{small['messages']} blocks of 100 samples x 2 channels ({small['message_bytes']:.0f} bytes): "
                  f"per-message costs dominate; no target; value 0 if a block is lost")
    return [_figure("recorder_msgs_per_s", campaign["msgs_per_s"], "msg/s", "mcap_writer_direct_msgs_per_s",
                    campaign["direct_msgs_per_s"], note=note),
            _figure("recorder_mb_per_s", campaign["mb_per_s"], "MB/s", "mcap_writer_direct_mb_per_s",
                    campaign["direct_mb_per_s"], note=note, target=f"ratio >= {RECORDER_TARGET:g}",
                    met=campaign["mb_per_s"] >= RECORDER_TARGET * campaign["direct_mb_per_s"]),
            _figure("recorder_small_block_mb_per_s", small["mb_per_s"], "MB/s", "mcap_writer_direct_mb_per_s",
                    small["direct_mb_per_s"], note=small_note)]


if __name__ == "__main__":
    import json
    print(json.dumps(recorder_figures(), indent=1))
