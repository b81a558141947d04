"""The rub at the bearing rings (touchdown = 1): a synchronous full rub against the linear model's harmonic balance
with the contact in it, the friction torque on the spin, the conservative contact, and the default stop."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from mb_sim.elements.reference import mechanical_energy
from mb_sim.linear import harmonic_response, periodic_forces, rotating_force_amplitude
from mb_sim.params import resolve_params
from mb_sim.simulation import RotorSimulation, initial_state

RATE = 10_000.0


def full_rub(params, z_plane):
    """Synchronous full rub of the bearing plane at ``z_plane``: its radius, normal force and the rotor's response.

    An independent solution: the linear model's harmonic balance (isotropic rotor, forward whirl at the spin
    frequency) with the contact force written as a forward-rotating force at the plane. With the plane's free
    response ``P0`` (complex X amplitude, Y = -i X) and its compliance ``g`` to a rotating unit force there, the
    contact force ``-F_n (1 + i mu_rub) P / |P|`` with ``F_n = rub_stiffness (|P| - clearance)`` (no radial
    velocity on a circle) gives ``P (1 + g F_n (1 + i mu_rub) / |P|) = P0``: one real equation in ``r = |P|``,
    ``|r + g F_n(r) (1 + i mu_rub)| = |P0|``, solved by Brent's method.
    """
    speed = params["speed_hz"]
    lever = np.array([1.0, 0.0, 0.0, z_plane])  # X amplitude of the plane point from q = [X, Y, tilt_x, tilt_y]
    q_free = harmonic_response(params, speed, 1, periodic_forces(params, speed)[1])
    q_unit = harmonic_response(params, speed, 1, rotating_force_amplitude(1.0, 0.0, z_plane))
    p0, g = lever @ q_free, lever @ q_unit
    gap, k_rub, mu = params["clearance"], params["rub_stiffness"], params["mu_rub"]
    radius = brentq(lambda r: abs(r + g * k_rub * (r - gap) * (1 + 1j * mu)) - abs(p0), gap, abs(p0), xtol=1e-20)
    normal = k_rub * (radius - gap)
    direction = p0 / (radius + g * normal * (1 + 1j * mu))
    return radius, normal, q_free - normal * (1 + 1j * mu) * direction * q_unit


def rubbing(**changes):
    # 15 Hz, below the first critical speed: the free orbit (12 um at the upper plane, 8 um at the lower) and a
    # clearance of 8 um; a soft contact so that the penetration (24 nm) is a measurable part of the radius; no
    # pivot friction, so the spin losses are b_v Omega and the rub's alone
    return resolve_params("wang2005", {"mu": 0.0, "speed_hz": 15.0, "touchdown": 1.0, "clearance": 8e-6,
                                       "rub_stiffness": 1e5, "mu_rub": 0.05, **changes})


def test_synchronous_full_rub_radius_normal_force_and_friction_torque():
    params = rubbing()
    radius, normal, q = full_rub(params, params["l_up"])
    lower = abs(q[0] - params["l_low"] * q[3])
    assert lower < params["clearance"] < radius  # the upper plane rubs, the lower one stays free
    sim = RotorSimulation(params, start="steady")  # on the free orbit, past the clearance: it hits the ring
    first = sim.advance(16_000, RATE)
    assert first.rub is not None and first.rub.plane == "upper" and first.rub.mode == "rub"
    assert sim.touchdown is None and first.n == 16_000  # the run goes on
    window = sim.advance(4_000, RATE)
    upper = window["upper_gap_radial"]
    penetration = np.mean(upper) - params["clearance"]
    measured_normal = np.mean(window["rub_normal_force"])
    # the orbit at the plane settles on a circle at clearance + F_n / rub_stiffness (here 8.0244 um)
    assert np.ptp(upper) < 0.01 * penetration  # still settling by 0.2 nm
    assert penetration == pytest.approx(normal / params["rub_stiffness"], rel=1e-3)
    assert penetration == pytest.approx(measured_normal / params["rub_stiffness"], rel=1e-3)
    assert measured_normal == pytest.approx(normal, rel=1e-3)
    assert np.all(window["lower_gap_radial"] < params["clearance"])
    # friction torque on the spin: the speed loop holds 15 Hz, so its drive torque is the losses b_v Omega plus
    # mu_rub F_n rub_radius (0.37 uN m, half the air drag)
    omega = 2 * math.pi * np.mean(window["speed_hz"])
    assert omega == pytest.approx(2 * math.pi * params["speed_hz"], rel=1e-6)
    rub_torque = np.mean(window["drive_torque"]) - params["b_v"] * omega
    assert rub_torque == pytest.approx(params["mu_rub"] * normal * params["rub_radius"], rel=1e-3)
    assert np.mean(window["friction_torque"]) == pytest.approx(np.mean(window["drive_torque"]), rel=1e-4)


def test_the_default_stop_is_unchanged_by_the_rub_parameters():
    # touchdown = 0: the same run stops at the first contact, whatever the rub's settings
    for changes in ({}, {"rub_stiffness": 1e7, "mu_rub": 1.0}):
        sim = RotorSimulation(rubbing(touchdown=0.0, **changes), start="steady")
        block = sim.advance(1_000, RATE)
        assert sim.touchdown is not None and sim.touchdown.mode == "stop" and block.rub is None
        assert block.n < 1_000 and np.all(block["rub_normal_force"] == 0.0)


def test_frictionless_undamped_rub_conserves_energy():
    # rub_damping = 0 and mu_rub = 0: the contact is a spring; with the rest of the model conservative (as in
    # test_model_energy) and asymmetric bearings, the energy (with the rub's spring) stays constant over ~70
    # contacts but for the step's error at each contact's onset and end (the force's kink): 0.08 % of the
    # vibration energy at dt = 2.5e-5 s (1.9 % at 1e-4 s)
    params = resolve_params(overrides={"c": 0.0, "mu": 0.0, "b_v": 0.0, "pivot_damping": 0.0, "speed_kp": 0.0,
                                       "speed_ki": 0.0, "U": 0.0, "touchdown": 1.0, "clearance": 2e-5,
                                       "rub_damping": 0.0, "mu_rub": 0.0, "k_asym_up": 0.3, "k_asym_low": 0.1,
                                       "dt": 2.5e-5})
    equilibrium, _ = initial_state(params, "rest")
    sim = RotorSimulation(params, start="rest")
    sim.fire_hammer(impulse_ns=2e-4, duration_s=1e-3, z_body_m=4e-3, direction=(0.6, 0.8))
    sim.advance(20, RATE)
    start = mechanical_energy(params, sim.state_vector)
    vibration = start - mechanical_energy(params, equilibrium)
    block = sim.advance(10_000, RATE)
    contacts = np.count_nonzero(np.diff((block["rub_normal_force"] > 0).astype(int)) == 1)
    assert contacts > 30
    assert abs(mechanical_energy(params, sim.state_vector) - start) < 3e-3 * vibration
