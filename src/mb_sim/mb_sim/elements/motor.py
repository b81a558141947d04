"""Motor and spin losses (MODEL.md 6).

A PI speed loop on the body spin rate ``wz`` gives the drive torque about the body z axis, limited to
``torque_max`` with conditional integration (the integrator holds while the output saturates and the error
would push it further).  The loss torque it works against is the pivot spin friction ``(2/3) mu N a_c``
(smoothed through zero speed with the contact-rim velocity ``wz a_c`` against ``friction_v_reg``; with
``pivot_friction = 1`` reduced by the contact's slip, ``pivot.spin_friction_factor``) plus the
linear loss ``b_v wz`` and, for a ball-bearing motor, the constant running torque ``rolling_torque`` of its
rolling bearings (with the same smoothed sign).
"""

from __future__ import annotations

import math

from ..state import QUAT, SPEED_INTEGRAL, WZ
from .pivot import spin_friction_factor
from .rotor import quaternion_matrix


def friction_torque(params, spin_rate, normal, slip=0.0):
    """Spin loss torque [N m], positive when it opposes a positive spin rate.

    Parameters
    ----------
    params : dict
    spin_rate : float
        Body spin rate ``wz`` [rad/s].
    normal : float
        Pivot normal force [N].
    slip : float
        Speed of the pivot's contact point on the plate [m/s]; it reduces the spin friction only with
        ``pivot_friction = 1`` (Contensou).

    Returns
    -------
    float
    """
    rim_velocity = spin_rate * params["a_c"]
    sign = rim_velocity / math.sqrt(rim_velocity * rim_velocity + params["friction_v_reg"] ** 2)
    spin = (2.0 / 3.0) * params["mu"] * normal * params["a_c"] * spin_friction_factor(params, slip, spin_rate)
    return (spin + params["rolling_torque"]) * sign + params["b_v"] * spin_rate


def drive_torque(params, spin_rate, speed_integral, commanded_rate):
    """Speed-loop output.

    Returns
    -------
    torque : float
        Drive torque about the body z axis [N m], within +-torque_max.
    integral_rate : float
        Time derivative of the speed-loop integral [rad/s].
    """
    error = commanded_rate - spin_rate
    raw = params["speed_kp"] * error + params["speed_ki"] * speed_integral
    limit = params["torque_max"]
    torque = min(max(raw, -limit), limit)
    winding_up = (raw > limit and error > 0.0) or (raw < -limit and error < 0.0)
    return torque, (0.0 if winding_up else error)


def motor_torque(params, state, commanded_rate, normal, slip=0.0):
    """Net spin torque (drive minus losses) on the rotor (``slip``: see ``friction_torque``).

    Returns
    -------
    torque : ndarray (3,)
        Inertial torque vector along the body z axis [N m].
    drive, loss : float
        Drive torque and loss torque [N m].
    integral_rate : float
        Derivative of the speed-loop integral state.
    """
    spin_rate = state[WZ]
    drive, integral_rate = drive_torque(params, spin_rate, state[SPEED_INTEGRAL], commanded_rate)
    loss = friction_torque(params, spin_rate, normal, slip)
    axis = quaternion_matrix(state[QUAT])[:, 2]
    return (drive - loss) * axis, drive, loss, integral_rate


def balancing_integral(params, commanded_rate, normal):
    """Speed-loop integral that makes the drive equal the losses at the commanded speed (steady start)."""
    if params["speed_ki"] == 0.0:
        return 0.0
    return friction_torque(params, commanded_rate, normal) / params["speed_ki"]
