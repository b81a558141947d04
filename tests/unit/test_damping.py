"""Log-decrement damping fit on synthetic hammer tests with known truth and datasheet-level noise.

The accelerometer of section 2.3 resolves 1.6e-4 G = 1.57e-3 m/s^2: the records are quantised to that step and
carry white noise of the same order (1e-3 m/s^2 RMS).
"""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import signal as sps

from mb_analysis.damping import DampingStatus, log_decrement, zeta_from_delta

ACCEL_RESOLUTION = 1.6e-4 * 9.80665  # m/s^2
ACCEL_NOISE_RMS = 1e-3  # m/s^2
FS = 2000.0  # Hz


def modal_response(modes, force, fs, output="acceleration"):
    """Response of uncoupled SDOF modes to a sampled force.

    Parameters
    ----------
    modes : list of (fn_hz, zeta, modal_mass_kg)
    force : ndarray, sampled force [N] (linear between samples, as lsim assumes)
    output : "acceleration" or "displacement"
    """
    t = np.arange(force.size) / fs
    total = np.zeros_like(force)
    for fn, zeta, mass in modes:
        wn = 2.0 * math.pi * fn
        a = [[0.0, 1.0], [-wn**2, -2.0 * zeta * wn]]
        b = [[0.0], [1.0 / mass]]
        if output == "acceleration":
            c, d = [[-wn**2, -2.0 * zeta * wn]], [[1.0 / mass]]
        else:
            c, d = [[1.0, 0.0]], [[0.0]]
        _, y, _ = sps.lsim((a, b, c, d), force, t)
        total += y
    return total


def hammer_force(n, fs, t_hit=0.2, peak_n=2.0, duration_s=2e-3):
    """Half-sine hammer pulse sampled at fs."""
    t = np.arange(n) / fs
    tau = t - t_hit
    return np.where((tau >= 0) & (tau <= duration_s), peak_n * np.sin(math.pi * tau / duration_s), 0.0)


def accelerometer(a, rng):
    """Datasheet accelerometer: white noise then quantisation to the resolution."""
    noisy = a + rng.normal(0.0, ACCEL_NOISE_RMS, a.size)
    return ACCEL_RESOLUTION * np.round(noisy / ACCEL_RESOLUTION)


def hammer_record(modes, duration_s, rng, accel_0pk=1.0):
    """Force and accelerometer record of a hit sized so that the first mode rings at about accel_0pk [m/s^2]."""
    n = int(duration_s * FS)
    fn, _, mass = modes[0]
    impulse = mass * accel_0pk / (2 * math.pi * fn)  # N s: a = (J / m) wn for a short hit
    duration = 2e-3
    force = hammer_force(n, FS, peak_n=impulse * math.pi / (2 * duration), duration_s=duration)
    return force, accelerometer(modal_response(modes, force, FS), rng)


def test_zeta_from_delta_is_exact_inverse():
    # delta = 2 pi zeta / sqrt(1 - zeta^2) for a viscous SDOF decay.
    zetas = np.array([0.001, 0.0655, 0.3, 0.7])
    deltas = 2 * math.pi * zetas / np.sqrt(1 - zetas**2)
    assert_allclose([zeta_from_delta(d) for d in deltas], zetas, rtol=1e-12)


@pytest.mark.parametrize("fn_hz", [6.7, 23.5])
@pytest.mark.parametrize("zeta", [0.01, 0.03, 0.0655, 0.1, 0.2, 0.3])
def test_single_mode_zeta_and_fn(zeta, fn_hz):
    rng = np.random.default_rng(1234)
    mass = 0.071
    # A hit ringing at 1 m/s^2 (630 times the accelerometer's resolution); the record lasts 6 decay time
    # constants (at least 1 s).
    duration = min(max(6.0 / (zeta * 2 * math.pi * fn_hz), 1.0), 12.0)
    _, acc = hammer_record([(fn_hz, zeta, mass)], duration, rng)
    res = log_decrement(acc, FS, mass_kg=mass)
    assert res.status == DampingStatus.OK, res.status_text
    # Tolerances: zeta 3 % relative, natural frequency 0.5 %.
    assert_allclose(res.zeta, zeta, rtol=0.03)
    assert_allclose(res.fn_hz, fn_hz, rtol=0.005)
    assert res.peaks_used >= 4
    # The stated 1-sigma uncertainty covers the error within 4 sigma (it is not wildly optimistic).
    assert abs(res.zeta - zeta) < 4 * res.zeta_uncertainty + 1e-3 * zeta
    wn = 2 * math.pi * res.fn_hz
    assert_allclose(res.k_n_per_m, mass * wn**2, rtol=1e-12)
    assert_allclose(res.c_ns_per_m, 2 * mass * wn * res.zeta, rtol=1e-12)


def test_fit_starts_after_the_impulse():
    rng = np.random.default_rng(7)
    force, acc = hammer_record([(23.5, 0.0655, 0.071)], 2.0, rng)
    res = log_decrement(acc, FS)
    t_hit_end = np.nonzero(force)[0][-1] / FS
    assert res.fit_start_s > t_hit_end
    assert res.peak_times_s[0] > t_hit_end


def test_fit_stops_before_noise_floor():
    rng = np.random.default_rng(8)
    _, acc = hammer_record([(23.5, 0.0655, 0.071)], 4.0, rng)
    res = log_decrement(acc, FS)
    assert res.ok
    # Every peak used stands above the noise floor, and the decay reached the floor well before the end.
    assert np.min(np.abs(res.peak_values)) >= res.noise_floor
    assert res.peak_times_s[-1] < 2.0


def test_two_beating_modes_isolates_dominant():
    # Free-sliding rotor: cylindrical mode 23.8 Hz dominant, conical 6.7 Hz beating with it.
    rng = np.random.default_rng(42)
    modes = [(23.8, 0.0655, 0.071), (6.7, 0.05, 0.071 * 2.5)]
    _, acc = hammer_record(modes, 4.0, rng)
    raw = log_decrement(acc, FS, isolate="none")
    res = log_decrement(acc, FS)
    assert res.ok, res.status_text
    assert res.band_hz is not None and res.band_hz[0] > 6.7 and res.band_hz[1] > 23.8
    assert_allclose(res.fn_hz, 23.8, rtol=0.005)
    assert_allclose(res.zeta, 0.0655, rtol=0.03)
    # Without isolation the beating spoils the fit: shows the isolation is what makes it right.
    assert not (raw.ok and abs(raw.zeta - 0.0655) < 0.03 * 0.0655)


@pytest.mark.parametrize("case", ["gap", "short", "noise", "steady", "few"])
def test_bad_records_give_status_not_nan(case):
    rng = np.random.default_rng(3)
    t = np.arange(int(2.0 * FS)) / FS
    if case == "gap":
        _, x = hammer_record([(23.5, 0.0655, 0.071)], 2.0, rng)
        x[1500:1600] = np.nan
        expected = DampingStatus.GAP
    elif case == "short":
        x = rng.normal(size=20)
        expected = DampingStatus.TOO_SHORT
    elif case == "noise":
        x = accelerometer(np.zeros_like(t), rng)
        expected = (DampingStatus.NO_DECAY, DampingStatus.NOT_ENOUGH_PEAKS)
    elif case == "steady":
        x = accelerometer(0.5 * np.sin(2 * math.pi * 23.5 * t), rng)
        expected = DampingStatus.NO_DECAY
    else:
        # Heavy damping and a tiny hit: the decay sinks into the noise within its first peak (with two peaks the
        # damped-sinusoid fit takes it: see test_heavy_damping_by_the_damped_sinusoid_fit)
        _, x = hammer_record([(23.5, 0.4, 0.071)], 2.0, rng, accel_0pk=0.05)
        expected = DampingStatus.NOT_ENOUGH_PEAKS
    res = log_decrement(x, FS, mass_kg=0.071)
    expected = expected if isinstance(expected, tuple) else (expected,)
    assert res.status in expected, res.status_text
    assert res.status_text
    d = res.to_dict()
    assert d["zeta"] is None and d["k_n_per_m"] is None
    assert all(not (isinstance(v, float) and math.isnan(v)) for v in d.values())


def test_gap_reported_by_caller():
    rng = np.random.default_rng(4)
    _, x = hammer_record([(23.5, 0.0655, 0.071)], 2.0, rng)
    assert log_decrement(x, FS, gaps=1).status == DampingStatus.GAP


def test_bad_arguments_name_the_parameter():
    with pytest.raises(ValueError, match="sample_rate"):
        log_decrement(np.zeros(100), -1.0)
    with pytest.raises(ValueError, match="mass_kg"):
        log_decrement(np.zeros(100), FS, mass_kg=0.0)


def test_to_dict_and_plots(tmp_path):
    rng = np.random.default_rng(5)
    _, acc = hammer_record([(23.5, 0.0655, 0.071)], 2.0, rng)
    res = log_decrement(acc, FS, mass_kg=0.071)
    d = res.to_dict()
    assert d["status"] == "OK" and d["peaks_used"] == res.peaks_used
    assert_allclose(d["k_n_per_m"], 0.071 * (2 * math.pi * 23.5) ** 2, rtol=0.01)
    ax = res.plot_decay()
    res.plot_fit()
    ax.figure.savefig(tmp_path / "decay.png")
    assert (tmp_path / "decay.png").stat().st_size > 0


def unit_decay(fn, zeta, fs, noise, seed, duration_s=2.0):
    """A hammer test of one mode, its response scaled to 1 at its largest, with white noise of ``noise`` RMS."""
    n = int(duration_s * fs)
    a = modal_response([(fn, zeta, 0.071)], hammer_force(n, fs), fs)
    return a / np.max(np.abs(a)) + np.random.default_rng(seed).normal(0.0, noise, n)


@pytest.mark.parametrize("fn,zeta", [(56.6, 0.2258), (56.6, 0.286), (23.5, 0.15)])
def test_heavy_damping_by_the_damped_sinusoid_fit(fn, zeta):
    """Decays with three or four peaks above 0.5 % noise, at the accelerometer's 10 kHz: the time-domain fit
    gives zeta within 3 % and fn within 0.5 % (the issue-5 tolerances) for every seed; the log decrement alone
    missed fn by 0.51 % at zeta 0.2258 and refused zeta 0.286."""
    for seed in range(10):
        res = log_decrement(unit_decay(fn, zeta, 10_000.0, 0.005, seed), 10_000.0)
        assert res.ok and res.method == "damped_sinusoid_fit", res.status_text
        assert_allclose(res.zeta, zeta, rtol=0.03)
        assert_allclose(res.fn_hz, fn, rtol=0.005)


def test_damped_sinusoid_fit_uncertainty_matches_its_scatter():
    """The fit's 1-sigma (from its Jacobian, widened for the filtered noise's correlation) is the scatter of its
    estimates over independent noise, within a factor 1.6 either way."""
    fn, zeta = 56.6, 0.2258
    results = [log_decrement(unit_decay(fn, zeta, 10_000.0, 0.005, seed), 10_000.0) for seed in range(30)]
    scatter = np.std([r.zeta for r in results])
    stated = np.mean([r.zeta_uncertainty for r in results])
    assert 1 / 1.6 < stated / scatter < 1.6
    scatter_fn = np.std([r.fn_hz for r in results])
    stated_fn = np.mean([r.fn_hz_uncertainty for r in results])
    assert 1 / 1.6 < stated_fn / scatter_fn < 1.6 * 1.25  # fn's is a little conservative


def coulomb_decay(fn, friction_accel, x0, fs, duration_s):
    """Free decay of an oscillator with dry friction only: x'' + wn^2 x = -a_f sign(x'), from rest at x0.

    Piecewise exact: each half-cycle is a cosine about +-a_f / wn^2, its amplitude falling by 2 a_f / wn^2;
    it sticks when the amplitude is below a_f / wn^2."""
    wn = 2.0 * math.pi * fn
    d = friction_accel / wn**2
    t = np.arange(int(duration_s * fs)) / fs
    x = np.full(t.size, 0.0)
    amp, t0, side = x0, 0.0, 1.0
    while amp > d:
        centre = side * d  # moving toward -side: friction pushes toward +side
        t1 = t0 + math.pi / wn
        inside = (t >= t0) & (t < t1)
        x[inside] = centre + (side * amp - centre) * np.cos(wn * (t[inside] - t0))
        amp, t0, side = amp - 2.0 * d, t1, -side
    x[t >= t0] = side * amp
    return x


def test_a_linear_envelope_is_not_presented_as_viscous_damping():
    """Dry friction (the pivot's stick-slip) gives peaks on a straight line: status NOT_EXPONENTIAL, no zeta;
    a viscous decay with the same peak count stays OK."""
    fs = 10_000.0
    x = coulomb_decay(23.5, 2.0, 3e-3, fs, 2.0)  # 16 half-cycles before it sticks
    x = np.concatenate([np.zeros(2000), x]) + np.random.default_rng(1).normal(0.0, 1e-7, x.size + 2000)
    res = log_decrement(x, fs, trigger_index=2000)
    assert res.status == DampingStatus.NOT_EXPONENTIAL, res.status_text
    assert res.zeta is None and "straight line" in res.status_text
    viscous = log_decrement(unit_decay(23.5, 0.02, fs, 1e-4, 0), fs)
    assert viscous.ok and viscous.method == "log_decrement"
