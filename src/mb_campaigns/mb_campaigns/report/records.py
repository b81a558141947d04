"""Instrument streams of a recording on the simulation's time axis, for the report's figures.

Sample blocks are read by :func:`mb_recording.cdr.read_sample_block` (one numpy view per block); other
messages with the ``ros2msg`` schema stored in the file (mcap_ros2's dynamic decoder, pure Python), and when a
damaged file has lost its summary, with the installed interface definitions. Sample blocks of
one topic are joined with :class:`mb_analysis.blocks.BlockAssembler`; a block whose ``first_index`` falls back
while its stamp moves on is an instrument reset and starts a new segment. Sample times are the block's
``header.stamp`` (simulated time of its first sample) plus the index step over the sample rate.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from mcap.records import Schema
from mcap_ros2.decoder import DecoderFactory

from mb_analysis.blocks import BlockAssembler
from mb_recording.cdr import read_sample_block
from mb_recording.reader import read_recording
from mb_recording.schema import InterfaceNotFoundError, message_definition
from mb_rig_common.stamps import stamp_s

__all__ = ["Stream", "Recording", "load_recording"]

SAMPLE_BLOCK = "mb_interfaces/msg/SampleBlock"
RIG_EVENT = "mb_interfaces/msg/RigEvent"


@dataclass
class _Segment:
    start_s: float
    assembler: BlockAssembler


@dataclass
class Stream:
    """One instrument's samples: ``times_s`` (simulated time) and one array per channel, NaN in gaps."""

    topic: str
    sample_rate_hz: float
    times_s: np.ndarray
    channels: dict[str, np.ndarray]
    dropped_samples: int = 0

    def window(self, t_start_s: float, t_end_s: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Times and channels of the samples with ``t_start_s <= t < t_end_s``."""
        keep = (self.times_s >= t_start_s) & (self.times_s < t_end_s)
        return self.times_s[keep], {name: values[keep] for name, values in self.channels.items()}


@dataclass
class Recording:
    """What the report needs of a recording: streams by topic, rig events, and what went wrong reading it."""

    paths: list[Path]
    streams: dict[str, Stream] = field(default_factory=dict)
    events: list[dict] = field(default_factory=list)
    topics: set[str] = field(default_factory=set)
    notes: list[str] = field(default_factory=list)


class _TopicBlocks:
    """Segments of one topic's blocks, a new one at each instrument reset."""

    def __init__(self, topic: str):
        self.topic = topic
        self.segments: list[_Segment] = []

    def add(self, msg) -> None:
        fs = float(msg.sample_rate_hz)
        stamp = stamp_s(msg.header.stamp)
        current = self.segments[-1] if self.segments else None
        if current is not None and current.assembler.next_index is not None and fs > 0:
            expected = current.start_s + (int(msg.first_index) - current.assembler.start_index) / fs
            # an index that falls back while the stamp moves on is a reset, not a repeated block
            if int(msg.first_index) < current.assembler.next_index and stamp > expected + 0.5 / fs:
                current = None
        if current is None:
            current = _Segment(stamp, BlockAssembler())
            self.segments.append(current)
        current.assembler.add(msg)

    def stream(self) -> Stream | None:
        parts = [s for s in self.segments if s.assembler.samples and s.assembler.sample_rate_hz]
        if not parts:
            return None
        fs = parts[0].assembler.sample_rate_hz
        times = np.concatenate([s.start_s + np.arange(s.assembler.samples) / s.assembler.sample_rate_hz
                                for s in parts])
        names = parts[0].assembler.channels
        channels = {}
        for name in names:
            channels[name] = np.concatenate([
                s.assembler.channel(name) if name in s.assembler.channels else np.full(s.assembler.samples, np.nan)
                for s in parts])
        return Stream(self.topic, fs, times, channels, sum(s.assembler.dropped_samples for s in parts))


def _file_schemas(paths: list[Path]) -> dict[str, Schema]:
    """Schemas by name from the files' summaries (empty for a file whose summary is lost)."""
    schemas: dict[str, Schema] = {}
    for path in paths:
        try:
            with open(path, "rb") as handle:
                summary = make_reader(handle).get_summary()
        except Exception:  # noqa: BLE001 - a damaged file: fall back on the installed definitions
            continue
        for schema in (summary.schemas.values() if summary else ()):
            schemas.setdefault(schema.name, schema)
    return schemas


def load_recording(path: str | Path, topics: set[str] | None = None) -> Recording:
    """Read the sample-block topics (all, or those in ``topics``) and ``/rig/events`` of a recording.

    Never raises for a missing or damaged recording: what could not be read is said in ``notes``.
    """
    try:
        reader = read_recording(path)
    except FileNotFoundError as error:
        return Recording([], notes=[f"recording not readable: {error}"])
    recording = Recording(list(reader.files))
    schemas = _file_schemas(recording.paths)
    factory = DecoderFactory()
    decoders: dict[str, object] = {}
    blocks: dict[str, _TopicBlocks] = {}
    failed: dict[str, str] = {}

    def decoder_for(name: str):
        if name not in decoders:
            schema = schemas.get(name)
            if schema is None:
                try:
                    schema = Schema(id=len(decoders) + 1, name=name, encoding="ros2msg",
                                    data=message_definition(name).encode())
                except (InterfaceNotFoundError, ValueError) as error:
                    failed[name] = str(error)
                    decoders[name] = None
                    return None
            decoders[name] = factory.decoder_for("cdr", schema)
        return decoders[name]

    for message in reader:
        recording.topics.add(message.topic)
        wanted = message.schema_name == RIG_EVENT or (
            message.schema_name == SAMPLE_BLOCK and (topics is None or message.topic in topics))
        if not wanted:
            continue
        decode = read_sample_block if message.schema_name == SAMPLE_BLOCK else decoder_for(message.schema_name)
        if decode is None:
            continue
        try:
            msg = decode(message.data)
            if message.schema_name == RIG_EVENT:
                recording.events.append({"t_s": stamp_s(msg.header.stamp), "type": int(msg.type), "source": msg.source,
                                         "description": msg.description, "value": float(msg.value),
                                         "value_unit": msg.value_unit})
            else:
                blocks.setdefault(message.topic, _TopicBlocks(message.topic)).add(msg)
        except Exception as error:  # noqa: BLE001 - one bad message must not lose the report
            failed.setdefault(message.topic, f"undecodable message: {error}")
    for topic, entry in blocks.items():
        stream = entry.stream()
        if stream is not None:
            recording.streams[topic] = stream
    for name, reason in failed.items():
        recording.notes.append(f"{name}: {reason}")
    if not reader.damage.intact:
        recording.notes.append(f"recording {path}: {reader.damage.summary()}")
    return recording
