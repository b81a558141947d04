"""Read a recording sequentially, tolerating a truncated or damaged file, and say how much was lost.

Pure Python on mcap's stream reading (records in file order, no seeking through the summary), so a file whose
writer was killed, or whose tail was cut, still gives every message of its complete chunks, and of the readable
part of a cut uncompressed chunk. A chunk whose checksum fails is skipped; a record whose framing is broken is
passed by scanning for the next chunk that checks out.
"""

from __future__ import annotations

import mmap
import struct
import zlib
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import Iterator, NamedTuple

import yaml
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Message, MessageIndex, Metadata, Schema, Statistics
from mcap.stream_reader import StreamReader, breakup_chunk

MCAP_MAGIC = b"\x89MCAP0\r\n"
_RECORD_HEAD = struct.Struct("<BQ")
# A chunk's fixed header: start time, end time, uncompressed size, uncompressed CRC, compression name length.
_CHUNK_HEAD = struct.Struct("<QQQII")


class RecordedMessage(NamedTuple):
    """One message as recorded: the bytes are the CDR payload, untouched."""

    topic: str
    schema_name: str
    data: bytes
    log_time: int
    publish_time: int


@dataclass
class RecordingDamage:
    """What could not be read from a recording.

    Attributes
    ----------
    bytes_unreadable : int
        Bytes of the files that gave no message [bytes].
    messages_lost : int
        Messages known (or estimated, see ``messages_lost_exact``) to be unreadable [-].
    messages_lost_exact : bool
        True when ``messages_lost`` was counted from surviving indexes or statistics, False when it is an
        estimate from the lost bytes and the mean message size.
    lost_spans_ns : list of (int, int)
        Log-time intervals whose messages are (at least partly) lost [ns].
    reasons : list of str
        One sentence per problem found.
    """

    bytes_unreadable: int = 0
    messages_lost: int = 0
    messages_lost_exact: bool = True
    lost_spans_ns: list[tuple[int, int]] = field(default_factory=list)
    reasons: list[str] = field(default_factory=list)

    @property
    def intact(self) -> bool:
        """True when nothing was found wrong."""
        return not self.reasons

    @property
    def lost_time_s(self) -> float:
        """Total log time covered by the lost spans [s]."""
        return sum(max(0, end - start) for start, end in self.lost_spans_ns) * 1e-9

    def summary(self) -> str:
        """A sentence naming how much was lost, for a warning."""
        if self.intact:
            return "recording intact"
        count = f"{self.messages_lost}" if self.messages_lost_exact else f"about {self.messages_lost}"
        spans = ", ".join(f"{a * 1e-9:.6f}-{b * 1e-9:.6f} s" for a, b in self.lost_spans_ns) or "none known"
        return (f"{count} messages lost, {self.bytes_unreadable} bytes unreadable, "
                f"{self.lost_time_s:.6f} s of log time affected ({spans}): " + "; ".join(self.reasons))

    def to_dict(self) -> dict:
        """The report as plain numbers, for JSON."""
        return {"intact": self.intact, "bytes_unreadable": self.bytes_unreadable,
                "messages_lost": self.messages_lost, "messages_lost_exact": self.messages_lost_exact,
                "lost_time_s": self.lost_time_s, "lost_spans_ns": [list(s) for s in self.lost_spans_ns],
                "reasons": list(self.reasons)}


def recording_files(path: str | Path) -> list[Path]:
    """The MCAP files of a recording: the file itself, or a bag folder's files in order.

    A folder's order comes from its ``metadata.yaml`` when present, else from the ``_<i>`` suffix.

    Raises
    ------
    FileNotFoundError
        When the path does not exist or a folder holds no ``.mcap`` file.
    """
    path = Path(path)
    if path.is_file():
        return [path]
    if not path.is_dir():
        raise FileNotFoundError(f"recording {path} does not exist")
    metadata_file = path / "metadata.yaml"
    if metadata_file.is_file():
        try:
            info = yaml.safe_load(metadata_file.read_text())["rosbag2_bagfile_information"]
            files = [path / Path(name).name for name in info["relative_file_paths"]]
            if files and all(f.is_file() for f in files):
                return files
        except (yaml.YAMLError, KeyError, TypeError):
            pass  # an unreadable metadata.yaml: fall back on the files themselves

    def index(p: Path) -> tuple[int, str]:
        suffix = p.stem.rsplit("_", 1)[-1]
        return (int(suffix) if suffix.isdigit() else -1, p.name)

    files = sorted(path.glob("*.mcap"), key=index)
    if not files:
        raise FileNotFoundError(f"recording folder {path} holds no .mcap file")
    return files


class RecordingReader:
    """Iterate the messages of a recording (a ``.mcap`` file or a bag folder) in file order.

    After iteration, ``damage`` says what could not be read, ``metadata`` holds the MCAP metadata records
    (name -> dict) and ``channels`` every channel seen (topic -> (schema name, channel metadata)).
    """

    def __init__(self, path: str | Path):
        self.path = Path(path)
        self.files = recording_files(path)
        self.damage = RecordingDamage()
        self.metadata: dict[str, dict[str, str]] = {}
        self.channels: dict[str, tuple[str, dict[str, str]]] = {}
        self.messages_read = 0

    def __iter__(self) -> Iterator[RecordedMessage]:
        for path in self.files:
            yield from _FileReader(path, self).messages()


def read_recording(path: str | Path) -> RecordingReader:
    """Messages of a recording as ``(topic, schema_name, data, log_time, publish_time)`` tuples.

    Returns a :class:`RecordingReader`: iterate it, then read its ``damage`` (a :class:`RecordingDamage`).
    """
    return RecordingReader(path)


class _FileReader:
    """One file's records, read with framing checks; fills in the shared reader's damage report."""

    def __init__(self, path: Path, owner: RecordingReader):
        self.path = path
        self.owner = owner
        self.damage = owner.damage
        self.schemas: dict[int, Schema] = {}
        self.channels: dict[int, Channel] = {}
        self.statistics: Statistics | None = None
        self.read_here = 0
        self.lost_here = 0
        self.bytes_per_message: list[int] = []

    def lose(self, reason: str, nbytes: int, span: tuple[int, int] | None, messages: int, exact: bool) -> None:
        self.damage.reasons.append(f"{self.path.name}: {reason}")
        self.damage.bytes_unreadable += nbytes
        self.damage.messages_lost += messages
        self.lost_here += messages
        self.damage.messages_lost_exact &= exact
        if span is not None:
            self.damage.lost_spans_ns.append(span)

    def estimate(self, nbytes: int) -> int:
        """Messages that ``nbytes`` of lost records probably held, from the mean record size seen."""
        mean = sum(self.bytes_per_message) / len(self.bytes_per_message) if self.bytes_per_message else 0
        return int(round(nbytes / mean)) if mean else 0

    def messages(self) -> Iterator[RecordedMessage]:
        with open(self.path, "rb") as handle:
            size = self.path.stat().st_size
            if size < len(MCAP_MAGIC):
                self.lose("empty or shorter than the MCAP magic", size, None, 0, False)
                return
            with mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ) as data:
                if data[:len(MCAP_MAGIC)] != MCAP_MAGIC:
                    self.lose("does not start with the MCAP magic", size, None, 0, False)
                    return
                yield from self._records(data, size)

    def _records(self, data: mmap.mmap, size: int) -> Iterator[RecordedMessage]:
        pos = len(MCAP_MAGIC)
        footer_seen = False
        while pos < size:
            if pos + _RECORD_HEAD.size > size:
                self.lose(f"cut inside a record header at byte {pos}", size - pos, None, 0, False)
                break
            opcode, length = _RECORD_HEAD.unpack_from(data, pos)
            body_start = pos + _RECORD_HEAD.size
            if body_start + length > size:
                if opcode == Opcode.CHUNK:
                    yield from self._cut_chunk(data[body_start:size], pos, size)
                else:
                    self.lose(f"cut inside a record (opcode {opcode:#x}) at byte {pos}", size - pos, None, 0, False)
                break
            body = data[body_start:body_start + length]
            try:
                if opcode == Opcode.CHUNK:
                    yield from self._chunk(body, pos, data, body_start + length, size)
                elif opcode == Opcode.FOOTER:
                    footer_seen = True
                    break
                else:
                    message = self._record(opcode, body)
                    if message is not None:
                        yield message
            except (McapError, struct.error, UnicodeDecodeError, ValueError, EOFError) as error:
                resume = self._resync(data, body_start, size)
                self.lose(f"unreadable record (opcode {opcode:#x}) at byte {pos}: {error}", resume - pos,
                          None, 0, False)
                pos = resume
                continue
            pos = body_start + length
        if not footer_seen:
            self.lose("ends without its summary and footer (the writer did not finish)", 0, None, 0, False)
        elif self.statistics is not None and self.statistics.message_count - self.read_here != self.lost_here:
            # The statistics record counts what the writer wrote: it corrects the count of losses found above.
            self.damage.messages_lost += self.statistics.message_count - self.read_here - self.lost_here
            if not self.damage.reasons:
                self.lose("holds fewer messages than its statistics record counts", 0, None, 0, True)

    def _message(self, record: Message) -> RecordedMessage | None:
        channel = self.channels.get(record.channel_id)
        if channel is None:
            return None
        schema = self.schemas.get(channel.schema_id)
        self.read_here += 1
        self.owner.messages_read += 1
        self.bytes_per_message.append(len(record.data) + 31)
        return RecordedMessage(channel.topic, schema.name if schema else "", record.data, record.log_time,
                               record.publish_time)

    def _record(self, opcode: int, body: bytes) -> RecordedMessage | None:
        stream = ReadDataStream(BytesIO(body))
        if opcode == Opcode.SCHEMA:
            schema = Schema.read(stream)
            self.schemas[schema.id] = schema
        elif opcode == Opcode.CHANNEL:
            channel = Channel.read(stream)
            self.channels[channel.id] = channel
            schema = self.schemas.get(channel.schema_id)
            self.owner.channels[channel.topic] = (schema.name if schema else "", dict(channel.metadata))
        elif opcode == Opcode.MESSAGE:
            return self._message(Message.read(stream, len(body)))
        elif opcode == Opcode.METADATA:
            record = Metadata.read(stream)
            self.owner.metadata[record.name] = dict(record.metadata)
        elif opcode == Opcode.STATISTICS:
            self.statistics = Statistics.read(stream)
        return None

    def _inner(self, records) -> Iterator[RecordedMessage]:
        for record in records:
            if isinstance(record, Schema):
                self.schemas[record.id] = record
            elif isinstance(record, Channel):
                self.channels[record.id] = record
                schema = self.schemas.get(record.schema_id)
                self.owner.channels[record.topic] = (schema.name if schema else "", dict(record.metadata))
            elif isinstance(record, Message):
                message = self._message(record)
                if message is not None:
                    yield message

    def _chunk(self, body: bytes, pos: int, data: mmap.mmap, end: int, size: int) -> Iterator[RecordedMessage]:
        chunk = Chunk.read(ReadDataStream(BytesIO(body)))
        try:
            records = breakup_chunk(chunk, validate_crc=chunk.uncompressed_crc != 0)
        except Exception as error:  # a bad checksum or a decompression failure: the chunk is lost
            lost = self._indexed_count(data, end, size)
            exact = lost is not None
            self.lose(f"chunk at byte {pos} unreadable ({error})", len(body) + _RECORD_HEAD.size,
                      (chunk.message_start_time, chunk.message_end_time),
                      lost if exact else self.estimate(chunk.uncompressed_size), exact)
            return
        yield from self._inner(records)

    def _cut_chunk(self, partial: bytes, pos: int, size: int) -> Iterator[RecordedMessage]:
        """A chunk cut by the end of the file: recover its complete records when it is uncompressed."""
        lost_bytes = size - pos
        try:
            start, end, uncompressed_size, _, name_length = _CHUNK_HEAD.unpack_from(partial, 0)
            compression = bytes(partial[_CHUNK_HEAD.size:_CHUNK_HEAD.size + name_length]).decode()
        except (struct.error, UnicodeDecodeError):
            self.lose(f"cut inside a chunk header at byte {pos}", lost_bytes, None, 0, False)
            return
        records_start = _CHUNK_HEAD.size + name_length + 8
        recovered_to = start
        recovered_bytes = 0
        if compression == "":
            stream = StreamReader(BytesIO(bytes(partial[records_start:])), skip_magic=True)
            records = stream.records
            try:
                for message in self._inner(records):
                    recovered_to = message.log_time
                    recovered_bytes += len(message.data) + 31
                    yield message
            except (McapError, EOFError, struct.error, ValueError, UnicodeDecodeError):
                pass  # the record the cut fell in
        missing_bytes = max(0, uncompressed_size - recovered_bytes) if compression == "" else uncompressed_size
        self.lose(f"cut inside a chunk at byte {pos} (file is {size} bytes)", lost_bytes - recovered_bytes,
                  (recovered_to, end), self.estimate(missing_bytes), False)

    def _indexed_count(self, data: mmap.mmap, pos: int, size: int) -> int | None:
        """Messages listed by the message index records that follow a chunk, if they are there."""
        count = 0
        found = False
        while pos + _RECORD_HEAD.size <= size:
            opcode, length = _RECORD_HEAD.unpack_from(data, pos)
            if opcode != Opcode.MESSAGE_INDEX or pos + _RECORD_HEAD.size + length > size:
                break
            body = data[pos + _RECORD_HEAD.size:pos + _RECORD_HEAD.size + length]
            try:
                count += len(MessageIndex.read(ReadDataStream(BytesIO(body))).records)
            except (McapError, struct.error, EOFError):
                return None
            found = True
            pos += _RECORD_HEAD.size + length
        return count if found else None

    def _resync(self, data: mmap.mmap, start: int, size: int) -> int:
        """Offset of the next chunk record whose checksum checks out after ``start``, or the file's end."""
        pos = start
        while True:
            pos = data.find(bytes([Opcode.CHUNK]), pos, size)
            if pos < 0:
                return size
            try:
                _, length = _RECORD_HEAD.unpack_from(data, pos)
                body_start = pos + _RECORD_HEAD.size
                if 0 < length <= size - body_start:
                    chunk = Chunk.read(ReadDataStream(BytesIO(data[body_start:body_start + length])))
                    if chunk.uncompressed_crc and chunk.compression == "" and len(chunk.data) == \
                            chunk.uncompressed_size and zlib.crc32(chunk.data) == chunk.uncompressed_crc:
                        return pos
                    if chunk.uncompressed_crc and chunk.compression:
                        breakup_chunk(chunk, validate_crc=True)
                        return pos
            except Exception:  # not a chunk here: keep scanning
                pass
            pos += 1
