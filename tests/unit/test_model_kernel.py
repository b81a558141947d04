"""The compiled kernel's right-hand side equals the sum of the element reference functions."""

import numpy as np
import pytest

from mb_sim import kernel
from mb_sim.elements.hammer import make_pulse
from mb_sim.elements.reference import reference_rhs
from mb_sim.elements.rotor import quaternion_from_tilt
from mb_sim.params import resolve_params
from mb_sim.state import ABSORBER_POS, ABSORBER_VEL, NY, QUAT, SPEED_INTEGRAL, SPIN_INTEGRAL, VEL, WX, WY, WZ, X, Y, Z


def random_state(rng, params):
    state = np.zeros(NY)
    state[[X, Y]] = rng.normal(0, 1e-4, 2)
    state[Z] = params["l3"] - rng.uniform(-1e-6, 5e-6)  # both in contact and lifted off
    state[VEL] = rng.normal(0, 1e-2, 3)
    state[QUAT] = quaternion_from_tilt(*rng.normal(0, 5e-3, 2), rng.uniform(0, 6.3))
    state[[WX, WY]] = rng.normal(0, 1.0, 2)
    state[WZ] = rng.uniform(-50, 500)
    state[SPIN_INTEGRAL] = rng.uniform(0, 100)
    state[SPEED_INTEGRAL] = rng.normal(0, 0.1)
    state[ABSORBER_POS] = rng.normal(0, 1e-4, 2)  # bias magnet position and velocity
    state[ABSORBER_VEL] = rng.normal(0, 1e-2, 2)
    return state


ABSORBER = {"absorber_mass": 0.038, "absorber_stiffness": 5700.0, "absorber_damping": 0.6,
            "absorber_coupling": 50.0, "absorber_height": 7e-3, "bias_force": 0.539}


@pytest.mark.parametrize("seed", range(6))
def test_kernel_rhs_equals_reference_elements(seed):
    rng = np.random.default_rng(seed)
    # seeds 3-5 with the bias-magnet absorber and its pull, seeds 0-2 without (its states then stay idle); the
    # Contensou pivot (pivot_friction 1) on seeds 1, 2 and 5
    params = resolve_params(overrides={"k_c": 50.0, "l_e": 2e-3, "unbalance_phase": 0.7, "U": 1e-5,
                                       "mu": 0.05, "pivot_friction": float(seed in (1, 2, 5)),
                                       "speed_kp": 1.0 if seed % 2 else 1e-3, "rolling_torque": 3e-6 * (seed % 2),
                                       **(ABSORBER if seed >= 3 else {})})
    pulse = make_pulse(peak_force_n=0.8, duration_s=2e-3, start_s=0.0, z_body_m=4e-3, direction=(0.6, -0.8))
    commanded = 2 * np.pi * 60.5
    t = 0.7e-3
    states = [random_state(rng, params) for _ in range(4)]
    y = np.array(states).T.copy()
    column = kernel.pack_params(params, commanded, pulse)
    dy, diag = kernel.rhs_columns(t, y, np.repeat(column[:, None], len(states), axis=1))
    for s, state in enumerate(states):
        expected, parts = reference_rhs(t, state, params, commanded, pulse)
        np.testing.assert_allclose(dy[:, s], expected, rtol=1e-9, atol=1e-9 * float(np.max(np.abs(expected))))
        np.testing.assert_allclose(diag[kernel.D_NORMAL, s], parts["pivot_normal_force"], rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(diag[kernel.D_DRIVE, s], parts["drive_torque"], rtol=1e-12, atol=1e-18)
        np.testing.assert_allclose(diag[kernel.D_LOSS, s], parts["friction_torque"], rtol=1e-12, atol=1e-18)
        np.testing.assert_allclose(diag[[kernel.D_BFX, kernel.D_BFY], s], parts["bearing_force"][:2], rtol=1e-12)
        np.testing.assert_allclose(diag[[kernel.D_PFX, kernel.D_PFY], s], parts["pivot_force"][:2], rtol=1e-12,
                                   atol=1e-12 * float(np.max(np.abs(parts["pivot_force"][:2])) + 1e-30))


@pytest.mark.parametrize("seed", range(3))
def test_kernel_rhs_with_the_rub_and_asymmetric_bearings_equals_reference_elements(seed):
    # touchdown 1 with a clearance inside the random states' reach: planes in contact and out of it, both bearing
    # planes asymmetric; seed 2 with the absorber and the Contensou pivot
    rng = np.random.default_rng(100 + seed)
    params = resolve_params(overrides={"touchdown": 1.0, "clearance": 9e-5, "rub_damping": 80.0, "mu_rub": 0.3,
                                       "k_asym_up": 0.25, "k_asym_low": 0.6, "k_c": 30.0, "U": 1e-5,
                                       "pivot_friction": float(seed == 2), **(ABSORBER if seed == 2 else {})})
    commanded = 2 * np.pi * 60.5
    states = [random_state(rng, params) for _ in range(12)]
    y = np.array(states).T.copy()
    column = kernel.pack_params(params, commanded)
    dy, diag = kernel.rhs_columns(0.0, y, np.repeat(column[:, None], len(states), axis=1))
    touching = [0, 0]
    for s, state in enumerate(states):
        expected, parts = reference_rhs(0.0, state, params, commanded)
        touching = [t + (n > 0) for t, n in zip(touching, parts["rub_normal_force"])]
        np.testing.assert_allclose(dy[:, s], expected, rtol=1e-9, atol=1e-9 * float(np.max(np.abs(expected))))
        np.testing.assert_allclose(diag[kernel.D_RUB, s], sum(parts["rub_normal_force"]), rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(diag[[kernel.D_BFX, kernel.D_BFY], s], parts["bearing_force"][:2], rtol=1e-12)
        np.testing.assert_allclose(diag[kernel.D_LOSS, s], parts["friction_torque"], rtol=1e-11, atol=1e-18)
    # the states cover both planes in contact and out of it
    assert all(0 < t < len(states) for t in touching), touching
