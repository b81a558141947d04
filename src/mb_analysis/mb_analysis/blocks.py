"""Reassembly of sample blocks into contiguous per-channel arrays, with gap and drop counting.

A block (``mb_interfaces/msg/SampleBlock``) carries ``first_index``, ``samples_per_channel``, ``channel_names`` and
channel-major ``data`` (``data[c * n + i]`` is sample i of channel c). Block k+1 should start at
``first_index_k + samples_per_channel_k``: a larger index is a gap (samples lost on the way), a smaller one a
repeat (replayed or duplicated block). Blocks may be messages, any object with those attributes, or dicts, so the
same code serves the live nodes and the replay of a recording without importing ROS.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["BlockAssembler"]


def _field(block, name, default=None):
    if isinstance(block, dict):
        return block.get(name, default)
    return getattr(block, name, default)


class BlockAssembler:
    """Concatenate sample blocks of one instrument into per-channel arrays.

    Parameters
    ----------
    channels : sequence of str, optional
        Channels to keep (default all of the first block's); a block lacking one is an error.
    fill_gaps : bool
        When True (default) lost samples are filled with NaN so that array index and sample index stay in step
        (the analyses then report a GAP); when False the arrays join across the gap.
    max_samples : int, optional
        Keep only the latest ``max_samples`` per channel (a rolling window for live analysis). Samples let go
        this way are not counted as dropped.

    Attributes
    ----------
    gap_count : int
        Jumps forward in ``first_index``.
    dropped_samples : int
        Samples per channel missing in those jumps.
    repeated_samples : int
        Samples per channel received twice (ignored).
    blocks : int
        Blocks accepted.
    sample_rate_hz : float or None
        From the first block that gives one.
    """

    def __init__(self, channels=None, fill_gaps: bool = True, max_samples: int | None = None):
        if max_samples is not None and int(max_samples) < 1:
            raise ValueError(f"max_samples must be a positive number of samples or None, got {max_samples!r}")
        self.channels = None if channels is None else tuple(channels)
        self.fill_gaps = bool(fill_gaps)
        self.max_samples = None if max_samples is None else int(max_samples)
        self.reset()

    def reset(self) -> None:
        """Forget all samples and counts (the instrument's stream restarted)."""
        # the samples held are _buffer[:, _lo:_hi]; a block is copied in once, and the buffer is compacted (or
        # doubled) only when a block does not fit behind them, so adding a block costs its own samples, not the
        # window's (with max_samples the window slides by moving _lo)
        self._buffer: np.ndarray | None = None
        self._lo = self._hi = 0
        self.start_index: int | None = None
        self.next_index: int | None = None
        self.gap_count = 0
        self.dropped_samples = 0
        self.repeated_samples = 0
        self.blocks = 0
        self.sample_rate_hz: float | None = None

    def add(self, block) -> int:
        """Append one block; returns the samples per channel lost just before it (0 when contiguous).

        Raises
        ------
        ValueError
            When the block's data length does not match its channels and ``samples_per_channel``, or when it
            lacks a channel being assembled.
        """
        n = int(_field(block, "samples_per_channel", 0))
        first = int(_field(block, "first_index", 0))
        names = tuple(_field(block, "channel_names", ()) or ())
        data = np.asarray(_field(block, "data", ()), dtype=float)
        if n < 0 or data.size != n * len(names):
            raise ValueError(f"block data has {data.size} values, but {len(names)} channels x samples_per_channel "
                             f"{n} = {n * len(names)} were announced")
        if self.channels is None:
            self.channels = names
        missing = [c for c in self.channels if c not in names]
        if missing:
            raise ValueError(f"block lacks channel(s) {missing}; it has {list(names)}")
        rate = _field(block, "sample_rate_hz", None)
        if self.sample_rate_hz is None and rate is not None and math.isfinite(float(rate)) and float(rate) > 0.0:
            self.sample_rate_hz = float(rate)
        rows = data.reshape(len(names), n)[[names.index(c) for c in self.channels]]

        lost = 0
        if self.next_index is None:
            self.start_index = first
            self.next_index = first
        if first < self.next_index:
            overlap = min(self.next_index - first, n)
            self.repeated_samples += overlap
            rows = rows[:, overlap:]
            first += overlap
        if first > self.next_index:
            lost = first - self.next_index
            self.gap_count += 1
            self.dropped_samples += lost
            if self.fill_gaps:
                self._append(np.full((len(self.channels), lost), np.nan))
        if rows.shape[1]:
            self._append(rows)
        self.next_index = max(self.next_index, first + rows.shape[1])
        self.blocks += 1
        return lost

    def _append(self, rows: np.ndarray) -> None:
        n = rows.shape[1]
        if self._buffer is None or self._hi + n > self._buffer.shape[1]:
            held = self._buffer[:, self._lo:self._hi] if self._buffer is not None else rows[:, :0]
            needed = held.shape[1] + n
            capacity = self._buffer.shape[1] if self._buffer is not None else 0
            if 2 * needed > capacity:  # room for at least as much again after the compaction
                capacity = max(2 * needed, 1024)
                if self.max_samples is not None:
                    capacity = min(capacity, max(2 * (self.max_samples + n), 1024))
                buffer = np.empty((rows.shape[0], capacity))
            else:
                buffer = self._buffer
            buffer[:, :held.shape[1]] = held  # overlapping in place: numpy copies through a temporary
            self._buffer, self._lo, self._hi = buffer, 0, held.shape[1]
        self._buffer[:, self._hi:self._hi + n] = rows
        self._hi += n
        if self.max_samples is not None and self.samples > self.max_samples:
            drop = self.samples - self.max_samples
            self._lo += drop
            self.start_index += drop

    def _join(self) -> np.ndarray:
        """The samples held, (channels, samples): a view of the buffer, valid until the next block."""
        if self._buffer is None:
            return np.zeros((len(self.channels or ()), 0))
        return self._buffer[:, self._lo:self._hi]

    @property
    def samples(self) -> int:
        """Samples held per channel (gap fill included)."""
        return self._hi - self._lo

    def channel(self, name: str) -> np.ndarray:
        """Contiguous samples of one channel (a copy)."""
        if not self.channels or name not in self.channels:
            raise ValueError(f"channel must be one of {list(self.channels or ())}, got {name!r}")
        return self._join()[self.channels.index(name)].copy()

    def arrays(self) -> dict[str, np.ndarray]:
        """All channels as ``{name: samples}`` (copies)."""
        return self.segment(0, self.samples)

    def segment(self, start: int, stop: int) -> dict[str, np.ndarray]:
        """Samples ``start`` to ``stop`` (positions among those held, as in a slice) of every channel (copies).

        Only the segment is copied: a window of a long record costs its own length.

        Examples
        --------
        >>> asm = BlockAssembler()
        >>> asm.add({"first_index": 0, "samples_per_channel": 3, "channel_names": ["x"], "data": [1.0, 2.0, 3.0]})
        0
        >>> asm.segment(1, 3)
        {'x': array([2., 3.])}
        """
        joined = self._join()
        return {name: joined[i, start:stop].copy() for i, name in enumerate(self.channels or ())}

    def times(self) -> np.ndarray:
        """Time of each held sample since the stream's index 0 [s] (needs the blocks' sample rate)."""
        if not self.sample_rate_hz:
            raise ValueError("times() needs sample_rate_hz, which no block gave")
        held = self.samples
        return (self.start_index + np.arange(held)) / self.sample_rate_hz if held else np.zeros(0)

    def summary(self) -> dict:
        """JSON-safe counters."""
        return {"blocks": self.blocks, "samples": self.samples, "gap_count": self.gap_count,
                "dropped_samples": self.dropped_samples, "repeated_samples": self.repeated_samples,
                "start_index": self.start_index, "sample_rate_hz": self.sample_rate_hz}
