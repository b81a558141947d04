"""Unbalance response, amplification factor, separation margin and mode shapes of the linearised rotor.

The Bode curve is compared with the nonlinear model's steady 1X (mb_sim.steady.simulate_batch, no ROS), the
amplification factor with 1 / (2 zeta) of a rotor that is one degree of freedom, the mode shapes with free decays
of the nonlinear model started on them.
"""

import math

import numpy as np
import pytest

from mb_rig_common.quantities import order_fit
from mb_sim.params import resolve_params
from mb_sim.rotordynamics import (
    critical_speed_margins,
    half_power,
    mode_shapes,
    required_separation_margin,
    unbalance_response,
)
from mb_sim.simulation import RotorSimulation
from mb_sim.steady import simulate_batch


def test_bode_curve_passes_through_the_simulated_points_within_1_percent():
    # below, near and above the first critical speed (1384 rpm), with the preset's pivot friction (mu = 0.01);
    # the simulation starts on the linear model's orbit (as the campaigns do) and integrates the nonlinear model
    # for 1.5 s: RRO pk-pk, 1X 0-pk and the 1X phase of its last third against the curve, tolerance 1 % (1 deg)
    params = resolve_params()
    speeds_hz = [18.0, 50.0, 100.0]
    simulated = simulate_batch([{**params, "speed_hz": s} for s in speeds_hz], duration_s=1.5)
    bode = unbalance_response(params, speeds_hz)
    assert bode.status == ["ok"] * 3
    for i, result in enumerate(simulated):
        assert result.status == "ok"
        np.testing.assert_allclose(bode.rro_pkpk_m[i], result.rro_m, rtol=0.01)
        np.testing.assert_allclose(bode.amplitude_x_0pk_m[i], result.harmonics_x_m[1], rtol=0.01)
        np.testing.assert_allclose(bode.amplitude_y_0pk_m[i], result.harmonics_y_m[1], rtol=0.01)
        # phase of x = A cos(psi + phi): the lag behind the heavy spot (unbalance_phase 0) is -phi
        phi = order_fit(result.spin_angle, result.laser_x[:, None], (1,)).phases_deg[0, 0]
        lag = (bode.phase_lag_deg[i] + phi + 180.0) % 360.0 - 180.0
        assert abs(lag) < 1.0, (speeds_hz[i], bode.phase_lag_deg[i], phi)
    # without friction the response near the critical is that of the bearings' damping alone: larger
    assert unbalance_response(params, [22.0], friction=False).rro_pkpk_m[0] > 2.0 * \
        unbalance_response(params, [22.0]).rro_pkpk_m[0]


def test_bode_curve_solved_for_all_speeds_at_once_is_the_steady_response_at_each():
    # the curve solves every speed in one batch (linear.steady_response_batch): each point must be the one-speed
    # steady_response at its own speed (pivot friction on, so each speed has its own fixed point), to 1e-9
    from mb_sim.linear import steady_response
    params = resolve_params()
    speeds_hz = [5.0, 21.0, 23.5, 60.5, 140.0]
    bode = unbalance_response(params, speeds_hz, z_body=0.0)
    for i, speed in enumerate(speeds_hz):
        q = steady_response({**params, "speed_hz": speed}).amplitudes[1]
        np.testing.assert_allclose([bode.amplitude_x_0pk_m[i], bode.amplitude_y_0pk_m[i]],
                                   [abs(q[0]), abs(q[1])], rtol=1e-9)


@pytest.mark.parametrize("zeta", [0.02, 0.05])
def test_amplification_factor_of_one_degree_of_freedom_is_one_over_two_zeta(zeta):
    # symmetric bearings and the unbalance in the CM plane, mu = 0: the CM translates as m X'' + 2c X' + 2k X =
    # U Omega^2 and the tilt is not excited; zeta = 2c / (2 sqrt(2k m)).  Tolerance 2 % (the half-power method
    # is exact only as zeta -> 0: its error grows as zeta^2, 0.6 % at zeta 0.05, 2.6 % at 0.08).
    base = resolve_params(overrides={"l_up": 5.75e-3, "l_low": 5.75e-3, "l_e": 0.0, "mu": 0.0})
    c = zeta * math.sqrt(2.0 * base["k"] * base["m"])
    params = {**base, "c": c}
    margins = critical_speed_margins(params, friction=False)
    assert len(margins) == 1 and margins[0].status == "ok"
    np.testing.assert_allclose(margins[0].half_power.amplification_factor, 1.0 / (2.0 * zeta), rtol=0.02)
    # the critical speed is the damped frequency, sqrt(1 - zeta^2) below the undamped one
    np.testing.assert_allclose(margins[0].critical_speed_hz, math.sqrt(2 * base["k"] / base["m"]) / (2 * math.pi),
                               rtol=2e-3)


def test_half_power_of_sampled_curve_and_its_statuses():
    speeds = np.linspace(0.5, 1.5, 801)
    curve = 1.0 / np.abs(1.0 - speeds**2 + 2j * 0.05 * speeds)
    found = half_power(speeds, curve)
    assert found.status == "ok"
    np.testing.assert_allclose(found.amplification_factor, 10.0, rtol=0.02)
    assert found.lower_hz < found.peak_hz < found.upper_hz
    # a curve that does not fall to 1/sqrt(2) of its peak on one side, and one without a peak
    assert half_power(speeds[speeds < 1.02], curve[speeds < 1.02]).status == "half-power point outside the range"
    assert half_power(speeds, speeds).status == "no peak inside the range"
    assert half_power(speeds, speeds).amplification_factor is None


def test_required_separation_margin_follows_api_684():
    assert required_separation_margin(2.4, below_operating=True) == 0.0  # critically damped
    assert required_separation_margin(None, below_operating=True) is None
    np.testing.assert_allclose(required_separation_margin(3.5, below_operating=True), 8.5)
    np.testing.assert_allclose(required_separation_margin(3.5, below_operating=False), 18.5)
    assert required_separation_margin(100.0, below_operating=True) == 16.0
    assert required_separation_margin(100.0, below_operating=False) == 26.0


def test_at_rest_cylindrical_mode_moves_bearing_planes_in_phase_and_conical_in_antiphase():
    shapes = mode_shapes(resolve_params(overrides={"mu": 0.0}), speed_hz=0.0)
    assert [s.kind for s in shapes] == ["conical", "cylindrical"]
    for shape in shapes:
        upper, lower = shape.stations["upper bearing"][1], shape.stations["lower bearing"][1]
        assert min(abs(upper), abs(lower)) > 0.1  # both planes move (shapes scaled to 1)
        difference = abs(math.degrees(np.angle(upper / lower)))
        expected = 0.0 if shape.kind == "cylindrical" else 180.0
        assert abs(difference - expected) < 5.0, (shape.kind, difference)
        assert shape.whirl == "planar" and np.allclose([s[2] for s in shape.stations.values()], 0.0)


def fit_one_mode(block, shape, t):
    """Least-squares complex amplitude of ``Re(a q e^(lambda t))`` in the recorded coordinates; relative residual."""
    names = ("cm_x", "cm_y", "tilt_x", "tilt_y")
    scale = np.array([1.0, 1.0, 0.01, 0.01])  # tilts [rad] weighted by ~1 cm of lever
    recorded = np.concatenate([block[n] * s for n, s in zip(names, scale)])
    rows = [np.exp(shape.eigenvalue * t) * q * s for q, s in zip(shape.coordinates, scale)]
    basis = np.concatenate(rows)
    design = np.column_stack([basis.real, -basis.imag])  # Re(a b) = a_r Re(b) - a_i Im(b)
    coefficients, *_ = np.linalg.lstsq(design, recorded, rcond=None)
    residual = np.linalg.norm(recorded - design @ coefficients) / np.linalg.norm(recorded)
    return complex(coefficients[0], coefficients[1]), residual


@pytest.mark.parametrize("speed_hz, kind, whirl", [(0.0, "conical", "planar"), (60.5, "cylindrical", "forward")])
def test_free_decay_started_on_a_mode_shape_stays_in_that_mode(speed_hz, kind, whirl):
    # the nonlinear model (mu = 0: the pivot slides freely, no unbalance) started on Re(a q), Re(a lambda q)
    params = resolve_params(overrides={"mu": 0.0, "U": 0.0, "speed_hz": max(speed_hz, 1.0)})
    shapes = mode_shapes(params, speed_hz)
    shape = next(s for s in shapes if s.kind == kind and s.whirl == whirl)
    other = [s for s in shapes if s is not shape]
    amplitude = 10e-6  # [m] the largest station orbit
    sim = RotorSimulation(params, start="spinning" if speed_hz else "rest")
    sim.set_linear_state((amplitude * shape.coordinates).real, (amplitude * shape.eigenvalue * shape.coordinates).real)
    rate = 1000.0
    start = sim.t
    block = sim.advance(1000 if speed_hz == 0.0 else 400, rate)
    t = block.times - start
    a, residual = fit_one_mode(block, shape, t)
    assert residual < 0.01  # one mode explains the decay to 1 %
    np.testing.assert_allclose(a, amplitude, rtol=0.02)
    for wrong in other:  # the same record is not another mode's
        assert fit_one_mode(block, wrong, t)[1] > 0.3
    # the laser target station of the shape is where the laser target moves
    laser = (a * shape.stations["laser target"][1] * np.exp(shape.eigenvalue * t)).real
    np.testing.assert_allclose(block["laser_x"], laser, atol=0.01 * amplitude)
