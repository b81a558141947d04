"""Instrument models against analytic expectations: readings, ICP high-pass, DAQ decimation filter, noise density,
quantisation, keyphasor, blocks."""

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy import signal, stats

from mb_rig_common.keyphasor import keyphasor_edge_times, shaft_angle_from_keyphasor
from mb_sensors.models import (
    DAQ_PASSBAND,
    DAQ_STOPBAND,
    GRAVITY,
    INSTRUMENTS,
    DecimationFilter,
    InstrumentChain,
    InstrumentParameterError,
    InstrumentSettings,
    TruthStreamTracker,
    calibration_error,
    daq_decimation_taps,
    decimate_block,
    decimation_ratio,
    quantise,
)

TRUTH_RATE = 10_000.0


def chain_for(instrument, rate=None, options=None, **changes):
    """The instrument's chain; on a truth at ``rate``, by default TRUTH_RATE, or twice the instrument's rate where an
    analogue input with its DAQ filter samples at TRUTH_RATE (as rotor_sim's 20 kHz truth for the 10 kHz ones)."""
    settings = InstrumentSettings.defaults(instrument)
    for name, value in changes.items():
        setattr(settings, name, value)
    settings.options.update(options or {})
    if rate is None:
        analogue = settings.aaf_enabled and not INSTRUMENTS[instrument].counter
        rate = 2 * TRUTH_RATE if analogue and settings.sample_rate_hz >= TRUTH_RATE else TRUTH_RATE
    return InstrumentChain(INSTRUMENTS[instrument], settings, rate)


def quiet(instrument, **changes):
    """The instrument without noise, quantisation or calibration error (unless changed)."""
    n = len(INSTRUMENTS[instrument].channels)
    changes.setdefault("noise_density", np.zeros(n))
    changes.setdefault("resolution", np.zeros(n))
    if instrument == "torque_meter":
        changes.setdefault("options", {"accuracy": 0.0})
    return chain_for(instrument, **changes)


def n_sources(instrument):
    spec = INSTRUMENTS[instrument]
    return len(spec.sources[spec.default_location])


def run(chain, truth, block=100):
    """Process ``truth`` in blocks; the output samples and the output index of the first."""
    outs = [chain.process(truth[:, i:i + block], i) for i in range(0, truth.shape[1], block)]
    kept = [o for o in outs if o.data.shape[1]]
    return np.concatenate([o.data for o in kept], axis=1), kept[0].first_index


def phasor(y, t, frequency_hz):
    """Least-squares A exp(j phi) of A sin(2 pi f t + phi) (plus a constant) in the 1-D record y."""
    w = 2 * np.pi * frequency_hz * t
    basis = np.column_stack([np.sin(w), np.cos(w), np.ones_like(t)])
    (a, b, _), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return complex(a, b)


def test_datasheet_defaults_are_the_dissertation_numbers():
    assert_allclose(INSTRUMENTS["accelerometer"].channels[0].resolution, 1.6e-4 * 9.8, rtol=1e-12)
    assert GRAVITY == 9.8
    assert_allclose(INSTRUMENTS["laser_displacement"].channels[0].resolution, 0.5e-6, rtol=1e-12)
    torque = INSTRUMENTS["torque_meter"]
    # the accuracy is the bound of a systematic error, no longer a 1-sigma noise
    assert_allclose(InstrumentSettings.defaults("torque_meter").options["accuracy"], 1e-5, rtol=1e-12)
    assert_allclose(torque.channels[0].range_max, 5e-5, rtol=1e-12)
    assert torque.saturation_enabled is False  # capacity below the 4.2e-4 N m it is said to measure


@pytest.mark.parametrize("instrument", sorted(INSTRUMENTS))
def test_quantisation_step_equals_resolution(instrument):
    chain = chain_for(instrument, noise_density=np.zeros(len(INSTRUMENTS[instrument].channels)),
                      options={"accuracy": 0.0} if instrument == "torque_meter" else None)
    resolution = chain.settings.resolution
    n = 20_000
    # a slow ramp crossing a few hundred steps of every channel
    ramp = np.tile(np.linspace(0.0, 300.0, n) * resolution.max(), (n_sources(instrument), 1))
    out = chain.process(ramp, 0).data
    for c, q in enumerate(resolution):
        if q == 0:
            continue
        levels = out[c] / q
        assert_allclose(levels, np.rint(levels), atol=1e-6)  # every sample on the grid
        steps = np.diff(out[c])
        assert_allclose(np.abs(steps[steps != 0]).min(), q, rtol=1e-9)  # consecutive levels one step apart


def test_quantise_leaves_unquantised_channel_alone():
    x = np.array([[0.12345, -0.2], [0.12345, -0.2]])
    out = quantise(x, np.array([0.1, 0.0]))
    assert_allclose(out[0], [0.1, -0.2], atol=1e-15)
    assert_array_equal(out[1], x[1])


def test_the_lasers_noise_dithers_its_quantisation():
    """The laser's datasheet noise (half a step RMS) dithers its 0.5 um steps: averaged readings of a value between
    two steps give the value (within 2 % of a step), where the rounding alone would give the nearer step.

    With Gaussian noise of sigma = q/2 the mean of the rounded value differs from the value by at most
    (q/pi) exp(-2 pi^2 sigma^2 / q^2) = 0.23 % of q (the first term of its Fourier series)."""
    chain = chain_for("laser_displacement")
    q = chain.settings.resolution[0]
    assert_allclose(chain.noise_sigma, q / 2, rtol=1e-12)
    for fraction in (0.25, 0.45):
        truth = np.zeros((n_sources("laser_displacement"), 400_000))
        truth[0] = (7 + fraction) * q
        out = chain.process(truth, 0).data[0]
        assert abs(out.mean() / q - (7 + fraction)) < 0.02, fraction  # standard error 0.0012 q
        assert abs(quantise(truth[:1, :1], np.array([q]))[0, 0] / q - (7 + fraction)) >= 0.24  # undithered: off


@pytest.mark.parametrize("instrument", ["load_cell", "hammer_force"])
def test_resolution_only_instrument_counts_its_quantisation_once(instrument):
    """Where only a resolution is known the error of a fine ramp is the rounding alone: uniform, q^2/12.

    (Before, a Gaussian noise of q/sqrt(12) was added and then rounded: twice the variance.)
    """
    chain = chain_for(instrument)
    q = chain.settings.resolution[0]
    assert np.all(chain.settings.noise_density == 0)
    truth = np.zeros((n_sources(instrument), 2_000_000 // chain.ratio))
    truth[0] = np.linspace(0.0, 1234.5678 * q, truth.shape[1])  # no whole number of samples per step
    out = chain.process(truth, 0)
    j = out.first_index + np.arange(out.data.shape[1])
    past_start = j * chain.ratio >= chain.latency  # the filter holds the first sample backwards
    error = out.data[0, past_start] - truth[0, j[past_start] * chain.ratio]
    assert_allclose(error.var(), q**2 / 12, rtol=0.02)  # standard error of the variance: 0.4 %
    assert np.abs(error).max() <= q / 2 * (1 + 1e-9)
    assert stats.kstest(error / q, stats.uniform(loc=-0.5, scale=1).cdf).pvalue > 1e-3


@pytest.mark.parametrize("instrument", sorted(INSTRUMENTS))
def test_noise_density_as_stated(instrument):
    """White noise of the stated one-sided density over the output band: Welch PSD within 10 %."""
    spec = INSTRUMENTS[instrument]
    n_channels = len(spec.channels)
    density = np.array([1e-3 * max(c.range_max, 1.0) for c in spec.channels])  # in the datasheet units
    rate = 1000.0
    chain = quiet(instrument, noise_density=density, sample_rate_hz=rate)
    truth = np.full((n_sources(instrument), 1_000_000), 0.25)
    out = chain.process(truth, 0).data
    mean = out.mean(axis=1, keepdims=True)
    f, psd = signal.welch(out - mean, fs=rate, nperseg=1024, axis=-1)
    band = (f > 5) & (f < 0.45 * rate)
    si = density * np.array([c.density_to_si for c in spec.channels])
    # 195 averaged segments: the PSD's relative scatter per bin is 7 %, that of the band average 0.3 %
    assert_allclose(psd[:, band].mean(axis=1), si**2, rtol=0.03)
    assert np.all(np.abs(psd[:, band] / si[:, None] ** 2 - 1) < 0.35)
    assert_allclose(out.std(axis=1), si * math.sqrt(rate / 2), rtol=0.01)
    if n_channels > 1:
        assert abs(np.corrcoef(out)[0, 1]) < 0.01  # channels have independent noise


def test_noise_plus_quantisation_rms():
    """Rounding error of a signal spread over many steps is uniform and independent of the noise."""
    chain = chain_for("laser_displacement", aaf_enabled=False, sample_rate_hz=TRUTH_RATE,
                      noise_density=np.full(2, 2e-9))
    q, sigma = chain.settings.resolution[0], chain.noise_sigma[0]
    truth = np.tile(np.linspace(0.0, 1000 * q, 200_000), (3, 1))
    truth[2] = 0.0
    error = chain.process(truth, 0).data - truth[:2]
    assert_allclose(np.sqrt(np.mean(error**2, axis=1)), math.sqrt(sigma**2 + q**2 / 12), rtol=0.01)


def test_same_seed_same_noise_and_reseed_restarts_it():
    truth = np.zeros((1, 500))
    noisy = {"resolution": np.zeros(1), "noise_density": np.array([1e-3])}
    first = chain_for("load_cell", **noisy).process(truth, 0).data
    second_chain = chain_for("load_cell", **noisy)
    assert_array_equal(second_chain.process(truth, 0).data, first)
    assert not np.array_equal(second_chain.process(truth, 500).data, first)
    second_chain.reset(reseed=True)
    assert_array_equal(second_chain.process(truth, 0).data, first)


@pytest.mark.parametrize("ratio", [2, 3, 10, 100])
def test_daq_filter_design_meets_the_band_edges(ratio):
    """Over the whole pass band within 0.1 dB, over the whole stop band 80 dB down (dense frequency grid)."""
    taps = daq_decimation_taps(ratio)
    assert taps.size % 2 == 1 and np.allclose(taps, taps[::-1])  # odd, symmetric: linear phase
    _, passband = signal.freqz(taps, worN=np.linspace(0, DAQ_PASSBAND / ratio, 4000), fs=1.0)
    _, stopband = signal.freqz(taps, worN=np.linspace(DAQ_STOPBAND / ratio, 0.5, 40_000), fs=1.0)
    assert np.all(np.abs(20 * np.log10(np.abs(passband))) < 0.1)
    assert np.all(20 * np.log10(np.abs(stopband)) < -80)


@pytest.mark.parametrize("rate", [5000.0, 2000.0, 1000.0, 100.0])
def test_chain_passes_0p4_fs_rejects_0p6_fs_with_the_delay_taken_out(rate):
    """Sinusoids through the whole chain (blocks of 100 truth samples), fitted at the output sample instants."""
    n = 300_000
    t = np.arange(n) / TRUTH_RATE
    tones = [0.4 * rate, 0.6 * rate] + ([60.5] if 60.5 < DAQ_PASSBAND * rate else [])
    for frequency in tones:
        chain = quiet("load_cell", sample_rate_hz=rate)
        y, first = run(chain, np.sin(2 * np.pi * frequency * t + 0.3)[None, :])
        t_out = (first + np.arange(y.shape[1])) / rate  # the instant each output sample represents
        steady = slice(y.shape[1] // 10, None)
        measured = phasor(y[0, steady], t_out[steady], frequency) / np.exp(0.3j)
        if frequency > rate / 2:
            assert 20 * np.log10(abs(measured)) < -80, frequency
        else:
            assert abs(20 * np.log10(abs(measured))) < 0.1, frequency
            assert abs(math.degrees(np.angle(measured))) < 0.5, frequency


def test_chain_output_sample_is_the_truth_at_its_instant():
    """A ramp passes a linear-phase filter of unit DC gain exactly, so output j equals truth index j * ratio."""
    chain = quiet("load_cell")
    truth = np.arange(20_000, dtype=float)[None, :] * 1e-4 + 1.0
    y, first = run(chain, truth, block=37)
    j = first + np.arange(y.shape[1])
    inner = j * chain.ratio - chain.latency > 0  # past the first sample held backwards at the start
    assert_allclose(y[0, inner], truth[0, j[inner] * chain.ratio], rtol=0, atol=1e-9)
    assert chain.latency == (daq_decimation_taps(10).size - 1) // 2


@pytest.mark.parametrize("ratio", [1, 4, 10])
def test_decimation_filter_equals_convolution_then_picking(ratio):
    rng = np.random.default_rng(3)
    x = rng.standard_normal((3, 5000)) + 2.0
    fir = DecimationFilter(ratio)
    pieces = [fir.process(x[:, i:i + 100], i) for i in range(0, 5000, 100)]
    y = np.concatenate([p for p, _ in pieces if p.shape[1]], axis=1)
    d = fir.delay
    padded = np.concatenate([np.repeat(x[:, :1], d, axis=1), x], axis=1)
    reference = np.array([np.convolve(row, fir.taps, mode="valid") for row in padded])[:, ::ratio]
    assert_allclose(y, reference[:, :y.shape[1]], rtol=0, atol=1e-12)
    assert y.shape[1] == (5000 - 1 - d) // ratio + 1


def test_decimated_tone_above_nyquist_is_suppressed():
    """A 900 Hz tone measured at 1 kHz would alias to 100 Hz at full amplitude; the filter holds it down."""
    chain = quiet("torque_meter")
    n = 40_000
    t = np.arange(n) / TRUTH_RATE
    out = chain.process(np.sin(2 * np.pi * 900.0 * t)[None, :], 0).data
    alias = abs(phasor(out[0, 1000:], np.arange(out.shape[1] - 1000) / 1000.0, 100.0))
    assert alias < 1e-4  # 80 dB (before, a Butterworth at 0.4 fs held it below 0.05)
    assert_allclose(alias, abs(chain.decimator.response_at(900.0, TRUTH_RATE)), rtol=0.05)


def test_filter_starts_at_the_first_sample():
    """A constant input passes unchanged from the first sample: no start-up step."""
    fir = DecimationFilter(10)
    x = np.tile([[2.58], [-1e-5]], (1, 3000))
    y, first = fir.process(x, 0)
    assert first == 0 and y.shape[1] > 200
    assert_allclose(y, x[:, :y.shape[1]], rtol=1e-12)


def test_gap_flush_keeps_the_output_gap_equal_to_the_truth_gap():
    chain = quiet("load_cell")
    truth = np.full((1, 100), 2.58)
    firsts, counts = [], []
    for first_index in [0, 100, 200, 300, 1000, 1100, 1200, 1300]:
        if first_index == 1000:
            flushed = chain.flush()
            firsts.append(flushed.first_index)
            counts.append(flushed.data.shape[1])
        out = chain.process(truth, first_index)
        if out.data.shape[1]:
            firsts.append(out.first_index)
            counts.append(out.data.shape[1])
    ends = [f + c for f, c in zip(firsts, counts)]
    before = [i for i, f in enumerate(firsts) if f < 100]
    assert firsts[0] == 0 and ends[before[-1]] == 40  # truth 0..399 flushed: samples 0..39, none missing
    assert firsts[before[-1] + 1] == 100  # the gap of 600 truth samples is a gap of 60 samples


def test_block_split_invariance_survives_a_flush():
    chain = quiet("accelerometer", sample_rate_hz=1000.0, options={"mount_offset": 0.01})
    rng = np.random.default_rng(1)
    truth = 1e-3 * rng.standard_normal((4, 3000))
    whole = np.concatenate([chain.process(truth, 0).data, chain.flush().data], axis=1)
    split = quiet("accelerometer", sample_rate_hz=1000.0, options={"mount_offset": 0.01})
    pieces = [split.process(truth[:, i:i + 7], i).data for i in range(0, 3000, 7)] + [split.flush().data]
    assert whole.shape[1] == 300
    assert_allclose(np.concatenate(pieces, axis=1), whole, rtol=1e-12)


@pytest.mark.parametrize("instrument", sorted(INSTRUMENTS))
@pytest.mark.parametrize("block", [100, 37])
def test_block_split_invariance(instrument, block):
    n_rows = n_sources(instrument)
    rng = np.random.default_rng(7)
    n = 10_000
    t = np.arange(n) / TRUTH_RATE
    scale = max(INSTRUMENTS[instrument].channels[0].resolution * 1e3, 1e-3)
    truth = scale * (np.sin(2 * np.pi * 60.5 * t) + 0.3 * rng.standard_normal((n_rows, n)) + 1.0)
    if instrument == "tachometer":
        truth[1] = 2 * np.pi * 60.5 * t  # the keyphasor wants a turning shaft
    options = None
    if instrument == "accelerometer":
        truth[2:] *= 1e-3 / scale  # tilts of a milliradian
        options = {"mount_offset": 0.01}
    whole = chain_for(instrument, options=options).process(truth, 0)
    split_chain = chain_for(instrument, options=options)
    pieces = [split_chain.process(truth[:, i:i + block], i) for i in range(0, n, block)]
    kept = [p for p in pieces if p.data.shape[1]]
    for previous, following in zip(kept, kept[1:]):
        assert following.first_index == previous.first_index + previous.data.shape[1]  # continuous index
    assert kept[0].first_index == whole.first_index == 0
    tolerance = 1e-12 * max(scale, np.abs(whole.data).max())
    assert_allclose(np.concatenate([p.data for p in kept], axis=1), whole.data, rtol=0, atol=tolerance)


def test_accelerometer_on_a_statically_tilted_rotor_reads_g_sin_tilt():
    """DC-coupled (highpass_hz 0), at rest: the sensor's tilted axes see the projection of gravity."""
    # the reading itself: the DAQ filter off, at the truth rate
    chain = quiet("accelerometer", options={"highpass_hz": 0.0}, aaf_enabled=False, sample_rate_hz=TRUTH_RATE)
    tilts = np.array([-0.05, -1e-3, 2e-4, 0.02])
    for tilt in tilts:
        about_x = np.array([[0.0] * 50, [0.0] * 50, [tilt] * 50, [0.0] * 50])
        about_y = np.array([[0.0] * 50, [0.0] * 50, [0.0] * 50, [tilt] * 50])
        f = chain.process(about_x, 0).data
        assert_allclose(f[1], GRAVITY * math.sin(tilt), rtol=1e-12)  # y axis tilted up by tilt_x
        assert_allclose(f[0], 0.0, atol=1e-15)
        f = chain.process(about_y, 50).data
        assert_allclose(f[0], -GRAVITY * math.sin(tilt), rtol=1e-12)  # x axis tilted down by tilt_y
        assert_allclose(f[1], 0.0, atol=1e-15)


def test_accelerometer_above_the_laser_target_adds_the_rocking_acceleration():
    """Rocking about the laser target, theta(t) = th0 sin(w t) about Y: at height h above it the point moves by
    x = h sin(theta), so it reads x'' cos(theta) - g sin(theta) with x'' in closed form; central differences at
    10 kHz are within (w dt)^2 / 12 = 1.2e-4 of it."""
    h, th0, w = 0.01, 2e-3, 2 * np.pi * 60.5
    t = np.arange(20_000) / TRUTH_RATE
    theta = th0 * np.sin(w * t)
    dtheta, ddtheta = th0 * w * np.cos(w * t), -th0 * w**2 * np.sin(w * t)
    x_dd = h * (ddtheta * np.cos(theta) - dtheta**2 * np.sin(theta))
    expected = x_dd * np.cos(theta) - GRAVITY * np.sin(theta)
    truth = np.vstack([np.zeros_like(t), np.zeros_like(t), np.zeros_like(t), theta])
    chain = quiet("accelerometer", options={"highpass_hz": 0.0, "mount_offset": h}, aaf_enabled=False,
                  sample_rate_hz=TRUTH_RATE)
    y, first = run(chain, truth)
    inner = slice(1, None)  # the first sample has no neighbour before it
    kinematic = h * th0 * w**2
    assert kinematic > 0.5 * GRAVITY * th0  # as large as the gravity term at this frequency
    assert_allclose(y[0, inner], expected[first:first + y.shape[1]][inner], rtol=0, atol=1.5e-4 * kinematic)
    assert y.shape[1] == t.size - 1 and chain.latency == 1  # the central difference waits for the next sample


def test_icp_high_pass_is_first_order_at_its_corner():
    """At the corner: magnitude 1/sqrt(2), phase +45 degrees; a decade below, 1/sqrt(101) at +84.3 degrees."""
    rate = 1000.0
    for corner, frequency in [(0.5, 0.5), (2.0, 0.2)]:
        chain = chain_for("accelerometer", rate=rate, sample_rate_hz=rate, noise_density=np.zeros(2),
                          resolution=np.zeros(2), options={"highpass_hz": corner}, aaf_enabled=False)
        t = np.arange(int(400 / frequency * rate / 10)) / rate
        truth = np.vstack([np.sin(2 * np.pi * frequency * t), np.zeros_like(t), np.zeros_like(t), np.zeros_like(t)])
        y, _ = run(chain, truth, block=1000)
        steady = slice(t.size // 2, None)
        measured = phasor(y[0, steady], t[steady], frequency)
        ratio = frequency / corner
        assert_allclose(abs(measured), ratio / math.sqrt(1 + ratio**2), rtol=0.005)
        assert_allclose(math.degrees(np.angle(measured)), math.degrees(math.atan(1 / ratio)), atol=0.5)


def test_laser_reads_the_eccentric_and_oval_target_surface():
    psi = np.linspace(0.0, 20.0, 2000)
    a1, p1, a2, p2 = 3e-6, 0.4, 1e-6, -1.1
    chain = quiet("laser_displacement", options={"form_amplitudes": (a1, a2), "form_phases": (p1, p2)},
                  aaf_enabled=False, sample_rate_hz=TRUTH_RATE)
    truth = np.vstack([np.full_like(psi, 1e-5), np.full_like(psi, -2e-5), psi])
    x, y = chain.process(truth, 0).data
    # the surface r(theta) = a1 cos(theta - p1) + a2 cos(2 theta - p2), read at body angles -psi and pi/2 - psi
    assert_allclose(x, 1e-5 + a1 * np.cos(psi + p1) + a2 * np.cos(2 * psi + p2), rtol=0, atol=1e-15)
    assert_allclose(y, -2e-5 + a1 * np.sin(psi + p1) + a2 * np.cos(np.pi - 2 * psi - p2), rtol=0, atol=1e-15)
    with pytest.raises(InstrumentParameterError, match="form_phases"):
        chain_for("laser_displacement", options={"form_amplitudes": (a1, a2), "form_phases": (p1,)})


def test_torque_meter_error_is_systematic_within_the_accuracy():
    accuracy, capacity = 1e-5, 5e-5
    errors = np.array([calibration_error(seed, accuracy, capacity) for seed in range(2000)])
    assert np.all(np.abs(errors[:, 1]) <= accuracy / 2)
    assert np.all(np.abs(errors[:, 0]) * capacity <= accuracy / 2)
    worst = np.abs(errors[:, 1]) + np.abs(errors[:, 0]) * capacity
    assert worst.max() <= accuracy and worst.max() > 0.9 * accuracy  # the bound is used, not exceeded
    assert abs(np.corrcoef(errors.T)[0, 1]) < 0.1
    # fixed per run: the same offset and gain at every sample and after a reseed; no per-sample scatter
    chain = chain_for("torque_meter", resolution=np.zeros(1), noise_density=np.zeros(1), sample_rate_hz=TRUTH_RATE,
                      aaf_enabled=False)
    gain_error, offset = calibration_error(3, accuracy, capacity)
    torque = np.array([[1.6e-5] * 500 + [4e-5] * 500])
    first = chain.process(torque, 0).data
    assert_allclose(first, (1 + gain_error) * torque + offset, rtol=1e-12)
    chain.reset(reseed=True)
    assert_array_equal(chain.process(torque, 0).data, first)


@pytest.mark.parametrize("rate", [10_000.0, 5_000.0])
def test_keyphasor_angle_equals_the_encoder_angle_at_steady_speed(rate):
    speed, phase0 = 60.5, 1.234
    mark = 0.7
    t = np.arange(40_000) / TRUTH_RATE
    angle = phase0 + 2 * np.pi * speed * t
    chain = chain_for("tachometer", sample_rate_hz=rate, options={"keyphasor_angle": mark})
    out, first = run(chain, np.vstack([np.full_like(t, speed), angle]))
    encoder, pulses = out[1], out[2]
    assert np.any((pulses > 0) & (pulses < 1))  # the edge samples read the fraction of their interval
    # the pulse is high 30 degrees in 360: its mean over whole revolutions is 1/12
    assert_allclose(pulses.mean(), 1 / 12, rtol=0.01)
    rebuilt = shaft_angle_from_keyphasor(pulses, rate)
    known = np.isfinite(rebuilt)
    assert known.sum() > 0.9 * known.size
    difference = np.angle(np.exp(1j * (rebuilt[known] + mark - encoder[known])))
    assert np.abs(np.degrees(difference)).max() < 0.1  # the encoder's own step is 0.088 degrees
    # the edges at the mark crossings
    edges = keyphasor_edge_times(pulses, rate) + first / rate
    crossings = (mark + 2 * np.pi * np.arange(1, 1000) - phase0) / (2 * np.pi * speed)
    assert_allclose(edges, crossings[:edges.size], rtol=0, atol=1e-9)


def test_keyphasor_narrower_than_two_samples_is_refused():
    t = np.arange(2000) / 1000.0
    chain = chain_for("tachometer", rate=1000.0, sample_rate_hz=1000.0, options={"keyphasor_width": 0.1})
    pulses = chain.process(np.vstack([np.full_like(t, 60.5), 2 * np.pi * 60.5 * t]), 0).data[2]
    with pytest.raises(ValueError, match="narrower than two samples"):
        shaft_angle_from_keyphasor(pulses, 1000.0)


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


@pytest.mark.parametrize("instrument", ["accelerometer", "laser_displacement", "hammer_force", "torque_meter"])
def test_an_analogue_instrument_samples_at_most_at_half_the_truth_rate(instrument):
    """With its DAQ filter on, an analogue instrument at the truth rate would have nothing above its Nyquist
    frequency to reject: refused, naming the rate allowed; the counter and a filter turned off may sample at it.
    The default rates are at most half rotor_sim's default 20 kHz truth."""
    assert INSTRUMENTS[instrument].sample_rate_hz <= 20_000.0 / 2
    with pytest.raises(InstrumentParameterError, match=r"'sample_rate_hz' = 10000.0 .*at most 5000 Hz"):
        chain_for(instrument, rate=TRUTH_RATE, sample_rate_hz=TRUTH_RATE)
    assert chain_for(instrument, rate=TRUTH_RATE, sample_rate_hz=TRUTH_RATE, aaf_enabled=False).ratio == 1
    assert chain_for(instrument, sample_rate_hz=TRUTH_RATE / 2).ratio == 2
    assert chain_for("tachometer", sample_rate_hz=TRUTH_RATE).ratio == 1


def test_bad_settings_are_refused_with_the_parameter_name():
    with pytest.raises(InstrumentParameterError, match=r"'noise_density' = -1.0"):
        chain_for("load_cell", noise_density=np.array([-1.0]))
    with pytest.raises(InstrumentParameterError, match=r"'location' = 'ceiling'.*\['base', 'rotor'\]"):
        chain_for("accelerometer", location="ceiling")
    with pytest.raises(InstrumentParameterError, match=r"'angle_resolution'"):
        chain_for("tachometer", resolution=np.array([0.01, np.nan, 0.0]))
    with pytest.raises(InstrumentParameterError, match=r"'aaf_enabled'.*counter"):
        chain_for("tachometer", aaf_enabled=True)
    with pytest.raises(InstrumentParameterError, match=r"'highpass_hz'"):
        chain_for("accelerometer", options={"highpass_hz": -1.0})


def test_saturation_clips_and_counts():
    chain = chain_for("torque_meter", saturation_enabled=True, aaf_enabled=False, noise_density=np.zeros(1),
                      resolution=np.zeros(1), sample_rate_hz=TRUTH_RATE, options={"accuracy": 0.0})
    truth = np.array([[1e-5, 4.2e-4, -6e-5, 2e-5]])
    out = chain.process(truth, 0)
    assert_allclose(out.data[0], [1e-5, 5e-5, -5e-5, 2e-5], rtol=1e-12)
    assert out.saturated == 2


def test_base_accelerometer_is_minus_bearing_and_pivot_force_over_base_mass():
    chain = chain_for("accelerometer", location="base", aaf_enabled=False, noise_density=np.zeros(2),
                      resolution=np.zeros(2), options={"base_mass": 0.5, "highpass_hz": 0.0})
    assert chain.source_channels == ("bearing_force_x", "bearing_force_y", "pivot_force_x", "pivot_force_y")
    bearing = np.array([[0.023, -0.01], [0.0, 0.005]])
    pivot = np.array([[0.002, 0.0], [-0.001, 0.003]])
    assert_allclose(chain.process(np.vstack([bearing, pivot]), 0).data, -(bearing + pivot) / 0.5, rtol=1e-12)


def mounted_base(stiffness, damping, mass=0.5):
    """The base accelerometer without noise, quantisation, high-pass or DAQ filter, its base on a mount."""
    return chain_for("accelerometer", location="base", aaf_enabled=False, noise_density=np.zeros(2),
                     resolution=np.zeros(2), options={"base_mass": mass, "highpass_hz": 0.0,
                                                      "mount_stiffness": stiffness, "mount_damping": damping})


def harmonic_reaction(seconds, f_hz, amplitude, rate=TRUTH_RATE):
    """A force turning at ``f_hz`` (X cos, Y sin), 70 % of it on the bearing rows and 30 % on the pivot's."""
    t = np.arange(int(round(seconds * rate))) / rate
    force = amplitude * np.vstack([np.cos(2 * math.pi * f_hz * t), np.sin(2 * math.pi * f_hz * t)])
    return t, np.vstack([0.7 * force, 0.3 * force])


def cos_phasor(t, x, f_hz):
    """Complex amplitude ``A e^{i phi}`` of ``A cos(2 pi f t + phi)`` in ``x``, least squares with an offset."""
    w = 2 * math.pi * f_hz
    basis = np.vstack([np.cos(w * t), -np.sin(w * t), np.ones_like(t)]).T
    (re, im, _), *_ = np.linalg.lstsq(basis, x, rcond=None)
    return complex(re, im)


@pytest.mark.parametrize("stiffness, damping", [
    (0.0, 0.0),  # the free base
    (0.0, 10.0),  # a damper alone
    (1.25e5, 25.0),  # mount resonance 79.6 Hz, above 60.5 Hz
    (2e4, 2 * math.sqrt(2e4 * 0.5)),  # 31.8 Hz, critically damped
    (5e5, 5.0),  # 159 Hz, zeta 0.005
])
def test_base_on_a_mount_is_a_mass_spring_damper(stiffness, damping):
    """The base's 1X under a harmonic reaction F e^{iwt} is w^2 F / (k - m w^2 + i c w) of a mass on a spring and
    damper to ground (both axes; -F / m for the free base); blocks leave no trace in it."""
    m, f, amplitude = 0.5, 60.5, 0.04
    t, truth = harmonic_reaction(3.0, f, amplitude)
    chain = mounted_base(stiffness, damping, m)
    out = np.hstack([chain.process(truth[:, i:i + 500], i).data for i in range(0, t.size, 500)])
    w = 2 * math.pi * f
    expected = w ** 2 * amplitude / (stiffness - m * w ** 2 + 1j * damping * w)
    late = t >= 2.0  # the start from rest (zeta 0.005 at 159 Hz: 1/e in 0.2 s) has died out
    got_x = cos_phasor(t[late], out[0, late], f)
    got_y = cos_phasor(t[late], out[1, late], f) * 1j  # Y lags X by a quarter turn: the same phasor
    # first-order hold of the force between samples: an error of order (w dt)^2 / 12 = 1.2e-4 of each term, a few
    # times that where the spring's and the mass's terms nearly cancel
    tolerance = 1e-12 if stiffness == damping == 0 else 2e-3
    assert abs(got_x / expected - 1) < tolerance and abs(got_y / expected - 1) < tolerance
    whole = mounted_base(stiffness, damping, m).process(truth, 0).data
    assert_allclose(out, whole, rtol=0, atol=1e-9 * np.abs(whole).max())  # round-off only


def test_non_finite_truth_is_refused():
    with pytest.raises(ValueError, match="laser_y"):
        chain_for("laser_displacement").process(np.array([[0.0, 1e-6], [np.nan, 0.0], [0.0, 0.0]]), 0)


def test_stream_tracker_sees_gaps_and_resets():
    tracker = TruthStreamTracker()
    assert tracker.observe(500, 100).kind == "first"
    assert tracker.observe(600, 100).kind == "continuous"
    gap = tracker.observe(1000, 100)
    assert (gap.kind, gap.missing) == ("gap", 300)
    assert tracker.observe(0, 100).kind == "reset"
    assert tracker.observe(100, 100).kind == "continuous"


def test_drain_at_the_end_of_a_run_then_the_run_goes_on():
    """The drained samples reach the last truth index; if the truth goes on, the later samples are exact."""
    options = {"mount_offset": 0.01}
    rng = np.random.default_rng(5)
    truth = 1e-3 * rng.standard_normal((4, 6000))
    reference, _ = run(quiet("accelerometer", sample_rate_hz=1000.0, options=options), truth)
    chain = quiet("accelerometer", sample_rate_hz=1000.0, options=options)
    before, _ = run(chain, truth[:, :3000])
    drained = chain.drain()
    assert drained.first_index == before.shape[1] and drained.first_index + drained.data.shape[1] == 300
    after = [chain.process(truth[:, i:i + 100], i) for i in range(3000, 6000, 100)]
    after = [o for o in after if o.data.shape[1]]
    assert after[0].first_index == 300  # no sample given twice
    assert_allclose(np.concatenate([o.data for o in after], axis=1), reference[:, 300:], rtol=1e-12)
    assert_allclose(before, reference[:, :before.shape[1]], rtol=1e-12)
