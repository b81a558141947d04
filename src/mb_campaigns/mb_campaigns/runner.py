"""The campaign runner: one test procedure through the ROS graph, recorded, analysed.

A campaign is a data file (``campaigns/<name>.yaml``): the preset, the runs (each on a ROS graph of rotor_sim, the
instruments, the three analysis nodes and the recorder, started through their ``ros2 run`` launchers, and kept up
for the next run: :class:`WarmGraph`) and, per run, the points. Its procedure (:mod:`mb_campaigns.procedures`) says
which point kinds it holds and drives each point on the session (:mod:`mb_campaigns.procedures.points`); the runner
loops over the runs and their points.

Simulated time drives everything: the runner advances the simulation with ``run_until_s`` and waits until every
consumer reports on ``/rig/progress`` that it has processed up to there, so a result is never read early and, in
fast mode, no sample is dropped (the rotor_sim lock-steps with all of them).
"""
from __future__ import annotations

import json
import math
import os
import time
import types
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from mb_campaigns.graph import launch, stop_all
from mb_campaigns.procedures import procedure_for
from mb_rig_common import topics
from mb_rig_common.numbers import finite_or_none
from mb_rig_common.stamps import stamp_s

CAMPAIGN_DIR = Path(__file__).resolve().parent / 'campaigns'
INSTRUMENTS = ('accelerometer', 'laser_displacement', 'torque_meter', 'load_cell', 'tachometer', 'hammer_force')
ANALYSES = tuple(topics.ANALYSIS_INPUTS)  # the analysis nodes, by name
EXCLUDED_FROM_RECORDING = r'^/rig/truth$'  # the exact simulation output: 1.5 MB per simulated second
# rotor_sim in campaigns: as fast as the slowest consumer takes it (fast mode), in blocks of BLOCK_DURATION_S, at
# most PACE_WINDOW_S ahead of the slowest consumer; the cost of a run is per message, so larger blocks run faster
BLOCK_DURATION_S = 0.1
PACE_WINDOW_S = 0.5


class CampaignError(ValueError):
    """A bad campaign name, file or setting: the message names it and what is allowed."""


class CampaignFailure(RuntimeError):
    """The graph did not do what the procedure needed (a node died, a result never came)."""


class CampaignInterrupted(CampaignFailure):
    """The run was asked to stop (a signal, a cancelled goal); ``reason`` says by what."""

    def __init__(self, reason: str):
        super().__init__(f'interrupted: {reason}')
        self.reason = reason


class Touchdown(CampaignFailure):
    """The rotor touched down during a point: a result of the point, not a failure of the campaign.

    Attributes
    ----------
    details : dict
        ``time_s``, ``plane``, ``radial_m``, ``clearance_m`` and ``description`` of the TOUCHDOWN event.
    """

    def __init__(self, event):
        values = dict(zip(event.keys, event.values))
        self.details = {'time_s': stamp_s(event.header.stamp), 'plane': values.get('plane'),
                        'radial_m': float(values.get('radial_m', event.value)),
                        'clearance_m': float(values['clearance_m']) if 'clearance_m' in values else None,
                        'description': event.description}
        super().__init__(f"{event.description} at {self.details['time_s']:.6f} s")


def available_campaigns() -> list[str]:
    """The campaign names: the stems of the campaign files."""
    return sorted(p.stem for p in CAMPAIGN_DIR.glob('*.yaml'))


def load_campaign(name: str) -> dict:
    """The campaign file ``name`` (a name of :func:`available_campaigns` or a path), checked."""
    path = Path(name)
    if not path.suffix:
        path = CAMPAIGN_DIR / f'{name}.yaml'
    if not path.is_file():
        raise CampaignError(f"campaign {name!r} not found; available: {', '.join(available_campaigns())}")
    campaign = yaml.safe_load(path.read_text())
    campaign.setdefault('name', path.stem)
    try:
        kinds = tuple(procedure_for(campaign).POINTS)
    except ValueError as error:
        raise CampaignError(f'{path.name}: {error}') from None
    for i, run in enumerate(campaign.get('runs') or []):
        for j, point in enumerate(run.get('points') or []):
            if point.get('procedure') not in kinds:
                raise CampaignError(f"{path.name}: runs[{i}].points[{j}].procedure = {point.get('procedure')!r}: "
                                    f"one of {kinds}")
    if not campaign.get('runs'):
        raise CampaignError(f'{path.name}: no runs')
    return campaign


@dataclass
class PointResult:
    """What one point of the procedure gave: its settings, its window of simulated time, the analysis result."""

    label: str
    procedure: str
    settings: dict
    t_start_s: float
    t_end_s: float
    result: dict | None = None
    stream: list = field(default_factory=list)
    touchdown: dict | None = None  # Touchdown.details when the rotor touched down during the point

    def to_dict(self) -> dict:
        """The point as JSON-ready data (its settings, window, analysis result and touchdown)."""
        return {'label': self.label, 'kind': self.procedure, 'settings': self.settings, 't_start_s': self.t_start_s,
                't_end_s': self.t_end_s, 'result': self.result, 'touchdown': self.touchdown}


def message_to_dict(msg) -> dict:
    """A ROS message as plain JSON-safe Python (non-finite floats become None)."""
    out = {}
    for name in msg.get_fields_and_field_types():
        value = getattr(msg, name)
        if hasattr(value, 'get_fields_and_field_types'):
            value = message_to_dict(value)
        elif not isinstance(value, (str, bool, int, float)):
            value = [float(v) if isinstance(v, float) else v for v in list(value)]
        out[name] = finite_or_none(value) if isinstance(value, float) else value
    return out


class GraphDriver:
    """A ROS graph of the rig's nodes as processes, driven from an in-process node.

    The node hears the rig's events, every consumer's progress and the analysis results. Subclasses start the
    nodes in :meth:`start_nodes`.
    """

    def __init__(self, run_dir: Path, label: str, env: dict | None = None):
        self.run_dir, self.label = run_dir, label
        self.env = dict(env or os.environ)
        self.processes: list = []
        self.log_paths: dict[str, Path] = {}  # process label -> its log, where it was launched
        self.paced: list[str] = []
        # progress reports stamped past this are not of the run now under way (a warm graph's run before) [s]
        self.horizon = math.inf
        self.dropped_before: dict[str, int] = {}  # per node: samples it had found missing before this run
        # stop_requested(): None to go on, or why to stop (a signal, a cancelled goal); checked while waiting
        self.stop_requested = lambda: None

    def __enter__(self):
        try:
            self._open()
            self.start_nodes()
            return self
        except BaseException:
            self.__exit__(None, None, None)
            raise

    def _open(self) -> None:
        import rclpy
        from mb_interfaces.msg import DampingEstimate, FrictionCurve, Progress, RigEvent, RunoutHarmonics
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor

        from mb_rig_common.qos import EVENT_QOS, PROGRESS_QOS
        self.RigEvent = RigEvent
        (self.run_dir / 'logs').mkdir(parents=True, exist_ok=True)
        self.context = Context()
        rclpy.init(context=self.context, domain_id=int(self.env.get('ROS_DOMAIN_ID', '0')))
        self.node = rclpy.create_node(f'campaign_runner_{os.getpid()}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.events, self.progress, self.results = [], {}, {'damping': [], 'runout': [], 'friction': []}
        self.node.create_subscription(RigEvent, topics.EVENTS, self.events.append, EVENT_QOS)
        self.progress_sub = self.node.create_subscription(Progress, topics.PROGRESS, self._on_progress, PROGRESS_QOS)
        # results: a reader as deep and as latched as the events' (a late joiner gets every result of the run)
        for key, cls in (('damping', DampingEstimate), ('runout', RunoutHarmonics), ('friction', FrictionCurve)):
            self.node.create_subscription(cls, topics.RESULTS[key], self.results[key].append, EVENT_QOS)

    def log_path(self, name: str) -> Path:
        """Where the output of process ``name`` goes."""
        return self.run_dir / 'logs' / f'{self.label}_{name}.log'

    def log_tail(self, name: str, chars: int = 2000) -> str:
        """The end of process ``name``'s log ('' before it wrote one)."""
        log = self.log_paths.get(name, self.log_path(name))
        return log.read_text(errors='replace')[-chars:] if log.exists() else ''

    def start(self, package: str, name: str, *args: str, label: str | None = None, **kwargs):
        """Launch ``ros2 run package name args`` (keyword arguments: :func:`mb_campaigns.graph.launch`'s).

        ``label`` (default ``name``) names the process in :attr:`processes` and its log.
        """
        label = label or name
        self.log_paths[label] = self.log_path(label)
        proc = launch(package, name, *args, env=self.env, log_path=self.log_paths[label], **kwargs)
        self.processes.append((label, proc))
        return proc

    def start_analysis_nodes(self, analysis_params: dict) -> None:
        """The three analysis nodes in one process, each with its settings from a parameters file."""
        params_file = self.run_dir / f'analyses_{self.label}.yaml'
        params_file.write_text(yaml.safe_dump({name: {'ros__parameters': {
            'use_sim_time': True, **analysis_params.get(name, {})}} for name in ANALYSES}))
        self.start('mb_analysis', 'analyses', params_file=params_file)

    def start_nodes(self) -> None:
        raise NotImplementedError

    def before_stop(self) -> None:
        """Called before the processes are stopped (the recorder closes its file here)."""

    def __exit__(self, *exc):
        try:
            # (a process whose rclpy contexts were shut down by a signal has no node left to call with: SIGINT to
            # the processes below then makes the recorder close its file)
            if hasattr(self, 'node') and self.context.ok():
                try:
                    self.before_stop()
                except Exception:
                    # rclpy shuts the contexts down on SIGINT from a thread of its own: one that went down while
                    # the recorder was being asked to stop fails the call ("context is invalid"), and the SIGINT
                    # sent below closes the file instead
                    if self.context.ok():
                        raise
        finally:
            stop_all([proc for _, proc in self.processes])
            if hasattr(self, 'executor'):
                self.executor.shutdown()
                self.node.destroy_node()
                self.context.try_shutdown()

    def _on_progress(self, msg) -> None:
        stamp = stamp_s(msg.header.stamp)
        if stamp <= self.horizon + 1e-9:
            self.progress[msg.node] = (stamp, msg.dropped_samples)

    @property
    def dropped_samples(self) -> int:
        """Samples the consumers found missing in this run (their counts go on across a warm graph's runs)."""
        return int(sum(max(0, dropped - self.dropped_before.get(node, 0))
                       for node, (_, dropped) in self.progress.items()))

    # --- waiting ----------------------------------------------------------------------------------------------
    def spin_until(self, predicate, timeout: float, what: str, may_have_ended=(), required: bool = True) -> bool:
        """Spin until ``predicate()``.

        A CampaignFailure when a node process ends (other than those named in ``may_have_ended``) and after
        ``timeout`` s, or, when not ``required``, False after ``timeout`` s.
        """
        deadline = time.monotonic() + timeout
        while not predicate():
            reason = self.stop_requested()
            if reason:
                raise CampaignInterrupted(reason)
            for name, proc in self.processes:
                if name not in may_have_ended and proc.poll() is not None:
                    raise CampaignFailure(f'{name} ended (exit {proc.returncode}) while waiting for {what}:\n'
                                          f'{self.log_tail(name)}')
            if time.monotonic() > deadline:
                if not required:
                    return False
                where = ', '.join(f'{n} {t:.3f} s' for n, (t, _) in sorted(self.progress.items())) or 'none yet'
                raise CampaignFailure(f'timed out after {timeout:g} s waiting for {what} (progress: {where})')
            self.executor.spin_once(timeout_sec=0.02)
        return True

    def wait_for_nodes(self, names, timeout: float) -> None:
        wanted = set(names)
        self.spin_until(lambda: wanted <= set(self.node.get_node_names()), timeout, f'nodes {sorted(wanted)}')

    def wait_for_subscriptions(self, node: str, topics, timeout: float) -> None:
        from rclpy.node import NodeNameNonExistentError

        def subscribed():
            try:
                have = {t for t, _ in self.node.get_subscriber_names_and_types_by_node(node, '/')}
            except NodeNameNonExistentError:  # not discovered yet
                return False
            return set(topics) <= have
        self.spin_until(subscribed, timeout, f'{node} subscribing to {sorted(topics)}')

    def _call(self, client, request, timeout: float = 30.0):
        self.spin_until(client.service_is_ready, timeout, f'service {client.srv_name}')
        future = client.call_async(request)
        self.spin_until(future.done, timeout, f'a reply from {client.srv_name}')
        return future.result()

    def _request(self, srv_type, service: str, request):
        """One call of ``service`` (type ``srv_type``) on a client made for it; the reply."""
        client = self.node.create_client(srv_type, service)
        reply = self._call(client, request)
        self.node.destroy_client(client)
        return reply


def _parameter_msgs(values: dict) -> list:
    """``rcl_interfaces/Parameter`` messages of ``name=value`` pairs."""
    from rclpy.parameter import Parameter
    return [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]


class RigSession(GraphDriver):
    """One ROS graph of the rig for one run of a campaign: rotor_sim, instruments, analyses and recorder."""

    def __init__(self, run_dir: Path, label: str, params: dict, node_params: dict, analysis_params: dict,
                 config: dict, env: dict | None = None, output_root: Path | None = None):
        super().__init__(run_dir, label, env)
        self.output_root = output_root  # where a warm graph's later recordings may go (default: run_dir)
        self.configure(run_dir, label, params, node_params, analysis_params, config)

    def configure(self, run_dir: Path, label: str, params: dict, node_params: dict, analysis_params: dict,
                  config: dict) -> None:
        """What the run is: its folder, label, model parameters, rotor_sim's and the analyses' settings, config."""
        self.run_dir, self.label = run_dir, label
        self.params, self.node_params = params, node_params
        self.analysis_params, self.config = analysis_params, config
        self.t = 0.0
        self.friction_started = False
        self.recording_dir = run_dir / f'recording_{label}'

    def start_nodes(self) -> None:
        """Every process at once (the simulation starts paused), then wait until the recorder hears them all."""
        self.start('mb_sensors', 'instruments', params={'use_sim_time': True})
        self.start_analysis_nodes(self.analysis_params)
        self.start_recorder()
        self.start_rotor_sim(INSTRUMENTS + ANALYSES + ('recorder',))
        self.wait_for_graph(INSTRUMENTS + ANALYSES + ('recorder',))

    def start_recorder(self) -> None:
        """The recorder of the run into ``recording_dir``, with the run's configuration in the file."""
        recorder_file = self.run_dir / f'recorder_{self.label}.yaml'  # a JSON string is not a -p value
        recorder_file.write_text(yaml.safe_dump({'recorder': {'ros__parameters': {
            'use_sim_time': True, 'output': str(self.recording_dir), 'exclude': EXCLUDED_FROM_RECORDING,
            'config_json': json.dumps(self.config), 'output_root': str(self.output_root or self.run_dir)}}}))
        self.start('mb_recording', 'recorder', params_file=recorder_file)

    def start_rotor_sim(self, consumers, also_paced=()) -> None:
        """rotor_sim, paused, paced with the nodes ``consumers`` (and the fully qualified names ``also_paced``).

        ``paced``, the nodes :meth:`run` waits for, are the consumers.
        """
        self.paced = [f'/{n}' for n in consumers]
        self.pace_with = self.paced + list(also_paced)
        params_file = self.run_dir / f'params_{self.label}.yaml'
        params_file.write_text(yaml.safe_dump({'rotor_sim': {'ros__parameters': self.rotor_sim_values()}},
                                              sort_keys=False))
        self.start('mb_sim', 'rotor_sim', params_file=params_file)

    def rotor_sim_values(self) -> dict:
        """rotor_sim's parameters at the start of the run: the model's, the run's node settings, paused."""
        return {**{k: float(v) for k, v in self.params.items()}, **self.node_params, 'pace_with': list(self.pace_with),
                'running': False}

    def wait_for_graph(self, consumers, timeout: float = 90.0) -> None:
        """Until rotor_sim and ``consumers`` are on the graph and the recorder, if one runs, hears every topic."""
        self.wait_for_nodes(tuple(consumers) + ('rotor_sim',), timeout)
        # every consumer's progress reaches the runner too: the reports are volatile, and a run of a few blocks can
        # be over before a writer that matched this reader late sends it any. The reader seeing the writer is not
        # the writer seeing the reader (discovery is not symmetric): what proves the path is a report received, the
        # ready report each consumer repeats until its first block, as rotor_sim waits for it
        wanted = {f'/{name}' for name in consumers}
        self.spin_until(lambda: wanted <= set(self.progress), timeout,
                        'a progress report (its ready report) from every consumer')
        if 'recorder' in consumers:
            # the recorder finds topics as they appear: every one of the run must be in the file from its start
            self.wait_for_subscriptions(topics.RECORDER, [topics.sensor(n) for n in INSTRUMENTS]
                                        + [topics.EVENTS, topics.STATE], timeout)

    def before_stop(self) -> None:
        from std_srvs.srv import Trigger
        recorder = next((p for n, p in self.processes if n == 'recorder'), None)
        if recorder is not None and recorder.poll() is None:
            client = self.node.create_client(Trigger, topics.RECORDER_STOP)
            if client.wait_for_service(timeout_sec=5.0):
                client.call_async(Trigger.Request())
                # the recorder writes what is still in flight, closes its file and exits: its exit status 0 says the
                # bag is whole (its reply only says that it is stopping)
                deadline = time.monotonic() + 30.0
                while recorder.poll() is None:
                    if time.monotonic() > deadline:
                        raise CampaignFailure('timed out after 30 s waiting for the recorder to close its file '
                                              'after /recorder/stop')
                    self.executor.spin_once(timeout_sec=0.02)
                if recorder.poll() not in (None, 0):
                    raise CampaignFailure(f'recorder ended (exit {recorder.returncode}) on stop:\n'
                                          f'{self.log_tail("recorder")}')

    def recordings(self) -> list[str]:
        return sorted(str(p) for p in self.recording_dir.glob('*.mcap'))

    # --- driving the simulation -------------------------------------------------------------------------------
    def set(self, node: str = '/rotor_sim', **values) -> None:
        """Set parameters of a node; a refusal is a CampaignError naming the parameter and the reason."""
        from rcl_interfaces.srv import SetParameters
        reply = self._request(SetParameters, f'{node}/set_parameters',
                              SetParameters.Request(parameters=_parameter_msgs(values)))
        for (name, value), result in zip(values.items(), reply.results):
            if not result.successful:
                raise CampaignError(f'{node}: {name} = {value!r} refused: {result.reason}')

    def clear(self, node: str) -> None:
        """Make an analysis node forget what it holds (its ``~/clear`` service)."""
        self._trigger(f'{node}/clear')

    def reset(self) -> float:
        """Restart the rotor (``~/reset``); the simulated time of the reset, from its RESET event."""
        from std_srvs.srv import Trigger
        seen = len(self.events)
        reply = self._request(Trigger, topics.RESET, Trigger.Request())
        if not reply.success:
            raise CampaignFailure(f'reset refused: {reply.message}')
        resets = lambda: [e for e in self.events[seen:] if e.type == self.RigEvent.RESET]  # noqa: E731
        self.spin_until(resets, 30.0, 'the RESET event')
        return stamp_s(resets()[0].header.stamp)

    def recover(self) -> None:
        """After a touchdown: reset the rotor and take simulated time from where the simulation stopped."""
        self.t = max(self.t, self.reset())

    def run(self, seconds: float, timeout: float | None = None) -> float:
        """Advance simulated time by ``seconds`` and wait until every consumer has processed it."""
        target = self.t + seconds
        seen = len(self.events)
        # the run stops on the whole step nearest the target: reports up to a step past it are this run's
        self.horizon = round(target, 9) + 2.0 * float(self.params.get('dt', 1e-3))
        self.set(run_until_s=round(target, 9), running=True)
        budget = timeout or 60.0 + 20.0 * seconds
        finished = lambda: any(e.type in (self.RigEvent.RUN_FINISHED, self.RigEvent.TOUCHDOWN)  # noqa: E731
                               for e in self.events[seen:])
        self.spin_until(finished, budget, f'simulated time {target:.3f} s')
        touchdown = next((e for e in self.events[seen:] if e.type == self.RigEvent.TOUCHDOWN), None)
        if touchdown is not None:
            raise Touchdown(touchdown)
        # the simulation stops on the truth sample nearest the target: that is where time now is
        reached = next(e.value for e in self.events[seen:] if e.type == self.RigEvent.RUN_FINISHED)
        self.spin_until(lambda: all(self.progress.get(n, (-1.0, 0))[0] >= reached - 1e-9 for n in self.paced),
                        budget, f'every consumer to reach {reached:.4f} s')
        self.t = reached
        return reached

    def hammer(self, peak_force_n=0.5, duration_s=1e-3, z_body_m=0.0, direction=(1.0, 0.0)) -> float:
        from mb_interfaces.srv import FireHammer
        request = FireHammer.Request(peak_force_n=float(peak_force_n), duration_s=float(duration_s),
                                     z_body_m=float(z_body_m))
        request.direction.x, request.direction.y = (float(v) for v in direction)
        reply = self._request(FireHammer, topics.FIRE_HAMMER, request)
        if not reply.accepted:
            raise CampaignError(f'hammer refused: {reply.message}')
        return stamp_s(reply.start_time)

    def inject(self, target: str, kind: str, magnitude: float = 0.0, start_s: float = 0.0, ramp_s: float = 0.0,
               duration_s: float = 0.0, options: dict | None = None) -> str:
        """A fault on ``target`` (``rotor_sim`` or an instrument) through its ``~/inject_fault``; its description."""
        from mb_interfaces.srv import InjectFault
        options = {k: str(v) for k, v in (options or {}).items()}
        request = InjectFault.Request(kind=kind, magnitude=float(magnitude), start_s=float(start_s),
                                      ramp_s=float(ramp_s), duration_s=float(duration_s), keys=list(options),
                                      values=list(options.values()))
        reply = self._request(InjectFault, f'/{target}/inject_fault', request)
        if not reply.accepted:
            raise CampaignError(f'fault on {target} refused: {reply.message}')
        return reply.message

    def results_between(self, key: str, t_start: float, t_end: float) -> list:
        """Analysis results of ``key`` stamped within [t_start, t_end] (with a sample's tolerance)."""
        return [m for m in self.results[key] if t_start - 1e-4 <= stamp_s(m.header.stamp) <= t_end + 1e-4]

    def wait_for_results(self, key: str, t_start: float, accept=lambda m: True, timeout: float = 10.0) -> list:
        """``results_between(key, t_start, t)`` that ``accept`` takes, once at least one has arrived.

        Called after ``run``: every consumer has reported the data processed, but a result is a message on
        another topic and may arrive after that report.  An analysis node publishes a result (with its status)
        for every record it closes, so none within ``timeout`` means none was made: the list is then empty.
        """
        def found():
            return [m for m in self.results_between(key, t_start, self.t) if accept(m)]
        self.spin_until(found, timeout, f'a {key} result after {t_start:.4f} s', required=False)
        return found()


    # --- one run after another on the same processes (a warm graph) -----------------------------------------------
    def set_atomically(self, node: str, **values) -> None:
        """Set parameters of a node in one request (all or none); a refusal is a CampaignError with the reason."""
        from rcl_interfaces.srv import SetParametersAtomically
        reply = self._request(SetParametersAtomically, f'{node}/set_parameters_atomically',
                              SetParametersAtomically.Request(parameters=_parameter_msgs(values)))
        if not reply.result.successful:
            raise CampaignError(f'{node}: {", ".join(values)} refused: {reply.result.reason}')

    def _trigger(self, service: str) -> str:
        """Call a ``std_srvs/Trigger`` service; its message, or a CampaignFailure when it did not succeed."""
        from std_srvs.srv import Trigger
        reply = self._request(Trigger, service, Trigger.Request())
        if not reply.success:
            raise CampaignFailure(f'{service}: {reply.message}')
        return reply.message

    def close_recording(self) -> None:
        """The run's bag written to its end and closed, the recorder left running (``/recorder/close``)."""
        self._trigger(topics.RECORDER_CLOSE)

    def next_run(self, number: int) -> None:
        """Start run ``number`` on the running graph, as :meth:`start_nodes` starts the first (after :meth:`configure`).

        The recorder opens the run's bag; each analysis node forgets what it held and takes the run's settings; the
        driver forgets the run before's events, progress and results; rotor_sim starts the run (parameter ``run``)
        paused at time 0, with the run's model and settings.
        """
        self.set_atomically(f'/{topics.RECORDER}', output=str(self.recording_dir), config_json=json.dumps(self.config))
        for name in ANALYSES:
            self.clear(f'/{name}')
            if self.analysis_params.get(name):
                self.set_atomically(f'/{name}', **self.analysis_params[name])
        self.dropped_before = {node: dropped for node, (_, dropped) in self.progress.items()}
        self.events.clear()
        self.progress.clear()
        for results in self.results.values():
            results.clear()
        self.horizon = 0.0
        self.set_atomically('/rotor_sim', **self.rotor_sim_values(), run_until_s=0.0, run=number)


class WarmGraph:
    """The default graph of the rig (:meth:`RigSession.start_nodes`) kept up across runs and campaigns.

    The first run starts the processes; each later one starts on them (:meth:`RigSession.next_run`), so a run costs
    its simulated work, not the processes' start and stop. Results and recordings are those of a graph started for
    the run: every node starts the run from the state it starts a process in. A run that fails stops the graph (its
    recording closed, as a cold run's); the next run starts a new one. :meth:`close` stops it.

    Parameters
    ----------
    output_root : Path
        The folder every run folder lies in (the recorder refuses a recording outside it).
    env : dict, optional
        The environment of the processes (their ROS_DOMAIN_ID).
    """

    def __init__(self, output_root: Path, env: dict | None = None):
        self.output_root, self.env = Path(output_root).resolve(), env
        self.session: RigSession | None = None
        self.runs = 0  # runs on the graph that is up

    def run(self, session: RigSession):
        """A context manager: the graph, ready for the run ``session`` describes, started with it or reused.

        ``session`` is a :meth:`CampaignRunner.session`, not started; the run's bag is closed on leaving.
        """
        import contextlib

        @contextlib.contextmanager
        def running():
            graph = self.session
            try:
                if graph is None:
                    graph, session.output_root = session, self.output_root
                    graph.__enter__()
                    self.session, self.runs = graph, 1
                else:
                    graph.stop_requested = session.stop_requested
                    graph.configure(session.run_dir, session.label, session.params, session.node_params,
                                    session.analysis_params, session.config)
                    self.runs += 1
                    graph.next_run(self.runs)
                yield graph
                graph.close_recording()
            except BaseException as error:
                self.close(error)
                raise
        return running()

    def close(self, error: BaseException | None = None) -> None:
        """Stop the graph's processes (the recorder closes an open bag first)."""
        session, self.session = self.session, None
        if session is not None:
            session.__exit__(type(error) if error else None, error, None)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class CampaignRunner:
    """Runs a campaign file through the graph and gathers its points (see the module docstring)."""

    def __init__(self, campaign: dict, run_dir: Path, preset: str, overrides: dict, quick: bool = False,
                 env: dict | None = None, say=print, block_duration_s: float = BLOCK_DURATION_S,
                 pace_window_s: float = PACE_WINDOW_S, on_point=None, stop_requested=None,
                 graph: WarmGraph | None = None):
        self.campaign, self.run_dir, self.preset, self.overrides = campaign, run_dir, preset, overrides
        # the warm graph the runs go on (None: one of the campaign's own, for its runs)
        self.graph = graph
        self.quick, self.env, self.say = quick, env, say
        # on_point(index, total, label, sim_time_s): called as each point starts (the action server's feedback)
        self.on_point = on_point
        # stop_requested(): None, or why to stop; the graph then stops cleanly and the points so far are kept
        self.stop_requested = stop_requested or (lambda: None)
        self.block_duration_s, self.pace_window_s = float(block_duration_s), float(pace_window_s)
        self.procedure = procedure_for(campaign)
        self.points: list[PointResult] = []
        self.sessions: list[dict] = []

    def setting(self, point: dict, name: str, default=None):
        """A point's setting: the point, else the campaign's defaults; ``quick`` values win in quick mode."""
        for source in ((point.get('quick') or {}) if self.quick else {}, point,
                       (self.campaign.get('quick') or {}) if self.quick else {}, self.campaign.get('defaults') or {}):
            if name in source:
                return source[name]
        return default

    def settings_block(self, name: str) -> dict:
        """A campaign-level block of settings (e.g. ``base_vibration``); its ``quick:`` values on top in quick mode."""
        block = dict(self.campaign.get(name) or {})
        if self.quick:
            block.update((self.campaign.get('quick') or {}).get(name) or {})
        return block

    def run(self) -> list[PointResult]:
        """Every run of the campaign and its points; each run on the warm graph unless its procedure has its own.

        A procedure with nodes of its own starts its own graph in the same ROS domain: a warm graph still up there
        (the campaign before's) is stopped first, so that two simulations never share the domain.
        """
        if hasattr(self.procedure, 'start_nodes'):
            if self.graph is not None:
                self.graph.close()
                self.graph = None
            return self._run_all()
        if self.graph is None:
            with WarmGraph(self.run_dir, self.env) as graph:
                self.graph = graph
                try:
                    return self._run_all()
                finally:
                    self.graph = None
        return self._run_all()

    def _graph_for(self, session: RigSession):
        """The context the run goes on: the warm graph, or the session's own graph (a procedure's own nodes)."""
        return session if self.graph is None else self.graph.run(session)

    def _run_all(self) -> list[PointResult]:
        total = sum(len(r['points']) for r in self.campaign['runs'])
        done = 0
        for i, run in enumerate(self.campaign['runs']):
            session = self.session(i)
            preset, params, label = session.config['preset'], session.params, session.label
            self.say(f'run {i + 1}/{len(self.campaign["runs"])}: {label} on {preset} '
                     f'(start {session.node_params["start"]})')
            warm = self.graph is not None and self.graph.session is not None
            try:
                with self._graph_for(session) as session:
                    self.say('  graph up' + (' (warm: the processes of the run before)' if warm else ''))
                    for point in run['points']:
                        done += 1
                        self.say(f'  [{done}/{total}] {point.get("label", point["procedure"])}')
                        if self.on_point is not None:
                            self.on_point(done, total, point.get('label', point['procedure']), session.t)
                        self.points.append(self.run_point(session, point, params, preset, label))
                    session.set(running=False)
                    self.say('  closing the recording' if self.graph is not None else '  stopping the graph')
            finally:  # also when the run is cut short: what it recorded is part of the campaign's results
                self.sessions.append({'label': label, 'preset': preset, 'params': params,
                                      'recordings': session.recordings(), 'dropped_samples': session.dropped_samples})
        return self.points

    def session(self, i: int) -> RigSession:
        """The graph of run ``i`` of the campaign, not started yet (``with`` starts it)."""
        from mb_sim.params import resolve_params
        from mb_sim.simulation import STARTS
        run = self.campaign['runs'][i]
        preset = run.get('preset') or self.preset
        params = resolve_params(preset, {**(run.get('set') or {}), **self.overrides})
        start = run.get('start', self.campaign.get('start', 'rest'))
        if start not in STARTS:
            raise CampaignError(f'start = {start!r}: one of {STARTS}')
        label = run.get('label', f'{i}_{preset}').replace(' ', '_')
        node_params = {'mode': 'fast', 'start': start, 'preset': preset, 'speed_ramp_hz_per_s': 0.0,
                       'block_duration_s': self.block_duration_s, 'pace_window_s': self.pace_window_s}
        config = {'campaign': self.campaign['name'], 'preset': preset, 'run': label, 'params': params,
                  'analysis_params': self.analysis_params(run, params), 'block_duration_s': self.block_duration_s,
                  'versions': package_versions()}
        session = RigSession(self.run_dir, label, params, node_params, self.analysis_params(run, params), config,
                             self.env)
        session.stop_requested = self.stop_requested
        if hasattr(self.procedure, 'start_nodes'):  # a procedure with a graph of its own
            session.start_nodes = types.MethodType(self.procedure.start_nodes, session)
        return session

    def analysis_params(self, run: dict, params: dict) -> dict:
        c = lambda name, default: self.setting(run, name, default)  # noqa: E731
        return {
            # the modal mass of k = m wn^2 and c = 2 zeta m wn: the run's rotor mass, as the dissertation takes it
            'damping_estimator': {'record_s': float(c('record_s', 3.0)), 'mass_kg': float(params['m'])},
            'runout_analyzer': {'settle_s': float(c('analyzer_settle_s', c('settle_s', 2.0))),
                                'record_revolutions': int(c('record_revolutions', 30))},
            'friction_analyzer': {'settle_s': float(c('settle_s', 2.0)), 'plateau_s': float(c('plateau_s', 1.0))},
        }

    def run_point(self, session: RigSession, point: dict, params: dict, preset: str, run_label: str) -> PointResult:
        """One point, driven by its procedure's driver of its kind."""
        drive = self.procedure.POINTS[point['procedure']]
        t0 = session.t
        try:
            return drive(self, session, point, params, preset, run_label)
        except Touchdown as touchdown:
            # a result of the point: say so, restart the rotor and go on with the next point
            self.say(f'    touchdown: {touchdown}; the next point starts from a reset')
            session.recover()
            return PointResult(point.get('label', point['procedure']), point['procedure'],
                               {**(point.get('set') or {}), 'preset': preset, 'run': run_label}, t0,
                               touchdown.details['time_s'], None, touchdown=touchdown.details)


def package_versions() -> dict:
    from importlib import metadata
    out = {}
    for dist in ('mb_rig_common', 'mb_sim', 'mb_sensors', 'mb_analysis', 'mb_recording', 'mb_campaigns',
                 'ros-rclpy', 'numpy', 'scipy', 'numba', 'mcap'):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out
