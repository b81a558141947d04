"""Simulated time: seconds and nanoseconds to and from ``builtin_interfaces/Time`` (one definition for the rig).

Works on any object with ``sec`` and ``nanosec`` (a message's ``header.stamp``); only :func:`to_time_msg` needs
the message class.
"""
from __future__ import annotations

NS = 1_000_000_000


def stamp_ns(stamp) -> int:
    """A stamp as integer nanoseconds."""
    return stamp.sec * NS + stamp.nanosec


def stamp_s(stamp) -> float:
    """A stamp in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def set_stamp_ns(stamp, ns: int) -> None:
    """Set ``stamp`` to ``ns`` nanoseconds (negative times clip to 0: a ROS stamp cannot hold them)."""
    stamp.sec, stamp.nanosec = divmod(max(int(ns), 0), NS)


def set_stamp_s(stamp, seconds: float) -> None:
    """Set ``stamp`` to ``seconds``, rounded to the nanosecond."""
    set_stamp_ns(stamp, int(round(seconds * 1e9)))


def to_time_msg(seconds: float):
    """A new ``builtin_interfaces/Time`` of ``seconds``."""
    from builtin_interfaces.msg import Time
    msg = Time()
    set_stamp_s(msg, seconds)
    return msg


def block_end_ns(block) -> int:
    """Simulated time just past the last sample of a SampleBlock [ns]."""
    return span_end_ns(stamp_ns(block.header.stamp), block.samples_per_channel, block.sample_rate_hz)


def span_end_ns(start_ns: int, samples: int, rate_hz: float) -> int:
    """Simulated time just past ``samples`` samples at ``rate_hz`` from ``start_ns`` [ns] (``start_ns`` at rate 0)."""
    if rate_hz <= 0:
        return start_ns
    return start_ns + int(round(samples / rate_hz * 1e9))
