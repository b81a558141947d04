"""Mass unbalance: the rotating force ``U Omega_s^2`` along a body-fixed radial direction (MODEL.md 5, eqs. 31-33).

The body frame turns with the rotor, so the direction is fixed in it: body angle ``unbalance_phase`` from the
body x axis, i.e. at spin angle ``psi + unbalance_phase`` in the stator.  ``Omega_s`` is the body spin rate
``wz``.  The force acts at the body point on the axis ``l_e`` above the CM.
"""

from __future__ import annotations

import math

import numpy as np

from ..state import QUAT, WZ
from .rotor import quaternion_matrix


def unbalance_force(params, state):
    """Force and torque of the unbalance on the rotor (inertial frame, torque about the CM)."""
    rot = quaternion_matrix(state[QUAT])
    spin_rate = state[WZ]
    magnitude = params["U"] * spin_rate * spin_rate
    phase = params["unbalance_phase"]
    force = rot @ np.array([magnitude * math.cos(phase), magnitude * math.sin(phase), 0.0])
    lever = rot @ np.array([0.0, 0.0, params["l_e"]])
    return force, np.cross(lever, force)
