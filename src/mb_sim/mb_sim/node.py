"""The ``rotor_sim`` node: a thin ROS 2 adapter around :class:`mb_sim.simulation.RotorSimulation`.

It owns simulated time. Every block of ``block_duration_s`` it advances the model, publishes the exact truth
samples on ``/rig/truth`` (``mb_interfaces/SampleBlock``, the instruments' input), then ``/clock``; the rotor state
on ``/rig/state`` at ``state_rate_hz``; rig events on ``/rig/events``. Services: ``~/fire_hammer``
(``mb_interfaces/FireHammer``) and ``~/reset`` (``std_srvs/Trigger``). Every physical parameter of
:data:`mb_sim.params.PARAMS` is a ROS parameter (a preset is a ``--params-file``) and can change while running;
an invalid value is refused with the reason and the node carries on.

Two modes (parameter ``mode``):

``realtime``
    paced by the wall clock (steady time) at ``real_time_factor``: the node sleeps until the next block is due
    and publishes it then. A run that cannot keep up (more than ``max_lag_s`` of wall time behind) reports a
    ``REALTIME_LAG`` event with the factor it achieves and a warning, once per episode, and slips: the time lost
    is not made up later in a burst.

``fast``
    as fast as possible without losing a sample: the node never runs more than ``pace_window_s`` of simulated
    time ahead of the slowest node named in ``pace_with``, as reported on ``/rig/progress``
    (``mb_interfaces/Progress``); when it has to wait, the next report wakes it.
In both, the run starts only once every node named in ``pace_with`` is on the graph with its subscriptions.

Blocks: ``block_duration_s`` of simulated time each, by default (0) sized for the mode: short in realtime, where
a block is also the latency of everything downstream (:data:`REALTIME_BLOCK_S`), long in fast mode, where the
cost of a run is per message (:data:`FAST_BLOCK_S`).

Simulated time only moves forward within a run: ``~/reset`` restarts the rotor, not the clock, and sample indices
stay continuous. A new value of the parameter ``run`` starts a new run on the running node, as if it had just been
started with the parameters set in the same (atomic) request: simulated time, sample indices and block counts
from 0, the model built anew, faults and the paced nodes' progress forgotten. The campaigns' warm graph runs one
campaign after another on the same processes that way.
"""
from __future__ import annotations

import math
import sys
import time

import numpy as np
import rclpy
from mb_interfaces.msg import Progress, RigEvent, RotorState, SampleBlock
from mb_interfaces.srv import FireHammer, InjectFault
from rcl_interfaces.msg import SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock as ClockMsg
from std_srvs.srv import Trigger

from mb_rig_common import topics
from mb_rig_common.arrays import float64_array
from mb_rig_common.diagnostics import Health, Status
from mb_rig_common.qos import (
    BLOCK_QOS,
    CLOCK_QOS,
    EVENT_QOS,
    PROGRESS_QOS,
    QUIET_PUBLISHER,
    QUIET_SUBSCRIPTION,
    STATE_QOS,
)
from mb_rig_common.ros_params import declare_plain, declare_table
from mb_rig_common.spin import init, start_and_spin
from mb_rig_common.stamps import stamp_s, to_time_msg
from mb_sim.faults import MECHANICAL_FAULTS, FaultSchedule, make_fault
from mb_sim.params import PARAMS, ParameterError, check_params
from mb_sim.simulation import STARTS, RotorSimulation
from mb_sim.state import TRUTH_CHANNELS

MODES = ('realtime', 'fast')
# How close the spin speed must come to the command for SPEED_REACHED [-, relative] (and at least 0.05 Hz).
SPEED_TOLERANCE = 0.005
# Longest run of work in one timer callback [s], so services and parameter changes stay responsive.
CALLBACK_BUDGET_S = 0.02
# With touchdown = rub: simulated time without contact after which a new contact is a new RUB event [s].
RUB_QUIET_S = 1.0
# Default simulated time per block [s] (block_duration_s = 0): realtime, where a block is the latency of every
# consumer, and fast mode, where fewer, larger messages run faster (the campaigns' blocks).
REALTIME_BLOCK_S = 0.05
FAST_BLOCK_S = 0.1
# Wall time between two looks at the state when there is nothing to do (paused, finished, waiting for the paced
# nodes to say they are ready) [s]; a parameter change, a reset or a progress report the run waits on wakes the
# node at once.
IDLE_PERIOD_S = 0.05
# Wall time between two repeats of a waiting message in the log [s].
LOG_PERIOD_S = 5.0


class RotorSimNode(Node):
    """Simulation node of the rig (see the module docstring)."""

    def __init__(self, **kwargs):
        super().__init__('rotor_sim', **kwargs)
        self._declare_parameters()
        # raises ParameterError (the caller exits with status 2) when a preset or -p value is out of range
        self.sim = self._model(self._param)
        params = self.sim.params
        self.truth_rate_hz = float(self._param('truth_rate_hz'))
        block_s = self._param('block_duration_s')
        if not (isinstance(block_s, (int, float)) and math.isfinite(block_s) and block_s >= 0):
            raise ParameterError(f'block_duration_s = {block_s!r}: must be a number >= 0 [s] (0: by mode, '
                                 f'{REALTIME_BLOCK_S:g} s in realtime, {FAST_BLOCK_S:g} s in fast mode)')
        self.sim.advance(0, self.truth_rate_hz)  # refuses a truth rate that the step does not divide
        self.paced_ready = False
        self._log_marks: dict[str, float] = {}  # message key -> wall time it was last logged [s]
        self._new_run_state()

        quiet = {'event_callbacks': QUIET_PUBLISHER}
        self.truth_pub = self.create_publisher(SampleBlock, topics.TRUTH, BLOCK_QOS, **quiet)
        self.clock_pub = self.create_publisher(ClockMsg, topics.CLOCK, CLOCK_QOS, **quiet)
        self.state_pub = self.create_publisher(RotorState, topics.STATE, STATE_QOS, **quiet)
        self.event_pub = self.create_publisher(RigEvent, topics.EVENTS, EVENT_QOS, **quiet)
        # /rig/progress on a hidden helper node of this process, spun only while the reports matter (fast mode, and
        # until the paced nodes are ready): in realtime they would wake the node hundreds of times a second for
        # nothing. Its reader keeps the latest reports meanwhile (PROGRESS_QOS history).
        self.progress_node = rclpy.create_node(
            f'_{self.get_name()}_progress', namespace=self.get_namespace(), context=self.context,
            use_global_arguments=False, enable_rosout=False, start_parameter_services=False)
        self.progress_node.create_subscription(Progress, topics.PROGRESS, self._on_progress, PROGRESS_QOS,
                                               event_callbacks=QUIET_SUBSCRIPTION)
        self.listening = False  # progress_node is spun by this node's executor
        self.create_service(FireHammer, '~/fire_hammer', self._on_fire_hammer)
        self.create_service(Trigger, '~/reset', self._on_reset)
        self.faults = FaultSchedule(self.sim.params)
        self.create_service(InjectFault, '~/inject_fault', self._on_inject_fault)
        # The node owns simulated time, so it paces itself on the steady clock whatever use_sim_time says. One
        # timer, set after each tick to when the next is due (see _schedule), rather than a fast periodic poll.
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.timer = self.create_timer(IDLE_PERIOD_S, self._tick, clock=self.steady)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._health_mark = (time.monotonic(), 0.0)  # (wall, simulated) time of the last health report [s]
        self.health = Health(self, 'rotor simulation', self._health_status)
        self._publish_clock()
        self.get_logger().info(
            f"{self._param('mode')} mode, truth {self.truth_rate_hz:g} Hz in blocks of {self.block_samples}, "
            f"dt {params['dt']:g} s, speed {params['speed_hz']:g} Hz, start '{self._param('start')}'")

    @staticmethod
    def _model(value) -> RotorSimulation:
        """The model of the parameters ``value(name)`` gives, at the start ``value('start')``.

        A ParameterError when a value is refused.
        """
        return RotorSimulation(check_params({name: float(value(name)) for name in PARAMS}), start=value('start'))

    def _new_run_state(self) -> None:
        """What a run starts from: time, indices and counts at 0, no progress heard, nothing reported yet."""
        self.time_offset_s = 0.0  # simulated time at the last reset: published time = offset + model time
        self.next_index = 0
        self.blocks_published = 0
        self.progress: dict[str, float] = {}
        self.running_since_wall = None
        self.running_since_sim = 0.0
        self.lagging = False  # a REALTIME_LAG episode is under way
        self.lag_marks: list[tuple[float, float]] = []  # (wall, simulated) time of recent ticks [s]
        self.speed_reached_reported = self.sim.commanded_speed_hz == 0.0
        self.finished_reported = False
        self.touchdown_reported = False
        self.last_rub_s = None  # touchdown = rub: simulated time of the last block with contact [s]
        self.ramp_target_hz = None  # speed_hz target while a speed ramp is under way [Hz]
        self.awaiting_progress = False  # fast mode: the next block waits for a progress report

    def _start_new_run(self, parameters) -> str | None:
        """A new run with ``parameters`` over the present values (see the module docstring); None, or why not.

        The paced nodes stay ready when ``pace_with`` names the same nodes: they said so once, and their inputs are
        still matched.
        """
        new = {p.name: p.value for p in parameters}
        value = lambda name: new[name] if name in new else self._param(name)  # noqa: E731
        try:
            sim = self._model(value)
            params = sim.params
            sim.advance(0, float(value('truth_rate_hz')))
        except (ParameterError, TypeError, ValueError) as error:
            return f'run = {new["run"]!r} refused: {error}'
        same_pacing = sorted(n for n in value('pace_with') if n) == sorted(self._paced_nodes())
        self.sim, self.truth_rate_hz = sim, float(value('truth_rate_hz'))
        self.faults = FaultSchedule(self.sim.params)
        self._new_run_state()
        self.paced_ready = self.paced_ready and same_pacing
        self._health_mark = (time.monotonic(), 0.0)
        self.clock_pub.publish(ClockMsg(clock=to_time_msg(0.0)))
        self.get_logger().info(f"run {new['run']}: {value('mode')} mode, preset '{value('preset')}', dt "
                               f"{params['dt']:g} s, speed {params['speed_hz']:g} Hz, start '{value('start')}'")
        return None

    # --- parameters ---------------------------------------------------------------------------------------------
    def _declare_parameters(self) -> None:
        declare_table(self, PARAMS)
        node_params = [
            ('preset', '', 'name of the preset the parameters came from (recorded with the run) [-]'),
            ('mode', 'realtime', f'pacing: one of {MODES}'),
            ('real_time_factor', 1.0, 'simulated seconds per wall second in realtime mode [-]'),
            ('max_lag_s', 0.5, 'realtime mode: wall time the run may fall behind before it reports REALTIME_LAG '
             'and slips [s]'),
            ('truth_rate_hz', 20000.0, 'sample rate of /rig/truth, twice the instruments\' 10 kHz (their DAQ '
             'filter anti-aliases); a whole number of half steps dt / 2 per sample, 2/(h dt); at an odd h each '
             'block holds an even number of samples, to end on a whole step [Hz]'),
            ('block_duration_s', 0.0, f'simulated time per published block [s]; 0: by mode, {REALTIME_BLOCK_S:g} s '
             f'in realtime (a block is the latency of every consumer), {FAST_BLOCK_S:g} s in fast mode (the cost '
             f'of a run is per message)'),
            ('state_rate_hz', 50.0, 'rate of /rig/state [Hz]'),
            ('start', 'rest', f'initial condition and reset state: one of {STARTS}'),
            ('running', True, 'advance the simulation (false pauses it)'),
            ('run_until_s', 0.0, 'pause when simulated time reaches this (0: no limit) [s]'),
            ('speed_ramp_hz_per_s', 0.0, 'rate at which the speed command moves to speed_hz (0: a step) [Hz/s]'),
            ('pace_with', [''], 'fully qualified names of the nodes the run waits for before it starts and, in '
             'fast mode, lock-steps with on /rig/progress'),
            ('pace_window_s', 0.1, 'fast mode: how far simulated time may run ahead of the slowest paced node [s]'),
            ('run', 0, 'run number: a new value starts a new run with the parameters set in the same request '
             '(time and sample indices from 0, the model built anew, faults cleared) [-]'),
        ]
        declare_plain(self, node_params)

    def _param(self, name):
        return self.get_parameter(name).value

    def _refusal(self, parameters, begun: bool) -> str | None:
        """Why these values are refused (None: they are not), before the model sees them.

        ``begun``: a run is under way, whose step, truth rate and block size cannot change.
        """
        for p in parameters:
            if p.name in PARAMS:
                if p.type_ not in (Parameter.Type.DOUBLE, Parameter.Type.INTEGER):
                    return f'{p.name} = {p.value!r}: must be a number [{PARAMS[p.name].unit}]'
                if p.name == 'dt' and begun:
                    return 'dt cannot change once the run has begun (a new value of run starts a new one)'
            elif p.name == 'mode' and p.value not in MODES:
                return f'mode = {p.value!r}: one of {MODES}'
            elif p.name == 'start' and p.value not in STARTS:
                return f'start = {p.value!r}: one of {STARTS}'
            elif p.name == 'run' and p.type_ != Parameter.Type.INTEGER:
                return f'run = {p.value!r}: must be an integer'
            elif p.name in ('truth_rate_hz', 'block_duration_s') and begun:  # dt: a model parameter, above
                return f'{p.name} cannot change once the run has begun (a new value of run starts a new one)'
            elif p.name in ('real_time_factor', 'state_rate_hz', 'pace_window_s', 'max_lag_s') and not (
                    isinstance(p.value, (int, float)) and math.isfinite(p.value) and p.value > 0):
                return f'{p.name} = {p.value!r}: must be a number > 0'
            elif p.name in ('run_until_s', 'block_duration_s') and not (
                    isinstance(p.value, (int, float)) and math.isfinite(p.value) and p.value >= 0):
                return f'{p.name} = {p.value!r}: must be >= 0'
        ramp = next((p.value for p in parameters if p.name == 'speed_ramp_hz_per_s'),
                    self._param('speed_ramp_hz_per_s'))
        if not (isinstance(ramp, (int, float)) and math.isfinite(ramp) and ramp >= 0):
            return f'speed_ramp_hz_per_s = {ramp!r}: must be >= 0'
        return None

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        new_run = any(p.name == 'run' and p.value != self._param('run') for p in parameters)
        reason = self._refusal(parameters, begun=bool(self.blocks_published) and not new_run)
        if reason is None and new_run:
            reason = self._start_new_run(parameters)
        if reason is not None:
            return SetParametersResult(successful=False, reason=reason)
        if new_run:
            self._schedule(0.0)
            return SetParametersResult(successful=True)
        physical = {p.name: float(p.value) for p in parameters if p.name in PARAMS}
        ramp = next((p.value for p in parameters if p.name == 'speed_ramp_hz_per_s'),
                    self._param('speed_ramp_hz_per_s'))
        if physical:
            if 'speed_hz' in physical and ramp > 0:
                # the ramp moves the command block by block from the present command to this target
                self.ramp_target_hz = physical['speed_hz']
                physical['speed_hz'] = self.sim.commanded_speed_hz
            try:
                self.sim.set_params(**physical)
            except ParameterError as error:
                return SetParametersResult(successful=False, reason=str(error))
            self.faults.set_healthy(**physical)  # what a fault starts from and returns to
            for name, value in physical.items():
                self._event(RigEvent.PARAMETER_CHANGED, f'{name} = {value:g} {PARAMS[name].unit}', value,
                            PARAMS[name].unit, parameter=name)
            if 'speed_hz' in physical:
                self.speed_reached_reported = False
        for p in parameters:
            if p.name in ('running', 'mode', 'real_time_factor'):
                self.running_since_wall = None  # re-anchor real-time pacing
            if p.name == 'run_until_s':
                self.finished_reported = False
            if p.name == 'pace_with':
                self.paced_ready = False
        self._schedule(0.0)  # look at the new values as soon as they are set
        return SetParametersResult(successful=True)

    # --- services -----------------------------------------------------------------------------------------------
    def _on_fire_hammer(self, request, response):
        direction = (request.direction.x, request.direction.y)
        if math.hypot(*direction) == 0.0:
            direction = (1.0, 0.0)
        try:
            start, impulse = self.sim.fire_hammer(
                peak_force_n=request.peak_force_n or None, impulse_ns=request.impulse_ns or None,
                duration_s=request.duration_s or None, z_body_m=request.z_body_m, direction=direction,
                delay_s=request.delay_s)
        except ParameterError as error:
            response.accepted, response.message = False, str(error)
            return response
        start += self.time_offset_s
        response.accepted, response.start_time, response.impulse_ns = True, to_time_msg(start), impulse
        response.message = f'half-sine pulse of {impulse:.4g} N s starting at {start:.6f} s'
        self._event(RigEvent.IMPULSE_APPLIED, response.message, impulse, 'N s', stamp=start,
                    start_s=f'{start:.9f}', z_body_m=f'{request.z_body_m:g}',
                    direction=f'{direction[0]:g},{direction[1]:g}')
        return response

    def _on_inject_fault(self, request, response):
        """A mechanical fault (``mb_sim.faults``) from ``start_s`` (at the next block when 0 or past), or clear."""
        now = self.sim_time
        if request.clear:
            for fault in self.faults.clear(now):
                self._fault_event(RigEvent.FAULT_CLEARED, fault, now)
            self.faults.apply(self.sim, now)
            response.accepted, response.message = True, f'faults cleared at {now:.6f} s'
            return response
        try:
            fault = make_fault(request.kind, request.magnitude, max(request.start_s, now), request.ramp_s,
                               request.duration_s, dict(zip(request.keys, request.values)))
            self.faults.add(fault)
        except ParameterError as error:
            response.accepted, response.message = False, f'{error} (kinds: {", ".join(MECHANICAL_FAULTS)})'
            return response
        response.accepted, response.message = True, f'scheduled: {fault.describe()}'
        self.get_logger().info(response.message)
        return response

    def _fault_event(self, kind: int, fault, t: float) -> None:
        what = 'began' if kind == RigEvent.FAULT_INJECTED else 'ended'
        self._event(kind, f'fault {what}: {fault.describe()}', fault.magnitude, fault.unit, stamp=t,
                    fault=fault.kind, target=self.get_fully_qualified_name(),
                    mode='ramp' if fault.ramp_s > 0 else 'step', start_s=f'{fault.start_s:.9f}',
                    ramp_s=f'{fault.ramp_s:g}', duration_s=f'{fault.duration_s:g}', **fault.option_texts())

    def _on_reset(self, request, response):
        self.time_offset_s = self.sim_time
        self.sim.reset(start=self._param('start'))
        self.touchdown_reported = False
        self.last_rub_s = None
        self.speed_reached_reported = self.sim.commanded_speed_hz == 0.0
        self._event(RigEvent.RESET, f"rotor restarted from '{self._param('start')}' at {self.time_offset_s:.6f} s",
                    self.time_offset_s, 's')
        response.success, response.message = True, f'reset at {self.time_offset_s:.6f} s'
        self._schedule(0.0)  # a touchdown had stopped the run
        return response

    # --- stepping -----------------------------------------------------------------------------------------------
    @property
    def sim_time(self) -> float:
        return self.time_offset_s + self.sim.t

    @property
    def block_samples(self) -> int:
        """Truth samples per block: ``block_duration_s``, or by mode when it is 0."""
        block_s = self._param('block_duration_s') or (
            FAST_BLOCK_S if self._param('mode') == 'fast' else REALTIME_BLOCK_S)
        return self.sim.whole_step_samples(max(1, int(round(block_s * self.truth_rate_hz))), self.truth_rate_hz)

    def _log_due(self, key: str) -> bool:
        """True at most once per LOG_PERIOD_S for ``key``.

        The logger's own throttle inspects the caller's frame on every call, even a throttled one: too dear for a
        loop that asks hundreds of times a second.
        """
        now = time.monotonic()
        if now - self._log_marks.get(key, -math.inf) < LOG_PERIOD_S:
            return False
        self._log_marks[key] = now
        return True

    def _on_progress(self, msg: Progress) -> None:
        stamp = stamp_s(msg.header.stamp)
        if stamp > self.sim_time + 1e-9:
            return  # beyond what this run has published: a report of the run before, still on its way
        self.progress[msg.node] = stamp
        if self.awaiting_progress:  # fast mode, held by the pacing window: this report may let the run go on
            self.awaiting_progress = False
            self._tick()

    def _listen_to_progress(self, wanted: bool) -> None:
        """Spin the progress reader with this node (``wanted``) or leave its reports waiting in its history."""
        executor = self.executor
        if executor is None or wanted == self.listening:
            return
        if wanted:
            executor.add_node(self.progress_node)
        else:
            executor.remove_node(self.progress_node)
        self.listening = wanted

    def destroy_node(self):
        self.progress_node.destroy_node()
        return super().destroy_node()

    def _schedule(self, delay_s: float) -> None:
        """Let the timer fire once ``delay_s`` of wall time from now (then _tick sets it again)."""
        self.timer.timer_period_ns = max(1000, int(delay_s * 1e9))
        self.timer.reset()

    def _paced_nodes(self) -> list[str]:
        return [n for n in self._param('pace_with') if n]

    def _pacing_ready(self) -> bool:
        """True once every paced node and every /rig/truth subscriber is ready.

        The run starts once every paced node has reported (its ready report: inputs matched) and every subscriber of
        /rig/truth the graph knows of is matched, so none misses the first blocks.
        """
        if self.paced_ready:
            return True
        silent = [n for n in self._paced_nodes() if n not in self.progress]
        if silent:
            if self._log_due('ready'):
                self.get_logger().info(f'waiting for the ready report of {", ".join(silent)} on /rig/progress')
            return False
        if self.truth_pub.get_subscription_count() < self.count_subscribers(topics.TRUTH):
            if self._log_due('match'):
                self.get_logger().info('waiting for every subscriber of /rig/truth to match')
            return False
        self.paced_ready = True
        return True

    def _allowed_until(self) -> float:
        """Simulated time up to which the next block may reach."""
        paced = self._paced_nodes()
        if paced and not self._pacing_ready():
            return -math.inf
        if self._param('mode') == 'fast':
            if not paced:
                return math.inf
            slowest = min(self.progress.get(n, self.running_since_sim) for n in paced)
            return slowest + self._param('pace_window_s')
        now = self.steady.now().nanoseconds * 1e-9
        if self.running_since_wall is None:
            self.running_since_wall, self.running_since_sim = now, self.sim_time
        return self.running_since_sim + (now - self.running_since_wall) * self._param('real_time_factor')

    def _tick(self) -> None:
        """Publish the blocks that are due, then set the timer to when the next one is."""
        delay_s = IDLE_PERIOD_S
        try:
            delay_s = self._run_due_blocks()
        finally:
            self._schedule(delay_s)

    def _run_due_blocks(self) -> float:
        """Step and publish the blocks that are due (for at most CALLBACK_BUDGET_S).

        Returns the wall time until the next one is due [s]: 0 when the budget ran out first; in realtime, the time
        until the wall clock reaches the end of the next block; IDLE_PERIOD_S when nothing will be due before
        something else happens (paused, finished, touchdown, or in fast mode a progress report, which wakes the node
        itself).
        """
        self.awaiting_progress = False
        realtime = self._param('mode') == 'realtime'
        self._listen_to_progress(not realtime or bool(self._paced_nodes()) and not self.paced_ready)
        if not self._param('running') or self.sim.touchdown is not None:
            return IDLE_PERIOD_S
        if self.blocks_published == 0 and self.sim_time == 0.0:
            self.running_since_sim = 0.0
        budget_end = time.monotonic() + CALLBACK_BUDGET_S
        while time.monotonic() < budget_end:
            until = self._param('run_until_s')
            if until > 0 and self.sim_time + 0.5 / self.truth_rate_hz >= until:
                if not self.finished_reported:
                    self.finished_reported = True
                    self._event(RigEvent.RUN_FINISHED, f'reached run_until_s = {until:g} s', self.sim_time, 's')
                return IDLE_PERIOD_S
            n = self.block_samples
            if until > 0:
                n = min(n, max(1, int(round((until - self.sim_time) * self.truth_rate_hz))))
            transition = self.faults.next_transition(self.sim_time)
            if math.isfinite(transition):  # a block ends where a fault begins, ends or reaches its full size
                n = min(n, max(1, int(round((transition - self.sim_time) * self.truth_rate_hz))))
            n = self.sim.whole_step_samples(n, self.truth_rate_hz)  # a block ends on a whole step
            allowed = self._allowed_until()
            if allowed == -math.inf:  # the paced nodes are not all ready yet
                return IDLE_PERIOD_S
            early_s = self.sim_time + n / self.truth_rate_hz - allowed  # simulated time the block is early by
            if early_s > 1e-12 and not realtime:
                # fast mode: a shorter block up to what the pacing allows, when that is at least half a block (half
                # the pace window, when that is shorter than a block); the slowest node's progress lags the truth by
                # its filter's latency, so a whole block could wait for ever on a pace window no longer than the
                # block, and half a block on one shorter than half a block
                fits = int(math.floor((allowed - self.sim_time) * self.truth_rate_hz + 1e-9))
                room = self.sim.whole_step_samples(fits, self.truth_rate_hz) if fits > 0 else 0
                least = min(self.block_samples, self._param('pace_window_s') * self.truth_rate_hz)
                if room <= fits and 2 * room >= least and room < n:
                    n, early_s = room, 0.0
            if early_s > 1e-12:
                if realtime:
                    return early_s / self._param('real_time_factor')
                if self.paced_ready:
                    self.awaiting_progress = True
                    if self._log_due('slowest'):
                        slowest = min(self._paced_nodes(), key=lambda name: self.progress.get(name, 0.0))
                        self.get_logger().info(f'at {self.sim_time:.3f} s, waiting for {slowest} (at '
                                               f'{self.progress.get(slowest, 0.0):.3f} s)')
                return IDLE_PERIOD_S
            if self.blocks_published == 0:
                mode = self._param('mode')
                self._event(RigEvent.RUN_STARTED, f'run started in {mode} mode', 0.0, 's', mode=mode)
            self._step(n)
            if self.sim.touchdown is not None:
                return IDLE_PERIOD_S
        if realtime:
            self._check_lag()
        return 0.0

    def _health_status(self) -> Status:
        """The node's health for /diagnostics.

        Mode, the real-time factor achieved since the last report, the pacing lag, and touchdown (ERROR) or a
        real-time run that does not keep up (WARN).
        """
        wall, sim = time.monotonic(), self.sim_time
        achieved = (sim - self._health_mark[1]) / (wall - self._health_mark[0]) if wall > self._health_mark[0] else 0.0
        self._health_mark = (wall, sim)
        mode = self._param('mode')
        values = {'mode': mode, 'sim_time_s': sim, 'real_time_factor_achieved': achieved,
                  'blocks_published': self.blocks_published, 'running': self._param('running')}
        paced = self._paced_nodes()
        if mode == 'fast' and paced:
            slowest = min(self.progress.get(n, 0.0) for n in paced)
            values['pacing_lag_s'] = max(sim - slowest, 0.0)
        elif mode == 'realtime':
            values['real_time_factor'] = self._param('real_time_factor')
            values['behind_s'] = max((self._allowed_until() - sim) / self._param('real_time_factor'), 0.0) \
                if self.running_since_wall is not None else 0.0
        if self.sim.touchdown is not None:
            td = self.sim.touchdown
            return Status.error(f'touchdown: {td.message()}; stopped until ~/reset', plane=td.plane, **values)
        if self.last_rub_s is not None and sim - self.last_rub_s <= RUB_QUIET_S:
            return Status.warn(f'rubbing: a bearing point at the clearance within the last {RUB_QUIET_S:g} s '
                               '(touchdown = rub)', **values)
        if self.lagging:
            return Status.warn(f'real time not kept: achieved factor {achieved:.3g} of '
                               f"{self._param('real_time_factor'):g}", **values)
        if paced and not self.paced_ready:
            return Status.ok('waiting for the paced consumers', **values)
        return Status.ok(f'{mode} mode' + ('' if self._param('running') else ', paused'), **values)

    def _check_lag(self) -> None:
        """Report a run that falls behind real time (once per episode) and let it slip instead of bursting."""
        now = self.steady.now().nanoseconds * 1e-9
        self.lag_marks = [m for m in self.lag_marks if now - m[0] <= 1.0] + [(now, self.sim_time)]
        factor = self._param('real_time_factor')
        behind_s = (self._allowed_until() - self.sim_time) / factor  # wall time behind the schedule
        limit = self._param('max_lag_s')
        if behind_s > limit:
            (w0, s0), (w1, s1) = self.lag_marks[0], self.lag_marks[-1]
            if w1 <= w0:  # the first check of the run: since the schedule started instead
                (w0, s0), (w1, s1) = (self.running_since_wall, self.running_since_sim), (now, self.sim_time)
            achieved = (s1 - s0) / (w1 - w0) if w1 > w0 else 0.0
            if not self.lagging:
                self.lagging = True
                text = (f'real time not kept: {behind_s:.2f} s behind the wall clock, achieved factor '
                        f'{achieved:.3g} of {factor:g}; the run slips')
                self._event(RigEvent.REALTIME_LAG, text, achieved, '-', commanded=f'{factor:g}',
                            behind_s=f'{behind_s:.3f}')
                self.get_logger().warning(text)
            # slip: keep the schedule at most max_lag_s ahead, so a slow stretch is not made up in a burst
            self.running_since_wall, self.running_since_sim = now - limit, self.sim_time
        elif self.lagging and behind_s < 0.25 * limit:
            self.lagging = False
            self.get_logger().info(f'real time kept again at {self.sim_time:.3f} s')

    def _ramp_command(self, duration_s: float) -> None:
        """Move the speed command toward the ramp target by at most the ramp rate over this block."""
        command = self.sim.commanded_speed_hz
        step = self._param('speed_ramp_hz_per_s') * duration_s
        new = min(self.ramp_target_hz, command + step) if self.ramp_target_hz > command else max(
            self.ramp_target_hz, command - step)
        self.sim.command_speed(new)
        if new == self.ramp_target_hz:
            self.ramp_target_hz = None

    def _step(self, n: int) -> None:
        t0 = self.sim_time
        if self.ramp_target_hz is not None:
            self._ramp_command(n / self.truth_rate_hz)
        began, ended = self.faults.apply(self.sim, t0)
        for fault in began:
            self._fault_event(RigEvent.FAULT_INJECTED, fault, t0)
        for fault in ended:
            self._fault_event(RigEvent.FAULT_CLEARED, fault, t0)
        block = self.sim.advance(n, self.truth_rate_hz)
        self.faults.accumulate(t0, self.sim_time, float(np.mean(block['speed_hz'])) if block.n else 0.0)
        msg = SampleBlock()
        msg.header.stamp = to_time_msg(t0)
        msg.header.frame_id = 'stator'
        msg.sensor, msg.location = 'truth', 'rotor'
        msg.sample_rate_hz = self.truth_rate_hz
        msg.first_index = self.next_index
        msg.channel_names = [name for name, _ in TRUTH_CHANNELS]
        msg.units = [unit for _, unit in TRUTH_CHANNELS]
        msg.samples_per_channel = block.n
        msg.data = float64_array(block.as_array())
        msg.resolution = float64_array(np.zeros(len(TRUTH_CHANNELS)))  # exact: not quantised
        self.truth_pub.publish(msg)
        self.next_index += block.n
        self.blocks_published += 1
        self._publish_clock()
        period_blocks = max(1, int(round(self.truth_rate_hz / self.block_samples / self._param('state_rate_hz'))))
        if self.blocks_published % period_blocks == 0 or block.touchdown is not None:
            self._publish_state()
        self._check_speed()
        if block.touchdown is not None and not self.touchdown_reported:
            self.touchdown_reported = True
            td = block.touchdown
            t_td = self.time_offset_s + td.time_s
            # the value: the radial displacement of the bearing point that reached the clearance
            self._event(RigEvent.TOUCHDOWN, f'touchdown: {td.message()}; the simulation stopped (reset to go on)',
                        td.radial_m, 'm', stamp=t_td, plane=td.plane, time_s=f'{t_td:.9f}',
                        radial_m=f'{td.radial_m:.9g}', clearance_m=f'{td.clearance_m:.9g}')
            self.get_logger().error(f'touchdown at {t_td:.6f} s: {td.message()}; stopped')
        if block.rub is not None:
            self._report_rub(block.rub)

    def _report_rub(self, rub) -> None:
        """A RUB event at the first contact of an episode of rubbing (touchdown = rub: the run goes on)."""
        t_rub = self.time_offset_s + rub.time_s
        if self.last_rub_s is None or t_rub - self.last_rub_s > RUB_QUIET_S:
            self._event(RigEvent.RUB, f'rub: {rub.message()}', rub.radial_m, 'm', stamp=t_rub, plane=rub.plane,
                        time_s=f'{t_rub:.9f}', radial_m=f'{rub.radial_m:.9g}', clearance_m=f'{rub.clearance_m:.9g}')
            self.get_logger().warning(f'rub from {t_rub:.6f} s: {rub.message()}')
        self.last_rub_s = self.sim_time  # the contact may last to the end of the block

    def _check_speed(self) -> None:
        if self.speed_reached_reported or self.ramp_target_hz is not None:
            return
        target = self.sim.commanded_speed_hz
        speed = self.sim.state_summary()['speed_hz']
        if abs(speed - target) <= max(SPEED_TOLERANCE * abs(target), 0.05):
            self.speed_reached_reported = True
            self._event(RigEvent.SPEED_REACHED, f'speed {speed:.3f} Hz reached (commanded {target:g} Hz)', speed,
                        'Hz')

    # --- publishing ---------------------------------------------------------------------------------------------
    def _publish_clock(self) -> None:
        self.clock_pub.publish(ClockMsg(clock=to_time_msg(self.sim_time)))

    def _publish_state(self) -> None:
        s = self.sim.state_summary()
        msg = RotorState()
        msg.header.stamp = to_time_msg(self.sim_time)
        msg.header.frame_id = 'stator'
        msg.position.x, msg.position.y, msg.position.z = s['position']
        msg.velocity.x, msg.velocity.y, msg.velocity.z = s['velocity']
        msg.tilt_x, msg.tilt_y, msg.spin_angle = s['tilt_x'], s['tilt_y'], s['spin_angle']
        q = s['quaternion']  # (w, x, y, z)
        msg.orientation.w, msg.orientation.x, msg.orientation.y, msg.orientation.z = q
        msg.angular_velocity.x, msg.angular_velocity.y, msg.angular_velocity.z = s['angular_velocity']
        for field in ('speed_hz', 'commanded_speed_hz', 'drive_torque_nm', 'friction_torque_nm',
                      'pivot_normal_force_n', 'upper_bearing_radial_m', 'lower_bearing_radial_m', 'clearance_m'):
            setattr(msg, field, float(s[field]))
        msg.touchdown = bool(s['touchdown'])
        self.state_pub.publish(msg)

    def _event(self, kind: int, description: str, value: float = 0.0, unit: str = '', stamp: float | None = None,
               **details: str) -> None:
        msg = RigEvent()
        msg.header.stamp = to_time_msg(self.sim_time if stamp is None else stamp)
        msg.type, msg.source, msg.description = kind, self.get_fully_qualified_name(), description
        msg.value, msg.value_unit = (float(value), unit) if math.isfinite(value) else (0.0, '')
        msg.keys, msg.values = list(details), [str(v) for v in details.values()]
        self.event_pub.publish(msg)


def main(args: list[str] | None = None) -> int:
    """``ros2 run mb_sim rotor_sim [--ros-args ...]``."""
    init(sys.argv if args is None else args)
    return start_and_spin([RotorSimNode], (ParameterError, InvalidParameterValueException,
                                           InvalidParameterTypeException), 'rotor_sim: refused to start')


if __name__ == '__main__':
    sys.exit(main())
