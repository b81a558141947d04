"""Rigid rotor: attitude kinematics and the Newton-Euler equations.

The attitude is a unit quaternion ``q = (w, x, y, z)`` rotating body vectors into the inertial frame, so the
equations are non-singular at the upright operating point (the dissertation's Euler set of eq. 14 is singular
there).  The body angular velocity obeys Euler's equations with the full gyroscopic term ``omega x (I omega)``;
nothing is linearised in the tilt.

The state layout is that of ``mb_sim.state``.
"""

from __future__ import annotations

import math

import numpy as np

from ..state import NY, OMEGA, POS, QUAT, SPIN_INTEGRAL, VEL


def quaternion_matrix(q):
    """Rotation matrix (body to inertial) of the quaternion ``q = (w, x, y, z)``, normalised first."""
    w, x, y, z = np.asarray(q, dtype=float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_from_tilt(tilt_x, tilt_y, spin=0.0):
    """Quaternion of the attitude ``Rx(tilt_x) Ry(tilt_y) Rz(spin)`` (small-angle tilts about X and Y)."""

    def axis_quat(axis, angle):
        q = np.zeros(4)
        q[0] = math.cos(angle / 2)
        q[1 + axis] = math.sin(angle / 2)
        return q

    return quaternion_product(quaternion_product(axis_quat(0, tilt_x), axis_quat(1, tilt_y)), axis_quat(2, spin))


def quaternion_product(a, b):
    """Hamilton product ``a b`` of two quaternions (w, x, y, z)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def tilt_angles(q):
    """Tilt of the rotor axis as two angles (about inertial X, about inertial Y) [rad]."""
    axis = quaternion_matrix(q)[:, 2]
    return math.atan2(-axis[1], axis[2]), math.atan2(axis[0], axis[2])


def twist_angle(q, near):
    """Spin angle: the twist of ``q`` about the body z axis (swing-twist split), unwrapped next to ``near``."""
    w, _, _, z = q
    twist = 2.0 * math.atan2(z, w)
    return twist + 2.0 * math.pi * round((near - twist) / (2.0 * math.pi))


def body_point(state, z_body):
    """Inertial position and velocity of the body point on the axis at ``z_body`` above the CM.

    Returns
    -------
    position, velocity, lever : ndarray (3,)
        Lever is the inertial vector from the CM to the point.
    """
    rot = quaternion_matrix(state[QUAT])
    lever = rot @ np.array([0.0, 0.0, z_body])
    omega_inertial = rot @ state[OMEGA]
    return state[POS] + lever, state[VEL] + np.cross(omega_inertial, lever), lever


def gravity_and_preload(params):
    """Weight and axial preload at the CM: ``-(m g + Fa) Z``; no torque about the CM."""
    return np.array([0.0, 0.0, -(params["m"] * params["g"] + params["Fa"])]), np.zeros(3)


def rigid_body_rhs(state, force_inertial, torque_inertial, params):
    """Time derivative of the rigid-body part of the state (position to spin integral).

    Parameters
    ----------
    state : ndarray (NY,)
    force_inertial : ndarray (3,)
        Total force on the rotor, inertial frame [N].
    torque_inertial : ndarray (3,)
        Total torque about the CM, inertial frame [N m].
    params : dict

    Returns
    -------
    ndarray (NY,)
        Derivative; the speed-loop integral and the absorber entries are left 0 for the motor and the absorber
        to fill.
    """
    derivative = np.zeros(NY)
    derivative[POS] = state[VEL]
    derivative[VEL] = force_inertial / params["m"]
    q = state[QUAT]
    w = state[OMEGA]
    derivative[QUAT] = 0.5 * quaternion_product(q, np.array([0.0, w[0], w[1], w[2]]))
    inertia = np.array([params["It"], params["It"], params["Ip"]])
    torque_body = quaternion_matrix(q).T @ torque_inertial
    derivative[OMEGA] = (torque_body - np.cross(w, inertia * w)) / inertia
    derivative[SPIN_INTEGRAL] = w[2]
    return derivative
