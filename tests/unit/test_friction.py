"""Friction line fit on synthetic torque-meter data (accuracy 1e-5 N m, section 2.4)."""

import json

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mb_analysis.friction import BALL_BEARING_FIG_2_16, FrictionStatus, fit_friction_curve

TORQUE_ACCURACY = 1e-5  # N m
SPEEDS = np.array([3000.0, 4000.0, 5000.0, 6000.0])


def measured(slope, intercept, rng, repeats=10000):
    """Mean and standard error of `repeats` readings per speed (10 s at 1 kHz), each with 1e-5 N m noise.

    The intercept is an extrapolation to 0 rpm from 3000-6000 rpm: its 1-sigma is about twice a point's standard
    error, so 2 % of 3e-5 N m asks for 1e-7 N m per point, i.e. some 10^4 readings.
    """
    readings = slope * SPEEDS[:, None] + intercept + rng.normal(0, TORQUE_ACCURACY, (SPEEDS.size, repeats))
    return readings.mean(axis=1), readings.std(axis=1, ddof=1) / np.sqrt(repeats)


def test_reference_is_the_dissertation_point_on_a_line_through_origin():
    assert_allclose(BALL_BEARING_FIG_2_16.torque_nm(3840.0), 4.209e-4, rtol=1e-12)
    assert BALL_BEARING_FIG_2_16.intercept_nm == 0.0


@pytest.mark.parametrize("weighted", [True, False])
def test_slope_and_intercept_within_2_percent(weighted):
    rng = np.random.default_rng(2)
    slope, intercept = 5.0e-8, 3.0e-5  # N m/rpm, N m: an MB motor below the ball-bearing line
    torques, sem = measured(slope, intercept, rng)
    fit = fit_friction_curve(SPEEDS, torques, torque_std=sem if weighted else None)
    assert fit.ok
    assert_allclose(fit.slope_nm_per_rpm, slope, rtol=0.02)
    assert_allclose(fit.intercept_nm, intercept, rtol=0.02)
    # The uncertainties are those of the least-squares covariance: the errors lie within 4 sigma of them.
    assert abs(fit.slope_nm_per_rpm - slope) < 4 * fit.slope_uncertainty
    assert abs(fit.intercept_nm - intercept) < 4 * fit.intercept_uncertainty
    assert fit.r_squared > 0.999
    expected_ratio = (slope * 3840 + intercept) / 4.209e-4
    assert_allclose(fit.ratio_to_reference, expected_ratio, rtol=0.01)


def test_uncertainty_matches_analytic_for_known_sigma():
    # Unit weights sigma: var(slope) = sigma^2 / sum((x - mean x)^2) exactly.
    fit = fit_friction_curve(SPEEDS, 1e-7 * SPEEDS, torque_std=1e-5)
    assert_allclose(fit.slope_uncertainty, 1e-5 / np.sqrt(np.sum((SPEEDS - SPEEDS.mean()) ** 2)), rtol=1e-10)
    assert_allclose(fit.slope_nm_per_rpm, 1e-7, rtol=1e-10)
    assert_allclose(fit.intercept_nm, 0.0, atol=1e-15)


def test_bad_inputs_give_status_and_errors():
    assert fit_friction_curve([3000.0], [1e-4]).status == FrictionStatus.TOO_FEW_POINTS
    gap = fit_friction_curve([3000.0, np.nan, 5000.0], [1e-4, 2e-4, 3e-4])
    assert gap.status == FrictionStatus.GAP
    d = gap.to_dict()
    assert d["slope_nm_per_rpm"] is None
    two = fit_friction_curve([3000.0, 4000.0], [1e-4, 2e-4])
    assert two.ok and two.slope_uncertainty is None  # no scatter to estimate it from
    json.dumps(two.to_dict(), allow_nan=False)
    with pytest.raises(ValueError, match="torques_nm"):
        fit_friction_curve([1.0, 2.0], [1.0])
    with pytest.raises(ValueError, match="torque_std"):
        fit_friction_curve([1.0, 2.0], [1.0, 2.0], torque_std=0.0)


def test_to_dict_and_plot(tmp_path):
    rng = np.random.default_rng(3)
    torques, sem = measured(5e-8, 3e-5, rng)
    fit = fit_friction_curve(SPEEDS, torques, sem)
    d = fit.to_dict()
    json.dumps(d, allow_nan=False)
    for key in ("speeds_rpm", "torques_nm", "slope_nm_per_rpm", "intercept_nm", "slope_uncertainty",
                "intercept_uncertainty", "ratio_to_reference", "reference_name"):
        assert d[key] is not None
    assert d["reference_name"] == "ball_bearing_fig_2_16"
    ax = fit.plot_friction()
    ax.figure.savefig(tmp_path / "friction.png")
    assert (tmp_path / "friction.png").stat().st_size > 0
