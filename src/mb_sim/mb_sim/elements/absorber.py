"""Bias magnet above the shaft top (Chapter 4): a tuned vibration absorber and an upward axial pull.

The magnet (mass ``absorber_mass``) sits on the axis above the shaft on an xy-table mount of radial stiffness
``absorber_stiffness`` and damping ``absorber_damping`` to the base.  The magnetic coupling between it and the
rotor's shaft-top point (body point on the axis ``absorber_height`` above the CM) is a radial spring
``absorber_coupling`` acting on their relative horizontal position, both ways.  The magnet also pulls the shaft
top up with ``bias_force`` (vertical), which lowers the pivot load to ``m g + Fa - bias_force``.

Magnet, with ``a = (X_a, Y_a)`` and ``p`` the horizontal position of the shaft-top point::

    absorber_mass a'' = -absorber_stiffness a - absorber_damping a' - absorber_coupling (a - p)

and the rotor feels ``absorber_coupling (a - p)`` horizontally plus ``bias_force`` upward at the shaft top.
With ``absorber_mass = 0`` there is no absorber: the magnet states stay at rest and no coupling acts (the bias
force still does).  Tuned when ``sqrt((absorber_stiffness + absorber_coupling) / absorber_mass)`` equals the
running speed: the magnet's impedance vanishes and it holds the shaft top still.
"""

from __future__ import annotations

import math

import numpy as np

from ..params import absorber_active
from ..state import ABSORBER_POS, ABSORBER_VEL
from .rotor import body_point


def absorber_natural_frequency_hz(params) -> float:
    """Natural frequency of the magnet with the shaft top held still, ``sqrt((k_a + k_ab) / m_a) / 2 pi`` [Hz]."""
    if not absorber_active(params):
        return 0.0
    return math.sqrt((params["absorber_stiffness"] + params["absorber_coupling"]) / params["absorber_mass"]) \
        / (2.0 * math.pi)


def absorber_forces(params, state):
    """Force and torque of the bias magnet on the rotor and the rates of the magnet's states.

    Returns
    -------
    force : ndarray (3,)
        Inertial force on the rotor [N]: the radial coupling and the upward bias force at the shaft top.
    torque : ndarray (3,)
        Torque about the CM, inertial frame [N m].
    rates : ndarray (4,)
        Derivative of the magnet states (X_a, Y_a, X_a', Y_a') (zeros without an absorber).
    """
    top, _, lever = body_point(state, params["absorber_height"])
    force = np.array([0.0, 0.0, params["bias_force"]])
    rates = np.zeros(4)
    if absorber_active(params):
        position = state[ABSORBER_POS]
        velocity = state[ABSORBER_VEL]
        coupling = params["absorber_coupling"] * (position - top[:2])
        force[:2] = coupling
        rates[:2] = velocity
        rates[2:] = (-params["absorber_stiffness"] * position - params["absorber_damping"] * velocity
                     - coupling) / params["absorber_mass"]
    return force, np.cross(lever, force), rates


def absorber_energy(params, state):
    """Kinetic and potential energy of the magnet and its springs, and the bias force's potential [J]."""
    top, _, _ = body_point(state, params["absorber_height"])
    energy = -params["bias_force"] * top[2]
    if absorber_active(params):
        position = state[ABSORBER_POS]
        velocity = state[ABSORBER_VEL]
        relative = position - top[:2]
        energy += 0.5 * params["absorber_mass"] * float(velocity @ velocity) \
            + 0.5 * params["absorber_stiffness"] * float(position @ position) \
            + 0.5 * params["absorber_coupling"] * float(relative @ relative)
    return energy
