"""Faults of an instrument, applied to its output samples: plain numpy, no ROS.

Each fault acts on the samples an instrument gives out, by their time (the instant each sample represents), from
its onset for ``duration_s`` (0: until cleared), on one channel (option ``channel``) or all of them:

=============  =============================  ========================================================================
kind           magnitude                      what the output does
=============  =============================  ========================================================================
``dropout``    (not used)                     no samples while it lasts: a gap in ``first_index``
``stuck``      (not used)                     holds the last sample before the onset (a frozen ADC, a broken cable)
``saturation`` full-scale range [unit]        clipped to +-magnitude (a range set too low, a saturated amplifier)
``bias_drift`` drift rate [unit/s]            plus ``magnitude (t - onset)`` (a drifting zero)
``gain``       relative change [-]            times ``1 + magnitude`` (a loosened mount, a wrong sensitivity)
``spikes``     spike height [unit]            plus ``+-magnitude`` on single samples at ``rate_hz`` per second (10)
``mains``      0-pk of the fundamental [unit] plus ``magnitude sum_h cos(2 pi h f t) / h`` for ``h`` up to
                                              ``harmonics`` (3), ``f`` = ``mains_hz`` (50)
``stator_      fraction of the mount          not on the output: the base under the accelerometer (location
loosening``    stiffness lost [-], in [0, 1)  ``base`` on a mount, ``mount_stiffness > 0``) loosens, its mount
                                              stiffness ``k (1 - magnitude)`` (a loosened stator or base bolt): the
                                              base's motion changes (:class:`mb_sensors.models.BaseReading`)
=============  =============================  ========================================================================

A ramp (``ramp_s``) brings ``gain``, ``spikes``, ``mains`` and ``stator_loosening`` to their full size linearly; a
bias drift is a ramp by itself. The random spike times come from ``seed`` (option, default 0), drawn per sample, so
they do not depend on how the record is cut into blocks. A ``stator_loosening`` on one ``channel`` loosens the mount
along that axis only. It acts on the truth's sample times (:meth:`InstrumentFaults.mount_scale`, read by the
instrument's reading before its filters), the others on the output's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mb_rig_common.faults import FaultTiming, check_timing, checked_options, transitions

__all__ = ["INSTRUMENT_FAULTS", "MOUNT_FAULTS", "InstrumentFault", "InstrumentFaults", "InstrumentFaultError",
           "make_instrument_fault"]

#: kind -> (unit of the magnitude, options with their defaults)
INSTRUMENT_FAULTS = {
    "dropout": ("-", {}),
    "stuck": ("-", {}),
    "saturation": ("unit", {}),
    "bias_drift": ("unit/s", {}),
    "gain": ("-", {}),
    "spikes": ("unit", {"rate_hz": 10.0, "seed": 0.0}),
    "mains": ("unit", {"mains_hz": 50.0, "harmonics": 3.0}),
    "stator_loosening": ("-", {}),
}
#: kinds that change the physics the instrument reads, not its output samples
MOUNT_FAULTS = ("stator_loosening",)


class InstrumentFaultError(ValueError):
    """A bad fault request: the message names the setting, its value and what is allowed."""


@dataclass
class InstrumentFault(FaultTiming):
    """One fault of an instrument's output (times in simulated time) [s]."""

    channel: str = ""  # "" = every channel
    options: dict = field(default_factory=dict)
    held: np.ndarray | None = None  # stuck: the value held per channel

    def describe(self, unit: str = "") -> str:
        u = INSTRUMENT_FAULTS[self.kind][0].replace("unit", unit or "unit")
        size = "" if self.kind in ("dropout", "stuck") else f" {self.magnitude:g} {u}"
        lasting = f" for {self.duration_s:g} s" if self.duration_s > 0 else ""
        where = f" on {self.channel}" if self.channel else ""
        return f"{self.kind}{size}{where}{lasting} at {self.start_s:.3f} s"


def make_instrument_fault(kind: str, magnitude: float, start_s: float, ramp_s: float = 0.0,
                          duration_s: float = 0.0, options: dict | None = None,
                          channels: tuple = ()) -> InstrumentFault:
    """A checked :class:`InstrumentFault`; ``options`` may hold ``channel`` (one of ``channels``)."""
    if kind not in INSTRUMENT_FAULTS:
        raise InstrumentFaultError(f"fault kind {kind!r}: one of {', '.join(INSTRUMENT_FAULTS)}")
    check_timing(kind, magnitude, start_s, ramp_s, duration_s, InstrumentFaultError, signed_magnitude=True)
    if kind == "saturation" and not magnitude > 0:
        raise InstrumentFaultError(f"fault saturation: magnitude = {magnitude!r}: a range > 0")
    if kind == "stator_loosening" and not 0 <= magnitude < 1:
        raise InstrumentFaultError(f"fault stator_loosening: magnitude = {magnitude!r}: a fraction of the mount "
                                   "stiffness in [0, 1)")
    options = dict(options or {})
    channel = str(options.pop("channel", ""))
    if channel and channel not in channels:
        raise InstrumentFaultError(f"fault {kind}: channel = {channel!r}: one of {list(channels)} (or none: all)")
    merged = checked_options(kind, options, INSTRUMENT_FAULTS[kind][1], InstrumentFaultError, nonnegative=True,
                             also=("channel",))
    return InstrumentFault(kind, float(magnitude), float(start_s), float(ramp_s), float(duration_s), channel=channel,
                           options=merged)


def _uniform(index: np.ndarray, seed: int) -> np.ndarray:
    """A uniform number in [0, 1) for each sample index, the same whatever the blocks (splitmix64 of index, seed)."""
    with np.errstate(over="ignore"):
        z = index.astype(np.uint64) + np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15) + np.uint64(0x632BE59BD9B4E019)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z = z ^ (z >> np.uint64(31))
    return (z >> np.uint64(11)).astype(np.float64) / float(1 << 53)


class InstrumentFaults:
    """The faults of one instrument, applied block by block to its output.

    Parameters
    ----------
    channels : sequence of str
        The instrument's channel names, in the order of the rows of its output.
    sample_rate_hz : float
        Its output rate (the spike draw is per sample index).
    """

    def __init__(self, channels, sample_rate_hz: float):
        self.channels = tuple(channels)
        self.fs = float(sample_rate_hz)
        self.faults: list[InstrumentFault] = []
        self._last: np.ndarray | None = None  # last output sample (for a stuck channel)

    def add(self, fault: InstrumentFault) -> None:
        self.faults.append(fault)

    def clear(self, t: float) -> list[InstrumentFault]:
        """End every fault at ``t``; those that had begun."""
        began = [f for f in self.faults if f.started and not f.ended]
        self.faults = []
        return began

    def transitions(self, t: float) -> tuple[list, list]:
        """Faults that began and ended by ``t`` since the last call (each reported once); ended ones are dropped."""
        began, ended = transitions(self.faults, t)
        self.faults = [f for f in self.faults if not f.ended]
        return began, ended

    def mount_scale(self, t: np.ndarray) -> np.ndarray:
        """Factor on the base mount's stiffness per channel at the times ``t`` [s]: shape (n_channels, len(t)).

        1 where no ``stator_loosening`` acts; ``1 - magnitude * level`` where one does (the product of several).
        """
        times = np.asarray(t, dtype=float)
        scale = np.ones((len(self.channels), times.size))
        for f in self.faults:
            if f.kind in MOUNT_FAULTS:
                scale[self._rows(f)] *= 1.0 - f.magnitude * f.level(times)
        return scale

    def _rows(self, fault: InstrumentFault) -> np.ndarray:
        return np.array([self.channels.index(fault.channel)]) if fault.channel else np.arange(len(self.channels))

    def apply(self, data: np.ndarray, t: np.ndarray, first_index: int) -> list[tuple[np.ndarray, int]]:
        """The faulty output of one block: a list of (data, first_index) pieces (a dropout splits a block).

        Parameters
        ----------
        data : ndarray (n_channels, m)
            The block as the healthy instrument gives it.
        t : ndarray (m,)
            The instant each sample represents [s].
        first_index : int
            Output index of ``data[:, 0]``.
        """
        y = np.array(data, dtype=float, copy=True)
        keep = np.ones(t.size, dtype=bool)
        index = first_index + np.arange(t.size)
        for f in self.faults:
            if f.kind in MOUNT_FAULTS:
                continue  # acts on the reading (mount_scale), not on the output
            level = f.level(t)
            on = level > 0
            if not on.any():
                continue
            rows = self._rows(f)
            if f.kind == "dropout":
                keep &= ~on
            elif f.kind == "stuck":
                if f.held is None:
                    first = int(np.flatnonzero(on)[0])
                    f.held = (y[:, first - 1] if first > 0 else
                              (self._last if self._last is not None else y[:, first])).copy()
                for r in rows:
                    y[r, on] = f.held[r]
            elif f.kind == "saturation":
                for r in rows:
                    y[r, on] = np.clip(y[r, on], -f.magnitude, f.magnitude)
            elif f.kind == "bias_drift":
                y[rows] += np.where(on, f.magnitude * (t - f.start_s), 0.0)
            elif f.kind == "gain":
                y[rows] *= 1.0 + f.magnitude * level
            elif f.kind == "spikes":
                u = _uniform(index, int(f.options["seed"]))
                hit = on & (u < f.options["rate_hz"] / self.fs)
                sign = np.where(_uniform(index, int(f.options["seed"]) + 1) < 0.5, -1.0, 1.0)
                y[rows] += np.where(hit, f.magnitude * level * sign, 0.0)
            elif f.kind == "mains":
                wave = sum(np.cos(2.0 * math.pi * h * f.options["mains_hz"] * t) / h
                           for h in range(1, int(f.options["harmonics"]) + 1))
                y[rows] += f.magnitude * level * wave
        if y.shape[1]:
            self._last = y[:, -1].copy()
        pieces = []
        edges = np.flatnonzero(np.diff(np.concatenate([[0], keep.astype(np.int8), [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            pieces.append((y[:, a:b], first_index + int(a)))
        return pieces
