"""Instrument models against analytic expectations: quantisation, noise, anti-alias filter, decimation, blocks."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from mb_sensors.models import (
    GRAVITY,
    INSTRUMENTS,
    AntiAliasFilter,
    InstrumentChain,
    InstrumentParameterError,
    InstrumentSettings,
    TruthStreamTracker,
    decimate_block,
    decimation_ratio,
    quantise,
)

TRUTH_RATE = 10_000.0


def chain_for(instrument, **changes):
    settings = InstrumentSettings.defaults(instrument)
    for name, value in changes.items():
        setattr(settings, name, value)
    return InstrumentChain(INSTRUMENTS[instrument], settings, TRUTH_RATE)


def sine_amplitude(y, rate_hz, frequency_hz):
    """Least-squares 0-pk amplitude of a sinusoid of known frequency in each row of y."""
    t = np.arange(y.shape[-1]) / rate_hz
    basis = np.column_stack([np.sin(2 * np.pi * frequency_hz * t), np.cos(2 * np.pi * frequency_hz * t),
                             np.ones_like(t)])
    coefficients, *_ = np.linalg.lstsq(basis, np.atleast_2d(y).T, rcond=None)
    return np.hypot(coefficients[0], coefficients[1])


def test_datasheet_defaults_are_the_dissertation_numbers():
    assert_allclose(INSTRUMENTS["accelerometer"].channels[0].resolution, 1.6e-4 * 9.8, rtol=1e-12)
    assert GRAVITY == 9.8
    assert_allclose(INSTRUMENTS["laser_displacement"].channels[0].resolution, 0.5e-6, rtol=1e-12)
    torque = INSTRUMENTS["torque_meter"]
    assert_allclose(torque.channels[0].noise_sigma, 1e-5, rtol=1e-12)  # accuracy taken as 1 sigma
    assert_allclose(torque.channels[0].range_max, 5e-5, rtol=1e-12)
    assert torque.saturation_enabled is False  # capacity below the 4.2e-4 N m it is said to measure


@pytest.mark.parametrize("instrument", sorted(INSTRUMENTS))
def test_quantisation_step_equals_resolution(instrument):
    chain = chain_for(instrument, noise_sigma=np.zeros(len(INSTRUMENTS[instrument].channels)))
    resolution = chain.settings.resolution
    n = 20_000
    # a slow ramp crossing a few hundred steps of every channel
    ramp = np.linspace(0.0, 300.0, n)[None, :] * resolution[:, None]
    out = chain.process(ramp, 0).data
    for c, q in enumerate(resolution):
        levels = out[c] / q
        assert_allclose(levels, np.rint(levels), atol=1e-6)  # every sample on the grid
        steps = np.diff(out[c])
        assert_allclose(steps[steps != 0].min(), q, rtol=1e-9)  # consecutive levels one step apart


def test_quantise_leaves_unquantised_channel_alone():
    x = np.array([[0.12345, -0.2], [0.12345, -0.2]])
    out = quantise(x, np.array([0.1, 0.0]))
    assert_allclose(out[0], [0.1, -0.2], atol=1e-15)
    assert_array_equal(out[1], x[1])


@pytest.mark.parametrize("instrument", ["laser_displacement", "accelerometer", "load_cell", "hammer_force"])
def test_default_noise_is_resolution_limited(instrument):
    channel = INSTRUMENTS[instrument].channels[0]
    assert_allclose(channel.noise_sigma, channel.resolution / math.sqrt(12), rtol=1e-12)


@pytest.mark.parametrize("instrument", sorted(INSTRUMENTS))
def test_noise_sigma_as_stated(instrument):
    n_channels = len(INSTRUMENTS[instrument].channels)
    chain = chain_for(instrument, resolution=np.zeros(n_channels), aaf_enabled=False, sample_rate_hz=TRUTH_RATE)
    truth = np.full((n_channels, 200_000), 0.25)
    error = chain.process(truth, 0).data - truth
    # standard error of a standard deviation from 2e5 samples: 1/sqrt(4e5) = 0.16 %
    assert_allclose(error.std(axis=1), chain.settings.noise_sigma, rtol=0.01)
    assert_allclose(error.mean(axis=1), 0.0, atol=5 * chain.settings.noise_sigma.max() / math.sqrt(2e5))
    if n_channels > 1:
        assert abs(np.corrcoef(error)[0, 1]) < 0.01  # channels have independent noise


def test_noise_plus_quantisation_rms():
    """Rounding error of a signal spread over many steps is uniform and independent of the noise."""
    chain = chain_for("laser_displacement", aaf_enabled=False)
    q, sigma = chain.settings.resolution[0], chain.settings.noise_sigma[0]
    truth = np.tile(np.linspace(0.0, 1000 * q, 200_000), (2, 1))
    error = chain.process(truth, 0).data - truth
    assert_allclose(np.sqrt(np.mean(error**2, axis=1)), math.sqrt(sigma**2 + q**2 / 12), rtol=0.01)


def test_same_seed_same_noise_and_reseed_restarts_it():
    truth = np.zeros((1, 500))
    first = chain_for("load_cell", resolution=np.zeros(1)).process(truth, 0).data
    second_chain = chain_for("load_cell", resolution=np.zeros(1))
    assert_array_equal(second_chain.process(truth, 0).data, first)
    assert not np.array_equal(second_chain.process(truth, 500).data, first)
    second_chain.reset(reseed=True)
    assert_array_equal(second_chain.process(truth, 0).data, first)


@pytest.mark.parametrize("order", [2, 4, 6])
def test_anti_alias_filter_passes_band_and_attenuates_above_cutoff(order):
    cutoff = 0.4 * 1000.0  # default cutoff of a 1 kHz instrument
    n = 40_000
    t = np.arange(n) / TRUTH_RATE
    frequencies = np.array([cutoff / 10, cutoff, 2 * cutoff, 4 * cutoff])
    aaf = AntiAliasFilter(len(frequencies), TRUTH_RATE, cutoff, order)
    y = aaf.process(np.sin(2 * np.pi * frequencies[:, None] * t[None, :]))
    steady = slice(n // 4, None)  # after the start-up transient
    gains = np.array([sine_amplitude(y[k, steady], TRUTH_RATE, f)[0] for k, f in enumerate(frequencies)])
    assert_allclose(gains[0], 1.0, atol=0.005)  # pass band: within 0.5 % at a tenth of the cutoff
    assert_allclose(gains[1], 1 / math.sqrt(2), rtol=0.01)  # Butterworth: -3 dB at the cutoff
    # above the cutoff at least as steep as the analogue Butterworth 1/sqrt(1 + (f/fc)^(2n))
    analogue = 1 / np.sqrt(1 + (frequencies[2:] / cutoff) ** (2 * order))
    assert np.all(gains[2:] <= analogue * 1.01)
    assert_allclose(gains, [aaf.gain_at(f) for f in frequencies], rtol=0.01, atol=1e-4)


@pytest.mark.parametrize("order", [1, 4, 7])
def test_anti_alias_filter_equals_scipy_sosfilt(order):
    from scipy import signal
    rng = np.random.default_rng(3)
    x = rng.standard_normal((3, 5000)) + 2.0
    aaf = AntiAliasFilter(3, TRUTH_RATE, 400.0, order)
    y = np.concatenate([aaf.process(x[:, i:i + 100]) for i in range(0, 5000, 100)], axis=1)
    reference, _ = signal.sosfilt(aaf.sos, x, axis=-1, zi=signal.sosfilt_zi(aaf.sos)[:, None, :] * x[None, :, :1])
    assert_allclose(y, reference, rtol=0, atol=1e-12)


def test_decimated_tone_above_nyquist_is_suppressed():
    """A 900 Hz tone measured at 1 kHz would alias to 100 Hz at full amplitude; the filter holds it down."""
    chain = chain_for("torque_meter", noise_sigma=np.zeros(1), resolution=np.zeros(1))
    n = 40_000
    t = np.arange(n) / TRUTH_RATE
    out = chain.process(np.sin(2 * np.pi * 900.0 * t)[None, :], 0).data
    alias = sine_amplitude(out[0, 1000:], 1000.0, 100.0)[0]
    assert alias < 0.05
    assert_allclose(alias, chain.aaf.gain_at(900.0), rtol=0.02)


def test_filter_starts_at_the_first_sample():
    """A constant input passes unchanged from the first sample: no start-up step."""
    aaf = AntiAliasFilter(2, TRUTH_RATE, 400.0, 4)
    x = np.tile([[2.58], [-1e-5]], (1, 300))
    assert_allclose(aaf.process(x), x, rtol=1e-12)


@pytest.mark.parametrize("instrument", sorted(INSTRUMENTS))
@pytest.mark.parametrize("block", [100, 37])
def test_block_split_invariance(instrument, block):
    n_channels = len(INSTRUMENTS[instrument].channels)
    rng = np.random.default_rng(7)
    n = 10_000
    t = np.arange(n) / TRUTH_RATE
    scale = INSTRUMENTS[instrument].channels[0].resolution * 1e3
    truth = scale * (np.sin(2 * np.pi * 60.5 * t) + 0.3 * rng.standard_normal((n_channels, n)) + 1.0)
    whole = chain_for(instrument).process(truth, 0)
    split_chain = chain_for(instrument)
    pieces = [split_chain.process(truth[:, i:i + block], i) for i in range(0, n, block)]
    kept = [p for p in pieces if p.data.shape[1]]
    for previous, following in zip(kept, kept[1:]):
        assert following.first_index == previous.first_index + previous.data.shape[1]  # continuous index
    assert kept[0].first_index == whole.first_index == 0
    assert_allclose(np.concatenate([p.data for p in kept], axis=1), whole.data, rtol=0, atol=1e-12 * scale)


def test_decimation_keeps_truth_indices_divisible_by_the_ratio():
    truth = np.arange(25, dtype=float)[None, :] + 1000.0
    y, first, offset = decimate_block(truth, 1003, 10)
    assert (first, offset) == (101, 7)
    assert_array_equal(y[0], [1007.0, 1017.0])  # truth samples at indices 1010 and 1020


def test_decimation_ratio_errors_name_the_parameter():
    assert decimation_ratio(10_000.0, 1_000.0) == 10
    assert decimation_ratio(10_000.0, 10_000.0) == 1
    with pytest.raises(InstrumentParameterError, match=r"'sample_rate_hz' = 3000.0 .*divided by an integer"):
        decimation_ratio(10_000.0, 3_000.0)
    with pytest.raises(InstrumentParameterError, match=r"'sample_rate_hz' = 20000.0 .*\(0, 10000\]"):
        decimation_ratio(10_000.0, 20_000.0)
    with pytest.raises(InstrumentParameterError, match="sample_rate_hz"):
        chain_for("laser_displacement", sample_rate_hz=3_000.0)


def test_bad_settings_are_refused_with_the_parameter_name():
    with pytest.raises(InstrumentParameterError, match=r"'noise_sigma' = -1.0"):
        chain_for("load_cell", noise_sigma=np.array([-1.0]))
    with pytest.raises(InstrumentParameterError, match=r"'location' = 'ceiling'.*\['base', 'rotor'\]"):
        chain_for("accelerometer", location="ceiling")
    with pytest.raises(InstrumentParameterError, match=r"'angle_resolution'"):
        chain_for("tachometer", resolution=np.array([0.01, np.nan]))


def test_saturation_clips_and_counts():
    chain = chain_for("torque_meter", saturation_enabled=True, aaf_enabled=False, noise_sigma=np.zeros(1),
                      resolution=np.zeros(1), sample_rate_hz=TRUTH_RATE)
    truth = np.array([[1e-5, 4.2e-4, -6e-5, 2e-5]])
    out = chain.process(truth, 0)
    assert_allclose(out.data[0], [1e-5, 5e-5, -5e-5, 2e-5], rtol=1e-12)
    assert out.saturated == 2


def test_base_accelerometer_is_minus_bearing_force_over_base_mass():
    chain = chain_for("accelerometer", location="base", base_mass=0.5, aaf_enabled=False,
                      noise_sigma=np.zeros(2), resolution=np.zeros(2))
    assert chain.source_channels == ("bearing_force_x", "bearing_force_y")
    force = np.array([[0.023, -0.01], [0.0, 0.005]])
    assert_allclose(chain.process(force, 0).data, -force / 0.5, rtol=1e-12)


def test_non_finite_truth_is_refused():
    with pytest.raises(ValueError, match="laser_y"):
        chain_for("laser_displacement").process(np.array([[0.0, 1e-6], [np.nan, 0.0]]), 0)


def test_stream_tracker_sees_gaps_and_resets():
    tracker = TruthStreamTracker()
    assert tracker.observe(500, 100).kind == "first"
    assert tracker.observe(600, 100).kind == "continuous"
    gap = tracker.observe(1000, 100)
    assert (gap.kind, gap.missing) == ("gap", 300)
    assert tracker.observe(0, 100).kind == "reset"
    assert tracker.observe(100, 100).kind == "continuous"
