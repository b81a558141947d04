"""ROS 2 nodes of the rig's instruments: thin adapters around :mod:`mb_sensors.models`.

Each instrument node subscribes the simulation's truth blocks on ``/rig/truth``, runs its measuring chain and
publishes ``mb_interfaces/msg/SampleBlock`` on ``/sensors/<instrument>`` and, after every truth block, a
``mb_interfaces/msg/Progress`` on ``/rig/progress`` for the simulation's lock-step pacing. A sample is stamped at
the instant it represents; the DAQ decimation filter makes it known later than that (its latency: about 29 output
samples). So that a run's record is complete, a ``RUN_FINISHED`` on ``/rig/events`` makes the node give out the
samples still in its filter once the run's last truth block is measured (with the last truth sample held); a gap
or a reset of the truth index does the same for the stream before it. A truth index that goes back is a new run:
the node measures it as a node just started would (a new chain, its noise drawn again from the seed; no fault).

Run one instrument::

    python -m mb_sensors.nodes laser_displacement --ros-args -p use_sim_time:=true

or all of them in one process (one truth subscription shared by all the instrument nodes)::

    python -m mb_sensors.nodes all --ros-args -p use_sim_time:=true
"""

from __future__ import annotations

import functools
import sys
from dataclasses import replace

import numpy as np
from mb_interfaces.msg import RigEvent, SampleBlock
from mb_interfaces.srv import InjectFault
from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.utilities import remove_ros_args

from mb_rig_common import topics
from mb_rig_common.arrays import float64_array
from mb_rig_common.diagnostics import Health, Status
from mb_rig_common.progress import ProgressReporter
from mb_rig_common.qos import BLOCK_QOS, EVENT_QOS, QUIET_PUBLISHER, QUIET_SUBSCRIPTION
from mb_rig_common.ros_params import descriptor
from mb_rig_common.spin import init, start_and_spin
from mb_rig_common.stamps import set_stamp_ns, set_stamp_s, stamp_ns
from mb_sensors.faults import (
    INSTRUMENT_FAULTS,
    MOUNT_FAULTS,
    InstrumentFaultError,
    InstrumentFaults,
    make_instrument_fault,
)
from mb_sensors.models import (
    INSTRUMENTS,
    InstrumentChain,
    InstrumentDefaults,
    InstrumentOutput,
    InstrumentParameterError,
    InstrumentSettings,
    TruthStreamTracker,
    instrument_defaults,
    validate_settings,
)

_CHANNEL_PARAMETERS = ("resolution", "noise_density", "range_max")


class InstrumentNode(Node):
    """One instrument of the rig, configured by its :class:`~mb_sensors.models.InstrumentDefaults`.

    Parameters
    ----------
    instrument : str
        Key of :data:`mb_sensors.models.INSTRUMENTS`; also the node name and the output topic's last part.
    subscribe : bool
        Subscribe ``/rig/truth`` itself; False when a shared subscription hands it the blocks
        (see :func:`run`).
    """

    def __init__(self, instrument: str, subscribe: bool = True, **node_kwargs):
        self.spec: InstrumentDefaults = instrument_defaults(instrument)
        super().__init__(instrument, **node_kwargs)
        self.settings = self._declare_parameters()
        validate_settings(self.spec, self.settings)
        self.chain: InstrumentChain | None = None
        self.tracker = TruthStreamTracker()
        self.blocks_processed = 0
        self.dropped_samples = 0
        self.saturated_samples = 0
        self._truth_rate_hz: float | None = None
        # (truth rate, truth channel names) the chain was built for; None = build at the next block
        self._stream_key: tuple | None = None
        self._source_rows: list[int] = []
        self._template: SampleBlock | None = None
        self._template_chain: InstrumentChain | None = None
        self._reference: tuple[int, int, float] = (0, 0, 1.0)  # (stamp, first index, rate) of the last truth block
        self._truth_end_ns: int | None = None  # sim time up to which the truth has been measured
        self._drain_at_ns: int | None = None  # end of the run announced by RUN_FINISHED, not yet reached
        # Which run the truth stream and a RUN_FINISHED belong to, counted in RUN_STARTED events: on a warm graph
        # a run's RUN_FINISHED can be taken before its first truth block (events are taken first), while the
        # stream measured is still the run before's
        self._runs_started = 0  # RUN_STARTED events heard
        self._stream_run: int | None = None  # the run of the truth stream measured (None: no stream yet)
        self._stream_attributed = False  # its RUN_STARTED has been heard
        self._drain_run = 0  # the run of the RUN_FINISHED held in _drain_at_ns
        self.publisher = self.create_publisher(SampleBlock, topics.sensor(instrument), BLOCK_QOS,
                                               event_callbacks=QUIET_PUBLISHER)
        self.progress = ProgressReporter(self)
        self.progress.watch_output(self.publisher)
        if subscribe:
            self.progress.watch(self.create_subscription(SampleBlock, topics.TRUTH, self.on_truth, BLOCK_QOS,
                                                         event_callbacks=QUIET_SUBSCRIPTION))
        self.create_subscription(RigEvent, topics.EVENTS, self.on_event, EVENT_QOS, event_callbacks=QUIET_SUBSCRIPTION)
        self.faults = InstrumentFaults([c.name for c in self.spec.channels], self.settings.sample_rate_hz)
        self.event_pub = self.create_publisher(RigEvent, topics.EVENTS, EVENT_QOS, event_callbacks=QUIET_PUBLISHER)
        self.create_service(InjectFault, '~/inject_fault', self._on_inject_fault)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.samples_published = 0
        self.health = Health(self, "instrument", self._health_status)
        self.get_logger().info(
            f"{instrument}: {self.settings.sample_rate_hz:g} Hz, location {self.settings.location!r}, "
            f"resolution {self.settings.resolution.tolist()}, noise density {self.settings.noise_density.tolist()}")

    def _health_status(self) -> Status:
        """The instrument's health for /diagnostics.

        Its rate and counts; samples lost (a gap in the truth's indices) or clipped at the range are a WARN.
        """
        values = {"sample_rate_hz": self.settings.sample_rate_hz, "location": self.settings.location,
                  "blocks": self.blocks_processed, "samples_published": self.samples_published,
                  "dropped_samples": self.dropped_samples, "clipped_samples": self.saturated_samples}
        status = Status.ok(f"{self.settings.sample_rate_hz:g} Hz at {self.settings.location}", **values)
        if self.dropped_samples:
            status = status.worst(Status.warn(f"{self.dropped_samples} truth samples missing (gaps)", **values))
        if self.saturated_samples:
            status = status.worst(Status.warn(f"{self.saturated_samples} samples clipped at the range", **values))
        return status

    # -- parameters ------------------------------------------------------------------------------------------
    def _declare_parameters(self) -> InstrumentSettings:
        spec, defaults = self.spec, InstrumentSettings.defaults(self.spec.name)
        self._parameter_names: list[str] = []

        def declare(name, value, desc):
            self.declare_parameter(name, value, desc)
            self._parameter_names.append(name)

        declare("sample_rate_hz", defaults.sample_rate_hz, descriptor(
            "output sample rate [Hz]; must divide the truth sample rate by an integer. The DAQ filter rejects "
            "what lies above 0.55 of this rate and below the truth's Nyquist frequency: at a rate equal to the "
            "truth rate there is nothing above its Nyquist frequency to reject, so anti-aliasing wants a truth "
            "rate (rotor_sim truth_rate_hz) of at least twice this", 1.0, 1e6))
        declare("location", defaults.location, descriptor(
            f"where the instrument sits, one of {sorted(spec.sources)} [-]; {spec.notes}"))
        declare("sensitivity", defaults.sensitivity, descriptor(
            "gain of the instrument relative to its calibration [-] (assumed: 1, calibrated)", 0.01, 100.0))
        declare("aaf_enabled", defaults.aaf_enabled, descriptor(
            "a counter input: no decimation filter, false only [-]" if spec.counter else
            "DAQ decimation filter on/off [-]: a linear-phase FIR, flat within 0.1 dB to 0.45 sample_rate_hz, "
            "at least 80 dB down from 0.55 sample_rate_hz, group delay taken out of the stamps; off keeps the "
            "truth samples at the output instants (datasheet class: delta-sigma DAQ input)"))
        declare("saturation_enabled", defaults.saturation_enabled, descriptor(
            "clip the output to +-range_max and count the clipped samples [-] (off by default)"))
        declare("seed", defaults.seed, descriptor(
            "seed of the noise generator and of a meter's calibration error [-]", 0, 2**31 - 1))
        for option in spec.options:
            text = f"{option.description} [{option.unit}]"
            if isinstance(option.default, tuple):
                declare(option.name, list(option.default), descriptor(text))
            else:
                declare(option.name, option.default, descriptor(text, float(option.low), float(option.high)))
        for prefix in spec.param_prefixes:
            channel = next(c for c in spec.channels if c.param_prefix == prefix)
            declare(prefix + "resolution", channel.resolution, descriptor(
                f"quantisation step, 0 = none [{channel.unit}]; {channel.source}", 0.0,
                1e4 * max(channel.resolution, 1e-6)))
            declare(prefix + "noise_density", channel.noise_density, descriptor(
                f"one-sided amplitude spectral density of the white noise over the output bandwidth "
                f"[{channel.noise_density_unit}]; {channel.source}", 0.0, 1e3 * max(channel.range_max, 1.0)))
            declare(prefix + "range_max", channel.range_max, descriptor(
                f"full-scale range, output clipped to +-range_max when saturation_enabled [{channel.unit}]; "
                f"{channel.source}", 0.0, 1e3 * max(channel.range_max, 1.0)))
        return self._settings_from({name: self.get_parameter(name).value for name in self._parameter_names})

    def _settings_from(self, values: dict) -> InstrumentSettings:
        spec = self.spec
        per_channel = {name: np.array([float(values[c.param_prefix + name]) for c in spec.channels])
                       for name in _CHANNEL_PARAMETERS}
        options = {o.name: tuple(float(v) for v in values[o.name]) if isinstance(o.default, tuple)
                   else float(values[o.name]) for o in spec.options}
        return InstrumentSettings(
            sample_rate_hz=float(values["sample_rate_hz"]), location=str(values["location"]),
            sensitivity=float(values["sensitivity"]), aaf_enabled=bool(values["aaf_enabled"]),
            saturation_enabled=bool(values["saturation_enabled"]), seed=int(values["seed"]), options=options,
            **per_channel)

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        parameters = [p for p in parameters if p.name in self._parameter_names]  # e.g. not use_sim_time
        if not parameters:
            return SetParametersResult(successful=True)
        values = {name: self.get_parameter(name).value for name in self._parameter_names}
        values.update({p.name: p.value for p in parameters})
        try:
            candidate = self._settings_from(values)
            validate_settings(self.spec, candidate)
            if self._truth_rate_hz is not None:
                InstrumentChain(self.spec, replace(candidate), self._truth_rate_hz)  # what only a chain checks
        except (InstrumentParameterError, KeyError, TypeError, ValueError) as error:
            return SetParametersResult(successful=False, reason=str(error))
        noise_only = all(p.name.endswith("noise_density") for p in parameters)
        self.settings = candidate
        if self.chain is not None:
            if noise_only:
                self.chain.update_noise(candidate.noise_density)
            else:
                # a new chain restarts the filter (the old one gives out what it holds); the output index stays
                # tied to the truth index
                self._publish(self.chain.drain(), self._reference)
                self.chain, self._stream_key = None, None
        self.get_logger().info("parameters changed: " + ", ".join(f"{p.name}={p.value}" for p in parameters))
        return SetParametersResult(successful=True)

    # -- faults ----------------------------------------------------------------------------------------------
    def _on_inject_fault(self, request, response):
        """An instrument fault (``mb_sensors.faults``) from ``start_s`` (0 or past: now), or clear them all."""
        now = (self._truth_end_ns or 0) * 1e-9
        if request.clear:
            for fault in self.faults.clear(now):
                self._fault_event(RigEvent.FAULT_CLEARED, fault, now)
            response.accepted, response.message = True, f'faults cleared at {now:.6f} s'
            return response
        try:
            fault = make_instrument_fault(request.kind, request.magnitude, max(request.start_s, now), request.ramp_s,
                                          request.duration_s, dict(zip(request.keys, request.values)),
                                          self.faults.channels)
        except InstrumentFaultError as error:
            response.accepted, response.message = False, f'{error} (kinds: {", ".join(INSTRUMENT_FAULTS)})'
            return response
        if fault.kind in MOUNT_FAULTS and not (self.settings.location == 'base'
                                               and self.settings.options.get('mount_stiffness', 0.0) > 0):
            response.accepted = False
            response.message = (f'fault {fault.kind}: the {self.spec.name} is at location '
                                f'{self.settings.location!r} with mount_stiffness = '
                                f'{self.settings.options.get("mount_stiffness", 0.0)!r}: it needs location \'base\' '
                                'on a mount, mount_stiffness > 0 (a free base has no mount to loosen)')
            return response
        self.faults.add(fault)
        response.accepted, response.message = True, f'scheduled: {fault.describe(self.spec.channels[0].unit)}'
        self.get_logger().info(response.message)
        return response

    def _fault_event(self, kind: int, fault, t: float) -> None:
        msg = RigEvent()
        set_stamp_s(msg.header.stamp, t)
        msg.type, msg.source = kind, self.get_fully_qualified_name()
        what = 'began' if kind == RigEvent.FAULT_INJECTED else 'ended'
        msg.description = f'fault {what}: {self.spec.name} {fault.describe(self.spec.channels[0].unit)}'
        msg.value = float(fault.magnitude)
        unit = INSTRUMENT_FAULTS[fault.kind][0]
        msg.value_unit = unit.replace('unit', self.spec.channels[0].unit) if unit != '-' else '-'
        details = {'fault': fault.kind, 'target': self.get_fully_qualified_name(),
                   'mode': 'ramp' if fault.ramp_s > 0 else 'step', 'start_s': f'{fault.start_s:.9f}',
                   'ramp_s': f'{fault.ramp_s:g}', 'duration_s': f'{fault.duration_s:g}', 'channel': fault.channel,
                   **{k: f'{v:g}' for k, v in fault.options.items()}}
        msg.keys, msg.values = list(details), [str(v) for v in details.values()]
        self.event_pub.publish(msg)

    # -- truth blocks ----------------------------------------------------------------------------------------
    def _configure(self, truth: SampleBlock) -> None:
        """Build the chain for this truth stream (rate and channel layout); log why if it cannot."""
        self.chain = None
        self._truth_rate_hz = truth.sample_rate_hz
        self._stream_key = (truth.sample_rate_hz, tuple(truth.channel_names))
        try:
            chain = InstrumentChain(self.spec, replace(self.settings), truth.sample_rate_hz)
            names = list(truth.channel_names)
            missing = [name for name in chain.source_channels if name not in names]
            if missing:
                raise InstrumentParameterError(
                    "truth channel_names", names, f"a truth stream that carries {missing}")
        except InstrumentParameterError as error:
            self.get_logger().error(f"no measurement: {error}")
            return
        if hasattr(chain.reading, 'stiffness_scale'):
            chain.reading.stiffness_scale = self.faults.mount_scale  # a loosening mount (stator_loosening)
        self.chain = chain
        self._source_rows = [names.index(name) for name in chain.source_channels]

    def on_truth(self, truth: SampleBlock) -> None:
        """Measure one truth block, publish the instrument block, then the progress."""
        n = truth.samples_per_channel
        check = self.tracker.observe(truth.first_index, n)
        if check.kind == "gap":
            self.dropped_samples += check.missing
            self.get_logger().warning(
                f"truth gap: {check.missing} samples missing before index {truth.first_index}; filter restarted")
        elif check.kind == "reset":
            self.get_logger().info(f"truth index went back to {truth.first_index}: simulation reset")
        if check.kind == "reset" and self._drain_run <= (self._stream_run or 0):
            self._drain_at_ns = None  # a run's end announced before the reset is not this run's
        if check.kind in ("first", "reset"):
            self._begin_stream()
        if check.kind in ("gap", "reset") and self.chain is not None:
            # the samples still in the filter belong to the stream before the discontinuity
            self._publish(self.chain.flush(), self._reference)
        if check.kind == "reset":
            # a new run (the simulation started again): measured as by a node just started, with a new chain (its
            # noise and calibration error drawn again from the seed) and no fault
            self.chain, self._stream_key = None, None
            self.faults = InstrumentFaults([c.name for c in self.spec.channels], self.settings.sample_rate_hz)
        if self._stream_key != (truth.sample_rate_hz, tuple(truth.channel_names)):
            self._configure(truth)
        if self.chain is not None and n > 0:
            self._measure(truth, n)
        self._truth_end_ns = stamp_ns(truth.header.stamp) + round(n * 1e9 / truth.sample_rate_hz)
        self._drain_if_due()
        self.blocks_processed += 1
        self._publish_progress()

    def _begin_stream(self) -> None:
        """A truth stream begins: it is the run of the last RUN_STARTED heard, unless that one was already another's."""
        previous = self._stream_run or 0
        self._stream_attributed = self._runs_started > previous
        self._stream_run = self._runs_started if self._stream_attributed else previous

    def on_event(self, event: RigEvent) -> None:
        """At RUN_FINISHED, give out the samples still in the filter once the run's last truth is measured."""
        self.progress.follow(event)
        if event.type == RigEvent.RUN_STARTED:
            self._runs_started += 1
            if self._stream_run is not None and not self._stream_attributed:  # the stream began before its event
                self._stream_run, self._stream_attributed = self._runs_started, True
        elif event.type == RigEvent.RUN_FINISHED:
            self._drain_at_ns = round(event.value * 1e9)
            self._drain_run = self._runs_started
            self._drain_if_due()

    def _drain_if_due(self) -> None:
        if self._drain_at_ns is None or self._truth_end_ns is None or self.chain is None:
            return
        if self._drain_run > (self._stream_run or 0):
            return  # the end of a run whose truth has not begun here yet
        half_sample_ns = 0.5e9 / self._truth_rate_hz
        if self._truth_end_ns < self._drain_at_ns - half_sample_ns:
            return  # the run's last blocks are still to come
        if self._truth_end_ns <= self._drain_at_ns + half_sample_ns:  # else an end already passed (a late join)
            self._publish(self.chain.drain(), self._reference)
        self._drain_at_ns = None

    def _measure(self, truth: SampleBlock, n: int) -> None:
        block = np.frombuffer(truth.data, dtype=np.float64).reshape(-1, n)[self._source_rows]
        times = stamp_ns(truth.header.stamp) * 1e-9 + np.arange(n) / truth.sample_rate_hz
        try:
            out = self.chain.process(block, truth.first_index, times)
        except ValueError as error:
            # the block is skipped: downstream sees it as a gap in this instrument's first_index
            self.get_logger().error(f"block skipped: {error}")
            self.chain.reset()
            return
        self._reference = (stamp_ns(truth.header.stamp), truth.first_index, truth.sample_rate_hz)
        self._publish(out, self._reference)

    def _publish(self, out: InstrumentOutput, reference: tuple[int, int, float]) -> None:
        """Publish the samples of ``out``, stamped at the instant each represents.

        ``reference`` is (stamp, first index, rate) of the truth block the truth indices are counted from.
        """
        if out.saturated:
            self.saturated_samples += out.saturated
            self.get_logger().warning(
                f"{out.saturated} samples clipped to the range in the block at index {out.first_index} "
                f"({self.saturated_samples} so far)", throttle_duration_sec=1.0)
        m = out.data.shape[1]
        if m == 0:
            return
        stamp, first_index, rate = reference
        start_ns = stamp + round((out.truth_index - first_index) * 1e9 / rate)
        pieces = [(out.data, out.first_index)]
        if self.faults.faults:
            fs = self.settings.sample_rate_hz
            self.faults.fs = fs
            times = start_ns * 1e-9 + np.arange(m) / fs
            pieces = self.faults.apply(out.data, times, out.first_index)
            began, ended = self.faults.transitions(float(times[-1]))
            for fault in began:
                self._fault_event(RigEvent.FAULT_INJECTED, fault, fault.start_s)
            for fault in ended:
                self._fault_event(RigEvent.FAULT_CLEARED, fault, fault.end_s)
        for data, first in pieces:
            msg = self._block_message()
            set_stamp_ns(msg.header.stamp, start_ns + round((first - out.first_index) * 1e9
                                                            / self.settings.sample_rate_hz))
            msg.first_index = first
            msg.samples_per_channel = data.shape[1]
            msg.data = float64_array(data)
            self.publisher.publish(msg)
            self.samples_published += data.shape[1]

    def _block_message(self) -> SampleBlock:
        """The outgoing message with the fields that change only with the settings already filled in.

        One message is reused: publish() serialises it before returning, and setting the constant fields
        (each checked by the message's setters) once per chain rather than once per block saves their cost.
        """
        if self._template is None or self._template_chain is not self.chain:
            msg = SampleBlock()
            msg.header.frame_id = self.spec.frame_id
            msg.sensor = self.spec.name
            msg.location = self.chain.settings.location
            msg.sample_rate_hz = self.chain.settings.sample_rate_hz
            msg.channel_names = [c.name for c in self.spec.channels]
            msg.units = [c.unit for c in self.spec.channels]
            msg.resolution = float64_array(self.chain.settings.resolution)
            self._template, self._template_chain = msg, self.chain
        return self._template

    def _publish_progress(self) -> None:
        self.progress.update(self._truth_end_ns, self.blocks_processed, self.dropped_samples)


def run(instruments: list[str], args: list[str] | None = None) -> int:
    """Start the given instrument nodes in one process and spin them until shutdown.

    With several instruments, one truth subscription (on the first node) hands every block to all of them, so
    the block is received and decoded once; each node keeps its own parameters, publishers and progress.
    A single-threaded executor is used: the work is numpy under the GIL, so more threads would not help.
    """
    init(args)

    def share_truth(nodes: list[InstrumentNode]) -> None:
        if len(nodes) > 1:
            def fan_out(truth: SampleBlock) -> None:
                for node in nodes:
                    node.on_truth(truth)
            shared = nodes[0].create_subscription(SampleBlock, topics.TRUTH, fan_out, BLOCK_QOS,
                                                  event_callbacks=QUIET_SUBSCRIPTION)
            for node in nodes:
                node.progress.watch(shared)

    subscribe = len(instruments) == 1
    return start_and_spin([functools.partial(InstrumentNode, name, subscribe=subscribe) for name in instruments],
                          (InstrumentParameterError, ParameterException), "mb_sensors", started=share_truth)


def main(args: list[str] | None = None) -> int:
    """``python -m mb_sensors.nodes <instrument|all> [--ros-args ...]``."""
    argv = sys.argv if args is None else args
    names = remove_ros_args(argv)[1:]
    allowed = sorted(INSTRUMENTS) + ["all"]
    if len(names) != 1 or names[0] not in allowed:
        print(f"usage: python -m mb_sensors.nodes <instrument> [--ros-args ...], instrument one of {allowed}",
              file=sys.stderr)
        return 2
    instruments = list(INSTRUMENTS) if names[0] == "all" else names
    return run(instruments, argv)


def _entry(instrument: str):
    def entry(args: list[str] | None = None) -> int:
        argv = sys.argv if args is None else args
        return run([instrument], argv)
    entry.__name__ = f"main_{instrument}"
    entry.__doc__ = f"Entry point of the {instrument} node."
    return entry


main_accelerometer = _entry("accelerometer")
main_laser_displacement = _entry("laser_displacement")
main_torque_meter = _entry("torque_meter")
main_load_cell = _entry("load_cell")
main_tachometer = _entry("tachometer")
main_hammer_force = _entry("hammer_force")


def main_all(args: list[str] | None = None) -> int:
    """Entry point running every instrument node in one process."""
    return run(list(INSTRUMENTS), sys.argv if args is None else args)


if __name__ == "__main__":
    sys.exit(main())
