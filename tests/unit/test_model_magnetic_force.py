"""Unbalanced magnetic force of the motor: kernel against its reference element, 2X runout against the linear model."""

import math

import numpy as np
import pytest

from mb_rig_common.quantities import order_fit
from mb_sim import kernel
from mb_sim.elements.magnetic_force import magnetic_force
from mb_sim.elements.reference import reference_rhs
from mb_sim.elements.rotor import quaternion_from_tilt
from mb_sim.linear import harmonic_response, rotating_force_amplitude
from mb_sim.params import resolve_params
from mb_sim.simulation import RotorSimulation
from mb_sim.state import NY, QUAT, WZ, X, Y, Z
from mb_sim.steady import simulate

UMF = {"umf_2x": 0.01, "umf_3x": 0.004, "umf_2x_phase": 0.4, "umf_3x_phase": -1.2, "l_umf": 2e-3,
       "axial_6x": 0.05, "axial_12x": 0.02, "axial_6x_phase": 0.3, "axial_12x_phase": 2.0}


@pytest.mark.parametrize("seed", range(4))
def test_kernel_magnetic_force_equals_the_reference_element(seed):
    rng = np.random.default_rng(seed)
    params = resolve_params(overrides={**UMF, "U": 0.0, "mu": 0.0})
    state = np.zeros(NY)
    state[[X, Y]] = rng.normal(0, 1e-4, 2)
    state[Z] = params["l3"] + 1e-3  # lifted off the pivot: only gravity, preload, bearings and the magnetic force
    state[QUAT] = quaternion_from_tilt(*rng.normal(0, 5e-3, 2), rng.uniform(0, 6.3))
    state[WZ] = rng.uniform(0, 400)
    column = kernel.pack_params(params, 0.0)
    dy, _ = kernel.rhs_columns(0.0, state.reshape(NY, 1).copy(), column.reshape(-1, 1))
    expected, _ = reference_rhs(0.0, state, params, 0.0)
    np.testing.assert_allclose(dy[:, 0], expected, rtol=1e-9, atol=1e-9 * float(np.max(np.abs(expected))))
    # and the element itself: the axial ripple moves the vertical acceleration by its own amount
    force, _ = magnetic_force(params, state)
    off = magnetic_force(resolve_params(), state)[0]
    assert np.all(off == 0.0) and abs(force[2]) <= UMF["axial_6x"] + UMF["axial_12x"]



def harmonic_amplitudes(theta, signal, orders):
    """0-pk amplitude of each order of ``signal`` by the rig's order fit, keyed by order."""
    return dict(zip(orders, order_fit(theta, signal, orders).amplitudes))

def test_2x_runout_matches_the_linear_response_to_a_2x_rotating_force():
    # mu = 0: the pivot friction would mix the orders.  From "steady" (1X and 2X responses in place) the window
    # 1-3 s is past the forward-mode transients (zeta 0.05-0.09 at 23 Hz: e^-13) in any case.
    params = resolve_params(overrides={"mu": 0.0, "umf_2x": 0.05, "umf_2x_phase": 0.5, "l_umf": 2e-3})
    sim = RotorSimulation(params, start="steady")
    sim.advance(1000, 1000.0)
    block = sim.advance(20_000, 10_000.0)
    measured = harmonic_amplitudes(block["spin_angle"], block["laser_x"], (1, 2, 3))
    speed = params["speed_hz"]
    q2 = harmonic_response(params, speed, 2, rotating_force_amplitude(params["umf_2x"], 0.5, params["l_umf"]))
    predicted = abs(q2[0] + params["h_laser"] * q2[3])
    np.testing.assert_allclose(measured[2], predicted, rtol=0.02)
    assert measured[2] > 0.05 * measured[1]  # a visible 2X beside the 1X unbalance runout


def test_2x_runout_from_a_centred_start_too():
    # independent of the initial condition: the 2X amplitude is that of the forced response alone
    params = resolve_params(overrides={"mu": 0.0, "U": 0.0, "umf_2x": 0.02})
    result = simulate(params, duration_s=3.0, start="spinning")
    q2 = harmonic_response(params, params["speed_hz"], 2, rotating_force_amplitude(0.02, 0.0, 0.0))
    np.testing.assert_allclose(result.harmonics_x_m[2], abs(q2[0] + params["h_laser"] * q2[3]), rtol=0.02)


def test_off_by_default_gives_no_2x_or_3x():
    result = simulate(resolve_params(), duration_s=2.0, start="steady")
    assert result.harmonics_x_m[2] < 1e-4 * result.harmonics_x_m[1]
    assert result.harmonics_x_m[3] < 1e-4 * result.harmonics_x_m[1]


def test_axial_ripple_shows_in_the_pivot_normal_force_at_6x_and_12x():
    params = resolve_params(overrides={"U": 0.0, "mu": 0.0, "axial_6x": 0.05, "axial_12x": 0.02})
    sim = RotorSimulation(params, start="spinning")
    sim.advance(500, 1000.0)
    block = sim.advance(10_000, 10_000.0)
    amplitudes = harmonic_amplitudes(block["spin_angle"], block["pivot_normal_force"], orders=(6, 12))
    # quasi-static below the axial contact mode (k_p / m: 600 Hz): the plate carries the ripple, amplified
    # by 1 / (1 - (f / f_axial)^2)
    f_axial = math.sqrt(params["pivot_stiffness"] / params["m"]) / (2 * math.pi)
    for order, amplitude in ((6, 0.05), (12, 0.02)):
        gain = 1.0 / abs(1.0 - (order * params["speed_hz"] / f_axial) ** 2)
        np.testing.assert_allclose(amplitudes[order], amplitude * gain, rtol=0.05)


def test_fan_ch6_pivot_normal_force_shows_6x_and_12x_through_the_axial_contact_mode():
    # Chapter 6 fan motor: 1.66 mN at 6X and 0.12 mN at 12X on a 2.5 g rotor; the axial contact mode sqrt(k_p /
    # m) / 2 pi = 3.2 kHz lies 5 and 2.5 times above 6X and 12X, so the plate sees the ripple amplified by the
    # damped 1-DOF transmissibility |k_p + i w c_p| / |k_p - m w^2 + i w c_p|
    params = resolve_params("fan_ch6")
    sim = RotorSimulation(params, start="spinning")
    sim.advance(250, 1000.0)  # past the start transient of the axial mode (zeta 0.04 at 3.2 kHz)
    block = sim.advance(5_000, 10_000.0)
    amplitudes = harmonic_amplitudes(block["spin_angle"], block["pivot_normal_force"], orders=(1, 6, 12))
    k_p, c_p, m = params["pivot_stiffness"], params["pivot_damping"], params["m"]
    for order in (6, 12):
        w = 2 * math.pi * order * params["speed_hz"]
        gain = abs(k_p + 1j * w * c_p) / abs(k_p - m * w**2 + 1j * w * c_p)
        np.testing.assert_allclose(amplitudes[order], params[f"axial_{order}x"] * gain, rtol=0.02)
    assert gain > 1.15  # the 12X amplitude is visibly past the quasi-static value
    np.testing.assert_allclose(np.mean(block["pivot_normal_force"]), params["m"] * params["g"] + params["Fa"],
                               rtol=1e-3)
