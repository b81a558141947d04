"""The one definition of whole revolutions, order fit, synchronous average, RRO and TIR (mb_rig_common.quantities),
and the simulator's summary and the runout analysis agreeing on it."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mb_analysis.runout import runout_figures
from mb_rig_common.quantities import order_fit, runout, synchronous_average, whole_revolutions
from mb_sim.params import resolve_params
from mb_sim.steady import simulate

SAMPLES_PER_REV = 100
REVOLUTIONS = 200


def shaft_angle(n_samples, samples_per_rev=SAMPLES_PER_REV, start=0.0):
    """Shaft angle of a constant speed sampled ``samples_per_rev`` times per revolution."""
    return start + 2 * math.pi * np.arange(n_samples) / samples_per_rev


@pytest.mark.parametrize("extra", [0, 1, SAMPLES_PER_REV // 2, SAMPLES_PER_REV - 1])
def test_whole_revolutions_counts_the_revolutions_the_record_covers(extra):
    """A record of R N + e samples (N per revolution, 0 <= e < N) covers R whole revolutions in its first R N
    samples, whatever the sense of rotation, and the rule gives the same again on the record cut to them."""
    theta = shaft_angle(REVOLUTIONS * SAMPLES_PER_REV + extra, start=0.4)
    assert whole_revolutions(theta) == (REVOLUTIONS, REVOLUTIONS * SAMPLES_PER_REV)
    assert whole_revolutions(-theta) == (REVOLUTIONS, REVOLUTIONS * SAMPLES_PER_REV)
    revs, n = whole_revolutions(theta)
    assert whole_revolutions(theta[:n]) == (revs, n)


def test_whole_revolutions_with_a_fractional_number_of_samples_per_revolution():
    """60.5 Hz sampled at 10 kHz: L samples cover floor(L f / fs) revolutions; those need ceil(R fs / f) samples."""
    fs, speed = 10_000.0, 60.5
    for length in (166, 1000, 20_000, 20_001):
        theta = 2 * math.pi * speed * np.arange(length) / fs
        revs = math.floor(length * speed / fs)
        assert whole_revolutions(theta) == (revs, math.ceil(revs * fs / speed))
    assert whole_revolutions(2 * math.pi * speed * np.arange(165) / fs) == (0, 0)  # 0.998 revolution
    assert whole_revolutions(np.zeros(1)) == (0, 0)


def test_order_fit_recovers_the_orders_of_a_synthetic_signal():
    theta = shaft_angle(20 * SAMPLES_PER_REV)
    x = 3.0 + 5.0 * np.cos(theta + 0.4) + 0.7 * np.cos(3 * theta - 1.1)
    fit = order_fit(theta, np.column_stack((x, 2 * x)), (1, 2, 3))
    # noiseless over whole revolutions: exact to round-off
    assert_allclose(fit.amplitudes[:, 0], [5.0, 0.0, 0.7], atol=1e-12)
    assert_allclose(fit.amplitudes[:, 1], [10.0, 0.0, 1.4], atol=1e-12)
    assert_allclose(fit.phases_deg[[0, 2], 0], np.degrees([0.4, -1.1]), atol=1e-9)
    assert_allclose(fit.mean, [3.0, 6.0], rtol=1e-12)
    assert_allclose(fit.residual_rms, 0.0, atol=1e-12)


def test_rro_of_1x_and_2x_with_non_repeatable_motion():
    """x = A1 cos(theta) + A2 cos(2 theta), y = B1 sin(theta), plus white noise and an asynchronous whirl.

    For A1 < 4 A2 the maximum of x is A1 + A2 (theta = 0) and the minimum -A2 - A1^2 / (8 A2) (cos(theta) =
    -A1 / (4 A2)), so RRO_x = A1 + 2 A2 + A1^2 / (8 A2); RRO_y = 2 B1. The synchronous average over R revolutions
    keeps the repeatable part: white noise of sigma leaves sigma / sqrt(R) per bin, the asynchronous whirl of
    amplitude a at order r at most a / (R sin(pi r)); TIR keeps both.
    """
    a1, a2, b1 = 4e-6, 2e-6, 5e-6
    sigma, whirl, whirl_order = 0.1e-6, 3e-6, (math.sqrt(5) - 1) / 2
    theta = shaft_angle(REVOLUTIONS * SAMPLES_PER_REV)
    rng = np.random.default_rng(3)
    repeatable_x = a1 * np.cos(theta) + a2 * np.cos(2 * theta)
    repeatable_y = b1 * np.sin(theta)
    x = repeatable_x + whirl * np.cos(whirl_order * theta) + rng.normal(0, sigma, theta.size)
    y = repeatable_y + whirl * np.sin(whirl_order * theta) + rng.normal(0, sigma, theta.size)
    expected_x = a1 + 2 * a2 + a1**2 / (8 * a2)
    expected_y = 2 * b1
    # per extreme: 5 sigma of the bin mean and the whirl bound; the sampled grid misses the minimum of x by at most
    # x'' (pi / N)^2 / 2
    bound = 2 * (5 * sigma / math.sqrt(REVOLUTIONS) + whirl / (REVOLUTIONS * math.sin(math.pi * whirl_order)))
    grid = (a1 + 4 * a2) * (math.pi / SAMPLES_PER_REV) ** 2 / 2
    figures = runout(x, y, theta)
    assert figures.revolutions == REVOLUTIONS and figures.samples == theta.size
    assert_allclose(figures.rro_x, expected_x, atol=bound + grid)
    assert_allclose(figures.rro_y, expected_y, atol=bound + grid)
    assert_allclose(figures.rro, math.hypot(figures.rro_x, figures.rro_y), rtol=1e-15)
    # TIR: the whirl comes into phase with the extremes over 200 revolutions, adding close to 2 a
    assert figures.tir_x > expected_x + whirl and figures.tir_y > expected_y + whirl
    assert_allclose(figures.tir, math.hypot(figures.tir_x, figures.tir_y), rtol=1e-15)
    # without the non-repeatable part RRO and TIR coincide
    clean = runout(repeatable_x, repeatable_y, theta)
    assert_allclose([clean.rro_x, clean.rro_y], [clean.tir_x, clean.tir_y], rtol=1e-12)


def test_synchronous_average_refuses_less_than_a_revolution():
    with pytest.raises(ValueError, match="revolution"):
        synchronous_average(np.zeros(50), shaft_angle(50))


def test_simulator_summary_and_runout_analysis_agree_on_one_signal():
    """./rig simulate's figures and the runout analyzer's, on the same simulated laser-target record."""
    fs = 10_000.0
    result = simulate(resolve_params("wang2005", {"umf_2x": 0.01}), duration_s=1.5, sample_rate_hz=fs,
                      start="steady")
    analysis = runout_figures(result.laser_x, result.laser_y, fs, shaft_angle=result.spin_angle)
    assert analysis.ok and analysis.revolutions == result.revolutions
    # one function on one record: equal to round-off
    assert_allclose([analysis.rro_x_pkpk, analysis.rro_y_pkpk, analysis.rro_pkpk],
                    [result.rro_x_m, result.rro_y_m, result.rro_m], rtol=1e-12)
    assert_allclose([analysis.tir_x_pkpk, analysis.tir_y_pkpk, analysis.tir_pkpk],
                    [result.tir_x_m, result.tir_y_m, result.tir_m], rtol=1e-12)
    # the same order fit; the analysis fits orders 1-6 and the summary 1-3, nearly orthogonal over whole
    # revolutions
    for order in (1, 2):
        assert_allclose(analysis.x_spectrum.amplitudes[order], result.harmonics_x_m[order], rtol=1e-4)
    summary = result.to_dict()
    assert_allclose([summary["rro_um"], summary["tir_um"]], [result.rro_m * 1e6, result.tir_m * 1e6], rtol=1e-15)
    assert summary["tir_um"] >= summary["rro_um"]
