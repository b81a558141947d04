"""Readable right-hand side: the sum of the element reference functions (what the compiled kernel must equal)."""

from __future__ import annotations

import numpy as np

from ..state import ABSORBER_POS, ABSORBER_VEL, OMEGA, QUAT, SPEED_INTEGRAL, VEL, Z
from .absorber import absorber_energy, absorber_forces
from .bearing import bearing_asymmetries, bearing_forces, bearing_plane_offsets
from .hammer import hammer_force
from .magnetic_force import magnetic_force
from .motor import motor_torque
from .pivot import pivot_contact
from .rotor import body_point, gravity_and_preload, quaternion_matrix, rigid_body_rhs
from .rub import rub_forces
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
        Element outputs (drive and loss torque, normal force, bearing force, pivot force, hammer force, rub
        normal forces). The bearing force is that of the bearing planes' stators with their rub (the force of the
        rings on the rotor); the loss torque about the spin axis includes the rub's.
    """
    parts = [gravity_and_preload(params), unbalance_force(params, state), hammer_force(pulse, t, state),
             magnetic_force(params, state)]
    bearing_f, bearing_t, radial = bearing_forces(params, state)
    pivot_f, pivot_t, normal, slip = pivot_contact(params, state)
    motor_t, drive, loss, integral_rate = motor_torque(params, state, commanded_rate, normal, slip)
    absorber_f, absorber_t, absorber_rates = absorber_forces(params, state)
    rub_f, rub_t, rub_normals, rub_spin = rub_forces(params, state)
    force = bearing_f + rub_f + pivot_f + absorber_f + sum(p[0] for p in parts)
    torque = bearing_t + rub_t + pivot_t + motor_t + absorber_t + sum(p[1] for p in parts)
    derivative = rigid_body_rhs(state, force, torque, params)
    derivative[SPEED_INTEGRAL] = integral_rate
    derivative[ABSORBER_POS.start:ABSORBER_VEL.stop] = absorber_rates
    diagnostics = {
        "drive_torque": drive,
        "friction_torque": loss - rub_spin,
        "pivot_normal_force": normal,
        "bearing_force": bearing_f + rub_f,
        "rub_normal_force": rub_normals,
        "pivot_force": pivot_f,
        "hammer_force": float(np.linalg.norm(parts[2][0])),
        "radial": radial,
    }
    return derivative, diagnostics


def mechanical_energy(params, state):
    """Kinetic plus potential energy [J].

    Kinetic plus potential energy [J]: gravity and preload, bearing springs (k_c = 0; with their asymmetry), pivot
    penalty spring, the bias magnet (``absorber.absorber_energy``), the rub's penalty spring (``touchdown = 1``).

    Conserved by the model when c = 0, mu = 0, b_v = 0, pivot_damping = 0, no drive, no unbalance, no hammer (and
    with the rub, rub_damping = 0 and mu_rub = 0).
    """
    inertia = np.array([params["It"], params["It"], params["Ip"]])
    omega = state[OMEGA]
    kinetic = 0.5 * params["m"] * float(state[VEL] @ state[VEL]) + 0.5 * float(omega @ (inertia * omega))
    potential = (params["m"] * params["g"] + params["Fa"]) * state[Z]
    for z_body, asymmetry in zip(bearing_plane_offsets(params), bearing_asymmetries(params)):
        position, _, _ = body_point(state, z_body)
        potential += 0.5 * params["k"] * (position[0] ** 2 + (1.0 - asymmetry) * position[1] ** 2)
        past = float(np.hypot(position[0], position[1])) - params["clearance"]
        if params["touchdown"] != 0.0 and past > 0.0:
            potential += 0.5 * params["rub_stiffness"] * past**2
    axis = quaternion_matrix(state[QUAT])[:, 2]
    centre_z = state[Z] - (params["l3"] - params["r_f"]) * axis[2]
    penetration = params["r_f"] - centre_z
    if penetration > 0.0:
        potential += 0.5 * params["pivot_stiffness"] * penetration**2
    return kinetic + potential + absorber_energy(params, state)
