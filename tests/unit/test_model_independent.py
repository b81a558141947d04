"""RRO of the compiled model against an independent solution: solve_ivp (DOP853, rtol 1e-10) on a Python
right-hand side written in a different formulation (rotation matrix and inertial angular momentum instead of
quaternion and body angular velocity).  Tolerance 0.5 % on RRO_X, RRO_Y and RRO."""

import math

import numpy as np
from scipy.integrate import solve_ivp

from mb_rig_common.quantities import runout
from mb_sim.params import resolve_params
from mb_sim.simulation import initial_state
from mb_sim.state import POS, SPEED_INTEGRAL, VEL, WZ
from mb_sim.steady import simulate


def skew(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def matrix_formulation_rhs(t, z, p, commanded_rate):
    """State: r(3), v(3), R(9, row-major), H(3, inertial angular momentum about the CM), spin and speed integrals."""
    r, v, rot, h = z[0:3], z[3:6], z[6:15].reshape(3, 3), z[15:18]
    inertia_inv = np.diag([1 / p["It"], 1 / p["It"], 1 / p["Ip"]])
    omega = rot @ inertia_inv @ rot.T @ h
    axis = rot[:, 2]
    spin_rate = (rot.T @ omega)[2]
    force = np.array([0.0, 0.0, -(p["m"] * p["g"] + p["Fa"])])
    torque = np.zeros(3)

    def apply(f, lever):
        nonlocal force, torque
        force = force + f
        torque = torque + np.cross(lever, f)

    for z_b in (p["l_up"], -p["l_low"]):
        lever = z_b * axis
        pos, vel = r + lever, v + np.cross(omega, lever)
        f = np.array([-p["k"] * pos[0] - p["k_c"] * pos[1] - p["c"] * vel[0],
                      p["k_c"] * pos[0] - p["k"] * pos[1] - p["c"] * vel[1], 0.0])
        apply(f, lever)
    centre = -(p["l3"] - p["r_f"]) * axis
    depth = p["r_f"] - (r[2] + centre[2])
    normal = 0.0
    if depth > 0:
        normal = max(0.0, p["pivot_stiffness"] * depth - p["pivot_damping"] * (v + np.cross(omega, centre))[2])
    contact = centre - np.array([0.0, 0.0, p["r_f"]])
    slip = (v + np.cross(omega, contact))[:2]
    friction = -p["mu"] * normal * slip / math.sqrt(slip @ slip + p["friction_v_reg"] ** 2)
    apply(np.array([friction[0], friction[1], normal]), contact)
    body_dir = rot @ np.array([math.cos(p["unbalance_phase"]), math.sin(p["unbalance_phase"]), 0.0])
    apply(p["U"] * spin_rate**2 * body_dir, p["l_e"] * axis)
    error = commanded_rate - spin_rate
    raw = p["speed_kp"] * error + p["speed_ki"] * z[19]
    drive = min(max(raw, -p["torque_max"]), p["torque_max"])
    rim = spin_rate * p["a_c"]
    loss = 2 / 3 * p["mu"] * normal * p["a_c"] * rim / math.hypot(rim, p["friction_v_reg"]) + p["b_v"] * spin_rate
    torque = torque + (drive - loss) * axis
    saturated = (raw > p["torque_max"] and error > 0) or (raw < -p["torque_max"] and error < 0)
    return np.concatenate([v, force / p["m"], (skew(omega) @ rot).ravel(), torque,
                           [spin_rate, 0.0 if saturated else error]])


def test_rro_agrees_with_independent_solve_ivp():
    params = resolve_params(overrides={"speed_hz": 60.5})
    duration = 0.9
    state, rate = initial_state(params, "spinning")
    z0 = np.concatenate([state[POS], state[VEL], np.eye(3).ravel(),
                         [0.0, 0.0, params["Ip"] * state[WZ]], [0.0, state[SPEED_INTEGRAL]]])
    fs = 10_000.0
    times = np.arange(int(round(duration * fs))) / fs
    solution = solve_ivp(matrix_formulation_rhs, (0, times[-1]), z0, method="DOP853", t_eval=times, rtol=1e-10,
                         atol=1e-13, args=(params, rate))
    assert solution.success
    window = times >= times[int(math.ceil(len(times) * 2 / 3))]
    z = solution.y[:, window]
    axis = z[6:15].reshape(3, 3, -1)[:, 2, :]
    laser = z[0:3] + params["h_laser"] * axis
    independent = runout(laser[0], laser[1], z[18])  # the same definition of RRO and TIR on the other solution
    result = simulate(params, duration_s=duration, sample_rate_hz=fs, start="spinning")
    np.testing.assert_allclose([result.rro_x_m, result.rro_y_m, result.rro_m, result.tir_m],
                               [independent.rro_x, independent.rro_y, independent.rro, independent.tir], rtol=5e-3)
