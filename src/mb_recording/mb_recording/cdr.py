"""A fast reader of one message type in CDR: ``mb_interfaces/msg/SampleBlock``, the bulk of every recording.

A generic decoder walks ``float64[]`` sequences element by element in Python; here the sample array is one
``numpy.frombuffer`` view. Layout (XCDR1, as rclpy serialises it): a 4-byte encapsulation header, then the fields
in ``SampleBlock.msg`` order, each primitive aligned to its size counted from the end of that header; strings are a
uint32 length (with the terminating NUL) and the bytes; sequences a uint32 count and the elements.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

_STAMP = struct.Struct('<iI')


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
