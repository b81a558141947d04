"""ROS 2 nodes of the analyses.

ROS 2 nodes of the analyses: thin adapters around :mod:`mb_analysis.damping`, :mod:`~mb_analysis.runout` and
:mod:`~mb_analysis.friction`.

``damping_estimator``
    On each ``IMPULSE_APPLIED`` event it records ``/sensors/accelerometer`` (and ``/sensors/hammer_force`` when it
    arrives) from ``pre_trigger_s`` before the impulse to ``record_s`` after it, fits the log decrement (and the
    half-power bandwidth of the H1 FRF when the force was recorded) and publishes ``/analysis/damping``.
``runout_analyzer``
    Records ``/sensors/laser_displacement`` against the shaft angle of ``/sensors/tachometer`` from ``settle_s``
    after a speed or parameter change and publishes ``/analysis/runout`` for every ``record_revolutions``
    whole revolutions.
``friction_analyzer``
    Averages ``/sensors/torque_meter`` over ``plateau_s`` of each steady speed (from ``settle_s`` after
    ``SPEED_REACHED``) and publishes the line through the plateaus so far on ``/analysis/friction``.

Every timing comes from the data (block stamps and sample indices) and from the events on ``/rig/events``, never
from a timer, so a node gives the same results live and on the replay of a recording. After each input block a
node reports on ``/rig/progress`` how far it has got (the end of the last block of its slowest input), so that the
simulation or a replay can lock-step to it. Services ``~/analyze`` (analyse what is held now and publish) and
``~/clear`` (forget it, start a new record), both ``std_srvs/Trigger``. A record that cannot be analysed (a gap,
too short, no decay, no speed) gives a result with its status and the reason, numbers 0.

Run one::

    python -m mb_analysis.nodes damping_estimator --ros-args -p use_sim_time:=true
"""

from __future__ import annotations

import math
import sys

import numpy as np
from mb_interfaces.msg import DampingEstimate, FrictionCurve, RigEvent, RunoutHarmonics, SampleBlock
from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.utilities import remove_ros_args
from std_srvs.srv import Trigger

from mb_analysis.blocks import BlockAssembler
from mb_analysis.damping import DampingStatus, log_decrement
from mb_analysis.frf import h1_estimate, half_power_damping
from mb_analysis.friction import BALL_BEARING_FIG_2_16, FrictionStatus, fit_friction_curve
from mb_analysis.runout import RunoutStatus, runout_figures
from mb_rig_common import topics
from mb_rig_common.diagnostics import OK, WARN, Health, Status
from mb_rig_common.events import event_detail
from mb_rig_common.keyphasor import shaft_angle_from_keyphasor
from mb_rig_common.numbers import finite_or_zero as finite
from mb_rig_common.progress import ProgressReporter
from mb_rig_common.qos import BLOCK_QOS as INPUT_QOS
from mb_rig_common.qos import EVENT_QOS, QUIET_PUBLISHER, QUIET_SUBSCRIPTION, RESULT_QOS
from mb_rig_common.ros_params import descriptor
from mb_rig_common.spin import init, start_and_spin
from mb_rig_common.stamps import set_stamp_s as set_stamp
from mb_rig_common.stamps import stamp_s as stamp_seconds

# Each input is held this long beyond a record (``_keep_s``), for another input that lags it by up to the source's
# pacing window (the campaigns' 0.5 s) [s].
HELD_BEYOND_RECORD_S = 1.0
# Two sample times closer than this are the same instant [s] (stamps are whole nanoseconds).
TIME_TOLERANCE_S = 1e-9


class AnalysisParameterError(ValueError):
    """A parameter value the node refuses: the message names the parameter, the value and what is allowed."""


class InputStream:
    """One instrument topic: its blocks assembled (gaps filled with NaN and counted) and the sim time of samples.

    Sample ``i`` of the stream is at ``t0 + (i - i0) / rate`` with ``(i0, t0)`` the first block's index and stamp:
    time comes from the sample indices, never from the arrival of messages.

    Parameters
    ----------
    topic : str
    channels : sequence of str
        Channels kept.
    keep_s : float
        Seconds of samples held (older ones are let go).
    alternatives : sequence of sequences of str
        Other channel sets the stream may carry instead: the first block that lacks one of ``channels`` but has
        all of an alternative set fixes the stream to that set (see ``channels``).
    """

    def __init__(self, topic: str, channels, keep_s: float, alternatives=()):
        self.topic = topic
        self.channels = tuple(channels)
        self._choices = (self.channels,) + tuple(tuple(a) for a in alternatives)
        self.keep_s = float(keep_s)
        self.dropped_samples = 0
        self.assembler: BlockAssembler | None = None
        self.anchor: tuple[int, float] | None = None
        self.end_s: float | None = None
        self.resolution: dict[str, float] = {}

    @property
    def rate(self) -> float:
        return self.assembler.sample_rate_hz if self.assembler else 0.0

    def clear(self) -> None:
        """Forget the samples held (the counters of gaps stay)."""
        self.assembler, self.anchor, self.end_s = None, None, None

    def add(self, block: SampleBlock) -> int:
        """Append a block; returns the samples per channel lost just before it.

        Raises
        ------
        ValueError
            When the block lacks a channel, has no sample rate, or its data do not match its size.
        """
        rate = float(block.sample_rate_hz)
        if not (math.isfinite(rate) and rate > 0.0):
            raise ValueError(f'{self.topic}: block sample_rate_hz = {block.sample_rate_hz!r}, must be > 0 Hz')
        t0 = stamp_seconds(block.header.stamp)
        lost = 0
        if self.assembler is not None:
            expected = self.assembler.next_index
            if block.first_index < expected and t0 >= self.end_s - 0.5 / rate:
                # the index went back while time went on: the instrument's stream restarted
                self.clear()
            elif block.first_index - expected > self.keep_s * rate:
                # a gap longer than the window held: nothing of the old samples is usable with the new ones
                lost = block.first_index - expected
                self.dropped_samples += lost
                self.clear()
        if self.assembler is None:
            names = set(block.channel_names)
            self.channels = next((c for c in self._choices if names >= set(c)), self._choices[0])
            self.assembler = BlockAssembler(self.channels, fill_gaps=True,
                                            max_samples=max(int(math.ceil(self.keep_s * rate)), 1))
            self.anchor = (int(block.first_index), t0)
        before = self.assembler.dropped_samples
        self.assembler.add(block)  # ValueError on a bad block, before anything else changes
        step = self.assembler.dropped_samples - before
        self.dropped_samples += step
        lost += step
        self.end_s = self.time_of(self.assembler.next_index)
        names = list(block.channel_names)
        for name in self.channels:
            i = names.index(name)
            self.resolution[name] = float(block.resolution[i]) if i < len(block.resolution) else 0.0
        return lost

    def time_of(self, index: int) -> float:
        """Sim time of a sample index [s]."""
        i0, t0 = self.anchor
        return t0 + (index - i0) / self.rate

    def index_at(self, t: float) -> int:
        """First sample index at or after sim time t."""
        i0, t0 = self.anchor
        return i0 + int(math.ceil((t - t0) * self.rate - 1e-6))

    @property
    def start_s(self) -> float | None:
        """Sim time of the first sample held, or None."""
        return None if self.assembler is None or not self.assembler.samples else \
            self.time_of(self.assembler.start_index)

    def window(self, t_start: float, t_end: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Samples held with ``t_start <= t < t_end``: their times [s] and ``{channel: samples}``."""
        if self.assembler is None or not self.assembler.samples:
            return np.zeros(0), {c: np.zeros(0) for c in self.channels}
        first = self.assembler.start_index
        lo = min(max(self.index_at(t_start), first), self.assembler.next_index)
        hi = min(max(self.index_at(t_end), lo), self.assembler.next_index)
        return self.time_of(np.arange(lo, hi)), self.assembler.segment(lo - first, hi - first)


class AnalysisNode(Node):
    """What the three analysis nodes share: parameters, inputs, events, progress, the two services.

    Subclasses set ``result_type`` and implement ``_on_block``, ``_on_event``, ``_analyze_now`` and ``_clear``.
    """

    result_type = None
    result_topic = ''

    def __init__(self, name: str, **kwargs):
        super().__init__(name, **kwargs)
        self._inputs = topics.ANALYSIS_INPUTS[name]  # (by the node's own name: a remapped name reads the same)
        self._values: dict = {}
        self._float_ranges: dict[str, tuple[float, float]] = {}
        self.streams: dict[str, InputStream] = {}
        self.required: set[str] = set()
        self.blocks_processed = 0
        self.results_published = 0
        self.result_pub = self.create_publisher(self.result_type, self.result_topic, RESULT_QOS,
                                                 event_callbacks=QUIET_PUBLISHER)
        self.progress = ProgressReporter(self)
        self.last_result = None
        self.health = Health(self, 'analysis', self._health_status)
        # before any block subscription: an executor takes ready callbacks in the order their subscriptions were
        # made, so an event and a block that are both waiting are handled event first, as they were published
        self.create_subscription(RigEvent, topics.EVENTS, self._event_callback, EVENT_QOS,
                                 event_callbacks=QUIET_SUBSCRIPTION)
        self.optional_subscriptions: dict[str, object] = {}

    # --- parameters -------------------------------------------------------------------------------------------
    def _default_input(self, parameter: str) -> str:
        """The topic this node reads by default through ``parameter`` (``mb_rig_common.topics.ANALYSIS_INPUTS``)."""
        return topics.sensor(self._inputs[parameter])

    def _declare(self, name: str, default, description: str, low=None, high=None, read_only: bool = False):
        if isinstance(default, float):
            # dynamic typing so that -p record_s:=2 (an integer) is taken as 2.0; the range is checked here
            d = descriptor(description, float(low), float(high), read_only=read_only, dynamic_typing=True)
            self._float_ranges[name] = (float(low), float(high))
        elif low is not None and isinstance(default, int) and not isinstance(default, bool):
            d = descriptor(description, int(low), int(high), read_only=read_only)
        else:
            d = descriptor(description, read_only=read_only)
        self.declare_parameter(name, default, d)
        self._values[name] = self._checked(name, self.get_parameter(name).value)

    def _checked(self, name: str, value):
        """The value of a number parameter as a float inside its range (AnalysisParameterError otherwise)."""
        if name not in self._float_ranges:
            return value
        low, high = self._float_ranges[name]
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not low <= value <= high:
            raise AnalysisParameterError(f'{name} = {value!r}: must be a number in [{low:g}, {high:g}]')
        return float(value)

    def _start(self) -> None:
        """Validate the parameters as declared (AnalysisParameterError), then take set-parameter requests."""
        self._validate(self._values)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.create_service(Trigger, '~/analyze', self._on_analyze)
        self.create_service(Trigger, '~/clear', self._on_clear)

    def _validate(self, values: dict) -> None:
        """Raise AnalysisParameterError when a combination of values is not allowed."""

    def _keep_s(self, values: dict) -> float:
        """How much of each input the node holds with these values [s]."""
        raise NotImplementedError

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        candidate = dict(self._values)
        try:
            candidate.update({p.name: self._checked(p.name, p.value) for p in parameters if p.name in self._values})
            self._validate(candidate)
            keep_s = self._keep_s(candidate)
            held = [s for s in self.streams.values() if s.assembler is not None]
            if held and keep_s > min(s.keep_s for s in held):
                raise AnalysisParameterError(
                    f'{", ".join(p.name for p in parameters)}: these values hold {keep_s:g} s of each input, more '
                    f'than the {min(s.keep_s for s in held):g} s held now; ~/clear first (a new record)')
        except AnalysisParameterError as error:
            return SetParametersResult(successful=False, reason=str(error))
        self._values = candidate
        for stream in self.streams.values():
            if stream.assembler is None:  # nothing held: the next record is sized for the new values
                stream.keep_s = keep_s
        return SetParametersResult(successful=True)

    def value(self, name: str):
        return self._values[name]

    # --- inputs -----------------------------------------------------------------------------------------------
    def _subscribe(self, key: str, topic: str, channels, keep_s: float, required: bool = True,
                   alternatives=()) -> None:
        self.streams[key] = InputStream(topic, channels, keep_s, alternatives)
        subscription = self.create_subscription(SampleBlock, topic, lambda msg, k=key: self._block_callback(k, msg),
                                                INPUT_QOS, event_callbacks=QUIET_SUBSCRIPTION)
        if required:
            self.required.add(key)
            self.progress.watch(subscription)
        else:
            self.optional_subscriptions[key] = subscription

    def published(self, key: str) -> bool:
        """Whether an optional input has a publisher on the graph (its data will come, so a record waits for it)."""
        subscription = self.optional_subscriptions.get(key)
        return subscription is not None and subscription.get_publisher_count() > 0

    def _block_callback(self, key: str, block: SampleBlock) -> None:
        stream = self.streams[key]
        try:
            lost = stream.add(block)
        except ValueError as error:
            self.get_logger().error(f'block ignored: {error}', throttle_duration_sec=5.0)
            lost = None
        if lost:
            self.get_logger().warning(f'{stream.topic}: {lost} samples missing before index {block.first_index}')
        self.blocks_processed += 1
        if lost is not None:
            self._on_block(key, lost)
        self._publish_progress()

    def _publish_progress(self) -> None:
        ends = [s.end_s for s in self.streams.values() if s.end_s is not None]
        if not ends:
            return
        # an input not heard of yet (an optional one) does not hold the others back
        self.progress.update(round(min(ends) * 1e9), self.blocks_processed,
                             sum(s.dropped_samples for s in self.streams.values()))

    def data_end_s(self, keys=None) -> float | None:
        """End of the data received on all the given inputs (default the required ones) [s], or None."""
        ends = [self.streams[k].end_s for k in (keys or self.required)]
        return None if any(e is None for e in ends) else min(ends)

    def _event_callback(self, event: RigEvent) -> None:
        self.progress.follow(event)
        self._on_event(event, stamp_seconds(event.header.stamp))

    # --- services ---------------------------------------------------------------------------------------------
    def _on_analyze(self, request, response):
        msg = self._analyze_now()
        response.success = msg is not None and msg.status == 0
        response.message = 'nothing collected' if msg is None else self.summary(msg)
        return response

    def _on_clear(self, request, response):
        for stream in self.streams.values():
            stream.clear()
        self._clear()
        response.success, response.message = True, 'cleared: a new record starts with the next data'
        return response

    def _health_status(self) -> Status:
        """The node's health for /diagnostics: its last result's status (WARN when not OK) and input gaps (WARN)."""
        dropped = sum(s.dropped_samples for s in self.streams.values())
        values = {'blocks': self.blocks_processed, 'results': self.results_published, 'dropped_samples': dropped}
        last = self.last_result
        status = Status.ok('no result yet', **values) if last is None else \
            Status(OK if last.status == 0 else WARN, f'last result: {last.status_text}',
                   {'last_status': int(last.status), **values})
        if dropped:
            status = status.worst(Status.warn(f'{dropped} input samples missing', **values))
        return status

    def publish_result(self, msg) -> None:
        self.result_pub.publish(msg)
        self.results_published += 1
        self.last_result = msg
        # (rclpy refuses two severities from one call site)
        if msg.status == 0:
            self.get_logger().info(self.summary(msg))
        else:
            self.get_logger().warning(self.summary(msg))

    # --- to implement -----------------------------------------------------------------------------------------
    def _on_block(self, key: str, lost: int) -> None:
        raise NotImplementedError

    def _on_event(self, event: RigEvent, t: float) -> None:
        raise NotImplementedError

    def _analyze_now(self):
        raise NotImplementedError

    def _clear(self) -> None:
        raise NotImplementedError

    def summary(self, msg) -> str:
        raise NotImplementedError


# ======================================================================================================================
class DampingEstimator(AnalysisNode):
    """Log-decrement damping of the free decay after each hammer impulse (see the module docstring)."""

    result_type = DampingEstimate
    result_topic = topics.DAMPING

    def __init__(self, **kwargs):
        super().__init__('damping_estimator', **kwargs)
        self._declare('input_topic', self._default_input('input_topic'), 'response record (SampleBlock) analysed '
                      '[-]', read_only=True)
        self._declare('channel', 'x', 'channel of input_topic analysed, e.g. "x" or "y" [-]')
        self._declare('force_topic', self._default_input('force_topic'), 'hammer force (SampleBlock, channel '
                      '"force") for the H1 half-power cross-check; empty: none [-]', read_only=True)
        self._declare('response_kind', 'acceleration', 'what input_topic measures, for the FRF: "acceleration", '
                      '"velocity" or "displacement" [-]')
        self._declare('mass_kg', 0.0, 'modal mass for k = m wn^2 and c = 2 zeta m wn, e.g. the rotor mass m of '
                      'the parameter table (the campaigns pass the run\'s); 0: none (no k, c) [kg]', 0.0, 1000.0)
        self._declare('record_s', 2.0, 'record length after each impulse [s]', 0.05, 600.0)
        self._declare('pre_trigger_s', 0.1, 'record kept before each impulse, for the offset and noise [s]',
                      0.0, 10.0)
        keep_s = self._keep_s(self._values)
        self._validate(self._values)
        self._subscribe('response', self.value('input_topic'), (self.value('channel'),), keep_s)
        if self.value('force_topic'):
            self._subscribe('force', self.value('force_topic'), ('force',), keep_s, required=False)
        self.pending: list[float] = []  # impulse times waiting for their record [s]
        self._start()
        self.get_logger().info(f"{self.value('input_topic')} channel {self.value('channel')!r}: "
                               f"{self.value('record_s'):g} s after each impulse")

    def _keep_s(self, values: dict) -> float:
        return values['record_s'] + values['pre_trigger_s'] + HELD_BEYOND_RECORD_S

    def _validate(self, values: dict) -> None:
        if not values['channel']:
            raise AnalysisParameterError("channel = '': must name a channel of input_topic, e.g. 'x'")
        if values['response_kind'] not in ('acceleration', 'velocity', 'displacement'):
            raise AnalysisParameterError(f"response_kind = {values['response_kind']!r}: one of 'acceleration', "
                                         "'velocity', 'displacement'")
        if 'response' in self.streams and values['channel'] != self.streams['response'].channels[0]:
            raise AnalysisParameterError('channel cannot change while running (restart the node)')

    def _clear(self) -> None:
        self.pending.clear()

    def _on_event(self, event: RigEvent, t: float) -> None:
        if event.type != RigEvent.IMPULSE_APPLIED:
            return
        start = event_detail(event, 'start_s')
        t_impulse = float(start) if start else t
        response = self.streams['response']
        if response.end_s is not None and t_impulse + self.value('record_s') < (response.start_s or 0.0):
            self.get_logger().info(f'impulse at {t_impulse:.6f} s is older than the data held: ignored')
            return
        if t_impulse not in self.pending:
            self.pending.append(t_impulse)
            self.pending.sort()
        self._on_block('response', 0)

    def _record_end(self, i: int) -> float:
        """End of the record of pending impulse i: record_s after it, or just before the next impulse."""
        end = self.pending[i] + self.value('record_s')
        if i + 1 < len(self.pending):
            end = min(end, self.pending[i + 1] - self.value('pre_trigger_s'))
        return end

    def _on_block(self, key: str, lost: int) -> None:
        while self.pending:
            end = self._record_end(0)
            # the hammer force, once heard of or published, must cover the record as well (whichever of the two
            # streams arrives first, the record is analysed with both)
            waited = [k for k, stream in self.streams.items()
                      if k == 'force' and (stream.end_s is not None or self.published(k))]
            data_end = self.data_end_s(['response'] + waited)
            if data_end is None or data_end < end - TIME_TOLERANCE_S:
                return
            t_impulse = self.pending.pop(0)
            self.publish_result(self.analyze(t_impulse - self.value('pre_trigger_s'), end, t_impulse))

    def _analyze_now(self):
        response = self.streams['response']
        if response.end_s is None:
            return None
        if self.pending:
            end = min(self._record_end(0), response.end_s)
            t_impulse = self.pending.pop(0)
            msg = self.analyze(t_impulse - self.value('pre_trigger_s'), end, t_impulse)
        else:
            msg = self.analyze(response.start_s, response.end_s)
        self.publish_result(msg)
        return msg

    def analyze(self, t_start: float, t_end: float, t_impulse: float | None = None) -> DampingEstimate:
        """Fit the decay recorded after the impulse and fill the message.

        Fit the decay recorded in [t_start, t_end) after the impulse at t_impulse (None: the largest sample is the
        trigger) and fill the message (numbers 0 unless OK).
        """
        channel = self.value('channel')
        response = self.streams['response']
        times, arrays = response.window(t_start, t_end)
        x = arrays[channel]
        msg = DampingEstimate()
        msg.source_topic, msg.channel = response.topic, channel
        set_stamp(msg.header.stamp, times[-1] + 1.0 / response.rate if times.size else t_end)
        mass = self.value('mass_kg') or None
        if t_impulse is not None and (times.size == 0 or times[0] > t_impulse):
            msg.status = DampingStatus.TOO_SHORT
            msg.status_text = (f'no data from before the impulse at {t_impulse:.6f} s (the record held starts at '
                               f'{times[0] if times.size else t_end:.6f} s)')
            return msg
        result = log_decrement(x, response.rate or 1.0, mass)
        msg.status, msg.status_text = int(result.status), result.status_text
        if not result.ok:
            return msg
        for name in ('zeta', 'zeta_uncertainty', 'fn_hz', 'fn_hz_uncertainty', 'fd_hz', 'delta', 'span_s',
                     'k_n_per_m', 'c_ns_per_m'):
            setattr(msg, name, finite(getattr(result, name)))
        msg.peaks_used = int(result.peaks_used)
        msg.mass_kg = finite(mass)
        self._half_power(msg, t_start, t_end, x, response.rate)
        return msg

    def _half_power(self, msg: DampingEstimate, t_start: float, t_end: float, x: np.ndarray, rate: float) -> None:
        """H1 half-power cross-check when the hammer force covers the same samples (fields stay 0 otherwise)."""
        force = self.streams.get('force')
        if force is None or force.end_s is None or force.rate != rate:
            return
        _, arrays = force.window(t_start, t_end)
        f = arrays['force']
        if f.size != x.size or not np.all(np.isfinite(f)) or not np.any(f):
            return
        frf = h1_estimate(f, x, rate, self.value('response_kind'))
        zeta, fn = half_power_damping(frf)
        if zeta is not None:
            msg.zeta_half_power, msg.fn_half_power_hz = finite(zeta), finite(fn)
            msg.coherence_at_fn = finite(frf.coherence_at(fn))

    def summary(self, msg: DampingEstimate) -> str:
        if msg.status != DampingStatus.OK:
            return f'damping {DampingStatus(msg.status).name}: {msg.status_text}'
        text = (f'zeta {msg.zeta:.5f} +/- {msg.zeta_uncertainty:.2g}, fn {msg.fn_hz:.4f} +/- '
                f'{msg.fn_hz_uncertainty:.2g} Hz from {msg.peaks_used} peaks over {msg.span_s:.3g} s')
        if msg.mass_kg:
            text += f', k {msg.k_n_per_m:.5g} N/m, c {msg.c_ns_per_m:.4g} N s/m (m {msg.mass_kg:g} kg)'
        if msg.zeta_half_power:
            text += f'; half-power zeta {msg.zeta_half_power:.5f}, fn {msg.fn_half_power_hz:.4f} Hz'
        return text


# ======================================================================================================================
class RunoutAnalyzer(AnalysisNode):
    """RRO and order spectrum of the laser target over each record of whole revolutions."""

    result_type = RunoutHarmonics
    result_topic = topics.RUNOUT
    # Events after which the rotor is not steady: a new record starts settle_s after them.
    RESTARTS = (RigEvent.RUN_STARTED, RigEvent.SPEED_REACHED, RigEvent.PARAMETER_CHANGED, RigEvent.RESET,
                RigEvent.IMPULSE_APPLIED)

    def __init__(self, **kwargs):
        super().__init__('runout_analyzer', **kwargs)
        self._declare('input_topic', self._default_input('input_topic'), 'displacement record (SampleBlock, channels '
                      '"x", "y") [-]', read_only=True)
        self._declare('tachometer_topic', self._default_input('tachometer_topic'), 'shaft angle (SampleBlock, '
                      'channel "angle", unwrapped; or, when that is what it has, "keyphasor": a once-per-revolution '
                      'pulse, the angle interpolated between its rising edges as on a bench) [-]', read_only=True)
        self._declare('record_revolutions', 20, 'whole revolutions per record [-]', 1, 100000)
        self._declare('settle_s', 0.5, 'data ignored after a speed or parameter change, run start or impulse '
                      '[s]', 0.0, 600.0)
        self._declare('orders', [1, 2, 3, 4, 5, 6], 'orders fitted, distinct integers >= 1 (1 = once per '
                      'revolution) [-]')
        self._declare('max_record_s', 30.0, 'longest record: one not complete by then is analysed as it is '
                      '(e.g. NO_SPEED at rest) [s]', 0.01, 3600.0)
        self._validate(self._values)
        keep_s = self._keep_s(self._values)
        self._subscribe('laser', self.value('input_topic'), ('x', 'y'), keep_s)
        self._subscribe('tacho', self.value('tachometer_topic'), ('angle',), keep_s, alternatives=(('keyphasor',),))
        self.record_start: float | None = None  # None: from the first data
        self._start()
        self.get_logger().info(f"records of {self.value('record_revolutions')} revolutions of "
                               f"{self.value('input_topic')}, orders {list(self.value('orders'))}")

    def _keep_s(self, values: dict) -> float:
        return values['max_record_s'] + values['settle_s'] + HELD_BEYOND_RECORD_S

    def _validate(self, values: dict) -> None:
        orders = list(values['orders'])
        if not orders or any(int(k) != k or k < 1 for k in orders) or len(set(orders)) != len(orders):
            raise AnalysisParameterError(f'orders = {orders!r}: distinct integers >= 1')

    def _clear(self) -> None:
        self.record_start = None

    def _on_event(self, event: RigEvent, t: float) -> None:
        if event.type in self.RESTARTS:
            self.record_start = t + self.value('settle_s')

    def _on_block(self, key: str, lost: int) -> None:
        end = self.data_end_s()
        if end is None:
            return
        if lost:
            start = self._start_time(end)
            msg = self._failed(RunoutStatus.GAP, f'{lost} samples missing in {self.streams[key].topic} before '
                               f'{self.streams[key].end_s:.6f} s: record restarted', end)
            self.publish_result(msg)
            self.record_start = max(start, self.streams[key].end_s)
            return
        while True:
            start = self._start_time(end)
            if end <= start:
                return
            times, theta = self.shaft_angle(start, end)
            if times.size and self.streams['tacho'].channels == ('keyphasor',):
                start = float(times[0])  # a record from the first rising edge: the angle is known from there
            angle = np.abs(theta - theta[0]) if times.size else np.zeros(0)
            whole = np.nonzero(angle >= 2.0 * math.pi * self.value('record_revolutions') - 1e-9)[0]
            if whole.size:
                # the sample completing the revolutions closes this record (the fit stops just before it) and
                # opens the next
                boundary = float(times[whole[0]])
                self.publish_result(self.analyze(start, boundary + 0.5 / self.streams['tacho'].rate, boundary))
                self.record_start = boundary
            elif end - start >= self.value('max_record_s'):
                self.publish_result(self.analyze(start, end))
                self.record_start = end
            else:
                return

    def _start_time(self, end: float) -> float:
        """Start of the current record: after settling, and no earlier than the data held on every input."""
        held = [s.start_s for s in self.streams.values() if s.start_s is not None]
        start = max(held) if held else end
        return start if self.record_start is None else max(self.record_start, start)

    def shaft_angle(self, t_start: float, t_end: float) -> tuple[np.ndarray, np.ndarray]:
        """Times and shaft angle [rad] of the tachometer samples in [t_start, t_end) where the angle is known.

        The encoder's unwrapped ``angle`` where the tachometer gives it; from a ``keyphasor`` pulse alone, the
        angle interpolated between its rising edges (``mb_rig_common.keyphasor.shaft_angle_from_keyphasor``, the
        tachometer's own rule), so only between the first and the last edge of the window, and 0 at an edge.
        """
        tacho = self.streams['tacho']
        times, data = tacho.window(t_start, t_end)
        if tacho.channels != ('keyphasor',) or not times.size:
            return times, data.get('angle', np.zeros(0))
        try:
            theta = shaft_angle_from_keyphasor(data['keyphasor'], tacho.rate)
        except ValueError as error:  # pulses too narrow for the rate: no angle to be had
            self.get_logger().error(f'{tacho.topic}: {error}', throttle_duration_sec=5.0)
            return times[:0], times[:0]
        known = np.isfinite(theta)
        return times[known], theta[known]

    def _analyze_now(self):
        end = self.data_end_s()
        if end is None:
            return None
        msg = self.analyze(self._start_time(end), end)
        self.publish_result(msg)
        self.record_start = end
        return msg

    def _failed(self, status: int, text: str, t_end: float) -> RunoutHarmonics:
        msg = RunoutHarmonics(status=int(status), status_text=text, source_topic=self.streams['laser'].topic)
        set_stamp(msg.header.stamp, t_end)
        return msg

    def analyze(self, t_start: float, t_end: float, stamp: float | None = None) -> RunoutHarmonics:
        """RRO and orders of the record in [t_start, t_end); stamped ``stamp`` (default the end of the data)."""
        laser, tacho = self.streams['laser'], self.streams['tacho']
        times, xy = laser.window(t_start, t_end)
        last = t_end + 2.0 / tacho.rate
        if tacho.channels == ('keyphasor',):  # the angle at the record's end needs the edge after it
            last = max(last, tacho.end_s)
        t_angle, theta = self.shaft_angle(t_start - 2.0 / tacho.rate, last)
        if times.size < 2 or t_angle.size < 2 or t_angle[0] > times[0] + 1e-9 or t_angle[-1] < times[-1] - 1e-9:
            return self._failed(RunoutStatus.TOO_SHORT, f'{times.size} samples between {t_start:.6f} and '
                                f'{t_end:.6f} s with the shaft angle known', t_end)
        if laser.rate != tacho.rate or t_angle.size != times.size or np.any(np.abs(t_angle - times) > 1e-9):
            theta = np.interp(times, t_angle, theta)  # the angle at the laser's sample times
        result = runout_figures(xy['x'], xy['y'], laser.rate, shaft_angle=theta, orders=list(self.value('orders')),
                                min_amplitude=max(laser.resolution.values(), default=0.0))
        msg = self._failed(int(result.status), result.status_text,
                           times[-1] + 1.0 / laser.rate if stamp is None else stamp)
        if not result.ok:
            return msg
        msg.speed_hz, msg.revolutions = finite(result.speed_hz), int(result.revolutions)
        msg.rro_x_pkpk_m, msg.rro_y_pkpk_m = finite(result.rro_x_pkpk), finite(result.rro_y_pkpk)
        msg.rro_pkpk_m = finite(result.rro_pkpk)
        orders = list(result.x_spectrum.orders)
        msg.orders = orders
        msg.amplitude_x_0pk_m = [finite(result.x_spectrum.amplitudes[k]) for k in orders]
        msg.phase_x_deg = [finite(result.x_spectrum.phases_deg[k]) for k in orders]
        msg.amplitude_y_0pk_m = [finite(result.y_spectrum.amplitudes[k]) for k in orders]
        msg.phase_y_deg = [finite(result.y_spectrum.phases_deg[k]) for k in orders]
        msg.amplitude_radial_0pk_m = [finite(result.radial_amplitudes[k]) for k in orders]
        return msg

    def summary(self, msg: RunoutHarmonics) -> str:
        if msg.status != RunoutStatus.OK:
            return f'runout {RunoutStatus(msg.status).name}: {msg.status_text}'
        one = f', 1X radial {msg.amplitude_radial_0pk_m[0] * 1e6:.3f} um 0-pk' if msg.orders and \
            msg.orders[0] == 1 else ''
        return (f'RRO {msg.rro_pkpk_m * 1e6:.3f} um pk-pk (x {msg.rro_x_pkpk_m * 1e6:.3f}, y '
                f'{msg.rro_y_pkpk_m * 1e6:.3f}) over {msg.revolutions} revolutions at {msg.speed_hz:.3f} Hz{one}')


# ======================================================================================================================
class FrictionAnalyzer(AnalysisNode):
    """Mean drive torque per steady speed plateau and the friction line through the plateaus."""

    result_type = FrictionCurve
    result_topic = topics.FRICTION

    def __init__(self, **kwargs):
        super().__init__('friction_analyzer', **kwargs)
        self._declare('input_topic', self._default_input('input_topic'), 'drive torque (SampleBlock, channel '
                      '"drive_torque") [-]', read_only=True)
        self._declare('tachometer_topic', self._default_input('tachometer_topic'), 'spin speed (SampleBlock, '
                      'channel "speed" [Hz]); empty: the speed of the SPEED_REACHED event [-]', read_only=True)
        self._declare('settle_s', 0.5, 'data ignored after SPEED_REACHED [s]', 0.0, 600.0)
        self._declare('plateau_s', 1.0, 'data averaged per speed plateau [s]', 0.001, 600.0)
        self._validate(self._values)
        keep_s = self._keep_s(self._values)
        self._subscribe('torque', self.value('input_topic'), ('drive_torque',), keep_s)
        if self.value('tachometer_topic'):
            self._subscribe('speed', self.value('tachometer_topic'), ('speed',), keep_s, required=False)
        self.plateau: tuple[float, float] | None = None  # (start [s], speed of the event [Hz])
        self.closing: list[tuple[float, float, float]] = []  # plateaus ended by an event: (start, speed, end)
        self.points: list[tuple[float, float, float]] = []  # (rpm, mean torque, standard error)
        self._start()
        self.get_logger().info(f"plateaus of {self.value('plateau_s'):g} s on {self.value('input_topic')}, "
                               f"{self.value('settle_s'):g} s after each SPEED_REACHED")

    def _keep_s(self, values: dict) -> float:
        return values['plateau_s'] + values['settle_s'] + HELD_BEYOND_RECORD_S

    def _clear(self) -> None:
        self.plateau = None
        self.closing.clear()
        self.points.clear()

    def _on_event(self, event: RigEvent, t: float) -> None:
        if event.type == RigEvent.SPEED_REACHED:
            self.plateau = (t + self.value('settle_s'), float(event.value))
            self._on_block('torque', 0)
        elif (event.type == RigEvent.PARAMETER_CHANGED and event_detail(event, 'parameter') == 'speed_hz') or \
                event.type in (RigEvent.RESET, RigEvent.TOUCHDOWN):
            if self.plateau is not None:
                # the plateau ends at the event: closed once the torque has arrived up to it (the torque comes
                # later than the event, by the instrument's delay), so the record is the same however they arrive
                self.closing.append((*self.plateau, t))
                self.plateau = None
                self._on_block('torque', 0)

    def _on_block(self, key: str, lost: int) -> None:
        stream = self.streams['torque']
        while self.closing and stream.end_s is not None and stream.end_s >= self.closing[0][2] - TIME_TOLERANCE_S:
            self._close_plateau(self.closing.pop(0), early=True)
        if self.plateau is None:
            return
        if lost and key == 'torque' and stream.end_s > self.plateau[0]:
            self.plateau = None
            self.publish_result(self._curve(FrictionStatus.GAP, f'{lost} samples missing in {stream.topic} before '
                                            f'{stream.end_s:.6f} s: the plateau is dropped', stream.end_s))
            return
        end = self.plateau[0] + self.value('plateau_s')
        if stream.end_s is not None and stream.end_s >= end - TIME_TOLERANCE_S:
            plateau, self.plateau = self.plateau, None
            self._close_plateau((*plateau, end))

    def _close_plateau(self, plateau: tuple[float, float, float], early: bool = False) -> FrictionCurve | None:
        """Average the torque over the plateau ``(start, speed at its event [Hz], end)`` and refit the curve."""
        start, event_speed_hz, end = plateau
        _, torque = self.streams['torque'].window(start, end)
        torque = torque['drive_torque']
        if early and torque.size < 0.5 * self.value('plateau_s') * self.streams['torque'].rate:
            self.get_logger().warning(f'plateau from {start:.3f} s ended after {torque.size} samples, under half '
                                      'of plateau_s: dropped')
            return None
        if torque.size < 2 or not np.all(np.isfinite(torque)):
            msg = self._curve(FrictionStatus.GAP, f'plateau from {start:.6f} s has {torque.size} samples or missing '
                              'ones: dropped', end)
            self.publish_result(msg)
            return msg
        speed_hz = event_speed_hz
        if 'speed' in self.streams and self.streams['speed'].end_s is not None:
            _, speed = self.streams['speed'].window(start, end)
            if speed['speed'].size and np.all(np.isfinite(speed['speed'])):
                speed_hz = float(np.mean(speed['speed']))
        std_err = float(np.std(torque, ddof=1) / math.sqrt(torque.size))
        self.points.append((60.0 * speed_hz, float(np.mean(torque)), std_err))
        msg = self._fit(end)
        self.publish_result(msg)
        return msg

    def _fit(self, t_end: float) -> FrictionCurve:
        rpm, torque, std_err = (np.array(v) for v in zip(*self.points)) if self.points else (np.zeros(0),) * 3
        sigma = std_err if std_err.size and np.all(std_err > 0.0) else None
        curve = fit_friction_curve(rpm, torque, sigma, reference=BALL_BEARING_FIG_2_16)
        msg = self._curve(int(curve.status), curve.status_text, t_end)
        if curve.ok:
            msg.slope_nm_per_rpm, msg.intercept_nm = finite(curve.slope_nm_per_rpm), finite(curve.intercept_nm)
            msg.slope_uncertainty = finite(curve.slope_uncertainty)
            msg.intercept_uncertainty = finite(curve.intercept_uncertainty)
            msg.ratio_to_reference = finite(curve.ratio_to_reference)
        return msg

    def _curve(self, status: int, text: str, t_end: float) -> FrictionCurve:
        ref = BALL_BEARING_FIG_2_16
        msg = FrictionCurve(status=int(status), status_text=text, source_topic=self.streams['torque'].topic,
                            reference_name=ref.name, reference_slope_nm_per_rpm=ref.slope_nm_per_rpm,
                            reference_intercept_nm=ref.intercept_nm, reference_speed_rpm=ref.speed_rpm)
        msg.speeds_rpm = [p[0] for p in self.points]
        msg.torques_nm = [p[1] for p in self.points]
        msg.torque_std_err_nm = [p[2] for p in self.points]
        set_stamp(msg.header.stamp, t_end)
        return msg

    def _analyze_now(self):
        end = self.streams['torque'].end_s
        if end is None:
            return None
        msg = None
        for plateau in self.closing:
            msg = self._close_plateau((plateau[0], plateau[1], min(plateau[2], end)), early=True) or msg
        self.closing.clear()
        if self.plateau is not None and end > self.plateau[0]:
            plateau, self.plateau = self.plateau, None
            msg = self._close_plateau((*plateau, end), early=True)
        if msg is None:
            msg = self._fit(end)
            self.publish_result(msg)
        return msg

    def summary(self, msg: FrictionCurve) -> str:
        if msg.status != FrictionStatus.OK:
            return f'friction {FrictionStatus(msg.status).name} ({len(msg.speeds_rpm)} points): {msg.status_text}'
        return (f'friction T = {msg.slope_nm_per_rpm:.4g} N m/rpm x rpm + {msg.intercept_nm:.4g} N m over '
                f'{len(msg.speeds_rpm)} plateaus; {msg.ratio_to_reference:.3g} x {msg.reference_name} at '
                f'{msg.reference_speed_rpm:g} rpm')


NODES = {'damping_estimator': DampingEstimator, 'runout_analyzer': RunoutAnalyzer,
         'friction_analyzer': FrictionAnalyzer}


def main(args: list[str] | None = None) -> int:
    """``python -m mb_analysis.nodes <damping_estimator|runout_analyzer|friction_analyzer|all> [--ros-args ...]``.

    ``all`` runs the three nodes in one process (one executor): give per-node settings in a parameters file
    keyed by node name, since a ``-p`` applies to every node of the process.
    """
    argv = sys.argv if args is None else args
    names = remove_ros_args(argv)[1:]
    if len(names) != 1 or names[0] not in (*NODES, 'all'):
        print(f'usage: python -m mb_analysis.nodes <node> [--ros-args ...], node one of {sorted(NODES)} or all',
              file=sys.stderr)
        return 2
    wanted = list(NODES) if names[0] == 'all' else names
    init(argv)
    return start_and_spin([NODES[name] for name in wanted],
                          (AnalysisParameterError, InvalidParameterValueException, InvalidParameterTypeException),
                          names[0])


if __name__ == '__main__':
    sys.exit(main())
