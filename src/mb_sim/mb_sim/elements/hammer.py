"""Impulse hammer: a half-sine force pulse at a body point on the axis, horizontal direction (MODEL.md 8).

``F(t) = P sin(pi (t - t0) / T)`` for ``t0 <= t <= t0 + T``; its impulse is ``2 P T / pi``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .rotor import body_point


@dataclass(frozen=True)
class HammerPulse:
    """One half-sine pulse.

    Attributes
    ----------
    start_s : float
        Start time [s].
    duration_s : float
        Pulse duration [s].
    peak_force_n : float
        Peak force [N].
    direction : tuple of float
        Unit horizontal direction (X, Y) in the stator frame.
    z_body_m : float
        Axial body position of the impact above the CM [m].
    """

    start_s: float
    duration_s: float
    peak_force_n: float
    direction: tuple
    z_body_m: float

    @property
    def impulse_ns(self) -> float:
        """Impulse of the pulse [N s]."""
        return 2.0 * self.peak_force_n * self.duration_s / math.pi

    def magnitude(self, t: float) -> float:
        """Force magnitude at time ``t`` [N]."""
        phase = (t - self.start_s) / self.duration_s
        if phase < 0.0 or phase > 1.0:
            return 0.0
        return self.peak_force_n * math.sin(math.pi * phase)


def make_pulse(peak_force_n=None, impulse_ns=None, duration_s=1e-3, start_s=0.0, z_body_m=0.0, direction=(1.0, 0.0)):
    """Build a pulse from its peak or its impulse (exactly one of them) and its duration."""
    if (peak_force_n is None) == (impulse_ns is None):
        raise ValueError("give exactly one of peak_force_n and impulse_ns")
    if not duration_s > 0.0:
        raise ValueError(f"hammer duration_s = {duration_s!r}: must be > 0")
    norm = math.hypot(direction[0], direction[1])
    if not norm > 0.0:
        raise ValueError(f"hammer direction {direction!r}: must be a non-zero horizontal vector")
    peak = peak_force_n if peak_force_n is not None else impulse_ns * math.pi / (2.0 * duration_s)
    return HammerPulse(float(start_s), float(duration_s), float(peak),
                       (direction[0] / norm, direction[1] / norm), float(z_body_m))


def hammer_force(pulse, t, state):
    """Force and torque of the hammer on the rotor at time ``t`` (inertial, torque about the CM)."""
    if pulse is None:
        return np.zeros(3), np.zeros(3)
    magnitude = pulse.magnitude(t)
    force = np.array([magnitude * pulse.direction[0], magnitude * pulse.direction[1], 0.0])
    _, _, lever = body_point(state, pulse.z_body_m)
    return force, np.cross(lever, force)
