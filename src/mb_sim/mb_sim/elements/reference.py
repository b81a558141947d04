"""Readable right-hand side: the sum of the element reference functions (what the compiled kernel must equal)."""

from __future__ import annotations

import numpy as np

from ..state import ABSORBER_POS, ABSORBER_VEL, OMEGA, QUAT, SPEED_INTEGRAL, VEL, Z
from .absorber import absorber_energy, absorber_forces
from .bearing import bearing_forces, bearing_plane_offsets
from .hammer import hammer_force
from .magnetic_force import magnetic_force
from .motor import motor_torque
from .pivot import pivot_contact
from .rotor import body_point, gravity_and_preload, quaternion_matrix, rigid_body_rhs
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
        Element outputs (drive and loss torque, normal force, bearing force, pivot force, hammer force).
    """
    parts = [gravity_and_preload(params), unbalance_force(params, state), hammer_force(pulse, t, state),
             magnetic_force(params, state)]
    bearing_f, bearing_t, radial = bearing_forces(params, state)
    pivot_f, pivot_t, normal, slip = pivot_contact(params, state)
    motor_t, drive, loss, integral_rate = motor_torque(params, state, commanded_rate, normal, slip)
    absorber_f, absorber_t, absorber_rates = absorber_forces(params, state)
    force = bearing_f + pivot_f + absorber_f + sum(p[0] for p in parts)
    torque = bearing_t + pivot_t + motor_t + absorber_t + sum(p[1] for p in parts)
    derivative = rigid_body_rhs(state, force, torque, params)
    derivative[SPEED_INTEGRAL] = integral_rate
    derivative[ABSORBER_POS.start:ABSORBER_VEL.stop] = absorber_rates
    diagnostics = {
        "drive_torque": drive,
        "friction_torque": loss,
        "pivot_normal_force": normal,
        "bearing_force": bearing_f,
        "pivot_force": pivot_f,
        "hammer_force": float(np.linalg.norm(parts[2][0])),
        "radial": radial,
    }
    return derivative, diagnostics


def mechanical_energy(params, state):
    """Kinetic plus potential energy [J].

    Kinetic plus potential energy [J]: gravity and preload, bearing springs (k_c = 0), pivot penalty spring, the bias
    magnet (``absorber.absorber_energy``).

    Conserved by the model when c = 0, mu = 0, b_v = 0, pivot_damping = 0, no drive, no unbalance, no hammer.
    """
    inertia = np.array([params["It"], params["It"], params["Ip"]])
    omega = state[OMEGA]
    kinetic = 0.5 * params["m"] * float(state[VEL] @ state[VEL]) + 0.5 * float(omega @ (inertia * omega))
    potential = (params["m"] * params["g"] + params["Fa"]) * state[Z]
    for z_body in bearing_plane_offsets(params):
        position, _, _ = body_point(state, z_body)
        potential += 0.5 * params["k"] * float(position[:2] @ position[:2])
    axis = quaternion_matrix(state[QUAT])[:, 2]
    centre_z = state[Z] - (params["l3"] - params["r_f"]) * axis[2]
    penetration = params["r_f"] - centre_z
    if penetration > 0.0:
        potential += 0.5 * params["pivot_stiffness"] * penetration**2
    return kinetic + potential + absorber_energy(params, state)
