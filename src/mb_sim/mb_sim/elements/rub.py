"""Rub at the touchdown rings: what a bearing point past the clearance feels with ``touchdown = 1`` (MODEL.md 7).

With ``touchdown = 0`` (the default) the run stops at the clearance (``clearance.check_clearance``) and this
element gives nothing. With ``touchdown = 1`` the rotor goes on: where the horizontal radial displacement ``r`` of
a bearing point (the point on the axis at ``+l_up`` or ``-l_low``, as the touchdown check measures it) exceeds the
clearance, the stationary ring pushes back along ``-n`` (``n`` the radial unit vector of that point) with the
penalty normal force

    ``N = max(0, rub_stiffness (r - clearance) + rub_damping r')``,

and Coulomb friction ``mu_rub N`` acts along the tangent ``t = Z x n`` against the sliding velocity of the rotor's
surface on the ring at the contact, ``v_s = t . v_p + rub_radius Omega_Z``: the whirl's tangential velocity ``t .
v_p`` of the bearing point plus the spin's surface speed at the ring radius (``Omega_Z`` the spin's component
along the stator axis), regularised as the pivot's, ``F_t = -mu_rub N v_s / sqrt(v_s^2 + friction_v_reg^2)``.

The force acts at the contact, ``rub_radius`` out from the axis along ``n``: the normal force passes through the
axis, the friction gives the spin a retarding torque ``mu_rub N rub_radius`` (the speed loop supplies it, or the
rotor slows) and, on a forward whirl, a tangential force against it, which drives backward whirl. The axial
component of the sliding (axial motion and tilt rates at the contact) is left out.
"""

from __future__ import annotations

import math

import numpy as np

from ..state import OMEGA, QUAT
from .bearing import bearing_plane_offsets
from .rotor import body_point, quaternion_matrix


def rub_forces(params, state):
    """Force and torque of the rub of both bearing planes on the rotor.

    Returns
    -------
    force : ndarray (3,)
        Total inertial force on the rotor [N] (the stator rings, on the base, feel minus it).
    torque : ndarray (3,)
        Total torque about the CM, inertial frame [N m].
    normals : tuple of float
        Normal force of the upper and lower plane's contact [N] (0 off contact and with ``touchdown = 0``).
    spin_torque : float
        Component of ``torque`` along the rotor axis [N m] (negative: it retards a positive spin).
    """
    on = params["touchdown"]
    gap, radius = params["clearance"], params["rub_radius"]
    rot = quaternion_matrix(state[QUAT])
    axis = rot[:, 2]
    spin_z = float((rot @ state[OMEGA])[2])
    force = np.zeros(3)
    torque = np.zeros(3)
    normals = []
    for z_body in bearing_plane_offsets(params):
        position, velocity, lever = body_point(state, z_body)
        r = math.hypot(position[0], position[1])
        n = position[:2] / max(r, gap)  # the unit radial direction wherever the contact can act (r > gap)
        t = np.array([-n[1], n[0]])
        pressed = max(0.0, params["rub_stiffness"] * (r - gap) + params["rub_damping"] * float(n @ velocity[:2]))
        normal = on * pressed if r > gap else 0.0
        slip = float(t @ velocity[:2]) + radius * spin_z
        friction = -params["mu_rub"] * normal * slip / math.sqrt(slip * slip + params["friction_v_reg"] ** 2)
        plane_force = np.zeros(3)
        plane_force[:2] = -normal * n + friction * t
        contact = lever + radius * np.array([n[0], n[1], 0.0])
        force += plane_force
        torque += np.cross(contact, plane_force)
        normals.append(normal)
    return force, torque, tuple(normals), float(axis @ torque)
