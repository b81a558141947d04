"""Readable right-hand side: the sum of the element reference functions (what the compiled kernel must equal)."""

from __future__ import annotations

import numpy as np

from .bearing import bearing_forces
from .hammer import hammer_force
from .motor import motor_torque
from .pivot import pivot_contact
from .rotor import SPEED_INTEGRAL, gravity_and_preload, rigid_body_rhs
from .unbalance import unbalance_force


def reference_rhs(t, state, params, commanded_rate, pulse=None):
    """Time derivative of the state from the element functions.

    Parameters
    ----------
    t : float
        Time [s] (for the hammer).
    state : ndarray (NY,)
    params : dict
    commanded_rate : float
        Commanded spin rate [rad/s].
    pulse : HammerPulse, optional

    Returns
    -------
    derivative : ndarray (NY,)
    diagnostics : dict
        Element outputs (drive and loss torque, normal force, bearing force, hammer force).
    """
    parts = [gravity_and_preload(params), unbalance_force(params, state), hammer_force(pulse, t, state)]
    bearing_f, bearing_t, radial = bearing_forces(params, state)
    pivot_f, pivot_t, normal = pivot_contact(params, state)
    motor_t, drive, loss, integral_rate = motor_torque(params, state, commanded_rate, normal)
    force = bearing_f + pivot_f + sum(p[0] for p in parts)
    torque = bearing_t + pivot_t + motor_t + sum(p[1] for p in parts)
    derivative = rigid_body_rhs(state, force, torque, params)
    derivative[SPEED_INTEGRAL] = integral_rate
    diagnostics = {
        "drive_torque": drive,
        "friction_torque": loss,
        "pivot_normal_force": normal,
        "bearing_force": bearing_f,
        "hammer_force": float(np.linalg.norm(parts[2][0])),
        "radial": radial,
    }
    return derivative, diagnostics
