"""Radial clearance: touchdown when a bearing point's radial displacement reaches the air gap (MODEL.md 7).

With ``touchdown = 0`` (the default) the simulation reports the touchdown (time, plane, radial displacement) and
stops; with ``touchdown = 1`` it reports the first contact the same way and goes on with the rub of
``mb_sim.elements.rub``.
"""

from __future__ import annotations

from dataclasses import dataclass

from .bearing import bearing_forces

PLANES = ("upper", "lower")


@dataclass(frozen=True)
class Touchdown:
    """A bearing point reached the clearance.

    Attributes
    ----------
    time_s : float
        Time of the first step at which it was reached [s].
    plane : str
        "upper" or "lower".
    radial_m : float
        Radial displacement of that bearing point at that step [m].
    clearance_m : float
        The clearance [m].
    mode : str
        "stop" (``touchdown = 0``: the run ended there) or "rub" (``touchdown = 1``: the first contact of a rub,
        the run went on).
    """

    time_s: float
    plane: str
    radial_m: float
    clearance_m: float
    mode: str = "stop"

    def message(self) -> str:
        """Human-readable description."""
        text = (f"touchdown at t = {self.time_s:.6f} s: {self.plane} bearing radial displacement "
                f"{self.radial_m * 1e6:.1f} um reached the clearance {self.clearance_m * 1e6:.1f} um")
        return text + ("; the rotor rubs on (touchdown = rub)" if self.mode == "rub" else "")

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {"time_s": self.time_s, "plane": self.plane, "radial_m": self.radial_m,
                "clearance_m": self.clearance_m, "mode": self.mode}


def touchdown_from_kernel(touch, clearance, rub=False):
    """The :class:`Touchdown` of one column ``touch = (time, plane index, radial displacement)`` of the kernel."""
    return Touchdown(float(touch[0]), PLANES[int(touch[1])], float(touch[2]), clearance, "rub" if rub else "stop")


def check_clearance(params, state):
    """Return the index of the first plane whose radial displacement reaches the clearance, or -1, and both."""
    _, _, radial = bearing_forces(params, state)
    for index, value in enumerate(radial):
        if value >= params["clearance"]:
            return index, radial
    return -1, radial
