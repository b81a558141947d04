"""Unbalance response, runout trends and touchdown of the nonlinear model."""

import math

import numpy as np
import pytest

from mb_sim.params import resolve_params
from mb_sim.simulation import RotorSimulation
from mb_sim.steady import simulate, simulate_batch


def test_translation_approaches_u_over_m_well_above_the_critical_speed():
    # Symmetric bearings (l_up = l_low), unbalance in the CM plane (l_e = 0) and no pivot friction: the tilt is
    # not excited and the CM is a 1-DOF oscillator m X'' + 2c X' + 2k X = U Omega^2 e^(i psi).  At 300 Hz,
    # 2k / (m Omega^2) = 0.006, so the orbit radius is U/m within 1 %; it is also checked against the exact
    # 1-DOF amplitude at 0.2 %.
    params = resolve_params(overrides={"l_up": 5.75e-3, "l_low": 5.75e-3, "l_e": 0.0, "mu": 0.0, "speed_hz": 300.0,
                                       "U": 1e-6})
    sim = RotorSimulation(params, start="spinning")
    sim.advance(1500, 1000.0)  # transients (zeta 0.066 at 23.5 Hz) decay by e^-14
    block = sim.advance(3000, 10_000.0)
    radius = np.hypot(block["cm_x"], block["cm_y"])
    omega = 2 * math.pi * 300.0
    exact = params["U"] * omega**2 / abs(2 * params["k"] - params["m"] * omega**2 + 2j * params["c"] * omega)
    np.testing.assert_allclose(np.mean(radius), params["U"] / params["m"], rtol=0.02)
    np.testing.assert_allclose(np.mean(radius), exact, rtol=2e-3)
    assert np.ptp(radius) < 0.01 * np.mean(radius)  # a circle: synchronous whirl


def test_rro_falls_with_speed_and_grows_with_unbalance():
    base = resolve_params()
    speeds = [simulate({**base, "speed_hz": rpm / 60.0}, duration_s=3.0).rro_m for rpm in (3000, 4500, 6000)]
    assert speeds[0] > speeds[1] > speeds[2]
    unbalance = simulate_batch([{**base, "speed_hz": 50.0, "U": u} for u in (0.1e-5, 0.2e-5, 0.3e-5)],
                               duration_s=3.0)
    rro = np.array([r.rro_m for r in unbalance])
    # about proportional: Coulomb friction at the pivot is the only non-proportional force (tolerance 10 %)
    np.testing.assert_allclose(rro / rro[0], [1.0, 2.0, 3.0], rtol=0.10)


def test_batch_equals_single_runs():
    base = resolve_params()
    scenarios = [{**base, "U": u, "speed_hz": f} for u, f in ((1e-6, 50.0), (2e-6, 60.5), (3e-6, 75.0))]
    batch = simulate_batch(scenarios, duration_s=0.6)
    for scenario, result in zip(scenarios, batch):
        single = simulate(scenario, duration_s=0.6)
        np.testing.assert_allclose(result.rro_m, single.rro_m, rtol=1e-9)
        np.testing.assert_allclose(result.harmonics_x_m[1], single.harmonics_x_m[1], rtol=1e-9)


def test_a_batch_mixing_the_model_elements_equals_single_runs():
    # the lane code selects each element per lane (no branches): lanes with and without the bias magnet, the
    # magnetic force harmonics, rolling-bearing torque, an asymmetric bearing and a full rub (touchdown = 1 with
    # the gap closed to 14 um) side by side give what each gives alone
    base = resolve_params()
    absorber = {"absorber_mass": 0.038, "absorber_stiffness": 5700.0, "absorber_damping": 0.3,
                "absorber_coupling": 50.0, "absorber_height": 7e-3, "bias_force": 0.539}
    scenarios = [base, {**base, **absorber}, {**base, "umf_2x": 0.05, "umf_3x": 0.02, "axial_6x": 0.01},
                 {**base, "rolling_torque": 4e-6, "mu": 0.0}, {**base, **absorber, "speed_hz": 40.0},
                 {**base, "k_asym_low": 0.4}, {**base, "touchdown": 1.0, "clearance": 1.4e-5}]
    batch = simulate_batch(scenarios, duration_s=0.6)
    for scenario, result in zip(scenarios, batch):
        single = simulate(scenario, duration_s=0.6)
        np.testing.assert_allclose(result.rro_m, single.rro_m, rtol=1e-9)
        np.testing.assert_allclose(result.harmonics_x_m[2], single.harmonics_x_m[2], rtol=1e-7, atol=1e-15)
        np.testing.assert_allclose(result.drive_torque_nm, single.drive_torque_nm, rtol=1e-9)


def test_batch_result_does_not_depend_on_the_other_scenarios():
    # a scenario runs through the same SIMD lane code whichever block and lane it lands in: bit for bit equal
    base = resolve_params()
    probe = {**base, "U": 1.7e-6, "speed_hz": 55.0}
    others = [{**base, "U": 1e-6 * (1 + i % 3), "speed_hz": 40.0 + 3.0 * i} for i in range(20)]
    alone = simulate_batch([probe], duration_s=0.4)[0]
    inside = simulate_batch(others[:17] + [probe] + others[17:], duration_s=0.4)[17]
    assert inside.rro_m == alone.rro_m
    np.testing.assert_array_equal(inside.laser_x, alone.laser_x)


def test_touchdown_in_one_lane_leaves_the_others_running():
    base = resolve_params(overrides={"c": 0.05, "mu": 0.0})
    crashing = {**base, "U": 1e-5, "speed_hz": 23.0}
    normal = {**base, "U": 1e-6, "speed_hz": 60.5}
    batch = simulate_batch([normal, crashing, normal], duration_s=1.0)
    single_crash = simulate(crashing, duration_s=1.0)
    single_normal = simulate(normal, duration_s=1.0)
    assert single_crash.touchdown is not None
    # the same step in the lane as alone (lane and scalar code may round differently: one step of slack)
    assert abs(batch[1].touchdown.time_s - single_crash.touchdown.time_s) <= base["dt"] * 1.001
    assert batch[1].rro_m is None and batch[1].status == "touchdown"
    for result in (batch[0], batch[2]):
        assert result.touchdown is None
        np.testing.assert_allclose(result.rro_m, single_normal.rro_m, rtol=1e-9)


def test_large_unbalance_touches_down_and_returns_nothing_past_it():
    params = resolve_params(overrides={"U": 1e-5, "c": 0.05, "mu": 0.0, "speed_hz": 23.0})
    sim = RotorSimulation(params, start="spinning")
    block = sim.advance(20_000, 10_000.0)
    touchdown = sim.touchdown
    assert touchdown is not None and block.touchdown is touchdown
    assert touchdown.radial_m >= params["clearance"]
    assert block.n < 20_000 and np.all(block.times < touchdown.time_s)
    assert np.all(block["upper_gap_radial"] < params["clearance"])
    assert np.all(block["lower_gap_radial"] < params["clearance"])
    assert np.all(np.isfinite(block.as_array()))
    with pytest.raises(RuntimeError, match="touched down"):
        sim.advance(10, 10_000.0)
    result = simulate(params, duration_s=2.0, start="spinning")
    assert result.to_dict()["touchdown"] == pytest.approx(touchdown.time_s)
    assert result.to_dict()["rro_um"] is None


def test_sample_rate_must_divide_the_step():
    from mb_sim.params import ParameterError

    sim = RotorSimulation(resolve_params())
    with pytest.raises(ParameterError, match="sample_rate_hz"):
        sim.advance(10, 3000.0)
    block = sim.advance(10, 5000.0)
    assert block.n == 10 and sim.t == pytest.approx(10 / 5000.0)


def test_pivot_penalty_stiffness_does_not_move_the_runout():
    # MODEL.md 4: the penalty choice must move the results by less than 1 %; 1e6 N/m (default) against 1e8 N/m
    base = resolve_params(overrides={"dt": 2e-5})
    soft = simulate(base, duration_s=1.0, sample_rate_hz=10_000.0)
    stiff = simulate({**base, "pivot_stiffness": 1e8}, duration_s=1.0, sample_rate_hz=10_000.0)
    np.testing.assert_allclose(stiff.rro_m, soft.rro_m, rtol=1e-2)
    np.testing.assert_allclose(stiff.drive_torque_nm, soft.drive_torque_nm, rtol=1e-2)
