"""The pivot's Contensou law (pivot_friction = 1): the spinning patch's friction against its integral."""

import math

import numpy as np
import pytest
from scipy import integrate

from mb_sim import kernel
from mb_sim.elements.motor import friction_torque
from mb_sim.elements.pivot import (
    contensou_force_factor,
    contensou_torque_factor,
    lateral_friction_scale,
    pivot_contact,
    spin_friction_factor,
)
from mb_sim.elements.rotor import quaternion_from_tilt
from mb_sim.params import ParameterError, resolve_params
from mb_sim.state import NY, QUAT, VX, VY, WZ, Z
from mb_sim.steady import simulate


def patch_integrals(u):
    """Lateral force over mu N and spin torque over (2/3) mu N a of a unit patch under uniform pressure.

    Spin 1 about +z, slip ``u`` along +x: the point ``(x, y)`` slides with ``(u - y, x)``; the force on the body
    is ``-mu p`` times its direction.  With the instantaneous centre ``(0, u)`` inside the patch (``u <= 1``) the
    integral is taken in polar coordinates about it (the direction has no singularity there), else about the
    patch centre.
    """
    if u <= 1.0:
        def reach(theta):
            return -u * math.sin(theta) + math.sqrt(1.0 - (u * math.cos(theta)) ** 2)
        # about the centre: slip (-rho sin, rho cos) of length rho, lever (rho cos, u + rho sin)
        force = integrate.dblquad(lambda rho, th: -math.sin(th) * rho, 0.0, 2 * math.pi, 0.0, reach)[0]
        torque = integrate.dblquad(lambda rho, th: (rho + u * math.sin(th)) * rho, 0.0, 2 * math.pi, 0.0, reach)[0]
    else:
        def speed(r, phi):
            return math.sqrt(r * r - 2.0 * u * r * math.sin(phi) + u * u)
        force = integrate.dblquad(lambda r, ph: (u - r * math.sin(ph)) / speed(r, ph) * r, 0.0, 2 * math.pi, 0, 1)[0]
        torque = integrate.dblquad(lambda r, ph: (r * r - u * r * math.sin(ph)) / speed(r, ph) * r,
                                   0.0, 2 * math.pi, 0, 1)[0]
    return force / math.pi, torque / math.pi / (2.0 / 3.0)


@pytest.mark.parametrize("u", [1e-3, 0.05, 0.2, 0.5, 0.8, 1.0, 1.25, 2.0, 5.0, 30.0, 1e3])
def test_approximants_match_the_integral_over_the_patch_within_one_percent(u):
    force, torque = patch_integrals(u)
    assert contensou_force_factor(1.0 / u) == pytest.approx(force, rel=0.01)
    assert contensou_torque_factor(u) == pytest.approx(torque, rel=0.01)


def test_the_limits_are_pure_sliding_and_pure_spin():
    coulomb = resolve_params(overrides={"mu": 0.2})
    contensou = {**coulomb, "pivot_friction": 1.0}
    for slip in (1e-5, 1e-3, 0.3):
        # no spin: Coulomb's law, exactly; no slip: the pure-spin torque (2/3) mu N a_c, exactly
        assert lateral_friction_scale(contensou, slip, 0.0) == lateral_friction_scale(coulomb, slip, 0.0)
        assert spin_friction_factor(contensou, 0.0, 2 * math.pi * 60.5) == 1.0
    assert friction_torque(contensou, 380.0, 2.5) == friction_torque(coulomb, 380.0, 2.5)
    # fast spin: the lateral friction is the viscous mu N v / (w a_c) (Contensou), far below mu N
    slip, rate = 1e-3, 380.0
    viscous = slip / (rate * contensou["a_c"])
    assert lateral_friction_scale(contensou, slip, rate) * slip == pytest.approx(viscous, rel=0.01)
    assert lateral_friction_scale(coulomb, slip, rate) * slip == pytest.approx(1.0, rel=1e-2)
    # and the spin torque falls as mu N a_c / (4 u) once sliding dominates
    u = 40.0
    factor = spin_friction_factor(contensou, u * math.hypot(rate * contensou["a_c"], contensou["friction_v_reg"]),
                                  rate)
    assert factor * 2 / 3 == pytest.approx(1 / (4 * u), rel=0.01)


def test_only_the_two_laws_are_accepted():
    for value in (0.0, 1.0):
        assert resolve_params(overrides={"pivot_friction": value})["pivot_friction"] == value
    with pytest.raises(ParameterError, match="pivot_friction"):
        resolve_params(overrides={"pivot_friction": 0.5})


def test_the_kernel_applies_the_law_chosen():
    # the kernel's equality with the element functions for both laws is tests/unit/test_model_kernel.py; here the
    # law must change the pivot's lateral force and spin torque on a sliding, spinning contact
    state = np.zeros(NY)
    state[QUAT] = quaternion_from_tilt(1e-3, -2e-3, 0.3)
    state[Z] = resolve_params()["l3"] - 2e-6
    state[VX], state[VY], state[WZ] = 4e-3, -3e-3, 380.0
    accelerations, losses, lateral = [], [], []
    for law in (0.0, 1.0):
        params = resolve_params(overrides={"mu": 0.2, "pivot_friction": law})
        column = kernel.pack_params(params, 380.0)
        dy, diag = kernel.rhs_columns(0.0, state[:, None].copy(), column[:, None].copy())
        accelerations.append(dy[VX, 0] * params["m"])
        losses.append(diag[kernel.D_LOSS, 0])
        lateral.append(pivot_contact(params, state)[0][0])
    assert abs(lateral[1]) < 0.2 * abs(lateral[0])  # the spinning patch: the lateral friction mostly gone
    assert accelerations[1] - accelerations[0] == pytest.approx(lateral[1] - lateral[0], rel=1e-9)
    assert losses[1] < losses[0]  # and the spin torque a little lower


def test_the_two_laws_give_different_runout_with_a_larger_mu():
    # mu = 0.1 and the unbalance 5 mm above the CM: the full Coulomb force at the pivot more than doubles the RRO,
    # the spinning patch hardly resists the whirl (MODEL.md 4: tens of percent)
    rro = {}
    for law in (0.0, 1.0):
        params = resolve_params("wang2005", {"mu": 0.1, "l_e": 5e-3, "pivot_friction": law})
        rro[law] = simulate(params, duration_s=1.0).rro_m
    assert rro[1.0] < 0.5 * rro[0.0]
    frictionless = simulate(resolve_params("wang2005", {"mu": 0.0, "l_e": 5e-3}), duration_s=1.0).rro_m
    assert rro[1.0] == pytest.approx(frictionless, rel=0.25)
