"""Pivot: the spherical shaft end on the thrust plate Z = 0 (MODEL.md 4).

The shaft end is a sphere of radius ``r_f`` centred on the axis at ``-(l3 - r_f)`` from the CM; its lowest point
touches the plate.  Unilateral penalty contact: ``N = max(0, k_p d + c_p d')`` for penetration ``d > 0``,
``N = 0`` otherwise.  Coulomb friction ``-mu N v_t / sqrt(|v_t|^2 + v_reg^2)`` acts on the horizontal velocity
``v_t`` of the material point at the contact, including the part due to spin once the rotor tilts; ``v_reg``
(``friction_v_reg``, 1e-4 m/s by default) is the velocity below which friction fades linearly to zero.
"""

from __future__ import annotations

import math

import numpy as np

from ..params import pivot_load
from ..state import OMEGA, QUAT, VEL, Z
from .rotor import quaternion_matrix


def regularised_direction(velocity, v_reg):
    """``velocity / sqrt(|velocity|^2 + v_reg^2)``: the Coulomb sign, smooth through zero."""
    return velocity / math.sqrt(float(velocity @ velocity) + v_reg * v_reg)


def pivot_contact(params, state):
    """Contact force and torque of the thrust plate on the rotor.

    Returns
    -------
    force : ndarray (3,)
        Inertial force on the rotor [N] (normal plus friction).
    torque : ndarray (3,)
        Torque about the CM, inertial frame [N m].
    normal : float
        Normal force N >= 0 [N].
    """
    rot = quaternion_matrix(state[QUAT])
    omega = rot @ state[OMEGA]
    centre_lever = rot @ np.array([0.0, 0.0, -(params["l3"] - params["r_f"])])
    centre_velocity = state[VEL] + np.cross(omega, centre_lever)
    centre_z = state[Z] + centre_lever[2]
    penetration = params["r_f"] - centre_z
    if penetration <= 0.0:
        return np.zeros(3), np.zeros(3), 0.0
    normal = max(0.0, params["pivot_stiffness"] * penetration - params["pivot_damping"] * centre_velocity[2])
    contact_lever = centre_lever + np.array([0.0, 0.0, -params["r_f"]])
    contact_velocity = state[VEL] + np.cross(omega, contact_lever)
    force = np.zeros(3)
    force[:2] = -params["mu"] * normal * regularised_direction(contact_velocity[:2], params["friction_v_reg"])
    force[2] = normal
    return force, np.cross(contact_lever, force), normal


def static_penetration(params):
    """Penetration of the pivot at rest in static equilibrium [m]: ``(m g + Fa - bias_force) / k_p``."""
    return pivot_load(params) / params["pivot_stiffness"]
