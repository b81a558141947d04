"""Cross-coupled stiffness: instability thresholds of the linear model against the nonlinear time domain."""

import numpy as np
import pytest

from mb_sim.linear import critical_cross_coupling, instability_onset, max_real_part, modal
from mb_sim.params import ParameterError, resolve_params
from mb_sim.simulation import RotorSimulation


def growth_rate_in_time_domain(params):
    """Exponential rate [1/s] of the orbit radius after a 10 um kick along the least-damped mode (U = mu = 0).

    Only the initial condition comes from the linear model; the rate is fitted to ln |X + iY| of the CM in the
    nonlinear run (a forward circular mode of an isotropic rotor: the radius is exactly exponential).
    """
    mode = max(modal(params).modes, key=lambda m: m.eigenvalue.real)
    shape = 1e-5 * mode.shape
    sim = RotorSimulation(params, start="spinning")
    sim.set_linear_state(shape.real, (mode.eigenvalue * shape).real)
    block = sim.advance(2000, 1000.0)
    late = block.times > 0.2  # the other modes, excited at round-off level, have died out
    radius = np.hypot(block["cm_x"], block["cm_y"])[late]
    return np.polyfit(block.times[late], np.log(radius), 1)[0]


def test_critical_cross_coupling_matches_the_time_domain():
    params = resolve_params(overrides={"mu": 0.0, "U": 0.0})
    threshold = critical_cross_coupling(params, 60.5)
    assert threshold.status == "ok" and threshold.whirl == "forward"
    assert 20.0 < threshold.frequency_hz < 27.0  # the cylindrical mode (23.4 Hz) is the one driven unstable
    k_values = threshold.value * np.array([0.9, 0.95, 1.05, 1.1])
    rates = [growth_rate_in_time_domain({**params, "k_c": k_c}) for k_c in k_values]
    assert rates[0] < 0 < rates[-1]
    # zero of a quadratic through the four rates (Re lambda bends with k_c: a straight line is 0.5 % off)
    roots = np.roots(np.polyfit(k_values, rates, 2))
    root = min(roots[np.isreal(roots)].real, key=lambda r: abs(r - threshold.value))
    np.testing.assert_allclose(root, threshold.value, rtol=0.05)


def test_negative_cross_coupling_drives_the_backward_conical_mode():
    params = resolve_params(overrides={"mu": 0.0, "U": 0.0})
    threshold = critical_cross_coupling(params, 60.5, sign=-1.0)
    assert threshold.value < 0 and threshold.whirl == "backward" and threshold.frequency_hz < 1.0
    # the crossing is a root of the largest real part, stable on the near side
    np.testing.assert_allclose(max_real_part({**params, "k_c": threshold.value}, 60.5), 0.0, atol=1e-9)
    assert max_real_part({**params, "k_c": 0.9 * threshold.value}, 60.5) < 0


def test_instability_onset_is_consistent_with_the_k_c_threshold():
    params = resolve_params(overrides={"mu": 0.0, "U": 0.0, "k_c": -5.0})
    onset = instability_onset(params, max_speed_hz=200.0)
    assert onset.status == "ok" and onset.crossings[0][1] == "destabilising"
    assert max_real_part(params, 0.95 * onset.value) < 0 < max_real_part(params, 1.05 * onset.value)
    threshold = critical_cross_coupling(params, onset.value, sign=-1.0)
    np.testing.assert_allclose(threshold.value, -5.0, rtol=1e-6)


def test_without_cross_coupling_no_onset_and_bad_input_is_named():
    params = resolve_params(overrides={"mu": 0.0})
    assert instability_onset(params, max_speed_hz=200.0).value is None
    with pytest.raises(ParameterError, match="max_speed_hz"):
        instability_onset(params, max_speed_hz=-1.0)
    with pytest.raises(ParameterError, match="sign"):
        critical_cross_coupling(params, 60.5, sign=2.0)
