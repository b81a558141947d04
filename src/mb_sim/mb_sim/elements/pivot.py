"""Pivot: the spherical shaft end on the thrust plate Z = 0 (MODEL.md 4).

The shaft end is a sphere of radius ``r_f`` centred on the axis at ``-(l3 - r_f)`` from the CM; its lowest point
touches the plate.  Unilateral penalty contact: ``N = max(0, k_p d + c_p d')`` for penetration ``d > 0``,
``N = 0`` otherwise.  Friction acts on the horizontal velocity ``v_t`` of the material point at the contact,
including the part due to spin once the rotor tilts; ``v_reg`` (``friction_v_reg``, 1e-4 m/s by default) is the
velocity below which friction fades linearly to zero.  ``pivot_friction`` chooses the law:

- 0, Coulomb (the dissertation's eq. 19, the default): the full ``-mu N v_t / sqrt(|v_t|^2 + v_reg^2)`` laterally
  and, about the spin axis, the full pure-spin torque ``(2/3) mu N a_c`` (``motor.friction_torque``), both at once.
- 1, Contensou: the contact is a spinning circular patch of radius ``a_c`` under uniform pressure (the pressure
  that gives the ``(2/3) mu N a_c`` spin torque).  Each point of the patch slides with ``v_t + w x r``, and one
  integral of ``mu p`` times its sliding direction gives both the lateral force and the spin torque; they depend
  on the slip-to-spin ratio ``u = |v_t| / (|w| a_c)`` alone: ``F = -mu N f(u) v_t / |v_t|`` and
  ``M = (2/3) mu N a_c g(u)``.  Fast spin (``u`` small) leaves little lateral friction, ``f = u``: the pivot acts
  as a viscous damper ``mu N / (w a_c)`` (the Contensou effect); pure sliding (``w = 0``) gives Coulomb's law and
  pure spin (``v_t = 0``) the pure-spin torque exactly.

``f`` and ``g`` are Padé approximants of the patch integrals in the form of Zhuravlev (1998) and Kireenkov (2008):
rational functions of ``u`` with the exact limits of the integrals built in (``f = u`` and ``g = 1 - O(u^2)`` for
``u -> 0``; ``f = 1 - O(u^-2)`` and ``M = mu N a_c / (4 u)`` for ``u -> oo``), of order [5/5] for ``f`` and [5/6]
for ``g``, their free coefficients fitted here to the integrals over ``1e-4 <= u <= 1e4``.  Their largest error
against the integrals is 0.26 % for ``f`` and 0.31 % for ``g`` (tests/unit/test_pivot_friction.py checks 1 %
against ``scipy.integrate``); first-order approximants with the same limits, ``f = u / (u + 1)`` and
``g = 1 / (1 + 8 u / 3)``, are off by 41 % and 49 % near ``u = 1``.
"""

from __future__ import annotations

import math

import numpy as np

from ..params import pivot_load
from ..state import OMEGA, QUAT, VEL, WZ, Z
from .rotor import quaternion_matrix

# Padé approximants of the Contensou patch integrals (module docstring), coefficients highest power first:
# f = CONTENSOU_FORCE_NUM(t) / CONTENSOU_FORCE_DEN(t) in the spin-to-slip ratio t = 1/u (so that w = 0 is t = 0),
# g = CONTENSOU_TORQUE_NUM(u) / CONTENSOU_TORQUE_DEN(u) in the slip-to-spin ratio u.
CONTENSOU_FORCE_NUM = (1.0, -0.836799, 0.339428, -0.335425, 0.580344)
CONTENSOU_FORCE_DEN = (1.0, -0.820355, 0.334277, 0.0989141, -0.31019, 0.580344)
CONTENSOU_TORQUE_NUM = (0.918849, -1.43155, 0.681557, 0.8202, -1.71906, 1.0)
CONTENSOU_TORQUE_DEN = (8.0 / 3.0 * 0.918849, -3.92167, 2.73465, -1.60299, 1.69303, -1.71906, 1.0)


def polynomial(coefficients, x):
    """Value at ``x`` of the polynomial with ``coefficients``, highest power first (Horner)."""
    value = 0.0
    for coefficient in coefficients:
        value = value * x + coefficient
    return value


def contensou_force_factor(spin_to_slip):
    """Lateral friction of the spinning patch over the Coulomb force ``mu N``, at ``t = |w| a_c / |v_t|``."""
    return polynomial(CONTENSOU_FORCE_NUM, spin_to_slip) / polynomial(CONTENSOU_FORCE_DEN, spin_to_slip)


def contensou_torque_factor(slip_to_spin):
    """Spin friction torque of the sliding patch over the pure-spin torque ``(2/3) mu N a_c``, at ``u``."""
    return polynomial(CONTENSOU_TORQUE_NUM, slip_to_spin) / polynomial(CONTENSOU_TORQUE_DEN, slip_to_spin)


def lateral_friction_scale(params, slip, spin_rate):
    """Lateral friction per ``mu N`` and per unit of contact velocity [s/m]: ``F = -mu N scale v_t``.

    Parameters
    ----------
    params : dict
        Parameter values, or arrays of them over many scenarios (then ``slip`` and ``spin_rate`` are arrays too).
    slip : float
        Speed ``|v_t|`` of the contact point on the plate [m/s].
    spin_rate : float
        Spin rate of the rotor about its axis [rad/s].

    Returns
    -------
    float
        ``1 / sqrt(|v_t|^2 + v_reg^2)`` for Coulomb's law, times ``f`` at ``t = |w| a_c / sqrt(|v_t|^2 + v_reg^2)``
        for Contensou's (exactly Coulomb's at ``w = 0``).
    """
    slip_reg = np.sqrt(slip * slip + params["friction_v_reg"] ** 2)
    spin_to_slip = abs(spin_rate * params["a_c"]) / slip_reg
    return (1.0 + params["pivot_friction"] * (contensou_force_factor(spin_to_slip) - 1.0)) / slip_reg


def spin_friction_factor(params, slip, spin_rate):
    """Pivot spin friction torque over the pure-spin torque ``(2/3) mu N a_c``.

    1 for Coulomb's law; ``g`` at ``u = |v_t| / sqrt((w a_c)^2 + v_reg^2)`` for Contensou's (exactly 1 at
    ``v_t = 0``).
    """
    slip_to_spin = slip / math.sqrt((spin_rate * params["a_c"]) ** 2 + params["friction_v_reg"] ** 2)
    return 1.0 + params["pivot_friction"] * (contensou_torque_factor(slip_to_spin) - 1.0)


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
    slip : float
        Speed of the contact point on the plate [m/s] (0 off contact), for the spin friction torque.
    """
    rot = quaternion_matrix(state[QUAT])
    omega = rot @ state[OMEGA]
    centre_lever = rot @ np.array([0.0, 0.0, -(params["l3"] - params["r_f"])])
    centre_velocity = state[VEL] + np.cross(omega, centre_lever)
    centre_z = state[Z] + centre_lever[2]
    penetration = params["r_f"] - centre_z
    if penetration <= 0.0:
        return np.zeros(3), np.zeros(3), 0.0, 0.0
    normal = max(0.0, params["pivot_stiffness"] * penetration - params["pivot_damping"] * centre_velocity[2])
    contact_lever = centre_lever + np.array([0.0, 0.0, -params["r_f"]])
    contact_velocity = state[VEL] + np.cross(omega, contact_lever)
    slip = math.hypot(contact_velocity[0], contact_velocity[1])
    force = np.zeros(3)
    force[:2] = -params["mu"] * normal * lateral_friction_scale(params, slip, state[WZ]) * contact_velocity[:2]
    force[2] = normal
    return force, np.cross(contact_lever, force), normal, slip


def static_penetration(params):
    """Penetration of the pivot at rest in static equilibrium [m]: ``(m g + Fa - bias_force) / k_p``."""
    return pivot_load(params) / params["pivot_stiffness"]
