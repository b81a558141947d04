"""H1 estimate and half-power damping on synthetic hammer tests with known truth."""

import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from test_damping import FS, accelerometer, hammer_force, modal_response

from mb_analysis.frf import h1_estimate, half_power_damping


def hits(modes, n_hits, rng, duration_s=8.0, output="acceleration", noise=None):
    """Force and response of n_hits hammer hits of varying strength."""
    n = int(duration_s * FS)
    forces, responses = [], []
    for _ in range(n_hits):
        force = hammer_force(n, FS, t_hit=0.05, peak_n=rng.uniform(0.5, 1.5))
        resp = modal_response(modes, force, FS, output=output)
        forces.append(force)
        responses.append(noise(resp, rng))
    return np.array(forces), np.array(responses)


def laser(x, rng):
    """Laser displacement: 0.3 um noise, 0.5 um resolution."""
    return 0.5e-6 * np.round((x + rng.normal(0.0, 0.3e-6, x.size)) / 0.5e-6)


@pytest.mark.parametrize("zeta", [0.02, 0.0655, 0.2])
def test_half_power_accelerance_matches_known_zeta(zeta):
    rng = np.random.default_rng(9)
    force, acc = hits([(23.5, zeta, 0.071)], 5, rng, noise=accelerometer)
    frf = h1_estimate(force, acc, FS, response_kind="acceleration")
    assert frf.kind == "accelerance" and frf.n_averages == 5
    # H1 at the natural frequency of an SDOF accelerance is j wn / c in magnitude wn / c.
    wn = 2 * math.pi * 23.5
    assert_allclose(abs(frf.h1[np.argmin(abs(frf.frequencies_hz - 23.5))]), wn / (2 * zeta * wn * 0.071),
                    rtol=0.05)
    z, fn = half_power_damping(frf)
    # Tolerances: zeta 10 % relative (frequency resolution 1/32 Hz after padding, noise), fn 0.5 %.
    assert_allclose(z, zeta, rtol=0.10)
    assert_allclose(fn, 23.5, rtol=0.005)
    assert frf.coherence_at(fn) > 0.99


def test_half_power_receptance_from_laser():
    rng = np.random.default_rng(10)
    force, x = hits([(23.5, 0.0655, 0.071)], 3, rng, output="displacement", noise=laser)
    frf = h1_estimate(force, x, FS, response_kind="displacement")
    assert frf.kind == "receptance"
    z, fn = half_power_damping(frf)
    assert_allclose(z, 0.0655, rtol=0.10)
    assert_allclose(fn, 23.5, rtol=0.005)


def test_two_modes_with_band():
    rng = np.random.default_rng(11)
    force, acc = hits([(23.8, 0.0655, 0.071), (6.7, 0.05, 0.071 * 2.5)], 3, rng, noise=accelerometer)
    frf = h1_estimate(force, acc, FS)
    # The other mode's tail adds to each peak's flank, so the single-mode formulas are looser here: zeta 10 %,
    # fn 1 %.
    z, fn = half_power_damping(frf, f_range=(15.0, 40.0))
    assert_allclose(z, 0.0655, rtol=0.10)
    assert_allclose(fn, 23.8, rtol=0.01)
    z2, fn2 = half_power_damping(frf, f_range=(3.0, 12.0))
    assert_allclose(z2, 0.05, rtol=0.10)
    assert_allclose(fn2, 6.7, rtol=0.01)


def test_single_hit_coherence_is_trivially_one_and_unbracketed_peak_gives_none():
    rng = np.random.default_rng(12)
    force, acc = hits([(23.5, 0.0655, 0.071)], 1, rng, noise=accelerometer)
    frf = h1_estimate(force[0], acc[0], FS)
    assert_allclose(frf.coherence[1:2000], 1.0, atol=1e-9)
    # A band that cuts the peak off on one side has no half-power point there.
    assert half_power_damping(frf, f_range=(23.5, 40.0)) == (None, None)
    json.dumps(frf.to_dict(), allow_nan=False)


def test_bad_arguments_name_the_parameter():
    with pytest.raises(ValueError, match="response_kind"):
        h1_estimate(np.zeros(100), np.zeros(100), FS, response_kind="jerk")
    with pytest.raises(ValueError, match="same shape"):
        h1_estimate(np.zeros(100), np.zeros(99), FS)
    with pytest.raises(ValueError, match="finite"):
        h1_estimate(np.full(100, np.nan), np.zeros(100), FS)
