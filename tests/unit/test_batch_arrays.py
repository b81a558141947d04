"""The batch path's work on arrays over the scenarios against the one-by-one path it replaces.

Each pair is two independent computations: the parameter checks on arrays against ``check_params`` scenario by
scenario; the stacked linear solves and the vectorised Illinois root search of ``steady_response_batch`` (and of
``steady_response``, a batch of one) against a loop of small solves and scipy's Brent method; the summaries of
``_summarise_batch`` (one ``bincount`` over every scenario's bins, the cosines and sines of all as one array)
against ``_summarise`` (``runout`` and ``order_fit`` per scenario).
"""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from mb_rig_common.quantities import (
    order_amplitudes_rows,
    order_fit,
    runout,
    runout_rows,
    whole_revolutions,
    whole_revolutions_rows,
)
from mb_sim import kernel, steady
from mb_sim.elements.pivot import lateral_friction_scale
from mb_sim.linear import (
    SteadyResponse,
    _bracketed_roots,
    _contact_speed,
    harmonic_response,
    periodic_forces,
    steady_response,
    steady_response_batch,
)
from mb_sim.params import ParameterError, check_params, check_params_batch, pivot_load, resolve_params
from mb_sim.simulation import initial_state, initial_states

BASE = resolve_params()
ABSORBER = {"absorber_mass": 0.038, "absorber_stiffness": 5700.0, "absorber_damping": 0.3,
            "absorber_coupling": 50.0, "absorber_height": 7e-3, "bias_force": 0.539}
# every branch of the steady response: Coulomb and Contensou friction, none, the absorber's six coordinates with
# and without friction, the magnetic-force orders alone, no force at all, no spin
MIXED = [BASE, {**BASE, "mu": 0.0}, {**BASE, "pivot_friction": 1.0, "speed_hz": 90.0},
         {**BASE, "mu": 0.3, "umf_2x": 0.05, "umf_3x": 0.02}, {**BASE, **ABSORBER},
         {**BASE, **ABSORBER, "mu": 0.1, "speed_hz": 40.0}, {**BASE, "U": 0.0, "umf_2x": 0.05},
         {**BASE, "U": 0.0}, {**BASE, "speed_hz": 0.0}, {**BASE, "U": 3e-6, "speed_hz": 23.0}]


def test_parameter_checks_on_arrays_give_the_same_dicts_and_the_first_scenarios_error():
    scenarios = [{"U": 1e-6 * (1 + i % 3), "speed_hz": 40.0 + i} for i in range(12)]
    scenarios += [{"k": "800"}, {"k_from_geometry": 1.0}, {}, {"mu": 0}]  # a string, the geometry, defaults, an int
    one_by_one = [check_params(p) for p in scenarios]
    batch = check_params_batch(scenarios)
    assert batch == one_by_one
    assert all(list(a.items()) == list(b.items()) for a, b in zip(batch, one_by_one))  # the table's order
    assert all([type(v) for v in a.values()] == [type(v) for v in b.values()] for a, b in zip(batch, one_by_one))
    for bad in ({"r_f": 0.02, "l3": 0.01}, {"dt": 1e-3}, {"m": -1.0}, {"k": True}, {"clearence": 1e-4},
                {"pivot_friction": 0.5}, {"U": math.nan}):
        # two bad scenarios: the error is the first one's, as in the loop
        mixed = scenarios[:3] + [{**BASE, **bad}] + scenarios[3:5] + [{"m": 200.0}]
        with pytest.raises(ParameterError) as loop_error:
            [check_params(p) for p in mixed]
        with pytest.raises(ParameterError) as batch_error:
            check_params_batch(mixed)
        assert str(batch_error.value) == str(loop_error.value)
    assert check_params_batch([]) == []


def test_vectorised_root_search_finds_known_roots_each_on_its_own():
    c = np.array([0.5, 2.0, 27.0, 1e-6, 1e3])

    def f(index, x):
        return x**3 - c[index]

    upper = np.full(c.size, 20.0)
    roots = _bracketed_roots(f, np.zeros(c.size), upper, f(np.arange(c.size), np.zeros(c.size)),
                             f(np.arange(c.size), upper), xtol=1e-15, rtol=1e-12)
    np.testing.assert_allclose(roots, np.cbrt(c), rtol=3e-12, atol=1e-15)
    alone = _bracketed_roots(lambda index, x: x**3 - c[2], [0.0], [20.0], [-c[2]], [8000.0 - c[2]], 1e-15, 1e-12)
    assert alone[0] == roots[2]  # the same steps whatever the other functions do
    with pytest.raises(ValueError, match="opposite signs"):
        _bracketed_roots(f, [1.0], [2.0], [1.0], [2.0], 1e-15, 1e-12)


def brent_steady_response(params):
    """The steady response solved scenario by scenario: per-order solves of ``harmonic_response`` and the friction
    fixed point by scipy's Brent method (the search ``steady_response`` had before the array one)."""
    speed_hz = params["speed_hz"]
    forces = periodic_forces(params, speed_hz)

    def solve(friction_damping):
        return {n: harmonic_response(params, speed_hz, n, f, friction_damping) for n, f in forces.items()}

    friction_force = params["mu"] * pivot_load(params)
    if friction_force == 0.0 or not forces:
        amplitudes = solve(0.0)
        return SteadyResponse(speed_hz, amplitudes, 0.0, _contact_speed(params, speed_hz, amplitudes))

    def damping(speed):
        return friction_force * lateral_friction_scale(params, speed, 2.0 * math.pi * speed_hz)

    def mismatch(speed):
        return _contact_speed(params, speed_hz, solve(damping(speed))) - speed

    upper = _contact_speed(params, speed_hz, solve(0.0))
    while mismatch(upper) > 0.0:
        upper *= 2.0
    speed = brentq(mismatch, 0.0, upper, xtol=1e-15, rtol=1e-12)
    return SteadyResponse(speed_hz, solve(damping(speed)), damping(speed), speed)


def test_steady_response_batch_and_single_equal_a_brent_solve_scenario_by_scenario():
    batch = steady_response_batch(MIXED)
    for params, got_batch in zip(MIXED, batch):
        want = brent_steady_response(check_params(params))
        for got in (got_batch, steady_response(params)):
            assert_same_response(got, want)


def assert_same_response(got, want):
    assert got.amplitudes.keys() == want.amplitudes.keys()
    for order, amplitude in want.amplitudes.items():
        # Brent's and the Illinois search stop within 1e-15 m/s of the contact speed (~1e-4 m/s)
        np.testing.assert_allclose(got.amplitudes[order], amplitude, rtol=0, atol=1e-10 * np.max(np.abs(amplitude)))
    assert got.friction_damping_ns_per_m == pytest.approx(want.friction_damping_ns_per_m, rel=1e-10, abs=0)
    assert got.contact_speed_m_per_s == pytest.approx(want.contact_speed_m_per_s, rel=1e-10, abs=0)
    assert got.speed_hz == want.speed_hz


@pytest.mark.parametrize("start", ["steady", "spinning", "rest"])
def test_batch_initial_states_equal_initial_state(start):
    checked = check_params_batch(MIXED)
    states, rates = initial_states(checked, start)
    for s, params in enumerate(checked):
        state, rate = initial_state(params, start)
        assert rates[s] == rate
        np.testing.assert_allclose(states[:, s], state, rtol=1e-10, atol=1e-12 * np.max(np.abs(state)))


def test_batch_summaries_equal_the_per_scenario_ones(monkeypatch):
    crashing = {**BASE, "c": 0.05, "mu": 0.0, "U": 1e-5, "speed_hz": 23.0}  # touches down within the run
    slow = {**BASE, "speed_hz": 0.5}  # less than one revolution in the window: "too short"
    scenarios = MIXED[:6] + [crashing, slow, {**BASE, "speed_hz": 77.7, "unbalance_phase": 1.0}]
    checked, dt, rate, sps, n_samples, record_from, y, P, channels, out = steady._prepare(
        scenarios, 1.0, None, "steady", batch=True)
    active = np.ones(len(checked), dtype=np.bool_)
    n_valid = np.zeros(len(checked), dtype=np.int64)
    touch = np.zeros((3, len(checked)))
    kernel.integrate_batch(y, P, 0.0, dt, sps, n_samples, record_from, channels, out, active, n_valid, touch)
    monkeypatch.setattr(steady, "_SUMMARY_SAMPLES", 3 * out.shape[2])  # several chunks of three
    batch = steady._summarise_batch(checked, out, n_valid, touch, active, 1.0, 0.5)
    statuses = []
    for s, got in enumerate(batch):
        want = steady._summarise(checked[s], out[:, s], int(n_valid[s]), touch[:, s], bool(active[s]), 1.0, 0.5)
        statuses.append(got.status)
        assert (got.status, got.revolutions, got.touchdown) == (want.status, want.revolutions, want.touchdown)
        np.testing.assert_array_equal(got.laser_x, want.laser_x)
        if want.rro_m is None:
            assert got.rro_m is None and got.drive_torque_nm is None
            continue
        for name in ("rro_x_m", "rro_y_m", "rro_m", "tir_x_m", "tir_y_m", "tir_m"):
            assert getattr(got, name) == getattr(want, name)  # the same sums in the same order: bit for bit
        assert (got.harmonics_x_m, got.harmonics_y_m) == (want.harmonics_x_m, want.harmonics_y_m)  # bit for bit
        assert got.drive_torque_nm == pytest.approx(want.drive_torque_nm, rel=1e-12)  # a sum of other length
    assert statuses.count("ok") == 7 and "touchdown" in statuses and "too short" in statuses


def test_runout_and_order_fit_rows_equal_the_record_functions_on_ragged_records():
    rng = np.random.default_rng(4)
    lengths = np.array([700, 1000, 333, 999])
    theta = np.cumsum(rng.uniform(0.02, 0.06, (4, 1000)), axis=1)
    x = 1e-5 * np.cos(theta + 0.3) + 2e-6 * np.sin(2 * theta) + rng.normal(0.0, 1e-7, theta.shape)
    y = 1e-5 * np.sin(theta + 0.3) - 1e-6 * np.cos(3 * theta) + rng.normal(0.0, 1e-7, theta.shape)
    rows = runout_rows(x, y, theta, lengths)
    amplitudes = order_amplitudes_rows(theta, (x, y), lengths, (1, 2, 3))
    revs, n_whole = whole_revolutions_rows(theta, lengths)
    for i, n in enumerate(lengths):
        want = runout(x[i, :n], y[i, :n], theta[i, :n])
        assert (rows.rro_x[i], rows.rro_y[i], rows.rro[i], rows.tir[i]) == (want.rro_x, want.rro_y, want.rro, want.tir)
        assert (rows.revolutions[i], rows.samples[i]) == (want.revolutions, want.samples)
        assert (revs[i], n_whole[i]) == whole_revolutions(theta[i, :n])
        fit = order_fit(theta[i, :n], np.column_stack((x[i, :n], y[i, :n])), (1, 2, 3)).amplitudes
        np.testing.assert_array_equal(amplitudes[i], fit)
    short = whole_revolutions_rows(theta, [0, 1, 2, 10])
    assert [list(v) for v in short] == [[0, 0, 0, 0], [0, 0, 0, 0]]
    with pytest.raises(ValueError, match="less than one whole revolution"):
        runout_rows(x, y, theta, [700, 1000, 10, 999])
