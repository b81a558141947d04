"""Instrument models of the rig: pure numpy/scipy, no ROS.

Each instrument turns blocks of the simulation's truth output (sampled at the truth rate) into blocks of
measured samples at the instrument's own rate. The signal chain of an analogue input, in order:

    truth -> reading (what the transducer senses, x sensitivity; e.g. the accelerometer's specific force)
          -> ICP high-pass (accelerometer) -> DAQ decimation filter (linear-phase FIR) -> decimation
          -> additive white noise (from a noise density) -> range clip (optional, flagged) -> quantisation

A counter input (the tachometer) samples its counts at the output instants and forms its reading from them.

The DAQ decimation filter is what a delta-sigma input does: flat within 0.1 dB up to 0.45 fs, at least 80 dB down
from 0.55 fs, linear phase. Output sample ``j`` is the instrument's sample *at* truth index ``j * ratio``: the
filter is centred on it, so its group delay is taken out of the index and hence of the stamp. The price is a
latency: sample ``j`` is known once truth index ``j * ratio + delay`` has arrived. To anti-alias an instrument at
rate ``fs`` the truth must reach above its Nyquist frequency: with its DAQ filter on, an analogue instrument accepts
rates up to half the truth rate (ratio 2 or more; rotor_sim's default 20 kHz truth for the 10 kHz instruments);
at the truth rate itself there would be nothing to reject, and that needs ``aaf_enabled`` off.

Every stage with memory (filter states and histories, the noise generator) carries it from one block to the next,
so that processing a record in blocks gives the same samples as processing it in one piece: block boundaries
leave no trace. At the start of a stream the histories are filled with the first sample (no start-up step). At
the end of a run, :meth:`InstrumentChain.drain` gives out the samples still inside the filter, computed with the
last sample held (the states are kept: if the run goes on, the later samples are exact); at a gap or a reset,
:meth:`InstrumentChain.flush` does the same and restarts the states, so that a gap of ``k * ratio`` truth
samples is a gap of ``k`` instrument samples.

Datasheet defaults (:data:`INSTRUMENTS`) come from the dissertation where it gives them and are marked
"assumed" or by a datasheet class otherwise. Where only a resolution is known, the noise density is 0: the
quantisation alone then gives the resolution-limited error ``resolution / sqrt(12)`` RMS, counted once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np
from scipy import signal

from mb_sensors.keyphasor import keyphasor_pulses

#: Standard gravity used by the rig [m/s^2] (MODEL.md: g = 9.8 m/s^2).
GRAVITY = 9.8

#: DAQ decimation filter: pass band edge, stop band edge (fractions of the output rate) and the attenuation the
#: Kaiser-window design aims at [dB] (10 dB above the 80 dB the filter must reach, for the estimate's error).
DAQ_PASSBAND = 0.45
DAQ_STOPBAND = 0.55
DAQ_DESIGN_ATTENUATION_DB = 90.0


class InstrumentParameterError(ValueError):
    """A bad instrument parameter: the message names the parameter, the value and what is allowed."""

    def __init__(self, name: str, value, allowed: str):
        self.name = name
        self.value = value
        self.allowed = allowed
        super().__init__(f"parameter {name!r} = {value!r} is not allowed: {allowed}")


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


def daq_decimation_taps(ratio: int) -> np.ndarray:
    """Taps of the DAQ decimation filter for an integer decimation ratio (run at the input rate).

    A Kaiser-window low-pass (:func:`scipy.signal.firwin`) with its -6 dB point at half the output rate and its
    transition band from ``DAQ_PASSBAND`` to ``DAQ_STOPBAND`` of the output rate; odd length, symmetric (linear
    phase, group delay ``(len - 1) / 2`` input samples), unit gain at DC. About ``55 * ratio`` taps.
    Ratio 1 gives the identity ``[1.0]``: at the input rate there is nothing above the Nyquist frequency.
    """
    if ratio == 1:
        return np.ones(1)
    width = (DAQ_STOPBAND - DAQ_PASSBAND) / ratio  # of the input rate
    numtaps, beta = signal.kaiserord(DAQ_DESIGN_ATTENUATION_DB, 2.0 * width)  # width relative to Nyquist
    return signal.firwin(numtaps | 1, 0.5 / ratio, window=("kaiser", beta), fs=1.0)


class DecimationFilter:
    """Linear-phase FIR decimator on several channels, with the history carried across blocks.

    Output sample ``j`` is ``sum_k h[k] x[j * ratio - delay + k]`` (``h`` symmetric, ``delay = (len(h) - 1) / 2``):
    the filtered signal at input index ``j * ratio``, known once input ``j * ratio + delay`` has arrived. It is
    computed in polyphase form: with ``k = q * ratio + r``, the sum over ``r`` of the correlation of every
    ``ratio``-th input from ``r`` on with every ``ratio``-th tap from ``r`` on (``numpy.correlate``), so that only
    the outputs kept are computed and no window of the input is copied.

    Parameters
    ----------
    ratio : int
        Decimation ratio.
    """

    def __init__(self, ratio: int):
        self.ratio = int(ratio)
        self.taps = daq_decimation_taps(self.ratio)
        self.delay = (self.taps.size - 1) // 2
        self.reset()

    def reset(self) -> None:
        """Forget the history; the next block starts a new stream (its first sample held backwards)."""
        self._buffer: np.ndarray | None = None
        self._start = 0  # input index of _buffer[:, 0]
        self._next = 0  # next output index

    def process(self, x: np.ndarray, first_index: int) -> tuple[np.ndarray, int]:
        """Filter and decimate a contiguous block.

        Parameters
        ----------
        x : ndarray, shape (n_channels, n_samples)
            Block at the input rate, ``n_samples >= 1``.
        first_index : int
            Input index of ``x[:, 0]``; only read at the start of a stream (later blocks follow on).

        Returns
        -------
        y : ndarray, shape (n_channels, m)
            The output samples that became known (``m`` may be 0).
        out_first_index : int
            Output index of ``y[:, 0]``.
        """
        if self._buffer is None:
            self._buffer = np.concatenate([np.repeat(x[:, :1], self.delay, axis=1), x], axis=1)
            self._start = first_index - self.delay
            self._next = -(-first_index // self.ratio)
        else:
            self._buffer = np.concatenate([self._buffer, x], axis=1)
        return self._emit()

    def drain(self, pending: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """The samples still inside the filter, as if the input stopped here, with the last input held.

        Parameters
        ----------
        pending : ndarray, shape (n_channels, k), optional
            Provisional input samples after the last one received (an earlier stage's estimate of what it holds
            back); used for these outputs only.

        The history is kept: if the input goes on, the samples after the drained ones are computed from it.
        """
        if self._buffer is None:
            return np.zeros((0, 0)), 0
        if pending is not None and pending.shape[1]:
            tail = np.concatenate([self._buffer, pending], axis=1)
        else:
            tail = self._buffer
        return self._outputs(np.concatenate([tail, np.repeat(tail[:, -1:], self.delay, axis=1)], axis=1))

    def _emit(self) -> tuple[np.ndarray, int]:
        out = self._outputs(self._buffer)
        keep = min(self._next * self.ratio - self.delay - self._start, self._buffer.shape[1])
        self._buffer = self._buffer[:, keep:]
        self._start += keep
        return out

    def _outputs(self, buffer: np.ndarray) -> tuple[np.ndarray, int]:
        """The outputs from the next one on that ``buffer`` (starting at input ``_start``) covers."""
        last = self._start + buffer.shape[1] - 1
        count = (last - self.delay) // self.ratio - self._next + 1
        first = self._next
        if count <= 0:
            return np.zeros((buffer.shape[0], 0)), first
        position = first * self.ratio - self.delay - self._start
        y = np.zeros((buffer.shape[0], count))
        for r in range(min(self.ratio, self.taps.size)):
            h = self.taps[r::self.ratio]  # output a takes buffer[position + r + (a + q) * ratio] * h[q]
            stop = position + r + (count + h.size - 1) * self.ratio
            for row, x in zip(y, buffer):
                row += np.correlate(x[position + r:stop:self.ratio], h, 'valid')
        self._next += count
        return y, first

    def response_at(self, frequency_hz: float, input_rate_hz: float) -> complex:
        """Frequency response at ``frequency_hz`` with the group delay taken out (real for a linear phase)."""
        _, h = signal.freqz(self.taps, worN=[frequency_hz], fs=input_rate_hz)
        return complex(h[0] * np.exp(2j * np.pi * frequency_hz * self.delay / input_rate_hz))


class SamplePicker:
    """Decimation without a filter: keeps the input samples whose index is a multiple of the ratio.

    What a counter input does (it reads its count at the sample instant), and what an analogue input does with its
    anti-alias filter off.
    """

    delay = 0

    def __init__(self, ratio: int):
        self.ratio = int(ratio)

    def reset(self) -> None:
        """Nothing to forget: a picker has no memory."""

    def process(self, x: np.ndarray, first_index: int) -> tuple[np.ndarray, int]:
        """The kept samples of the block and the output index of the first of them."""
        y, out_first, _ = decimate_block(x, first_index, self.ratio)
        return y, out_first

    def drain(self, pending: np.ndarray | None = None) -> tuple[np.ndarray, int]:
        """Nothing is pending in a picker."""
        return np.zeros((0, 0)), 0


class FirstOrderHighPass:
    """The low-frequency roll-off of an ICP (IEPE) accelerometer: a first-order high-pass, state across blocks.

    Bilinear transform with the corner prewarped (:func:`scipy.signal.butter`, order 1), so that at the corner the
    response is exactly the analogue one, ``1 / sqrt(2)`` at +45 degrees. The state starts at the steady state of
    the first sample (an accelerometer powered long before): a constant input reads 0.

    Parameters
    ----------
    corner_hz : float
        -3 dB corner [Hz], below the Nyquist frequency.
    sample_rate_hz : float
        Rate of the samples it filters [Hz].
    """

    def __init__(self, corner_hz: float, sample_rate_hz: float):
        self.b, self.a = signal.butter(1, corner_hz, btype="high", fs=sample_rate_hz)
        self._zi: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the state; the next block restarts it from its first sample."""
        self._zi = None

    def process(self, x: np.ndarray) -> np.ndarray:
        """Filter a block ``x`` of shape (n_channels, n_samples)."""
        if x.shape[1] == 0:
            return x.copy()
        y, self._zi = signal.lfilter(self.b, self.a, x, axis=-1, zi=self._state(x))
        return y

    def peek(self, x: np.ndarray) -> np.ndarray:
        """Filter ``x`` as :meth:`process` would, leaving the state as it is (for provisional samples)."""
        return signal.lfilter(self.b, self.a, x, axis=-1, zi=self._state(x))[0]

    def _state(self, x: np.ndarray) -> np.ndarray:
        return signal.lfilter_zi(self.b, self.a)[None, :] * x[:, :1] if self._zi is None else self._zi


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


class _Memoryless:
    """Shared part of the readings that need no look-ahead: nothing to hold back or forget."""

    lookahead = 0

    def pending(self) -> np.ndarray:
        """Nothing is held back."""
        return np.zeros((self.n_out, 0))

    def reset(self) -> None:
        """Nothing to forget."""


class LinearReading(_Memoryless):
    """``gain * x + offset`` per channel: load cell, hammer, torque meter.

    Parameters
    ----------
    gain, offset : ndarray, shape (n_channels,)
        Gain [output unit per truth unit] and offset [output unit].
    """

    def __init__(self, gain: np.ndarray, offset: np.ndarray | None = None):
        self.gain = np.asarray(gain, dtype=float)
        self.offset = np.zeros_like(self.gain) if offset is None else np.asarray(offset, dtype=float)
        self.n_out = self.gain.size

    def process(self, x: np.ndarray) -> np.ndarray:
        """The reading of a truth block, rows in the order of the instrument's sources."""
        return x * self.gain[:, None] + self.offset[:, None]


class BaseReading:
    """Radial acceleration of the base: a mass on a mount to ground, driven by the reaction of the rotor's forces.

    Rows bearing_force_x, bearing_force_y, pivot_force_x, pivot_force_y (the forces of the base's parts on the
    rotor; the rotor pushes on the base with their opposite) -> X and Y. Per axis, with ``u = -(F_bearing +
    F_pivot) / mass`` the acceleration a free base would have::

        x'' + (c / m) x' + (k / m) x = u,        a = x'' = u - (c x' + k x) / m

    (``k`` the mount stiffness, ``c`` its damping, both to ground, the same in X and Y). With ``k = c = 0`` it is
    the free base, ``a = u`` (Ch. 4-6: the base "fixed to a free table"), computed as a gain: what the free base
    always gave, to round-off. A harmonic force ``F e^{i w t}`` gives ``a = w^2 F / (k - m w^2 + i c w)``:
    stiffness-controlled (``w^2 F / k``) below the mount's natural frequency, mass-controlled (``-F / m``) above.

    The motion is integrated exactly for a force linear between samples (first-order hold of the state equation,
    the matrix exponential of the augmented system): no phase lag, and for a tone an error of order
    ``(w dt)^2 / 12`` of each term (1.2e-4 at 60 Hz and 10 kHz; a few times that where the spring's and the mass's
    terms nearly cancel). The state (position, velocity, last input) carries over from
    block to block; a stream starts at rest under its first sample's force (settled, no start-up transient).

    The mount stiffness can be scaled in time (a loosening mount, :mod:`mb_sensors.faults` ``stator_loosening``):
    :attr:`stiffness_scale`, when set, maps sample times [s] to a factor per axis (shape (2, n)); the factor is
    taken constant over pieces of the block where it moves by less than ``SCALE_STEP`` (a ramp in small steps,
    a step exactly at its sample).

    Parameters
    ----------
    sensitivity : float
        Gain of the sensor [-].
    mass : float
        Mass of the base [kg].
    stiffness, damping : float
        Mount stiffness [N/m] and damping [N s/m] to ground, per axis.
    sample_rate_hz : float
        Truth rate [Hz].
    """

    n_out = 2
    lookahead = 0
    timed = True  # :meth:`process` takes the sample times (for :attr:`stiffness_scale`)
    SCALE_STEP = 1e-3

    def __init__(self, sensitivity: float, mass: float, stiffness: float = 0.0, damping: float = 0.0,
                 sample_rate_hz: float = 10_000.0):
        self.sensitivity, self.mass = float(sensitivity), float(mass)
        self.stiffness, self.damping = float(stiffness), float(damping)
        self.dt = 1.0 / float(sample_rate_hz)
        self.stiffness_scale: Callable | None = None
        self._models: dict[float, tuple] = {}
        self.reset()

    @property
    def free(self) -> bool:
        """No mount: the acceleration is the reaction over the mass."""
        return self.stiffness == 0.0 and self.damping == 0.0

    def reset(self) -> None:
        """Forget the base's motion; the next block starts at rest under its first force."""
        self._state: np.ndarray | None = None  # (2 axes, [x, v]) at the last sample
        self._last_u: np.ndarray | None = None  # (2,) input at the last sample

    def pending(self) -> np.ndarray:
        """Nothing is held back."""
        return np.zeros((2, 0))

    def _model(self, scale: float) -> tuple:
        """Discrete model of the mount with stiffness ``scale * k``: (Phi, Gamma0, Gamma1, filters of x and v)."""
        key = round(float(scale), 12)
        if key not in self._models:
            from scipy.linalg import expm

            k, c, h = scale * self.stiffness / self.mass, self.damping / self.mass, self.dt
            augmented = np.zeros((4, 4))
            augmented[:2, :2] = [[0.0, 1.0], [-k, -c]]
            augmented[1, 2] = 1.0  # the input u drives the velocity
            augmented[2, 3] = 1.0  # u changes linearly over the step: u' = (u1 - u0) / h
            e = expm(augmented * h)
            phi, psi1, psi2 = e[:2, :2], e[:2, 2], e[:2, 3]
            gamma1 = psi2 / h
            gamma0 = psi1 - gamma1
            # z[n+1] = Phi z[n] + Gamma0 u[n] + Gamma1 u[n+1]; with zeta = z - Gamma1 u the usual form
            # zeta[n+1] = Phi zeta[n] + (Phi Gamma1 + Gamma0) u[n], z = zeta + Gamma1 u
            b_in = phi @ gamma1 + gamma0
            # the transfer functions from u to x and to v: den = det(zI - Phi), num = C adj(zI - Phi) b_in + D den
            den = np.array([1.0, -np.trace(phi), np.linalg.det(phi)])
            adjugate = np.array([[-phi[1, 1], phi[0, 1]], [phi[1, 0], -phi[0, 0]]])
            filters = [gamma1[row] * den + np.array([0.0, b_in[row], (adjugate @ b_in)[row]]) for row in range(2)]
            self._models[key] = (phi, gamma0, gamma1, b_in, den, filters, k, c)
        return self._models[key]

    def _settled(self, u0: np.ndarray, scale: np.ndarray) -> np.ndarray:
        """State at rest under the constant input ``u0`` (per axis): x = u / (k/m), or the drift v = u / (c/m)."""
        z = np.zeros((2, 2))
        for axis in range(2):
            k = scale[axis] * self.stiffness / self.mass
            if k > 0:
                z[axis, 0] = u0[axis] / k
            elif self.damping > 0:
                z[axis, 1] = u0[axis] * self.mass / self.damping
        return z

    def _pieces(self, scale: np.ndarray):
        """(start, end, factor) of the runs of one axis's samples over which the factor is taken constant."""
        n = scale.size
        start = 0
        while start < n:
            moved = np.flatnonzero(np.abs(scale[start:] - scale[start]) > self.SCALE_STEP)
            end = n if moved.size == 0 else start + int(moved[0])
            yield start, end, float(np.mean(scale[start:end])) if end - start > 1 else float(scale[start])
            start = end

    def process(self, x: np.ndarray, t: np.ndarray | None = None) -> np.ndarray:
        """The two readings of a truth block; ``t`` the sample times [s] (for :attr:`stiffness_scale`)."""
        u = -(x[0:2] + x[2:4]) / self.mass
        n = u.shape[1]
        if n == 0:
            return np.zeros((2, 0))
        if self.stiffness_scale is not None and t is not None:
            scale = np.asarray(self.stiffness_scale(np.asarray(t, dtype=float)), dtype=float)
            scale = np.broadcast_to(scale, (2, n))
        else:
            scale = np.ones((2, n))
        if self.free:
            return self.sensitivity * u
        if self._state is None:
            self._state = self._settled(u[:, 0], scale[:, 0])
            self._last_u = u[:, 0].copy()
        a = np.empty_like(u)
        # both axes in one pass when their mount is the same (the usual case), else one at a time
        groups = [(0, 1)] if np.array_equal(scale[0], scale[1]) else [(0,), (1,)]
        for rows in map(list, groups):
            z_prev, u_prev = self._state[rows], self._last_u[rows]
            for i0, i1, factor in self._pieces(scale[rows[0]]):
                phi, gamma0, gamma1, b_in, den, filters, k, c = self._model(factor)
                # the state-space state after the step into sample i0, as the filters' initial conditions
                zeta = (z_prev - u_prev[:, None] * gamma1) @ phi.T + u_prev[:, None] * b_in
                piece = u[rows, i0:i1]
                motion = []
                for row in range(2):
                    zi = np.stack([zeta[:, row], zeta @ (phi[row] + den[1] * np.eye(2)[row])], axis=1)
                    motion.append(signal.lfilter(filters[row], den, piece, axis=-1, zi=zi)[0])
                position, velocity = motion
                a[rows, i0:i1] = piece - c * velocity - k * position
                z_prev, u_prev = np.stack([position[:, -1], velocity[:, -1]], axis=1), piece[:, -1].copy()
            self._state[rows], self._last_u[rows] = z_prev, u_prev
        return self.sensitivity * a


class LaserReading(_Memoryless):
    """Two laser displacement sensors reading the surface of the yoke bush, not its axis.

    The surface's radius deviation at the body angle ``theta`` (from the body's spin-angle reference) is
    ``r(theta) = sum_k a_k cos(k theta - phi_k)``, order ``k`` from 1: order 1 is the eccentricity of the bush
    on the axis, higher orders its form error (ovality, lobing). The X sensor looks at the surface point at
    inertial azimuth 0, which is at body angle ``-psi`` (``psi`` the spin angle); the Y sensor at azimuth
    ``pi / 2``. So ``x_read = laser_x + r(-psi)``, ``y_read = laser_y + r(pi / 2 - psi)``; for order 1 the pair
    reads the axis plus the vector ``a_1 (cos(psi + phi_1), sin(psi + phi_1))`` turning with the rotor.

    Parameters
    ----------
    amplitudes, phases : sequence of float
        ``a_k`` [m] and ``phi_k`` [rad] for the orders 1, 2, ...
    sensitivity : float
        Gain of the sensor [-].
    """

    n_out = 2

    def __init__(self, amplitudes, phases, sensitivity: float = 1.0):
        self.amplitudes = np.asarray(amplitudes, dtype=float)
        self.phases = np.asarray(phases, dtype=float)
        if self.amplitudes.shape != self.phases.shape:
            raise InstrumentParameterError(
                "form_phases", self.phases.tolist(), f"{self.amplitudes.size} phases, one per form_amplitudes order")
        self.orders = np.arange(1, self.amplitudes.size + 1)[:, None]
        self.sensitivity = sensitivity

    def surface(self, theta: np.ndarray) -> np.ndarray:
        """Radius deviation of the target surface at body angles ``theta`` [m]."""
        return self.amplitudes @ np.cos(self.orders * theta[None, :] - self.phases[:, None])

    def process(self, x: np.ndarray) -> np.ndarray:
        """Rows laser_x, laser_y, spin_angle -> the two readings [m]."""
        psi = x[2]
        return self.sensitivity * np.vstack([x[0] + self.surface(-psi), x[1] + self.surface(0.5 * math.pi - psi)])


def rotor_axis(tilt_x: np.ndarray, tilt_y: np.ndarray) -> np.ndarray:
    """Unit vector of the rotor axis, shape (3, n), from the truth's tilts.

    The truth defines ``tilt_x = atan2(-e_y, e_z)`` and ``tilt_y = atan2(e_x, e_z)``.
    """
    v = np.vstack([np.tan(tilt_y), -np.tan(tilt_x), np.ones_like(tilt_x)])
    return v / np.linalg.norm(v, axis=0)


class RotorAccelerometerReading:
    """Specific force along the radial axes of an accelerometer on the rotor axis.

    The sensor sits on the axis at ``mount_offset`` above the laser target (a rigid rotor), its axes the stator's
    X and Y tilted with the rotor (the tilt that takes Z to the axis ``e``, no twist: the sensor is read as it
    would be at rest, in the impulse tests). It measures ``(a - g_vec) . x_s`` with ``g_vec = -g Z``:

        f_x = a_X (1 - e_x^2 / (1 + e_z)) - a_Y e_x e_y / (1 + e_z) - g e_x
        f_y = -a_X e_x e_y / (1 + e_z) + a_Y (1 - e_y^2 / (1 + e_z)) - g e_y

    so that a static tilt about Y by ``beta`` reads ``f_x = -g sin(beta)`` and one about X by ``alpha`` reads
    ``f_y = g sin(alpha)``. The vertical acceleration of the point is left out of the gravity term (it enters
    multiplied by the tilt, a product of two small quantities).

    The horizontal acceleration at the mount is the laser target's (a truth channel) plus
    ``mount_offset * d^2 e / dt^2``, the second derivative of the axis taken by the central difference
    ``(e[n+1] - 2 e[n] + e[n-1]) / dt^2``. For a component at frequency ``f`` that difference reads
    ``(sin(pi f dt) / (pi f dt))^2`` of the exact value: a relative error ``(2 pi f dt)^2 / 12``, 1.2e-4 at 60.5 Hz
    and 10 kHz, 1 % at 0.055 of the truth rate. It needs the next sample: with ``mount_offset != 0`` the reading
    lags the truth by one sample (``lookahead = 1``), and a stream's first sample takes its neighbour before it
    as equal to itself.

    Parameters
    ----------
    mount_offset : float
        Height of the sensor above the laser target along the rotor axis [m].
    sample_rate_hz : float
        Truth rate [Hz].
    sensitivity : float
        Gain of the sensor [-].
    """

    n_out = 2

    def __init__(self, mount_offset: float, sample_rate_hz: float, sensitivity: float = 1.0):
        self.mount_offset = float(mount_offset)
        self.dt = 1.0 / sample_rate_hz
        self.sensitivity = sensitivity
        self.lookahead = 1 if self.mount_offset else 0
        self._tail: np.ndarray | None = None

    def reset(self) -> None:
        """Forget the last two samples; the next block starts a new stream."""
        self._tail = None

    def process(self, x: np.ndarray) -> np.ndarray:
        """Rows accel_x, accel_y, tilt_x, tilt_y -> (f_x, f_y) [m/s^2], ``lookahead`` samples behind."""
        if not self.lookahead:
            return self._specific_force(x, np.zeros((2, x.shape[1])))
        if x.shape[1] == 0:
            return np.zeros((2, 0))
        z = np.concatenate([x[:, :1] if self._tail is None else self._tail, x], axis=1)
        self._tail = z[:, -2:]
        return self._centred(z)

    def pending(self) -> np.ndarray:
        """Provisional reading of the sample held back, its next neighbour taken as equal to itself."""
        if self._tail is None or not self.lookahead:
            return np.zeros((2, 0))
        return self._centred(np.concatenate([self._tail, self._tail[:, -1:]], axis=1))

    def _centred(self, z: np.ndarray) -> np.ndarray:
        e = rotor_axis(z[2], z[3])[:2]
        curvature = (e[:, 2:] - 2.0 * e[:, 1:-1] + e[:, :-2]) / self.dt**2
        return self._specific_force(z[:, 1:-1], curvature)

    def _specific_force(self, x: np.ndarray, curvature: np.ndarray) -> np.ndarray:
        ex, ey, ez = rotor_axis(x[2], x[3])
        a_x = x[0] + self.mount_offset * curvature[0]
        a_y = x[1] + self.mount_offset * curvature[1]
        cross = ex * ey / (1.0 + ez)
        f_x = a_x * (1.0 - ex**2 / (1.0 + ez)) - a_y * cross - GRAVITY * ex
        f_y = -a_x * cross + a_y * (1.0 - ey**2 / (1.0 + ez)) - GRAVITY * ey
        return self.sensitivity * np.vstack([f_x, f_y])


class TachometerReading:
    """Speed, unwrapped shaft angle and the keyphasor pulse, formed at the output instants (a counter input).

    Parameters
    ----------
    mark : float
        Shaft angle at which the keyphasor pulse rises [rad].
    width : float
        Angular width of the pulse [rad].
    sensitivity : float
        Gain of the speed and angle readings [-] (the pulse is a level, not scaled).
    """

    n_out = 3
    lookahead = 0

    def __init__(self, mark: float, width: float, sensitivity: float = 1.0):
        self.mark, self.width, self.sensitivity = float(mark), float(width), sensitivity
        self._previous: float | None = None

    def reset(self) -> None:
        """Forget the previous angle; the next sample reads the pulse level at its instant."""
        self._previous = None

    def pending(self) -> np.ndarray:
        """Nothing is held back."""
        return np.zeros((3, 0))

    def process(self, x: np.ndarray) -> np.ndarray:
        """Rows speed_hz, spin_angle at the output instants -> speed, angle, keyphasor."""
        pulses = keyphasor_pulses(x[1], self._previous, self.mark, self.width)
        if x.shape[1]:
            self._previous = float(x[1, -1])
        return np.vstack([self.sensitivity * x[0], self.sensitivity * x[1], pulses])


def calibration_error(seed: int, accuracy: float, capacity: float) -> tuple[float, float]:
    """Gain error and offset of a meter of the stated accuracy, fixed for a run by its seed.

    The accuracy bounds the systematic error over the meter's capacity: the offset is drawn uniformly within
    ``+-accuracy / 2`` and the gain error within ``+-accuracy / (2 capacity)``, so that ``|offset + gain_error *
    T| <= accuracy`` for ``|T| <= capacity`` (the even split of the bound between the two is assumed). The draw
    comes from its own stream of the seed, apart from the noise.

    Returns
    -------
    gain_error : float
        Relative gain error [-]: the meter reads ``(1 + gain_error) T + offset``.
    offset : float
        Zero offset [unit of the accuracy].
    """
    u = np.random.default_rng([int(seed), 1]).uniform(-1.0, 1.0, 2)
    return float(u[0] * accuracy / (2.0 * capacity)), float(u[1] * accuracy / 2.0)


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
    noise_density : float
        One-sided amplitude spectral density of the white noise [density_unit].
    range_max : float
        Full-scale range: with saturation on, the output is clipped to +-range_max [unit].
    source : str
        Where the numbers come from.
    density_unit : str
        Unit of ``noise_density``, the datasheet's (``unit/sqrt(Hz)`` when empty).
    density_to_si : float
        Factor from ``density_unit`` to ``unit/sqrt(Hz)``.
    """

    name: str
    unit: str
    param_prefix: str
    resolution: float
    noise_density: float
    range_max: float
    source: str
    density_unit: str = ""
    density_to_si: float = 1.0

    @property
    def noise_density_unit(self) -> str:
        """Unit of the noise density parameter."""
        return self.density_unit or f"{self.unit}/sqrt(Hz)"


@dataclass(frozen=True)
class InstrumentOption:
    """An instrument-specific parameter (a ROS parameter of its node).

    Attributes
    ----------
    name, unit : str
    default : float or tuple of float
        A tuple for a list parameter (no range).
    low, high : float or None
        Allowed range of a scalar.
    description : str
        What it is and where its default comes from.
    """

    name: str
    default: float | tuple[float, ...]
    unit: str
    low: float | None
    high: float | None
    description: str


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
    sources : mapping location -> tuple of truth channel names
        The truth channels the instrument reads at each location, in the order its reading takes them.
    default_location : str
    reading : callable (settings, truth rate) -> reading
        Builds the reading stage (what the transducer senses) for the settings.
    frame_id : str
        Frame of the measured channels.
    aaf_enabled : bool
        Whether the DAQ decimation filter is on by default.
    counter : bool
        A counter input: samples its truth at the output instants, forms its reading from them, no filter.
    saturation_enabled : bool
        Whether the range clip is on by default.
    seed : int
        Default noise seed (distinct per instrument, so their noises are independent).
    options : tuple of InstrumentOption
        Instrument-specific parameters.
    notes : str
        Why the defaults are what they are.
    """

    name: str
    sample_rate_hz: float
    channels: tuple[ChannelDefaults, ...]
    sources: Mapping[str, tuple[str, ...]]
    default_location: str
    reading: Callable
    frame_id: str = "stator"
    aaf_enabled: bool = True
    counter: bool = False
    saturation_enabled: bool = False
    seed: int = 0
    options: tuple[InstrumentOption, ...] = ()
    notes: str = ""

    @property
    def param_prefixes(self) -> tuple[str, ...]:
        """Distinct parameter prefixes of the channels, in channel order."""
        return tuple(dict.fromkeys(c.param_prefix for c in self.channels))


def _plain_reading(settings: InstrumentSettings, input_rate_hz: float) -> LinearReading:
    return LinearReading(np.full(settings.resolution.size, settings.sensitivity))


def _accelerometer_reading(settings: InstrumentSettings, input_rate_hz: float):
    if settings.location == "base":
        # the base driven by the reaction to what the base puts on the rotor radially, both bearing planes and
        # the pivot's lateral force on the thrust plate, on its mount to ground (none: a free base,
        # a = -(F_bearing + F_pivot) / base_mass); the base does not tilt, so gravity has no radial part
        o = settings.options
        return BaseReading(settings.sensitivity, o["base_mass"], o["mount_stiffness"], o["mount_damping"],
                           input_rate_hz)
    return RotorAccelerometerReading(settings.options["mount_offset"], input_rate_hz, settings.sensitivity)


def _laser_reading(settings: InstrumentSettings, input_rate_hz: float) -> LaserReading:
    return LaserReading(settings.options["form_amplitudes"], settings.options["form_phases"], settings.sensitivity)


def _torque_reading(settings: InstrumentSettings, input_rate_hz: float) -> LinearReading:
    accuracy, capacity = settings.options["accuracy"], float(settings.range_max[0])
    if accuracy > 0 and capacity <= 0:
        raise InstrumentParameterError("range_max", capacity, "the capacity > 0 over which the accuracy holds")
    gain_error, offset = calibration_error(settings.seed, accuracy, capacity) if accuracy > 0 else (0.0, 0.0)
    return LinearReading([settings.sensitivity * (1.0 + gain_error)], [offset])


def _tachometer_reading(settings: InstrumentSettings, input_rate_hz: float) -> TachometerReading:
    return TachometerReading(settings.options["keyphasor_angle"], settings.options["keyphasor_width"],
                             settings.sensitivity)


_ACCEL_RESOLUTION = 1.6e-4 * GRAVITY  # 1.6e-4 G, dissertation Ch. 2 (impulse test)
_ACCEL_NOISE_DENSITY = 2.0  # ug/sqrt(Hz), datasheet class: general-purpose ICP accelerometer, 100 mV/g, at 100 Hz
_LASER_RESOLUTION = 0.5e-6  # 0.5 um, dissertation Ch. 2 (RRO measurement)
# m/sqrt(Hz), assumed: a triangulation laser's resolution is its noise-limited step; white noise of half a
# resolution step RMS (0.25 um) over the 5 kHz band of the default 10 kHz rate, which also dithers the quantisation
_LASER_NOISE_DENSITY = 0.5 * _LASER_RESOLUTION / math.sqrt(5000.0)
_TORQUE_ACCURACY = 1e-5  # N m, dissertation Ch. 2 (friction torque loss)
_TORQUE_CAPACITY = 5e-5  # N m, dissertation Ch. 2
_TORQUE_NOISE_DENSITY = 5e-8  # N m/sqrt(Hz), assumed: 1.1e-6 N m RMS over 500 Hz, about one resolution step
_LOAD_CELL_RESOLUTION = 1e-3  # N, assumed: the dissertation gives no load-cell datasheet
_SPEED_RESOLUTION = 1.0 / 60.0  # Hz = 1 rpm, assumed: an RPM meter reading whole rpm (Ch. 4)
_ANGLE_RESOLUTION = 2.0 * math.pi / 4096  # rad, assumed: a 12-bit shaft encoder
_HAMMER_RESOLUTION = 1e-4  # N, assumed: the dissertation gives no hammer datasheet

#: Default base mass for the accelerometer on the base [kg], assumed: the dissertation does not weigh the base.
BASE_MASS_KG = 0.5

_RESOLUTION_ONLY = "noise density 0: only a resolution is known, the quantisation is the noise floor"

INSTRUMENTS: dict[str, InstrumentDefaults] = {
    "accelerometer": InstrumentDefaults(
        name="accelerometer", sample_rate_hz=10_000.0,
        channels=tuple(
            ChannelDefaults(axis, "m/s^2", "", _ACCEL_RESOLUTION, _ACCEL_NOISE_DENSITY, 50 * GRAVITY,
                            "resolution 1.6e-4 G (dissertation Ch. 2) x g 9.8; noise density 2 ug/sqrt(Hz) "
                            "(datasheet class: ICP accelerometer, 100 mV/g, at 100 Hz; assumed); range +-50 G "
                            "assumed", density_unit="ug/sqrt(Hz)", density_to_si=1e-6 * GRAVITY)
            for axis in ("x", "y")),
        # rotor: specific force along the tilted radial axes at a point of the rotor axis (Ch. 2, accelerometer on
        # the rotor); base: the base (Ch. 4-6, "fixed to a free table": by default free, else on a mount to
        # ground) driven by the reaction of the bearing planes' and the pivot's forces on the rotor
        sources={"rotor": ("accel_x", "accel_y", "tilt_x", "tilt_y"),
                 "base": ("bearing_force_x", "bearing_force_y", "pivot_force_x", "pivot_force_y")},
        default_location="rotor", reading=_accelerometer_reading, seed=1,
        options=(
            InstrumentOption("base_mass", BASE_MASS_KG, "kg", 1e-3, 1e3,
                             "mass of the base for location 'base' (assumed: the dissertation does not weigh "
                             "the base)"),
            InstrumentOption("mount_stiffness", 0.0, "N/m", 0.0, 1e9,
                             "stiffness of the base's mount to ground, per radial axis, location 'base'; 0 = a free "
                             "base (assumed: the dissertation's base is \"fixed to a free table\", whose own "
                             "suspension of a few Hz changes the 1X at 60 Hz by under 1 %)"),
            InstrumentOption("mount_damping", 0.0, "N s/m", 0.0, 1e6,
                             "damping of the base's mount to ground, per radial axis, location 'base' (assumed: 0 "
                             "with the free base)"),
            InstrumentOption("mount_offset", 0.0, "m", -0.05, 0.05,
                             "height of the accelerometer above the laser target along the rotor axis, location "
                             "'rotor' (assumed: beside the laser target on the yoke bush)"),
            InstrumentOption("highpass_hz", 0.5, "Hz", 0.0, 100.0,
                             "low-frequency corner (-3 dB) of the ICP accelerometer, a first-order high-pass; "
                             "0 = DC-coupled (datasheet class: ICP accelerometers 0.3-1 Hz; 0.5 Hz assumed)"),
        ),
        notes="radial X and Y; location 'rotor' (specific force, tilting with the rotor) or 'base' (the base on "
              "its mount)"),
    "laser_displacement": InstrumentDefaults(
        name="laser_displacement", sample_rate_hz=10_000.0,
        channels=tuple(
            ChannelDefaults(axis, "m", "", _LASER_RESOLUTION, _LASER_NOISE_DENSITY, 1e-3,
                            "resolution 0.5 um (dissertation Ch. 2); noise density 3.5e-9 m/sqrt(Hz), 0.25 um RMS "
                            "at 10 kHz, half a resolution step (assumed: a laser's resolution is its noise-limited "
                            "step); range +-1 mm assumed")
            for axis in ("x", "y")),
        sources={"yoke_bush": ("laser_x", "laser_y", "spin_angle")},
        default_location="yoke_bush", reading=_laser_reading, seed=2,
        options=(
            InstrumentOption("form_amplitudes", (0.0,), "m", None, None,
                             "radius deviation amplitude of the yoke-bush target per order 1, 2, ... (order 1 = "
                             "eccentricity on the axis, higher orders = form error) (assumed: not given, 0)"),
            InstrumentOption("form_phases", (0.0,), "rad", None, None,
                             "body angle of the maximum of each order times the order, one per form_amplitudes "
                             "(assumed: not given, 0)"),
        ),
        notes="X and Y of the yoke-bush surface facing the two lasers"),
    "torque_meter": InstrumentDefaults(
        name="torque_meter", sample_rate_hz=1_000.0,
        channels=(ChannelDefaults(
            "drive_torque", "N m", "", 1e-6, _TORQUE_NOISE_DENSITY, _TORQUE_CAPACITY,
            "resolution 1e-6 N m assumed (a tenth of the accuracy); noise density 5e-8 N m/sqrt(Hz) assumed; "
            "capacity 5e-5 N m (dissertation Ch. 2)"),),
        sources={"shaft": ("drive_torque",)},
        default_location="shaft", reading=_torque_reading, frame_id="rotor", seed=3,
        # The dissertation's torque meter has a maximum capacity of 5e-5 N m, below the 4.2e-4 N m of
        # ball-bearing friction it reports measuring with it: clipping at the stated capacity would hide the
        # measurement, so the range clip is off by default.
        saturation_enabled=False,
        options=(
            InstrumentOption("accuracy", _TORQUE_ACCURACY, "N m", 0.0, 1e-2,
                             "bound of the systematic error over the capacity range_max: an offset within "
                             "+-accuracy/2 and a gain error within +-accuracy/(2 range_max), fixed per run by the "
                             "seed (dissertation Ch. 2: accuracy 1e-5 N m; the even split assumed)"),
        ),
        notes="drive torque the speed loop supplies against friction"),
    "load_cell": InstrumentDefaults(
        name="load_cell", sample_rate_hz=1_000.0,
        channels=(ChannelDefaults(
            "axial_force", "N", "", _LOAD_CELL_RESOLUTION, 0.0, 10.0,
            f"resolution 1e-3 N assumed; {_RESOLUTION_ONLY}; range 10 N assumed"),),
        sources={"pivot": ("pivot_normal_force",)},
        default_location="pivot", reading=_plain_reading, seed=4,
        notes="axial force = pivot normal force (Ch. 4, load shaft locked to a load cell)"),
    "tachometer": InstrumentDefaults(
        name="tachometer", sample_rate_hz=10_000.0,
        channels=(
            ChannelDefaults("speed", "Hz", "speed_", _SPEED_RESOLUTION, 0.0, 1000.0,
                            "resolution 1 rpm assumed (RPM meter, Ch. 4); a counter: no noise"),
            ChannelDefaults("angle", "rad", "angle_", _ANGLE_RESOLUTION, 0.0, 0.0,
                            "resolution 2 pi/4096 rad assumed (12-bit encoder); a counter: no noise"),
            ChannelDefaults("keyphasor", "-", "keyphasor_", 0.0, 0.0, 1.0,
                            "once-per-revolution pulse, 0/1, box-car sampled (the edge samples read the fraction "
                            "of their interval the pulse was high); assumed"),
        ),
        sources={"shaft": ("speed_hz", "spin_angle")},
        default_location="shaft", reading=_tachometer_reading, frame_id="rotor", seed=5,
        # a shaft encoder and a keyphasor count edges: there is no analogue signal to anti-alias, and a low-pass
        # on the unwrapped angle would only add a lag
        aaf_enabled=False, counter=True,
        options=(
            InstrumentOption("keyphasor_angle", 0.0, "rad", -2.0 * math.pi, 2.0 * math.pi,
                             "shaft angle at which the keyphasor pulse rises (assumed)"),
            InstrumentOption("keyphasor_width", math.pi / 6.0, "rad", 1e-3, 6.0,
                             "angular width of the keyphasor pulse; it must span two samples at the run's speed "
                             "(assumed: a 30 degree notch)"),
        ),
        notes="spin speed, unwrapped shaft angle and the keyphasor pulse"),
    "hammer_force": InstrumentDefaults(
        name="hammer_force", sample_rate_hz=10_000.0,
        channels=(ChannelDefaults(
            "force", "N", "", _HAMMER_RESOLUTION, 0.0, 50.0,
            f"resolution 1e-4 N assumed; {_RESOLUTION_ONLY}; range 50 N assumed"),),
        sources={"hammer_tip": ("hammer_force",)},
        default_location="hammer_tip", reading=_plain_reading, seed=6,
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
    resolution, noise_density, range_max : ndarray, shape (n_channels,)
        Per-channel quantisation step [channel unit], noise density [the channel's density unit] and full-scale
        range [channel unit].
    sensitivity : float
        Gain error of the instrument [-] (1 = calibrated).
    aaf_enabled : bool
        DAQ decimation filter on (off: the samples at the output instants are kept, aliasing as they are).
    saturation_enabled : bool
    seed : int
        Seed of the noise generator (and of a meter's calibration error).
    options : dict
        Values of the instrument's :class:`InstrumentOption` parameters, by name.
    """

    sample_rate_hz: float
    location: str
    resolution: np.ndarray
    noise_density: np.ndarray
    range_max: np.ndarray
    sensitivity: float = 1.0
    aaf_enabled: bool = True
    saturation_enabled: bool = False
    seed: int = 0
    options: dict = field(default_factory=dict)

    @classmethod
    def defaults(cls, instrument: str) -> "InstrumentSettings":
        """Datasheet defaults of ``instrument`` (a key of :data:`INSTRUMENTS`)."""
        spec = instrument_defaults(instrument)
        return cls(
            sample_rate_hz=spec.sample_rate_hz, location=spec.default_location,
            resolution=np.array([c.resolution for c in spec.channels]),
            noise_density=np.array([c.noise_density for c in spec.channels]),
            range_max=np.array([c.range_max for c in spec.channels]),
            aaf_enabled=spec.aaf_enabled, saturation_enabled=spec.saturation_enabled, seed=spec.seed,
            options={o.name: o.default for o in spec.options})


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
    for name in ("resolution", "noise_density", "range_max"):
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
    if spec.counter and settings.aaf_enabled:
        raise InstrumentParameterError("aaf_enabled", True, f"false: the {spec.name} is a counter input")
    if settings.seed < 0:
        raise InstrumentParameterError("seed", settings.seed, "an integer >= 0")
    for option in spec.options:
        value = settings.options.get(option.name)
        if option.low is None:
            ok = value is not None and np.all(np.isfinite(np.asarray(value, dtype=float)))
            allowed = f"a list of finite values in {option.unit}"
        else:
            ok = value is not None and np.isfinite(value) and option.low <= value <= option.high
            allowed = f"a value in [{option.low:g}, {option.high:g}] {option.unit}"
        if not ok:
            raise InstrumentParameterError(option.name, value, allowed)


@dataclass
class InstrumentOutput:
    """Samples of one processed block.

    Attributes
    ----------
    data : ndarray, shape (n_channels, n_samples)
        Measured samples in the channels' units (possibly zero samples).
    first_index : int
        Instrument-stream index of ``data[:, 0]``.
    truth_index : int
        Truth-stream index of the instant ``data[:, 0]`` represents (``first_index * ratio``); with the DAQ
        filter's delay it may lie in an earlier truth block than the one just processed.
    saturated : int
        Number of samples clipped to the range in this block.
    """

    data: np.ndarray
    first_index: int
    truth_index: int
    saturated: int = 0


class InstrumentChain:
    """The measuring chain of one instrument at a given truth rate.

    Parameters
    ----------
    spec : InstrumentDefaults
    settings : InstrumentSettings
    input_rate_hz : float
        Truth sample rate [Hz].
    """

    def __init__(self, spec: InstrumentDefaults, settings: InstrumentSettings, input_rate_hz: float):
        validate_settings(spec, settings)
        self.spec, self.settings, self.input_rate_hz = spec, settings, float(input_rate_hz)
        self.ratio = decimation_ratio(self.input_rate_hz, settings.sample_rate_hz)
        if self.ratio < 2 and settings.aaf_enabled and not spec.counter:
            raise InstrumentParameterError(
                "sample_rate_hz", settings.sample_rate_hz,
                f"a rate of at most {0.5 * self.input_rate_hz:g} Hz, half the truth rate {self.input_rate_hz:g} Hz: "
                f"the DAQ filter rejects what lies above the instrument's Nyquist frequency only when the truth "
                f"holds it (raise rotor_sim's truth_rate_hz for a faster instrument, or turn aaf_enabled off)")
        self.reading = spec.reading(settings, self.input_rate_hz)
        corner = settings.options.get("highpass_hz", 0.0)
        if corner >= 0.5 * self.input_rate_hz:
            raise InstrumentParameterError("highpass_hz", corner, f"a corner below {0.5 * self.input_rate_hz:g} Hz")
        self.highpass = FirstOrderHighPass(corner, self.input_rate_hz) if corner > 0 else None
        self.decimator = DecimationFilter(self.ratio) if settings.aaf_enabled else SamplePicker(self.ratio)
        self.rng = np.random.default_rng(settings.seed)
        self._next_index: int | None = None  # truth index of the next reading sample into the decimator

    @property
    def source_channels(self) -> tuple[str, ...]:
        """Truth channel names this instrument reads, in the order of its reading's rows."""
        return self.spec.sources[self.settings.location]

    @property
    def latency(self) -> int:
        """Truth samples after the instant an output sample represents until it is known."""
        return self.decimator.delay + self.reading.lookahead

    @property
    def noise_sigma(self) -> np.ndarray:
        """Standard deviation of the white noise per output sample: density x sqrt(output rate / 2) [unit]."""
        to_si = np.array([c.density_to_si for c in self.spec.channels])
        return self.settings.noise_density * to_si * math.sqrt(0.5 * self.settings.sample_rate_hz)

    def reset(self, reseed: bool = False) -> None:
        """Forget the filter states (after a gap); with ``reseed``, restart the noise sequence too (new run)."""
        for stage in (self.reading, self.highpass, self.decimator):
            if stage is not None:
                stage.reset()
        self._next_index = None
        if reseed:
            self.rng = np.random.default_rng(self.settings.seed)

    def update_noise(self, noise_density: np.ndarray) -> None:
        """Change the noise density without touching the filter state."""
        self.settings.noise_density = np.asarray(noise_density, dtype=float)

    def process(self, truth: np.ndarray, first_index: int, times_s: np.ndarray | None = None) -> InstrumentOutput:
        """Measure one contiguous truth block.

        Parameters
        ----------
        truth : ndarray, shape (n_sources, n_samples)
            The source channels (:attr:`source_channels`, in that order) at the truth rate, SI units.
        first_index : int
            Truth-stream index of ``truth[:, 0]``.
        times_s : ndarray, shape (n_samples,), optional
            Simulated time of each truth sample [s], for a reading whose physics changes in time (the base's
            mount under a ``stator_loosening`` fault); without it that reading stays as it was set up.

        Raises
        ------
        ValueError
            If the block holds a non-finite value (the filter state would carry it on for ever).
        """
        if not np.isfinite(truth).all():
            bad = int(np.flatnonzero(~np.isfinite(truth).all(axis=1))[0])
            raise ValueError(f"truth channel {self.source_channels[bad]!r} holds a non-finite value "
                             f"in the block starting at index {first_index}")
        if self.spec.counter:
            y, out_first = self.decimator.process(truth, first_index)
            return self._finish(self.reading.process(y), out_first)
        if self._next_index is None:
            self._next_index = first_index
        reading = (self.reading.process(truth, times_s) if getattr(self.reading, "timed", False)
                   else self.reading.process(truth))
        return self._finish(*self._filter(reading))

    def drain(self) -> InstrumentOutput:
        """The samples still inside the chain, as if the truth stopped here (the last truth sample held).

        For the end of a run: the samples up to the last truth index seen come out. The states are kept, so
        that if the truth goes on, the samples after these are computed from it.
        """
        empty = np.zeros((len(self.spec.channels), 0))
        if self.spec.counter or self._next_index is None:
            return self._finish(empty, 0)
        pending = self.reading.pending()
        if pending.shape[1] and self.highpass is not None:
            pending = self.highpass.peek(pending)
        y, first = self.decimator.drain(pending)
        return self._finish(y if y.shape[1] else empty, first)

    def flush(self) -> InstrumentOutput:
        """:meth:`drain`, then the stages restart: for a gap or a reset of the truth stream.

        The instrument's index then has the gap the truth has and no more. The noise sequence goes on.
        """
        out = self.drain()
        self.reset()
        return out

    def _filter(self, r: np.ndarray) -> tuple[np.ndarray, int]:
        if r.shape[1] == 0:
            return np.zeros((r.shape[0], 0)), 0
        if self.highpass is not None:
            r = self.highpass.process(r)
        out = self.decimator.process(r, self._next_index)
        self._next_index += r.shape[1]
        return out

    def _finish(self, y: np.ndarray, out_first: int) -> InstrumentOutput:
        # drawn sample-major (all channels of sample i, then sample i+1) so that the noise sequence does not
        # depend on how the record is split into blocks
        noise = self.rng.standard_normal((y.shape[1], y.shape[0])).T
        y = y + noise * self.noise_sigma[:, None]
        saturated = 0
        if self.settings.saturation_enabled:
            limit = self.settings.range_max[:, None]
            clipped = np.abs(y) > limit
            saturated = int(clipped.sum())
            if saturated:
                y = np.clip(y, -limit, limit)
        return InstrumentOutput(quantise(y, self.settings.resolution), out_first, out_first * self.ratio, saturated)


def measure_record(chain: InstrumentChain, truth: np.ndarray) -> np.ndarray:
    """A whole record through a fresh chain: its samples at the instrument's rate over the truth's span.

    Output sample ``j`` is the instrument's sample at truth index ``j * chain.ratio`` (the filter's delay taken
    out), so that a truth channel sampled as ``truth[:, ::chain.ratio]`` lines up with it; the end comes out with
    the last truth sample held (:meth:`InstrumentChain.drain`).

    Examples
    --------
    >>> settings = InstrumentSettings.defaults("laser_displacement")
    >>> chain = InstrumentChain(INSTRUMENTS["laser_displacement"], settings, 10_000.0)
    >>> measure_record(chain, np.zeros((3, 1000))).shape
    (2, 1000)
    """
    out = chain.process(truth, 0)
    rest = chain.drain()
    return np.hstack([out.data, rest.data])[:, :-(-truth.shape[1] // chain.ratio)]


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
