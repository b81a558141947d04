"""Instrument models of the rig: pure numpy/scipy, no ROS.

Each instrument turns blocks of the simulation's truth output (sampled at the truth rate) into blocks of
measured samples at the instrument's own rate. The signal chain, in order:

    truth -> gain (sensitivity x source scale) -> anti-alias low-pass -> decimation
          -> additive Gaussian noise -> range clip (optional, flagged) -> quantisation to the resolution

Every stage that has memory (the low-pass filter state, the noise generator) carries it from one block to the
next, so that processing a record in blocks gives the same samples as processing it in one piece: block
boundaries leave no trace. Decimation keeps the truth samples whose index is a multiple of the ratio, so output
sample ``j`` is the instrument's sample at truth index ``j * ratio`` and a gap in the truth index becomes the
matching gap in the instrument's index.

Datasheet defaults (:data:`INSTRUMENTS`) come from the dissertation where it gives them and are marked
"assumed" otherwise. Where only a resolution is known the noise floor is resolution-limited:
``noise_sigma = resolution / sqrt(12)`` (the RMS of a uniform error one step wide).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Mapping

import numpy as np
from scipy import signal

#: Standard gravity used by the rig [m/s^2] (MODEL.md: g = 9.8 m/s^2).
GRAVITY = 9.8


class InstrumentParameterError(ValueError):
    """A bad instrument parameter: the message names the parameter, the value and what is allowed."""

    def __init__(self, name: str, value, allowed: str):
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"parameter {name!r} = {value!r} is not allowed: {allowed}")


def resolution_limited_sigma(resolution: float) -> float:
    """RMS of a uniform error one quantisation step wide, ``resolution / sqrt(12)`` [unit of the resolution]."""
    return resolution / math.sqrt(12.0)


def decimation_ratio(input_rate_hz: float, output_rate_hz: float, parameter: str = "sample_rate_hz") -> int:
    """Integer ratio of the truth rate to the instrument rate.

    Parameters
    ----------
    input_rate_hz : float
        Sample rate of the input (truth) stream [Hz].
    output_rate_hz : float
        Requested instrument sample rate [Hz].
    parameter : str
        Name of the parameter that set ``output_rate_hz``, for the error message.

    Returns
    -------
    int
        ``input_rate_hz / output_rate_hz``, at least 1.

    Raises
    ------
    InstrumentParameterError
        If the output rate is not positive, exceeds the input rate or does not divide it.
    """
    if not (np.isfinite(input_rate_hz) and input_rate_hz > 0):
        raise InstrumentParameterError("truth sample_rate_hz", input_rate_hz, "a positive finite rate in Hz")
    if not (np.isfinite(output_rate_hz) and 0 < output_rate_hz <= input_rate_hz):
        raise InstrumentParameterError(
            parameter, output_rate_hz, f"a rate in Hz in (0, {input_rate_hz:g}] (the truth sample rate)")
    ratio = input_rate_hz / output_rate_hz
    nearest = round(ratio)
    if abs(ratio - nearest) > 1e-9 * ratio:
        raise InstrumentParameterError(
            parameter, output_rate_hz,
            f"the truth sample rate {input_rate_hz:g} Hz divided by an integer (decimation is by an integer "
            f"ratio; {input_rate_hz:g}/{output_rate_hz:g} = {ratio:.6g})")
    return int(nearest)


class AntiAliasFilter:
    """Butterworth low-pass on several channels, with filter state that persists across blocks.

    The state starts (and restarts after :meth:`reset`) at the steady state of the first sample it sees, so a
    signal with a constant part (the pivot normal force, a laser offset) shows no start-up step.

    Parameters
    ----------
    n_channels : int
        Number of channels filtered together.
    sample_rate_hz : float
        Rate of the samples it filters [Hz].
    cutoff_hz : float
        -3 dB frequency [Hz], below the Nyquist frequency ``sample_rate_hz / 2``.
    order : int
        Filter order (roll-off ``20 * order`` dB per decade above the cutoff).
    """

    def __init__(self, n_channels: int, sample_rate_hz: float, cutoff_hz: float, order: int = 4):
        nyquist = 0.5 * sample_rate_hz
        if not (0 < cutoff_hz < nyquist):
            raise InstrumentParameterError(
                "cutoff_hz", cutoff_hz, f"a cutoff in (0, {nyquist:g}) Hz, below the Nyquist frequency")
        if not (1 <= int(order) <= 12):
            raise InstrumentParameterError("aaf_order", order, "an integer from 1 to 12")
        self.n_channels = int(n_channels)
        self.sample_rate_hz = float(sample_rate_hz)
        self.cutoff_hz = float(cutoff_hz)
        self.order = int(order)
        self.sos = signal.butter(self.order, self.cutoff_hz, btype="low", fs=self.sample_rate_hz, output="sos")
        # unit-step steady state per section, shape (n_sections, 2)
        self._unit_zi = signal.sosfilt_zi(self.sos)
        self._zi = None

    def reset(self) -> None:
        """Forget the filter state; the next block restarts it from its first sample."""
        self._zi = None

    def process(self, x: np.ndarray) -> np.ndarray:
        """Filter a block ``x`` of shape (n_channels, n_samples); returns the filtered block, same shape."""
        if x.shape[1] == 0:
            return x.copy()
        if self._zi is None:
            self._zi = self._unit_zi[:, None, :] * x[None, :, 0, None]
        # the biquads one by one through lfilter: the same arithmetic as sosfilt (direct form II transposed,
        # section after section) at a fraction of its per-call overhead on blocks of a hundred samples
        y = x
        for k, section in enumerate(self.sos):
            y, self._zi[k] = signal.lfilter(section[:3], section[3:], y, axis=-1, zi=self._zi[k])
        return y

    def gain_at(self, frequency_hz: float) -> float:
        """Magnitude of the filter's frequency response at ``frequency_hz`` [-]."""
        _, h = signal.sosfreqz(self.sos, worN=[frequency_hz], fs=self.sample_rate_hz)
        return float(abs(h[0]))


def decimate_block(x: np.ndarray, first_index: int, ratio: int) -> tuple[np.ndarray, int, int]:
    """Keep the samples of a block whose absolute truth index is a multiple of ``ratio``.

    Parameters
    ----------
    x : ndarray, shape (n_channels, n_samples)
        Block at the input rate.
    first_index : int
        Input-stream index of ``x[:, 0]``.
    ratio : int
        Decimation ratio.

    Returns
    -------
    y : ndarray, shape (n_channels, m)
        The kept samples (``m`` may be 0 when the block is shorter than the ratio).
    out_first_index : int
        Output-stream index of ``y[:, 0]`` (the truth index divided by the ratio).
    offset : int
        Position in ``x`` of the first kept sample.
    """
    offset = (-first_index) % ratio
    return x[:, offset::ratio], (first_index + offset) // ratio, offset


def quantise(x: np.ndarray, resolution: np.ndarray) -> np.ndarray:
    """Round each channel to a multiple of its resolution; a resolution of 0 leaves the channel as it is.

    Parameters
    ----------
    x : ndarray, shape (n_channels, n_samples)
    resolution : ndarray, shape (n_channels,)
        Quantisation step per channel, in the channel's unit.
    """
    quantised = x.copy()
    for c in np.flatnonzero(resolution > 0):
        quantised[c] = np.rint(x[c] / resolution[c]) * resolution[c]
    return quantised


@dataclass(frozen=True)
class ChannelDefaults:
    """Datasheet defaults of one measured channel.

    Attributes
    ----------
    name, unit : str
        Output channel name and SI unit.
    param_prefix : str
        Prefix of this channel's ROS parameters (``""`` when all channels of the instrument share them).
    resolution : float
        Quantisation step [unit].
    noise_sigma : float
        Standard deviation of the additive Gaussian noise [unit].
    range_max : float
        Full-scale range: with saturation on, the output is clipped to +-range_max [unit].
    source : str
        Where the numbers come from.
    """

    name: str
    unit: str
    param_prefix: str
    resolution: float
    noise_sigma: float
    range_max: float
    source: str


@dataclass(frozen=True)
class InstrumentDefaults:
    """Datasheet defaults and truth sources of one instrument.

    Attributes
    ----------
    name : str
        Instrument name (also the node name and the ``/sensors/<name>`` topic).
    sample_rate_hz : float
        Default output rate [Hz].
    channels : tuple of ChannelDefaults
    sources : mapping location -> tuple of truth channel names, one per output channel
    default_location : str
    frame_id : str
        Frame of the measured channels.
    aaf_enabled : bool
        Whether the anti-alias filter is on by default.
    saturation_enabled : bool
        Whether the range clip is on by default.
    seed : int
        Default noise seed (distinct per instrument, so their noises are independent).
    notes : str
        Why the defaults are what they are.
    """

    name: str
    sample_rate_hz: float
    channels: tuple[ChannelDefaults, ...]
    sources: Mapping[str, tuple[str, ...]]
    default_location: str
    frame_id: str = "stator"
    aaf_enabled: bool = True
    saturation_enabled: bool = False
    seed: int = 0
    notes: str = ""

    @property
    def param_prefixes(self) -> tuple[str, ...]:
        """Distinct parameter prefixes of the channels, in channel order."""
        return tuple(dict.fromkeys(c.param_prefix for c in self.channels))


_ACCEL_RESOLUTION = 1.6e-4 * GRAVITY  # 1.6e-4 G, dissertation Ch. 2 (impulse test)
_LASER_RESOLUTION = 0.5e-6  # 0.5 um, dissertation Ch. 2 (RRO measurement)
_TORQUE_ACCURACY = 1e-5  # N m, dissertation Ch. 2 (friction torque loss)
_LOAD_CELL_RESOLUTION = 1e-3  # N, assumed: the dissertation gives no load-cell datasheet
_SPEED_RESOLUTION = 1.0 / 60.0  # Hz = 1 rpm, assumed: an RPM meter reading whole rpm (Ch. 4)
_ANGLE_RESOLUTION = 2.0 * math.pi / 4096  # rad, assumed: a 12-bit shaft encoder
_HAMMER_RESOLUTION = 1e-4  # N, assumed: the dissertation gives no hammer datasheet

#: Default base mass for the accelerometer on the base [kg], assumed: the dissertation does not weigh the base.
BASE_MASS_KG = 0.5

INSTRUMENTS: dict[str, InstrumentDefaults] = {
    "accelerometer": InstrumentDefaults(
        name="accelerometer", sample_rate_hz=10_000.0,
        channels=tuple(
            ChannelDefaults(axis, "m/s^2", "", _ACCEL_RESOLUTION, resolution_limited_sigma(_ACCEL_RESOLUTION),
                            50 * GRAVITY,
                            "resolution 1.6e-4 G (dissertation Ch. 2) x g 9.8; noise resolution-limited; "
                            "range +-50 G assumed")
            for axis in ("x", "y")),
        # rotor: the inertial acceleration of the laser-target rotor point (Ch. 2, accelerometer on the rotor);
        # base: a free base (Ch. 4-5, "fixed to a free table") driven by the reaction to the bearing force,
        # a = -F_bearing / base_mass; the lateral pivot force is not in the truth and is left out.
        sources={"rotor": ("accel_x", "accel_y"), "base": ("bearing_force_x", "bearing_force_y")},
        default_location="rotor", seed=1,
        notes="radial X and Y; location 'rotor' or 'base' (base_mass assumed 0.5 kg)"),
    "laser_displacement": InstrumentDefaults(
        name="laser_displacement", sample_rate_hz=10_000.0,
        channels=tuple(
            ChannelDefaults(axis, "m", "", _LASER_RESOLUTION, resolution_limited_sigma(_LASER_RESOLUTION), 1e-3,
                            "resolution 0.5 um (dissertation Ch. 2); noise resolution-limited; range +-1 mm "
                            "assumed")
            for axis in ("x", "y")),
        sources={"yoke_bush": ("laser_x", "laser_y")},
        default_location="yoke_bush", seed=2,
        notes="X and Y of the laser target on the yoke bush"),
    "torque_meter": InstrumentDefaults(
        name="torque_meter", sample_rate_hz=1_000.0,
        channels=(ChannelDefaults(
            "drive_torque", "N m", "", 1e-6, _TORQUE_ACCURACY, 5e-5,
            "accuracy 1e-5 N m (dissertation Ch. 2) taken as the 1-sigma noise; resolution 1e-6 N m assumed "
            "(a tenth of the accuracy); capacity 5e-5 N m (dissertation Ch. 2)"),),
        sources={"shaft": ("drive_torque",)},
        default_location="shaft", frame_id="rotor", seed=3,
        # The dissertation's torque meter has a maximum capacity of 5e-5 N m, below the 4.2e-4 N m of
        # ball-bearing friction it reports measuring with it: clipping at the stated capacity would hide the
        # measurement, so the range clip is off by default.
        saturation_enabled=False,
        notes="drive torque the speed loop supplies against friction"),
    "load_cell": InstrumentDefaults(
        name="load_cell", sample_rate_hz=1_000.0,
        channels=(ChannelDefaults(
            "axial_force", "N", "", _LOAD_CELL_RESOLUTION, resolution_limited_sigma(_LOAD_CELL_RESOLUTION), 10.0,
            "resolution 1e-3 N assumed; noise resolution-limited; range 10 N assumed"),),
        sources={"pivot": ("pivot_normal_force",)},
        default_location="pivot", seed=4,
        notes="axial force = pivot normal force (Ch. 4, load shaft locked to a load cell)"),
    "tachometer": InstrumentDefaults(
        name="tachometer", sample_rate_hz=10_000.0,
        channels=(
            ChannelDefaults("speed", "Hz", "speed_", _SPEED_RESOLUTION, resolution_limited_sigma(_SPEED_RESOLUTION),
                            1000.0, "resolution 1 rpm assumed (RPM meter, Ch. 4); noise resolution-limited"),
            ChannelDefaults("angle", "rad", "angle_", _ANGLE_RESOLUTION, resolution_limited_sigma(_ANGLE_RESOLUTION),
                            0.0, "resolution 2 pi/4096 rad assumed (12-bit encoder); noise resolution-limited"),
        ),
        sources={"shaft": ("speed_hz", "spin_angle")},
        default_location="shaft", frame_id="rotor", seed=5,
        # a shaft encoder counts edges: there is no analogue signal to anti-alias, and a low-pass on the
        # unwrapped angle would only add a lag
        aaf_enabled=False,
        notes="spin speed and unwrapped shaft angle"),
    "hammer_force": InstrumentDefaults(
        name="hammer_force", sample_rate_hz=10_000.0,
        channels=(ChannelDefaults(
            "force", "N", "", _HAMMER_RESOLUTION, resolution_limited_sigma(_HAMMER_RESOLUTION), 50.0,
            "resolution 1e-4 N assumed; noise resolution-limited; range 50 N assumed"),),
        sources={"hammer_tip": ("hammer_force",)},
        default_location="hammer_tip", seed=6,
        notes="impulse-hammer force transducer"),
}


@dataclass
class InstrumentSettings:
    """Run-time settings of one instrument (what the ROS parameters set).

    Attributes
    ----------
    sample_rate_hz : float
        Output rate [Hz]; must divide the truth rate.
    location : str
        One of the instrument's source locations.
    resolution, noise_sigma, range_max : ndarray, shape (n_channels,)
        Per-channel quantisation step, noise standard deviation and full-scale range [channel unit].
    sensitivity : float
        Gain error of the instrument [-] (1 = calibrated).
    aaf_enabled : bool
    aaf_cutoff_fraction : float
        Anti-alias cutoff as a fraction of the output rate [-], below 0.5.
    aaf_order : int
    saturation_enabled : bool
    seed : int
        Seed of the noise generator.
    base_mass : float
        Base mass for the accelerometer on the base [kg].
    """

    sample_rate_hz: float
    location: str
    resolution: np.ndarray
    noise_sigma: np.ndarray
    range_max: np.ndarray
    sensitivity: float = 1.0
    aaf_enabled: bool = True
    aaf_cutoff_fraction: float = 0.4
    aaf_order: int = 4
    saturation_enabled: bool = False
    seed: int = 0
    base_mass: float = BASE_MASS_KG

    @classmethod
    def defaults(cls, instrument: str) -> "InstrumentSettings":
        """Datasheet defaults of ``instrument`` (a key of :data:`INSTRUMENTS`)."""
        spec = instrument_defaults(instrument)
        return cls(
            sample_rate_hz=spec.sample_rate_hz, location=spec.default_location,
            resolution=np.array([c.resolution for c in spec.channels]),
            noise_sigma=np.array([c.noise_sigma for c in spec.channels]),
            range_max=np.array([c.range_max for c in spec.channels]),
            aaf_enabled=spec.aaf_enabled, saturation_enabled=spec.saturation_enabled, seed=spec.seed)


def instrument_defaults(instrument: str) -> InstrumentDefaults:
    """The :class:`InstrumentDefaults` of ``instrument``, with a clear error for an unknown name."""
    try:
        return INSTRUMENTS[instrument]
    except KeyError:
        raise InstrumentParameterError("instrument", instrument, f"one of {sorted(INSTRUMENTS)}") from None


def validate_settings(spec: InstrumentDefaults, settings: InstrumentSettings) -> None:
    """Raise :class:`InstrumentParameterError` for any setting outside what the instrument allows."""
    if settings.location not in spec.sources:
        raise InstrumentParameterError("location", settings.location, f"one of {sorted(spec.sources)}")
    if not (np.isfinite(settings.sample_rate_hz) and settings.sample_rate_hz > 0):
        raise InstrumentParameterError("sample_rate_hz", settings.sample_rate_hz, "a positive rate in Hz")
    for name in ("resolution", "noise_sigma", "range_max"):
        values = np.asarray(getattr(settings, name), dtype=float)
        if values.shape != (len(spec.channels),):
            raise InstrumentParameterError(name, values.tolist(), f"{len(spec.channels)} values, one per channel")
        bad = ~(np.isfinite(values) & (values >= 0))
        if bad.any():
            channel = spec.channels[int(np.flatnonzero(bad)[0])]
            raise InstrumentParameterError(channel.param_prefix + name, float(values[bad][0]),
                                           f"a finite value >= 0 in {channel.unit}")
    if settings.saturation_enabled:
        for channel, limit in zip(spec.channels, settings.range_max):
            if limit <= 0:
                raise InstrumentParameterError(channel.param_prefix + "range_max", float(limit),
                                               "a range > 0 when saturation_enabled is true")
    if not (np.isfinite(settings.sensitivity) and settings.sensitivity > 0):
        raise InstrumentParameterError("sensitivity", settings.sensitivity, "a positive gain")
    if not (0 < settings.aaf_cutoff_fraction < 0.5):
        raise InstrumentParameterError("aaf_cutoff_fraction", settings.aaf_cutoff_fraction,
                                       "a fraction of the output rate in (0, 0.5)")
    if not (1 <= settings.aaf_order <= 12):
        raise InstrumentParameterError("aaf_order", settings.aaf_order, "an integer from 1 to 12")
    if settings.seed < 0:
        raise InstrumentParameterError("seed", settings.seed, "an integer >= 0")
    if settings.location == "base" and not (np.isfinite(settings.base_mass) and settings.base_mass > 0):
        raise InstrumentParameterError("base_mass", settings.base_mass, "a positive mass in kg")


@dataclass
class InstrumentOutput:
    """Samples of one processed block.

    Attributes
    ----------
    data : ndarray, shape (n_channels, n_samples)
        Measured samples in the channels' units (possibly zero samples).
    first_index : int
        Instrument-stream index of ``data[:, 0]``.
    offset : int
        Position, in the input block, of the truth sample ``data[:, 0]`` was taken at.
    saturated : int
        Number of samples clipped to the range in this block.
    """

    data: np.ndarray
    first_index: int
    offset: int
    saturated: int = 0


@dataclass
class InstrumentChain:
    """The measuring chain of one instrument at a given truth rate.

    Parameters
    ----------
    spec : InstrumentDefaults
    settings : InstrumentSettings
    input_rate_hz : float
        Truth sample rate [Hz].
    """

    spec: InstrumentDefaults
    settings: InstrumentSettings
    input_rate_hz: float
    ratio: int = field(init=False)
    aaf: AntiAliasFilter | None = field(init=False)
    gain: np.ndarray = field(init=False)

    def __post_init__(self):
        validate_settings(self.spec, self.settings)
        self.ratio = decimation_ratio(self.input_rate_hz, self.settings.sample_rate_hz)
        n_channels = len(self.spec.channels)
        self.aaf = None
        if self.settings.aaf_enabled:
            self.aaf = AntiAliasFilter(n_channels, self.input_rate_hz,
                                       self.settings.aaf_cutoff_fraction * self.settings.sample_rate_hz,
                                       self.settings.aaf_order)
        source_scale = -1.0 / self.settings.base_mass if self.settings.location == "base" else 1.0
        self.gain = np.full(n_channels, self.settings.sensitivity * source_scale)
        self.rng = np.random.default_rng(self.settings.seed)

    @property
    def source_channels(self) -> tuple[str, ...]:
        """Truth channel names this instrument reads, one per output channel."""
        return self.spec.sources[self.settings.location]

    def reset(self, reseed: bool = False) -> None:
        """Forget the filter state (after a gap); with ``reseed``, restart the noise sequence too (new run)."""
        if self.aaf is not None:
            self.aaf.reset()
        if reseed:
            self.rng = np.random.default_rng(self.settings.seed)

    def update_noise(self, noise_sigma: np.ndarray) -> None:
        """Change the noise level without touching the filter state."""
        self.settings.noise_sigma = np.asarray(noise_sigma, dtype=float)

    def process(self, truth: np.ndarray, first_index: int) -> InstrumentOutput:
        """Measure one contiguous truth block.

        Parameters
        ----------
        truth : ndarray, shape (n_channels, n_samples)
            The source channels (:attr:`source_channels`, in that order) at the truth rate, SI units.
        first_index : int
            Truth-stream index of ``truth[:, 0]``.

        Raises
        ------
        ValueError
            If the block holds a non-finite value (the filter state would carry it on for ever).
        """
        if not np.isfinite(truth).all():
            bad = int(np.flatnonzero(~np.isfinite(truth).all(axis=1))[0])
            raise ValueError(f"truth channel {self.source_channels[bad]!r} holds a non-finite value "
                             f"in the block starting at index {first_index}")
        x = truth * self.gain[:, None]
        if self.aaf is not None:
            x = self.aaf.process(x)
        y, out_first, offset = decimate_block(x, first_index, self.ratio)
        # drawn sample-major (all channels of sample i, then sample i+1) so that the noise sequence does not
        # depend on how the record is split into blocks
        noise = self.rng.standard_normal((y.shape[1], y.shape[0])).T
        y = y + noise * self.settings.noise_sigma[:, None]
        saturated = 0
        if self.settings.saturation_enabled:
            limit = self.settings.range_max[:, None]
            clipped = np.abs(y) > limit
            saturated = int(clipped.sum())
            if saturated:
                y = np.clip(y, -limit, limit)
        return InstrumentOutput(quantise(y, self.settings.resolution), out_first, offset, saturated)


@dataclass
class StreamCheck:
    """What the arrival of one truth block means for the stream.

    Attributes
    ----------
    kind : str
        ``"first"`` (first block seen), ``"continuous"``, ``"gap"`` (samples missing before it) or ``"reset"``
        (the index went back: the simulation restarted).
    missing : int
        Samples missing before this block (only for ``"gap"``).
    """

    kind: str
    missing: int = 0


class TruthStreamTracker:
    """Follows the truth stream's ``first_index`` and classifies each block as continuous, gap or reset."""

    def __init__(self):
        self.next_index: int | None = None

    def observe(self, first_index: int, n_samples: int) -> StreamCheck:
        """Classify a block starting at ``first_index`` with ``n_samples`` samples, then expect the next one."""
        expected = self.next_index
        self.next_index = first_index + n_samples
        if expected is None:
            return StreamCheck("first")
        if first_index == expected:
            return StreamCheck("continuous")
        if first_index > expected:
            return StreamCheck("gap", first_index - expected)
        return StreamCheck("reset")

    def reset(self) -> None:
        """Forget the stream; the next block counts as the first."""
        self.next_index = None
