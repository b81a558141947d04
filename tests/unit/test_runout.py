"""Order spectrum and RRO on synthetic laser records with known harmonics.

The laser of section 2.3 resolves 0.5 um: records are quantised to that step after white noise of 0.3 um RMS.
"""

import json
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mb_analysis.runout import RunoutStatus, order_spectrum, runout_figures

LASER_RESOLUTION = 0.5e-6  # m
LASER_NOISE_RMS = 0.3e-6  # m
FS = 10000.0  # Hz


def laser(x, rng):
    noisy = x + rng.normal(0.0, LASER_NOISE_RMS, x.size)
    return LASER_RESOLUTION * np.round(noisy / LASER_RESOLUTION)


def varying_shaft_angle(duration_s, speed_hz=60.5, wobble=0.02, wobble_hz=1.3):
    """Shaft angle [rad] of a speed that varies by +/- wobble (relative) at wobble_hz."""
    t = np.arange(int(duration_s * FS)) / FS
    theta = 2 * math.pi * speed_hz * (t - wobble / (2 * math.pi * wobble_hz) * np.cos(2 * math.pi * wobble_hz * t))
    return t, theta - theta[0] + 0.3


def harmonic_signal(theta, harmonics, offset=0.0):
    """sum_k A_k cos(k theta + phi_k) for harmonics {k: (A_k, phi_k_deg)}."""
    return offset + sum(a * np.cos(k * theta + math.radians(p)) for k, (a, p) in harmonics.items())


def test_1x_amplitude_and_phase_with_varying_speed():
    rng = np.random.default_rng(11)
    _, theta = varying_shaft_angle(1.0)
    truth = {1: (28e-6, 37.0), 2: (2.0e-6, -120.0), 3: (1.2e-6, 75.0)}
    x = laser(harmonic_signal(theta, truth, offset=5e-6), rng)
    # The tachometer's angle is wrapped to [0, 2 pi), as an encoder gives it.
    spec = order_spectrum(x, FS, shaft_angle=np.mod(theta, 2 * math.pi))
    assert spec.ok, spec.status_text
    # Tolerances: 1X amplitude 1 %, phase 1 degree; 2X and 3X amplitude 5 %, phase 3 degrees.
    assert_allclose(spec.amplitudes[1], 28e-6, rtol=0.01)
    assert abs(spec.phases_deg[1] - 37.0) < 1.0
    assert_allclose([spec.amplitudes[2], spec.amplitudes[3]], [2.0e-6, 1.2e-6], rtol=0.05)
    assert abs(spec.phases_deg[2] + 120.0) < 3.0 and abs(spec.phases_deg[3] - 75.0) < 3.0
    assert set(spec.significant) == {1, 2, 3}
    assert_allclose(spec.mean, 5e-6, atol=0.05e-6)


def test_speed_only_misreads_a_varying_speed_shaft_angle_does_not():
    # The same record analysed with the mean speed alone: the 1X estimate is worse than with the angle.
    rng = np.random.default_rng(12)
    _, theta = varying_shaft_angle(1.0, wobble=0.02)
    x = laser(harmonic_signal(theta, {1: (28e-6, 37.0)}), rng)
    with_angle = order_spectrum(x, FS, shaft_angle=theta)
    with_speed = order_spectrum(x, FS, speed_hz=60.5)
    assert abs(with_angle.amplitudes[1] - 28e-6) < 0.2 * abs(with_speed.amplitudes[1] - 28e-6)


def test_constant_speed_from_speed_hz():
    rng = np.random.default_rng(13)
    t = np.arange(int(0.5 * FS)) / FS
    theta = 2 * math.pi * 60.5 * t
    x = laser(harmonic_signal(theta, {1: (20e-6, -60.0), 3: (1.0e-6, 10.0)}), rng)
    spec = order_spectrum(x, FS, speed_hz=60.5)
    assert_allclose(spec.amplitudes[1], 20e-6, rtol=0.01)
    assert abs(spec.phases_deg[1] + 60.0) < 1.0
    assert spec.revolutions == 30  # 30.25 revolutions recorded, 30 whole ones used
    assert_allclose(spec.speed_hz, 60.5, rtol=0.005)
    assert 3 in spec.significant and 2 not in spec.significant


@pytest.mark.parametrize("seed", range(5))
def test_absent_orders_are_not_invented(seed):
    rng = np.random.default_rng(100 + seed)
    _, theta = varying_shaft_angle(1.0)
    x = laser(harmonic_signal(theta, {1: (28e-6, 10.0)}), rng)
    spec = order_spectrum(x, FS, shaft_angle=theta)
    assert spec.significant == (1,)
    # The absent orders come out at the noise level, far under the laser's resolution.
    assert max(spec.amplitudes[k] for k in (2, 3, 4, 5, 6)) < 0.1e-6


def test_runout_figures_circular_orbit():
    rng = np.random.default_rng(21)
    _, theta = varying_shaft_angle(1.0)
    r1, r2 = 25e-6, 2e-6
    # Forward circular 1X orbit plus an X-only 2X line: radial 0-pk of 1X = r1, of 2X = r2.
    x = laser(r1 * np.cos(theta) + r2 * np.cos(2 * theta), rng)
    y = laser(r1 * np.sin(theta), rng)
    res = runout_figures(x, y, FS, shaft_angle=theta)
    assert res.ok
    assert_allclose(res.radial_amplitudes[1], r1, rtol=0.01)
    assert_allclose(res.forward_amplitudes[1], r1, rtol=0.01)
    assert res.backward_amplitudes[1] < 0.01 * r1
    assert_allclose(res.radial_amplitudes[2], r2, rtol=0.05)
    # pk-pk over whole revolutions: the exact extremes of the noiseless signals, within the noise and quantum.
    n = res.x.size
    clean_x = r1 * np.cos(theta[:n]) + r2 * np.cos(2 * theta[:n])
    assert_allclose(res.rro_x_pkpk, np.ptp(clean_x), atol=3e-6)
    assert_allclose(res.rro_y_pkpk, 2 * r1, atol=3e-6)
    assert_allclose(res.rro_pkpk, math.hypot(res.rro_x_pkpk, res.rro_y_pkpk), rtol=1e-12)
    d = res.to_dict()
    json.dumps(d, allow_nan=False)
    assert {"1X", "2X", "3X"} <= set(d["harmonics_um"])
    assert_allclose(d["harmonics_um"]["1X"], r1 * 1e6, rtol=0.01)
    assert_allclose(d["rro_um"], res.rro_pkpk * 1e6)
    assert "1X" in d["significant"] and "3X" not in d["significant"]


@pytest.mark.parametrize("case,expected", [("gap", RunoutStatus.GAP), ("short", RunoutStatus.TOO_SHORT),
                                           ("no_speed", RunoutStatus.NO_SPEED),
                                           ("stopped", RunoutStatus.NO_SPEED)])
def test_bad_records_give_status(case, expected):
    rng = np.random.default_rng(31)
    t = np.arange(2000) / FS
    x = laser(20e-6 * np.cos(2 * math.pi * 60.5 * t), rng)
    kwargs = {"speed_hz": 60.5}
    if case == "gap":
        x[100:120] = np.nan
    elif case == "short":
        x = x[:100]  # 0.6 revolution
    elif case == "no_speed":
        kwargs = {}
    else:
        kwargs = {"shaft_angle": np.zeros_like(x)}
    res = runout_figures(x, x, FS, **kwargs)
    assert res.status == expected and res.status_text
    d = res.to_dict()
    json.dumps(d, allow_nan=False)
    assert d["rro_um"] is None
    assert order_spectrum(x, FS, **kwargs).status == expected


def test_bad_arguments_name_the_parameter():
    with pytest.raises(ValueError, match="orders"):
        order_spectrum(np.zeros(100), FS, speed_hz=60.5, orders=(0, 1))
    with pytest.raises(ValueError, match="shaft_angle"):
        order_spectrum(np.zeros(100), FS, shaft_angle=np.zeros(50))


def test_plots(tmp_path):
    rng = np.random.default_rng(41)
    _, theta = varying_shaft_angle(0.3)
    res = runout_figures(laser(20e-6 * np.cos(theta), rng), laser(20e-6 * np.sin(theta), rng), FS,
                         shaft_angle=theta)
    for name in ("plot_time", "plot_orbit", "plot_spectrum"):
        ax = getattr(res, name)()
        ax.figure.savefig(tmp_path / f"{name}.png")
        assert (tmp_path / f"{name}.png").stat().st_size > 0
    res.x_spectrum.plot_spectrum(scale=1e6, unit="[um]")


def test_rro_is_the_peak_to_peak_of_the_synchronous_average():
    """Sensor noise inflates the raw peak-to-peak (TIR); the repeatable part is the revolution average's."""
    fs, speed, revs = 10_000.0, 60.5, 40
    t = np.arange(int(fs * revs / speed) + 1) / fs
    theta = 2 * np.pi * speed * t
    rng = np.random.default_rng(7)
    x = 17e-6 * np.cos(theta) + 2e-6 * np.cos(2 * theta + 0.3)
    y = 17e-6 * np.sin(theta)
    clean = runout_figures(x, y, fs, shaft_angle=theta)
    noisy = runout_figures(x + rng.normal(0, 0.3e-6, t.size), y + rng.normal(0, 0.3e-6, t.size), fs,
                           shaft_angle=theta)
    assert_allclose(clean.rro_x_pkpk, np.ptp(x[: int(fs * 40 / speed)]), rtol=1e-3)
    assert_allclose(noisy.rro_pkpk, clean.rro_pkpk, rtol=0.005)
    assert noisy.tir_x_pkpk > clean.rro_x_pkpk + 1.0e-6  # about +-3 sigma of noise on the raw record
