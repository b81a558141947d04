"""An MCAP bag writer laid out as rosbag2 (Jazzy, ``rosbag2_storage_mcap``) writes one.

Pure Python on ``mcap.writer.Writer``, no ROS imports: it takes serialized CDR bytes and writes them untouched.
A bag is a folder holding ``<folder name>_0.mcap``, ``_1.mcap``... (a new file when ``max_bag_size`` or
``max_bag_duration`` is reached) and, once closed, ``metadata.yaml``.
"""

from __future__ import annotations

import errno
import json
import time
from dataclasses import dataclass, field
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import IO

import yaml
from mcap.writer import CompressionType, Writer

from .schema import QosProfile, message_definition, offered_qos_profiles_yaml, type_hash

#: The BagMetadata version rosbag2 0.26 (Jazzy) writes.
BAG_METADATA_VERSION = 9

#: rosbag2_storage_mcap's default chunk size [bytes].
DEFAULT_CHUNK_SIZE = 768 * 1024

COMPRESSIONS = {"none": CompressionType.NONE, "zstd": CompressionType.ZSTD}

# Bytes a message record adds to its data inside a chunk (opcode, length, channel, sequence, two times),
# and what its message index entry adds: used to estimate the chunk and file size without asking the writer.
_MESSAGE_OVERHEAD = 1 + 8 + 2 + 4 + 8 + 8 + 16


def _library() -> str:
    try:
        return f"mb_rig recorder; python mcap {version('mcap')}"
    except PackageNotFoundError:
        return "mb_rig recorder; python mcap"


def _write_error(path: Path, error: OSError) -> OSError:
    """An OSError that names the file and says what went wrong, keeping the errno."""
    reason = error.strerror or str(error)
    if error.errno == errno.ENOSPC:
        reason = "no space left on device"
    return OSError(error.errno, f"cannot write recording {path}: {reason}", str(path))


@dataclass
class _Topic:
    name: str
    type_name: str
    definition: str
    type_hash: str
    qos_profiles: list[QosProfile]
    message_count: int = 0


@dataclass
class _FileStats:
    path: Path
    message_count: int = 0
    start_ns: int | None = None
    end_ns: int | None = None
    bytes_written: int = 0
    messages_per_topic: dict[str, int] = field(default_factory=dict)

    def add(self, topic: str, log_time_ns: int, count: int, size: int) -> None:
        """Count ``count`` messages of ``size`` bytes in all, logged at ``log_time_ns``."""
        self.message_count += count
        if self.start_ns is None:
            self.start_ns = self.end_ns = log_time_ns
        elif log_time_ns < self.start_ns:
            self.start_ns = log_time_ns
        elif log_time_ns > self.end_ns:
            self.end_ns = log_time_ns
        self.bytes_written += size
        self.messages_per_topic[topic] = self.messages_per_topic.get(topic, 0) + count


class McapRecordingWriter:
    """Write a rosbag2-compatible MCAP bag: chunked, indexed, with summary and statistics.

    Parameters
    ----------
    folder : str or Path
        The bag folder; created (with parents) if missing. Files are ``<folder name>_<i>.mcap`` in it.
    compression : {"none", "zstd"}
        Chunk compression; "none" is rosbag2's default.
    rig_config : dict, optional
        The rig's configuration (preset, every parameter, package versions), stored as an MCAP metadata
        record named ``mb_rig``: one key per top-level entry, each value JSON-encoded.
    max_bag_size : int
        Start a new file once the current one holds this many bytes (0: never) [bytes].
    max_bag_duration_ns : int
        Start a new file once the current one spans this much log time (0: never) [ns].
    chunk_size : int
        Close a chunk once it holds this many bytes [bytes].
    flush_interval_s : float
        Also close the open chunk and flush the file once this much wall time has passed since the last
        flush, so that a killed process leaves a file readable up to its last chunk [s].
    ros_distro : str
        Written into the bag metadata.

    Raises
    ------
    OSError
        Naming the path, when the folder or a file cannot be created or written (including a full disk).
        What was written before stays readable up to its last complete chunk.
    ValueError
        When a parameter is out of range.
    """

    def __init__(self, folder: str | Path, *, compression: str = "none", rig_config: dict | None = None,
                 max_bag_size: int = 0, max_bag_duration_ns: int = 0, chunk_size: int = DEFAULT_CHUNK_SIZE,
                 flush_interval_s: float = 1.0, ros_distro: str = "jazzy"):
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression={compression!r} is not allowed: use one of {sorted(COMPRESSIONS)}")
        for name, value in (("max_bag_size", max_bag_size), ("max_bag_duration_ns", max_bag_duration_ns),
                            ("chunk_size", chunk_size), ("flush_interval_s", flush_interval_s)):
            if value < 0:
                raise ValueError(f"{name}={value!r} is not allowed: it must be >= 0")
        self.folder = Path(folder)
        self.compression = compression
        self.rig_config = dict(rig_config or {})
        self.max_bag_size = int(max_bag_size)
        self.max_bag_duration_ns = int(max_bag_duration_ns)
        self.chunk_size = int(chunk_size)
        self.flush_interval_s = float(flush_interval_s)
        self.ros_distro = ros_distro
        self.files: list[_FileStats] = []
        self._topics: dict[str, _Topic] = {}
        self._channel_ids: dict[str, int] = {}
        self._schema_ids: dict[str, int] = {}
        self._stream: IO[bytes] | None = None
        self._writer: Writer | None = None
        self._chunk_bytes = 0
        self._last_flush = time.monotonic()
        self._broken: OSError | None = None
        self.closed = False
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise _write_error(self.folder, error) from error
        self._open_file()

    # -- public API ------------------------------------------------------------------------------------------------

    @property
    def path(self) -> Path:
        """The file being written."""
        return self.files[-1].path

    @property
    def paths(self) -> list[Path]:
        """Every file of the bag so far, in order."""
        return [f.path for f in self.files]

    @property
    def topics(self) -> dict[str, str]:
        """Topic name -> type name of every topic added."""
        return {t.name: t.type_name for t in self._topics.values()}

    def add_topic(self, topic: str, type_name: str, qos_profiles: list[QosProfile] | None = None,
                  definition: str | None = None, topic_type_hash: str | None = None) -> None:
        """Register a topic: its schema (built from the installed ``.msg`` unless given) and channel.

        Adding a topic again with the same type is a no-op; with another type it is an error.
        """
        if topic in self._topics:
            if self._topics[topic].type_name != type_name:
                raise ValueError(f"topic {topic} is already recorded as {self._topics[topic].type_name}, "
                                 f"not {type_name}")
            return
        entry = _Topic(
            name=topic, type_name=type_name,
            definition=message_definition(type_name) if definition is None else definition,
            type_hash=type_hash(type_name) if topic_type_hash is None else topic_type_hash,
            qos_profiles=list(qos_profiles or []))
        self._topics[topic] = entry
        self._guard(lambda: self._register(entry))

    def write(self, topic: str, data: bytes, log_time_ns: int, publish_time_ns: int) -> None:
        """Write one serialized message.

        Parameters
        ----------
        topic : str
            A topic added with :meth:`add_topic`.
        data : bytes
            The CDR bytes, stored untouched.
        log_time_ns : int
            Receive time (the recorder's clock, sim time when it uses sim time) [ns].
        publish_time_ns : int
            The source's time stamp (the header stamp where the message has one) [ns].
        """
        self.write_batch(topic, ((data, publish_time_ns),), log_time_ns)

    def write_batch(self, topic: str, messages, log_time_ns: int) -> None:
        """Write serialized messages of one topic received at one time, in order: as :meth:`write` each.

        Parameters
        ----------
        topic : str
            A topic added with :meth:`add_topic`.
        messages : iterable of (bytes, int)
            Each message's CDR bytes and publish time [ns].
        log_time_ns : int
            Their receive time [ns].
        """
        if self._broken is not None:
            raise self._broken
        if self.closed:
            raise ValueError(f"recording {self.folder} is closed")
        entry = self._topics.get(topic)
        if entry is None:
            raise KeyError(f"topic {topic} was not added to recording {self.folder}")
        log_time_ns = int(log_time_ns)
        splits = bool(self.max_bag_size or self.max_bag_duration_ns)
        current, written, size = self.files[-1], 0, 0
        channel_id, add_message = self._channel_ids[topic], self._writer.add_message
        try:
            for data, publish_time_ns in messages:
                if splits and (current.message_count or written) and self._split_due(current, log_time_ns):
                    current.add(topic, log_time_ns, written, size)
                    written = size = 0
                    self._next_file()
                    current, channel_id, add_message = self.files[-1], self._channel_ids[topic], \
                        self._writer.add_message
                add_message(channel_id, log_time_ns, data, int(publish_time_ns), sequence=entry.message_count)
                entry.message_count += 1
                written += 1
                record = len(data) + _MESSAGE_OVERHEAD
                size += record
                self._chunk_bytes += record
                if self._chunk_bytes >= self.chunk_size:
                    self.flush()
        except OSError as error:
            if error is not self._broken:  # a new file that could not be opened has said which already
                self._broken = _write_error(self.path, error)
            raise self._broken from error
        finally:
            if written:
                current.add(topic, log_time_ns, written, size)
        if time.monotonic() - self._last_flush >= self.flush_interval_s:
            self.flush()

    def flush(self) -> None:
        """Close the open chunk and push the file to the operating system."""
        if self._writer is None or self._broken is not None:
            return
        self._guard(self._writer.flush)
        self._chunk_bytes = 0
        self._last_flush = time.monotonic()

    def bag_metadata(self) -> dict:
        """The bag's BagMetadata (version 9) as a dict, as of now."""
        starts = [f.start_ns for f in self.files if f.start_ns is not None]
        ends = [f.end_ns for f in self.files if f.end_ns is not None]
        start_ns = min(starts) if starts else 0
        return {
            "version": BAG_METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": (max(ends) - start_ns) if ends else 0},
            "starting_time": {"nanoseconds_since_epoch": start_ns},
            "message_count": sum(f.message_count for f in self.files),
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.type_name,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": [q.to_dict() for q in t.qos_profiles],
                        "type_description_hash": t.type_hash,
                    },
                    "message_count": t.message_count,
                }
                for t in self._topics.values()
            ],
            # Chunk compression is a storage setting, not rosbag2's file/message compression.
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f.path.name for f in self.files],
            "files": [
                {
                    "path": f.path.name,
                    "starting_time": {"nanoseconds_since_epoch": f.start_ns or 0},
                    "duration": {"nanoseconds": (f.end_ns - f.start_ns) if f.start_ns is not None else 0},
                    "message_count": f.message_count,
                }
                for f in self.files
            ],
            "custom_data": None,
            "ros_distro": self.ros_distro,
        }

    def close(self) -> list[Path]:
        """Finish the file in progress (metadata records, summary, statistics) and write ``metadata.yaml``.

        Returns
        -------
        list of Path
            Every file of the bag.
        """
        if self.closed:
            return self.paths
        self.closed = True
        if self._broken is None:
            self._guard(self._finish_file)
            metadata_file = self.folder / "metadata.yaml"
            try:
                metadata_file.write_text(bag_metadata_yaml(self.bag_metadata()))
            except OSError as error:
                raise _write_error(metadata_file, error) from error
        elif self._stream is not None:
            try:
                self._stream.close()
            except OSError:
                pass  # the error was raised already, at the write that met it
        return self.paths

    def __enter__(self) -> "McapRecordingWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- internals -------------------------------------------------------------------------------------------------

    def _guard(self, action, *args, **kwargs) -> None:
        """Run ``action(*args, **kwargs)``; turn an OSError into one naming the file, and refuse further writes."""
        try:
            action(*args, **kwargs)
        except OSError as error:
            self._broken = _write_error(self.path, error)
            raise self._broken from error

    def _split_due(self, current: _FileStats, log_time_ns: int) -> bool:
        if self.max_bag_size and self._stream.tell() + self._chunk_bytes >= self.max_bag_size:
            return True
        return bool(self.max_bag_duration_ns and current.start_ns is not None
                    and log_time_ns - current.start_ns >= self.max_bag_duration_ns)

    def _open_file(self) -> None:
        path = self.folder / f"{self.folder.name}_{len(self.files)}.mcap"
        self.files.append(_FileStats(path))
        try:
            self._stream = open(path, "wb")
        except OSError as error:
            self._broken = _write_error(path, error)
            raise self._broken from error
        # Chunks are closed here (flush) rather than by the writer's size check, so each reaches the file at once.
        self._writer = Writer(self._stream, chunk_size=2**62, compression=COMPRESSIONS[self.compression])
        self._schema_ids = {}
        self._channel_ids = {}
        self._chunk_bytes = 0
        self._guard(lambda: self._writer.start(profile="ros2", library=_library()))
        for entry in self._topics.values():
            self._guard(lambda entry=entry: self._register(entry))

    def _register(self, entry: _Topic) -> None:
        if entry.type_name not in self._schema_ids:
            self._schema_ids[entry.type_name] = self._writer.register_schema(
                name=entry.type_name, encoding="ros2msg", data=entry.definition.encode())
        self._channel_ids[entry.name] = self._writer.register_channel(
            topic=entry.name, message_encoding="cdr", schema_id=self._schema_ids[entry.type_name],
            metadata={"offered_qos_profiles": offered_qos_profiles_yaml(entry.qos_profiles),
                      "topic_type_hash": entry.type_hash})

    def _finish_file(self) -> None:
        self._writer.add_metadata("rosbag2", {"serialized_metadata": bag_metadata_yaml(self.bag_metadata())})
        if self.rig_config:
            self._writer.add_metadata("mb_rig", encode_rig_config(self.rig_config))
        self._writer.finish()
        self._stream.close()
        self._writer = None

    def _next_file(self) -> None:
        self._finish_file()
        self._open_file()


def bag_metadata_yaml(metadata: dict) -> str:
    """BagMetadata as rosbag2 serializes it (``metadata.yaml`` and the ``rosbag2`` metadata record)."""
    return yaml.safe_dump({"rosbag2_bagfile_information": metadata}, sort_keys=False, default_flow_style=False)


def encode_rig_config(config: dict) -> dict[str, str]:
    """The ``mb_rig`` metadata record: each top-level entry JSON-encoded (MCAP metadata values are strings)."""
    return {str(key): json.dumps(value, sort_keys=True) for key, value in config.items()}


def decode_rig_config(record: dict[str, str]) -> dict:
    """Inverse of :func:`encode_rig_config`."""
    return {key: json.loads(value) for key, value in record.items()}
