"""A fast reader of one message type in CDR: ``mb_interfaces/msg/SampleBlock``, the bulk of every recording.

And writers, without rclpy, of the two message types a bench data import writes (SampleBlock and RigEvent).

A generic decoder walks ``float64[]`` sequences element by element in Python; here the sample array is one
``numpy.frombuffer`` view. Layout (XCDR1, as rclpy serialises it): a 4-byte encapsulation header, then the fields
in ``SampleBlock.msg`` order, each primitive aligned to its size counted from the end of that header; strings are a
uint32 length (with the terminating NUL) and the bytes; sequences a uint32 count and the elements.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from mb_rig_common.stamps import NS, stamp_ns

_STAMP = struct.Struct('<iI')
_UINT32 = struct.Struct('<I')
_RATE_INDEX = struct.Struct('<dQ')


@dataclass
class Stamp:
    sec: int
    nanosec: int


@dataclass
class Header:
    stamp: Stamp
    frame_id: str


@dataclass
class SampleBlockView:
    """The fields of a SampleBlock, with ``data`` and ``resolution`` as read-only float64 arrays."""

    header: Header
    sensor: str
    location: str
    sample_rate_hz: float
    first_index: int
    channel_names: list[str]
    units: list[str]
    samples_per_channel: int
    data: np.ndarray
    resolution: np.ndarray


class _Cursor:
    def __init__(self, buffer: bytes):
        if len(buffer) < 4 or buffer[1] not in (0, 1):
            raise ValueError('not a CDR payload (bad encapsulation header)')
        self.buffer = memoryview(buffer)
        self.little = buffer[1] == 1
        self.pos = 4

    def align(self, size: int) -> None:
        self.pos += (-(self.pos - 4)) % size

    def unpack(self, fmt: str, size: int):
        self.align(size)
        value = struct.unpack_from(('<' if self.little else '>') + fmt, self.buffer, self.pos)[0]
        self.pos += size
        return value

    def string(self) -> str:
        n = self.unpack('I', 4)
        text = bytes(self.buffer[self.pos:self.pos + n]).rstrip(b'\0').decode()
        self.pos += n
        return text

    def strings(self) -> list[str]:
        return [self.string() for _ in range(self.unpack('I', 4))]

    def doubles(self) -> np.ndarray:
        n = self.unpack('I', 4)
        self.align(8)
        end = self.pos + 8 * n
        if end > len(self.buffer):
            raise ValueError(f'CDR payload too short for {n} float64 values')
        values = np.frombuffer(self.buffer[self.pos:end], dtype='<f8' if self.little else '>f8')
        self.pos = end
        return values


def leading_stamp_ns(payload: bytes) -> int | None:
    """The stamp leading a message's little-endian CDR bytes [ns]: a ``std_msgs/Header`` or ``Clock`` first.

    None when the payload is too short or big-endian.
    """
    if len(payload) < 12 or payload[1] != 1:
        return None
    sec, nanosec = _STAMP.unpack_from(payload, 4)
    return sec * 1_000_000_000 + nanosec


@dataclass
class SampleBlockSpan:
    """Where a SampleBlock lies in its stream: what :func:`mb_rig_common.stamps.block_end_ns` and a gap count need."""

    header: Header
    sample_rate_hz: float
    first_index: int
    samples_per_channel: int


def read_sample_block_span(payload: bytes) -> SampleBlockSpan:
    """The stamp, rate, first index and length of a SampleBlock's CDR bytes, its strings and samples skipped.

    What a recorder or a replay needs of every block, at a third of the cost of :func:`read_sample_block`;
    ValueError if malformed.

    Examples
    --------
    >>> import numpy as np
    >>> from mb_rig_common.stamps import block_end_ns
    >>> data = write_sample_block(10**9, 'stator', 'laser', 'bush', 1e4, 500, ['x'], ['m'], np.zeros((1, 100)), [0.0])
    >>> span = read_sample_block_span(data)
    >>> span.first_index, span.samples_per_channel, block_end_ns(span)
    (500, 100, 1010000000)
    """
    if len(payload) < 4 or payload[1] != 1:  # big-endian, or not CDR: the whole reader says which
        view = read_sample_block(payload)
        return SampleBlockSpan(view.header, view.sample_rate_hz, view.first_index, view.samples_per_channel)
    rate_pos, samples_pos = _span_offsets(payload)
    sec, nanosec = _STAMP.unpack_from(payload, 4)
    rate, first_index = _RATE_INDEX.unpack_from(payload, rate_pos)
    return SampleBlockSpan(Header(Stamp(sec, nanosec), ''), rate, first_index,
                           _UINT32.unpack_from(payload, samples_pos)[0])


def _span_offsets(payload: bytes) -> tuple[int, int]:
    """Where a little-endian SampleBlock's ``sample_rate_hz`` (with ``first_index``) and ``samples_per_channel`` lie.

    Offsets count from byte 4, the end of the encapsulation header; ValueError if the payload is too short.
    """
    try:
        pos = 12
        for _ in range(3):  # frame_id, sensor, location: a uint32 length, the bytes
            pos += (-(pos - 4)) % 4
            pos += 4 + _UINT32.unpack_from(payload, pos)[0]
        pos += (-(pos - 4)) % 8
        rate_pos = pos
        _RATE_INDEX.unpack_from(payload, rate_pos)
        pos += 16
        for _ in range(2):  # channel_names, units: a uint32 count, the strings
            pos += (-(pos - 4)) % 4
            count = _UINT32.unpack_from(payload, pos)[0]
            pos += 4
            for _ in range(count):
                pos += (-(pos - 4)) % 4
                pos += 4 + _UINT32.unpack_from(payload, pos)[0]
        pos += (-(pos - 4)) % 4
        _UINT32.unpack_from(payload, pos)
    except struct.error as error:
        raise ValueError(f'malformed SampleBlock: {error}') from None
    return rate_pos, pos


class SpanReader:
    """:func:`read_sample_block_span` for the blocks of one stream, as a tuple, at a fraction of its cost.

    A stream's blocks repeat their strings (frame, sensor, location, channel names, units), so the rate, first
    index and length lie where they lay in the block before whenever the bytes up to each are the same as there:
    two byte comparisons instead of a walk through eight strings. A block whose bytes differ is walked again.

    Examples
    --------
    >>> import numpy as np
    >>> reader = SpanReader()
    >>> data = write_sample_block(10**9, '', 'laser', 'bush', 1e4, 500, ['x'], ['m'], np.zeros((1, 100)), [0.0])
    >>> reader.read(data)
    (1000000000, 10000.0, 500, 100)
    """

    __slots__ = ('_head', '_rate_pos', '_middle', '_samples_pos')

    def __init__(self):
        self._head = None  # bytes 12 to the rate, of the last block walked (None: none yet)
        self._rate_pos = self._samples_pos = 0
        self._middle = b''  # the bytes between first_index and samples_per_channel

    def read(self, payload: bytes) -> tuple[int, float, int, int]:
        """(stamp [ns], ``sample_rate_hz``, ``first_index``, ``samples_per_channel``) of a SampleBlock's CDR bytes.

        ValueError if malformed.
        """
        head = self._head  # a match of it means more than 12 bytes, so payload[1] exists
        if head is None or not payload.startswith(head, 12) or payload[1] != 1 or \
                not payload.startswith(self._middle, self._rate_pos + 16):
            if len(payload) < 4 or payload[1] != 1:
                span = read_sample_block_span(payload)
                return (stamp_ns(span.header.stamp), span.sample_rate_hz, span.first_index,
                        span.samples_per_channel)
            self._rate_pos, self._samples_pos = _span_offsets(payload)
            self._head = payload[12:self._rate_pos]
            self._middle = payload[self._rate_pos + 16:self._samples_pos]
        try:
            sec, nanosec = _STAMP.unpack_from(payload, 4)
            rate, first_index = _RATE_INDEX.unpack_from(payload, self._rate_pos)
            samples = _UINT32.unpack_from(payload, self._samples_pos)[0]
        except struct.error as error:  # cut short just after the bytes compared
            raise ValueError(f'malformed SampleBlock: {error}') from None
        return sec * NS + nanosec, rate, first_index, samples


def read_sample_block(payload: bytes) -> SampleBlockView:
    """Decode the CDR bytes of one ``mb_interfaces/msg/SampleBlock`` (as recorded); ValueError if malformed."""
    c = _Cursor(payload)
    try:
        header = Header(Stamp(c.unpack('i', 4), c.unpack('I', 4)), c.string())
        return SampleBlockView(header=header, sensor=c.string(), location=c.string(),
                               sample_rate_hz=c.unpack('d', 8), first_index=c.unpack('Q', 8),
                               channel_names=c.strings(), units=c.strings(), samples_per_channel=c.unpack('I', 4),
                               data=c.doubles(), resolution=c.doubles())
    except struct.error as error:
        raise ValueError(f'malformed SampleBlock: {error}') from None


class _Builder:
    """Little-endian XCDR1 bytes, aligned from the end of the 4-byte encapsulation header, as rclpy writes them."""

    def __init__(self):
        self.parts = bytearray(b'\x00\x01\x00\x00')

    def align(self, size: int) -> None:
        self.parts += b'\0' * ((-(len(self.parts) - 4)) % size)

    def pack(self, fmt: str, value) -> None:
        size = struct.calcsize(fmt)
        self.align(size)
        self.parts += struct.pack('<' + fmt, value)

    def string(self, text: str) -> None:
        data = text.encode() + b'\0'
        self.pack('I', len(data))
        self.parts += data

    def strings(self, texts) -> None:
        texts = list(texts)
        self.pack('I', len(texts))
        for text in texts:
            self.string(text)

    def doubles(self, values) -> None:
        array = np.ascontiguousarray(values, dtype='<f8').ravel()
        self.pack('I', array.size)
        if array.size:
            self.align(8)
            self.parts += array.tobytes()

    def header(self, stamp_ns: int, frame_id: str) -> None:
        self.pack('i', int(stamp_ns // 1_000_000_000))
        self.pack('I', int(stamp_ns % 1_000_000_000))
        self.string(frame_id)


def write_sample_block(stamp_ns: int, frame_id: str, sensor: str, location: str, sample_rate_hz: float,
                       first_index: int, channel_names, units, data: np.ndarray, resolution) -> bytes:
    """The CDR bytes of one ``mb_interfaces/msg/SampleBlock`` as rclpy serialises them.

    The inverse of :func:`read_sample_block`. ``data`` has shape (n_channels, n_samples), in the channels'
    units; it is stored channel-major.
    """
    data = np.asarray(data, dtype=float)
    if data.ndim != 2 or data.shape[0] != len(channel_names) or len(units) != len(channel_names):
        raise ValueError(f'SampleBlock: data of shape {data.shape} for channels {list(channel_names)} '
                         f'with units {list(units)}')
    b = _Builder()
    b.header(stamp_ns, frame_id)
    b.string(sensor)
    b.string(location)
    b.pack('d', float(sample_rate_hz))
    b.pack('Q', int(first_index))
    b.strings(channel_names)
    b.strings(units)
    b.pack('I', data.shape[1])
    b.doubles(data)
    b.doubles(resolution)
    return bytes(b.parts)


def write_rig_event(stamp_ns: int, kind: int, source: str, description: str, value: float = 0.0,
                    value_unit: str = '', details: dict | None = None) -> bytes:
    """The CDR bytes of one ``mb_interfaces/msg/RigEvent`` (its ``keys`` and ``values`` from ``details``)."""
    details = {str(k): str(v) for k, v in (details or {}).items()}
    b = _Builder()
    b.header(stamp_ns, '')
    b.pack('B', int(kind))
    b.string(source)
    b.string(description)
    b.pack('d', float(value))
    b.string(value_unit)
    b.strings(details.keys())
    b.strings(details.values())
    return bytes(b.parts)
