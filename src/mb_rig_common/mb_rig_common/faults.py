"""What every fault of the rig shares, whichever layer applies it: its timing and its checked settings.

Plain Python and numpy, no ROS. A fault has an onset in simulated time, reaches its full size as a step
(``ramp_s = 0``) or a linear ramp over ``ramp_s``, and lasts ``duration_s`` (0: until cleared).
:mod:`mb_sim.faults` (mechanical faults, as schedules of the model's parameters) and :mod:`mb_sensors.faults` (an
instrument's faults, on its output samples) build on it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: [s] times summed block by block, or formed from sample indices, differ from the schedule's by round-off
EPS_S = 1e-9


@dataclass
class FaultTiming:
    """One fault's kind, size and timing (times in simulated time) [s]; what the layers' faults have in common."""

    kind: str
    magnitude: float
    start_s: float
    ramp_s: float = 0.0
    duration_s: float = 0.0
    started: bool = False
    ended: bool = False

    @property
    def end_s(self) -> float:
        return self.start_s + self.duration_s if self.duration_s > 0 else math.inf

    def level(self, t):
        """0 before the onset, after the end and once ended, 1 at full size, linear on the ramp.

        ``t`` is one time (a float comes back) or an array of times (an array of the same shape) [s].
        """
        times = np.asarray(t, dtype=float)
        on = (times >= self.start_s - EPS_S) & (times < self.end_s - EPS_S) & (not self.ended)
        ramp = 1.0 if self.ramp_s <= 0 else np.clip((times - self.start_s) / self.ramp_s, 0.0, 1.0)
        level = np.where(on, ramp, 0.0)
        return level if np.ndim(t) else float(level)


def transitions(faults, t: float) -> tuple[list, list]:
    """The faults of ``faults`` that began and that ended by ``t`` since the last call, each reported once."""
    began = [f for f in faults if not f.started and t >= f.start_s - EPS_S]
    for f in began:
        f.started = True
    ended = [f for f in faults if f.started and not f.ended and t >= f.end_s - EPS_S]
    for f in ended:
        f.ended = True
    return began, ended


def check_timing(kind: str, magnitude, start_s, ramp_s, duration_s, error, signed_magnitude: bool = False) -> None:
    """Raise ``error`` (an exception class) naming the first of the four that is not a finite number >= 0.

    With ``signed_magnitude`` the magnitude may be negative (e.g. a gain change).
    """
    for name, value in (("magnitude", magnitude), ("start_s", start_s), ("ramp_s", ramp_s),
                        ("duration_s", duration_s)):
        signed = signed_magnitude and name == "magnitude"
        if not (isinstance(value, (int, float)) and math.isfinite(value) and (signed or value >= 0)):
            raise error(f"fault {kind}: {name} = {value!r}: a finite number" + ("" if signed else " >= 0"))


def checked_options(kind: str, options: dict | None, defaults: dict, error, nonnegative: bool = False,
                    also=()) -> dict:
    """``defaults`` updated with ``options``, each a finite number (>= 0 with ``nonnegative``).

    An option not in ``defaults`` raises ``error`` naming the allowed ones (with ``also``: names taken before).
    """
    merged = dict(defaults)
    for name, value in (options or {}).items():
        if name not in defaults:
            raise error(f"fault {kind}: option {name!r}: one of {(sorted(defaults) + list(also)) or 'none'}")
        try:
            merged[name] = float(value)
        except (TypeError, ValueError):
            raise error(f"fault {kind}: option {name} = {value!r}: a number") from None
        if not (math.isfinite(merged[name]) and (merged[name] >= 0 or not nonnegative)):
            raise error(f"fault {kind}: option {name} = {value!r}: a finite number" + (" >= 0" if nonnegative else ""))
    return merged
