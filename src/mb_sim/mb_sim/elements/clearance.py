"""Radial clearance: touchdown when a bearing point's radial displacement reaches the air gap (MODEL.md 7).

The simulation does not model the rub: it reports the touchdown (time, plane, radial displacement) and stops.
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
    """

    time_s: float
    plane: str
    radial_m: float
    clearance_m: float

    def message(self) -> str:
        """Human-readable description."""
        return (f"touchdown at t = {self.time_s:.6f} s: {self.plane} bearing radial displacement "
                f"{self.radial_m * 1e6:.1f} um reached the clearance {self.clearance_m * 1e6:.1f} um")

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {"time_s": self.time_s, "plane": self.plane, "radial_m": self.radial_m,
                "clearance_m": self.clearance_m}


def check_clearance(params, state):
    """Return the index of the first plane whose radial displacement reaches the clearance, or -1, and both."""
    _, _, radial = bearing_forces(params, state)
    for index, value in enumerate(radial):
        if value >= params["clearance"]:
            return index, radial
    return -1, radial
