"""A bearing plane weaker along one axis (k_asym_*): the kernel's unbalance orbit against a closed form and against
the linear model's harmonic balance, and the linear model against the same closed form."""

import math

import numpy as np
import pytest

from mb_rig_common.quantities import order_fit, whole_revolutions
from mb_sim.linear import steady_response
from mb_sim.params import resolve_params
from mb_sim.simulation import RotorSimulation

RATE = 10_000.0


def one_x(block, x_name, y_name):
    """Complex 1X amplitudes (0-pk, x(t) = Re(X e^(i psi))) of two channels over the block's whole revolutions."""
    _, n = whole_revolutions(block["spin_angle"])
    fit = order_fit(block["spin_angle"][:n], np.column_stack([block[x_name][:n], block[y_name][:n]]), [1])
    return fit.amplitudes[0] * np.exp(1j * np.radians(fit.phases_deg[0]))


def test_asymmetric_jeffcott_orbit_is_the_two_axis_closed_form():
    # Symmetric planes (l_up = l_low), unbalance in the CM plane, no pivot friction and the same asymmetry in both
    # planes: the tilt is not excited and the CM is two 1-DOF oscillators, m X'' + 2c X' + 2k X = U W^2 cos(psi),
    # m Y'' + 2c Y' + 2k (1 - a) Y = U W^2 sin(psi). At 20 Hz, between the X (23.5 Hz) and Y (16.6 Hz) natural
    # frequencies, the two axes answer on opposite sides of their resonance: an ellipse turning backward.
    a = 0.5
    params = resolve_params(overrides={"l_up": 5.75e-3, "l_low": 5.75e-3, "l_e": 0.0, "mu": 0.0, "speed_hz": 20.0,
                                       "k_asym_up": a, "k_asym_low": a})
    omega = 2 * math.pi * params["speed_hz"]
    m, k, c, force = params["m"], params["k"], params["c"], params["U"] * omega**2
    closed_x = force / (2 * k - m * omega**2 + 2j * c * omega)
    closed_y = -1j * force / (2 * k * (1 - a) - m * omega**2 + 2j * c * omega)
    # the linear model's harmonic balance, an independent hand derivation, agrees with the closed form to round-off
    linear = steady_response(params).body_point_amplitude(0.0)
    np.testing.assert_allclose(linear, (closed_x, closed_y), rtol=1e-9)
    # the kernel from a centred start: the transient (zeta >= 0.065 at 16.6 Hz) decays by e^-11 in 1.6 s; RK4 at
    # Omega dt = 0.013 leaves errors near 1e-8
    sim = RotorSimulation(params, start="spinning")
    sim.advance(16_000, RATE)
    measured = one_x(sim.advance(5_000, RATE), "cm_x", "cm_y")
    np.testing.assert_allclose(measured, (closed_x, closed_y), rtol=1e-5)
    # the ellipse turns backward: its backward circular component |X - iY| / 2 outweighs the forward |X + iY| / 2
    assert abs(measured[0] - 1j * measured[1]) > 2 * abs(measured[0] + 1j * measured[1])


@pytest.mark.parametrize("speed_hz, start, settle_s", [(20.0, "spinning", 3.0), (60.5, "steady", 0.5)])
def test_one_weak_plane_orbit_at_the_laser_is_the_linear_steady_response(speed_hz, start, settle_s):
    # the wang2005 rotor with its lower bearing 40 % weaker along Y (the rotor tilts and translates, gyroscopics at
    # speed): the kernel's 1X at the laser target against the linear model's complex harmonic balance, within
    # 0.3 % of the larger axis. No pivot friction (the linear model holds it only as an equivalent damper, exact
    # for a circular whirl). At 20 Hz from a centred start (the modes near 1X, zeta >= 0.065, decay by e^-20 in
    # 3 s); at 60.5 Hz from the linear response, since the slow backward conical mode (0.45 Hz, zeta 0.006) would
    # take minutes to decay: a kernel that disagreed would leave it for its own forced response within the window.
    params = resolve_params("wang2005", {"k_asym_low": 0.4, "mu": 0.0, "speed_hz": speed_hz})
    predicted = np.array(steady_response(params).body_point_amplitude(params["h_laser"]))
    sim = RotorSimulation(params, start=start)
    sim.advance(int(settle_s * RATE), RATE)
    measured = one_x(sim.advance(5_000, RATE), "laser_x", "laser_y")
    tolerance = 3e-3 * np.abs(predicted).max()
    assert np.abs(measured - predicted).max() < tolerance
    # the asymmetry moves the orbit by far more than the tolerance (3.7 % at 60.5 Hz, 60 % at 20 Hz), and with
    # a = 0 the linear response is today's forward circle (Y = -i X)
    isotropic = np.array(steady_response({**params, "k_asym_low": 0.0}).body_point_amplitude(params["h_laser"]))
    assert np.abs(predicted - isotropic).max() > 10 * tolerance
    assert isotropic[1] == pytest.approx(-1j * isotropic[0], rel=1e-9)
