"""Chapter 4 bias magnet as a tuned vibration absorber: off by default, the linear steady response against the
time-domain kernel, the 1X runout drop when tuned to the running speed and the tuning curve."""

import math

import numpy as np
import pytest

from mb_sim.elements.absorber import absorber_natural_frequency_hz
from mb_sim.linear import linear_matrices, steady_response
from mb_sim.params import ParameterError, resolve_params
from mb_sim.simulation import RotorSimulation
from mb_sim.state import ABSORBER_POS, ABSORBER_VEL
from mb_sim.steady import simulate

PRESET = "bias_magnet_ch4"


def laser_1x_linear(params):
    """0-pk 1X amplitude of the laser target along X from the linear steady response [m]."""
    return abs(steady_response(params).body_point_amplitude(params["h_laser"])[0])


def tuned_to(params, frequency_hz):
    """``params`` with the mount stiffness moved so that the magnet's natural frequency is ``frequency_hz``."""
    stiffness = params["absorber_mass"] * (2 * math.pi * frequency_hz) ** 2 - params["absorber_coupling"]
    return resolve_params(PRESET, {"absorber_stiffness": stiffness})


def test_off_by_default():
    params = resolve_params()
    assert params["absorber_mass"] == 0.0 and params["bias_force"] == 0.0
    assert linear_matrices(params, 60.5)[0].shape == (4, 4)
    sim = RotorSimulation(params, start="steady")
    sim.advance(100, 1000.0)
    assert np.all(sim.state_vector[ABSORBER_POS.start:ABSORBER_VEL.stop] == 0.0)


def test_bias_force_above_the_pivot_load_is_refused():
    with pytest.raises(ParameterError, match="bias_force"):
        resolve_params(overrides={"bias_force": 3.0})  # m g + Fa = 2.58 N


def test_preset_is_tuned_to_the_running_speed():
    params = resolve_params(PRESET)
    np.testing.assert_allclose(absorber_natural_frequency_hz(params), 62.0, rtol=1e-9)
    assert params["speed_hz"] == 62.0


def test_tuned_absorber_lowers_the_1x_runout_and_the_kernel_agrees():
    on = resolve_params(PRESET)
    # the same motor with the magnet removed: neither its coupling nor its pull
    off = resolve_params(PRESET, {"absorber_mass": 0.0, "bias_force": 0.0})
    linear_on, linear_off = laser_1x_linear(on), laser_1x_linear(off)
    assert linear_on < 0.99 * linear_off
    for params, linear in ((on, linear_on), (off, linear_off)):
        # from the steady linear response (magnet included) the slow modes are not excited
        result = simulate(params, duration_s=3.0, start="steady")
        np.testing.assert_allclose(result.harmonics_x_m[1], linear, rtol=0.02)


def test_tuning_curve_has_its_minimum_at_the_running_speed():
    params = resolve_params(PRESET)
    frequencies = np.arange(50.0, 75.01, 0.25)
    response = [laser_1x_linear(tuned_to(params, f)) for f in frequencies]
    best = frequencies[int(np.argmin(response))]
    assert abs(best - params["speed_hz"]) <= 1.0
    # detuned far away, the absorber no longer helps
    assert min(response) < 0.999 * response[0] and min(response) < 0.999 * response[-1]
