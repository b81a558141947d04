"""The "steady" start: the rotor placed on the linear steady response stays on it in the nonlinear model."""

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from mb_sim.linear import steady_response
from mb_sim.params import ParameterError, resolve_params
from mb_sim.simulation import RotorSimulation
from mb_sim.steady import simulate

RATE_HZ = 10_000.0


def laser_rro_per_second(params, start, seconds):
    """Pk-pk RRO (rss of X and Y) of the laser target over each of the first ``seconds`` seconds [m]."""
    sim = RotorSimulation(params, start=start)
    values = []
    for _ in range(seconds):
        block = sim.advance(int(RATE_HZ), RATE_HZ)
        values.append(math.hypot(np.ptp(block["laser_x"]), np.ptp(block["laser_y"])))
    return np.array(values)


@pytest.mark.parametrize("mu", [0.0, 0.01])
def test_steady_start_has_no_transient_and_equals_the_linear_prediction(mu):
    # At 60.5 Hz the backward conical mode (0.45 Hz, zeta ~0.006) needs tens of seconds to decay from a centred
    # start: "spinning" with mu = 0 is still 2.7 % above the steady RRO over seconds 9-10 (48.7 vs 47.4 um) and
    # about twice it over the first second.  From "steady" the first second already equals seconds 9-10.
    params = resolve_params(overrides={"mu": mu})
    steady = laser_rro_per_second(params, "steady", 10)
    spinning = laser_rro_per_second(params, "spinning", 1)
    np.testing.assert_allclose(steady[0], steady[9], rtol=1e-2)
    assert abs(spinning[0] / steady[9] - 1.0) > 0.5  # the centred start is far from it: the check has teeth
    # Linear prediction: 2 |amplitude| per axis at the laser target.  Differences left: sampling of the pk-pk
    # (165 samples per revolution: 1 - cos(pi / 165) = 2e-4), RK4 at Omega dt = 0.04 (~1e-6) and the tilt
    # nonlinearity (tilts of ~1e-3 rad: ~1e-6); tolerance 1e-3.  With mu > 0 the prediction holds the pivot
    # friction as its exact equivalent damper of the circular whirl, so it is held to the same tolerance.
    predicted = steady_response(params).runout(params["h_laser"])[2]
    np.testing.assert_allclose(steady, predicted, rtol=1e-3)


def test_steady_start_follows_speed_and_unbalance_phase():
    params = resolve_params(overrides={"speed_hz": 40.0, "U": 2e-6, "unbalance_phase": 1.1, "l_e": 3e-3})
    result = simulate(params, duration_s=1.5, start="steady")
    response = steady_response(params)
    amplitude_x, amplitude_y = response.body_point_amplitude(params["h_laser"])
    np.testing.assert_allclose(result.harmonics_x_m[1], abs(amplitude_x), rtol=1e-3)
    np.testing.assert_allclose(result.harmonics_y_m[1], abs(amplitude_y), rtol=1e-3)


def test_steady_start_is_static_rest_without_unbalance():
    params = resolve_params(overrides={"U": 0.0})
    rest_state = RotorSimulation(params, start="spinning").state_vector
    steady_state = RotorSimulation(params, start="steady").state_vector
    np.testing.assert_allclose(steady_state, rest_state, atol=1e-15)


def test_unknown_start_names_the_choices():
    with pytest.raises(ParameterError, match="steady"):
        RotorSimulation(resolve_params(), start="centred")


def test_simulate_cli_starts_steady_by_default_and_takes_start():
    # mu = 0: without the pivot's friction damping the centred start's slow transient is largest
    command = [sys.executable, "-m", "mb_sim.cli", "simulate", "--duration", "1", "--set", "mu=0", "--json"]
    done = subprocess.run(command, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr

    summary = json.loads(done.stdout)
    params = resolve_params(overrides={"mu": 0.0})
    assert summary["start"] == "steady"
    np.testing.assert_allclose(summary["rro_um"] * 1e-6, steady_response(params).runout(params["h_laser"])[2],
                               rtol=1e-3)
    spinning = subprocess.run(command + ["--start", "spinning"], capture_output=True, text=True, check=False)
    assert spinning.returncode == 0, spinning.stderr
    assert json.loads(spinning.stdout)["start"] == "spinning"
    # the centred start leaves its slow whirl in the raw pk-pk (TIR); the steady start has none
    assert json.loads(spinning.stdout)["tir_um"] > summary["rro_um"] * 1.01 > summary["tir_um"]
    bad = subprocess.run(command + ["--start", "sideways"], capture_output=True, text=True, check=False)
    assert bad.returncode == 2 and "start" in bad.stderr
