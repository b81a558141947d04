"""Unbalanced magnetic force of the motor: radial 2X and 3X rotating forces, axial 6X and 12X ripple (off by default).

Chapter 2 reports 2X and 3X runout from the 4:4 slot/pole motor that the dissertation's own model leaves out;
Chapter 6 reports 6X and 12X axial force harmonics of the flat fan motor.  Both are modelled as forces locked
to the spin angle ``psi`` (the angle of the body x axis in the stator plane):

- radial: ``umf_nx (cos(n psi + umf_nx_phase), sin(n psi + umf_nx_phase), 0)`` for n = 2, 3, a horizontal force
  on the body point on the axis ``l_umf`` above the CM;
- axial: ``-(axial_6x cos(6 psi + axial_6x_phase) + axial_12x cos(12 psi + axial_12x_phase)) Z`` at the CM,
  a ripple on the preload ``Fa`` (positive adds to the downward pull).
"""

from __future__ import annotations

import math

import numpy as np

from ..state import QUAT
from .rotor import quaternion_matrix

RADIAL_ORDERS = (2, 3)
AXIAL_ORDERS = (6, 12)


def spin_angle_in_stator(rot):
    """Angle of the body x axis projected on the stator plane [rad] (the spin angle for small tilts)."""
    return math.atan2(rot[1, 0], rot[0, 0])


def magnetic_force(params, state):
    """Force and torque of the unbalanced magnetic pull on the rotor (inertial frame, torque about the CM)."""
    rot = quaternion_matrix(state[QUAT])
    psi = spin_angle_in_stator(rot)
    force = np.zeros(3)
    for order in RADIAL_ORDERS:
        angle = order * psi + params[f"umf_{order}x_phase"]
        force[:2] += params[f"umf_{order}x"] * np.array([math.cos(angle), math.sin(angle)])
    lever = rot @ np.array([0.0, 0.0, params["l_umf"]])
    torque = np.cross(lever, force)
    for order in AXIAL_ORDERS:
        force[2] -= params[f"axial_{order}x"] * math.cos(order * psi + params[f"axial_{order}x_phase"])
    return force, torque
