"""Radial passive magnetic bearings: two planes on the axis at ``+l_up`` and ``-l_low`` from the CM.

Each plane pushes on the rotor horizontally with ``F = -K_b p_xy - c v_xy``, ``K_b = [[k, k_c], [-k_c, k_y]]``,
where ``p_xy`` and ``v_xy`` are the inertial horizontal position and velocity of that body point (MODEL.md 3).
``k_y = k (1 - a)`` with the plane's stiffness asymmetry ``a`` (``k_asym_up``, ``k_asym_low``; 0 for a healthy,
isotropic bearing): a demagnetised or cracked ring is weaker along one direction of the stator, here its Y axis
(the rotor being axisymmetric, another direction only turns the response with it).
"""

from __future__ import annotations

import numpy as np

from .rotor import body_point


def bearing_plane_offsets(params):
    """Axial body positions of the upper and lower bearing planes [m]."""
    return params["l_up"], -params["l_low"]


def bearing_asymmetries(params):
    """Stiffness asymmetry ``a`` of the upper and lower bearing planes (``k_y = k (1 - a)``) [-]."""
    return params["k_asym_up"], params["k_asym_low"]


def plane_stiffness(params, asymmetry):
    """Stiffness matrix ``[[k, k_c], [-k_c, k (1 - asymmetry)]]`` of one bearing plane [N/m]."""
    k, k_c = params["k"], params["k_c"]
    return np.array([[k, k_c], [-k_c, k * (1.0 - asymmetry)]])


def bearing_forces(params, state):
    """Force and torque of both bearing planes on the rotor.

    Returns
    -------
    force : ndarray (3,)
        Total inertial force on the rotor [N] (the base feels minus it).
    torque : ndarray (3,)
        Total torque about the CM, inertial frame [N m].
    radial : tuple of float
        Radial displacement of the upper and lower bearing points from the bearing axis [m].
    """
    c = params["c"]
    force = np.zeros(3)
    torque = np.zeros(3)
    radial = []
    for z_body, asymmetry in zip(bearing_plane_offsets(params), bearing_asymmetries(params)):
        position, velocity, lever = body_point(state, z_body)
        plane_force = np.zeros(3)
        plane_force[:2] = -plane_stiffness(params, asymmetry) @ position[:2] - c * velocity[:2]
        force += plane_force
        torque += np.cross(lever, plane_force)
        radial.append(float(np.hypot(position[0], position[1])))
    return force, torque, tuple(radial)
