"""The hand-derived linear model against the nonlinear kernel (numerical Jacobian), against eqs. 44-45 of
Chapter 3, against the pinned-pivot formula, and the critical-speed definition."""

import math

import numpy as np
import pytest

from mb_sim import kernel
from mb_sim.elements.rotor import quaternion_from_tilt, quaternion_matrix
from mb_sim.linear import campbell, critical_speeds, linear_matrices, modal, state_matrix
from mb_sim.params import resolve_params
from mb_sim.simulation import initial_state
from mb_sim.state import ABSORBER_POS, ABSORBER_VEL, OMEGA, QUAT, VX, VY, WX, WY, X, Y


def nonlinear_rate(params, speed_hz, z):
    """[q', q''] of the kernel for q = [X, Y, tilt_x, tilt_y] (and [X_a, Y_a] of the bias magnet when z has 12
    entries) near the upright state spinning at speed_hz."""
    start = "spinning" if speed_hz > 0 else "rest"
    state, rate = initial_state({**params, "speed_hz": speed_hz}, start)
    omega = 2 * math.pi * speed_hz
    n = len(z) // 2
    (x, y, tilt_x, tilt_y), (vx, vy, rate_x, rate_y) = z[:4], z[n:n + 4]
    state[X], state[Y], state[VX], state[VY] = x, y, vx, vy
    state[QUAT] = quaternion_from_tilt(tilt_x, tilt_y, 0.0)
    state[WX], state[WY] = rate_x, rate_y  # body rates at spin angle 0, to first order
    if n > 4:
        state[ABSORBER_POS], state[ABSORBER_VEL] = z[4:n], z[n + 4:]
    column = kernel.pack_params({**params, "speed_hz": speed_hz}, rate)
    dy, _ = kernel.rhs_columns(0.0, state.reshape(-1, 1).copy(), column.reshape(-1, 1))
    angular = quaternion_matrix(state[QUAT]) @ dy[OMEGA, 0]  # inertial angular acceleration
    return np.concatenate([[vx, vy, rate_x, rate_y], z[n + 4:], [dy[VX, 0], dy[VY, 0], angular[0] - omega * rate_y,
                           angular[1] + omega * rate_x], dy[ABSORBER_VEL, 0][:n - 4]])


@pytest.mark.parametrize("speed_hz, k_c, asymmetry", [(0.0, 0.0, 0.0), (60.5, 0.0, 0.0), (100.0, 120.0, 0.0),
                                                      (60.5, 30.0, 0.4)])
def test_state_matrix_equals_numerical_jacobian_of_the_kernel(speed_hz, k_c, asymmetry):
    # asymmetry: the upper bearing plane that much weaker along Y, the lower one half as much
    params = resolve_params(overrides={"mu": 0.0, "U": 0.0, "k_c": k_c, "k_asym_up": asymmetry,
                                       "k_asym_low": asymmetry / 2})
    steps = np.array([1e-7, 1e-7, 1e-6, 1e-6, 1e-5, 1e-5, 1e-4, 1e-4])
    jacobian = np.column_stack([
        (nonlinear_rate(params, speed_hz, h * e) - nonlinear_rate(params, speed_hz, -h * e)) / (2 * h)
        for h, e in zip(steps, np.eye(8))])
    expected = state_matrix(params, speed_hz, "sliding")
    scale = np.abs(expected).max(axis=1, keepdims=True)
    np.testing.assert_allclose(jacobian / scale, expected / scale, atol=1e-6)


@pytest.mark.parametrize("speed_hz", [0.0, 62.0])
def test_state_matrix_with_the_bias_magnet_absorber_equals_numerical_jacobian(speed_hz):
    params = resolve_params(overrides={"mu": 0.0, "U": 0.0, "absorber_mass": 0.038, "absorber_stiffness": 5700.0,
                                       "absorber_damping": 0.6, "absorber_coupling": 50.0, "absorber_height": 7e-3,
                                       "bias_force": 0.539})
    steps = np.array([1e-7, 1e-7, 1e-6, 1e-6, 1e-7, 1e-7, 1e-5, 1e-5, 1e-4, 1e-4, 1e-5, 1e-5])
    jacobian = np.column_stack([
        (nonlinear_rate(params, speed_hz, h * e) - nonlinear_rate(params, speed_hz, -h * e)) / (2 * h)
        for h, e in zip(steps, np.eye(12))])
    expected = state_matrix(params, speed_hz, "sliding")
    assert expected.shape == (12, 12)
    scale = np.abs(expected).max(axis=1, keepdims=True)
    np.testing.assert_allclose(jacobian / scale, expected / scale, atol=1e-6)


def test_without_pivot_load_the_model_is_eqs_44_45():
    # eqs. 44-45 (Chapter 3) with the damper preset; g = Fa = 0 removes the pivot load the equations leave out
    params = resolve_params("wang2005_damper", {"g": 0.0, "Fa": 0.0})
    k, c, l1, l2, m, j = 1288.0, 0.2, 7.85e-3, 3.65e-3, 0.071, params["It"]
    mass = np.diag([m, j])
    stiffness = np.array([[2 * k, k * l2 - k * l1], [k * l2 - k * l1, k * l2**2 + k * l1**2]])
    damping = np.array([[2 * c, c * l2 - c * l1], [c * l2 - c * l1, c * l1**2 + c * l2**2]])
    a = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(mass, stiffness), -np.linalg.solve(mass, damping)]])
    expected = sorted(v for v in np.linalg.eigvals(a) if v.imag > 0)
    modes = modal(params, speed_hz=0.0).modes[::2]  # X-plane and Y-plane pairs are equal at rest
    np.testing.assert_allclose([m.eigenvalue for m in modes], sorted(expected, key=lambda v: v.imag), rtol=1e-9)
    # MODEL.md: these equations give zeta near 0.015 (the dissertation prints 0.1170)
    assert modes[1].zeta == pytest.approx(0.015, abs=1e-3)


def test_stuck_pivot_is_the_rocking_pendulum():
    params = resolve_params(overrides={"c": 0.0})
    l3, k, normal = params["l3"], params["k"], params["m"] * params["g"] + params["Fa"]
    stiffness = k * ((l3 + params["l_up"]) ** 2 + (l3 - params["l_low"]) ** 2) - normal * (l3 - params["r_f"])
    inertia = params["It"] + params["m"] * l3**2
    modes = modal(params, speed_hz=0.0, pivot="stuck").modes
    np.testing.assert_allclose(modes[0].frequency_hz, math.sqrt(stiffness / inertia) / (2 * math.pi), rtol=1e-10)
    assert [m.whirl for m in modes] == ["none", "none"]


def test_sliding_modes_at_rest_match_model_md_and_whirl_splits_with_speed():
    params = resolve_params()
    frequencies = [m.frequency_hz for m in modal(params, speed_hz=0.0).modes]
    np.testing.assert_allclose(frequencies[::2], [6.7, 23.8], rtol=0.01)  # MODEL.md: "near 6.7 / 23.8 Hz"
    spinning = modal(params, speed_hz=60.5).modes
    assert {m.whirl for m in spinning} == {"forward", "backward"}
    # the forward conical mode rises above the running speed (Ip > It)
    assert max(m.frequency_hz for m in spinning if m.whirl == "forward") > 60.5


def test_critical_speed_is_where_a_forward_whirl_meets_1x():
    params = resolve_params()
    speeds = critical_speeds(params)
    assert speeds, "expected a forward critical speed"
    for speed in speeds:
        frequencies, whirl = modal_at(params, speed)
        assert min(abs(f - speed) for f, w in zip(frequencies, whirl) if w == "forward") < 1e-6
    diagram = campbell(params, np.linspace(0, 100, 11))
    assert diagram.frequencies_hz.shape == (11, 4) and diagram.critical_speeds_hz == speeds


def modal_at(params, speed):
    modes = modal(params, speed_hz=speed).modes
    return [m.frequency_hz for m in modes], [m.whirl for m in modes]


def test_linear_matrices_are_symmetric_where_physics_says():
    params = resolve_params()
    mass, damping, stiffness = linear_matrices(params, 0.0)
    np.testing.assert_allclose(stiffness, stiffness.T)
    np.testing.assert_allclose(damping, damping.T)
    _, gyro_damping, _ = linear_matrices(params, 50.0)
    skew = gyro_damping - damping
    np.testing.assert_allclose(skew, -skew.T)
