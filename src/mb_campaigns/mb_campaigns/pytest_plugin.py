"""The rig as a pytest plugin: the ``rig`` fixture, to test a node of one's own against the virtual rig.

Installed with mb_campaigns (a ``pytest11`` entry point), so a user's ``pytest`` finds the fixture without an
import::

    def test_my_node_sees_the_1x(rig):
        rig.start(preset="wang2005", overrides={"U": 2e-6}, start="steady")
        rig.launch("my_pkg", "my_node")
        rig.run(1.0)
        laser = rig.collect("/sensors/laser_displacement")
        assert laser["x"].size == 10000
        events = rig.messages("/rig/events")

Each fixture runs its graph on a free ROS domain of its own (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``), through
the same launchers ``ros2 run`` uses, driven by a :class:`~mb_campaigns.runner.RigSession`: ``run(seconds)``
advances simulated time and returns when every consumer has processed it. What the graph publishes is collected
from :meth:`Rig.start` on: the instruments' SampleBlocks (the fixture is one of the nodes the simulation paces
with in fast mode, so it is never outrun), the events, the analysis results and every other topic as it appears.
Teardown stops every process the fixture started, whatever the test's outcome; a failed test's report quotes the
tail of each node's log.
"""
from __future__ import annotations

import re
import time
from pathlib import Path

import pytest

from mb_campaigns.runner import ANALYSES, BLOCK_DURATION_S, INSTRUMENTS, PACE_WINDOW_S, CampaignError, RigSession

NODE_GROUPS = {'rotor_sim': (), 'instruments': INSTRUMENTS, 'analyses': ANALYSES, 'recorder': ('recorder',)}
DEFAULT_NODES = ('rotor_sim', 'instruments')
MODES = ('fast', 'realtime')
# not followed unless asked for: the exact simulation output (1.5 MB per simulated second), the clock, the
# progress reports of the lock-step and the ROS graph's own topics
DEFAULT_EXCLUDE = r'^/(rig/truth|clock|rig/progress|rosout|parameter_events)$'
LOG_TAIL_CHARS = 3000


class RigError(CampaignError):
    """A bad setting of the fixture (preset, override, node set, mode) or a misuse; the message names it."""


class SampleGap(RigError):
    """The SampleBlocks of a topic skip samples: ``first_index`` jumps."""


class BlockFollower:
    """SampleBlock subscriptions of a node whose progress it reports on ``/rig/progress``.

    The progress is the end (in simulated time) of the slowest followed topic's last block, so a fast-mode
    simulation that paces with this node never outruns it.

    Parameters
    ----------
    node : rclpy.node.Node
        The node that subscribes and reports.
    """

    def __init__(self, node):
        self.node = node
        self._reporter = None
        self._ends: dict[str, int] = {}
        self._blocks = 0

    def follow(self, topic: str) -> list:
        """Subscribe to SampleBlocks on ``topic``; returns the list they arrive in."""
        from mb_interfaces.msg import SampleBlock

        from mb_rig_common.progress import ProgressReporter
        from mb_rig_common.qos import BLOCK_QOS
        from mb_rig_common.stamps import block_end_ns
        if self._reporter is None:
            self._reporter = ProgressReporter(self.node)
        received: list = []
        self._ends[topic] = 0

        def on_block(msg):
            received.append(msg)
            self._blocks += 1
            self._ends[topic] = block_end_ns(msg)
            self._reporter.update(min(self._ends.values()), self._blocks, 0)
        self._reporter.watch(self.node.create_subscription(SampleBlock, topic, on_block, BLOCK_QOS))
        return received


def samples(blocks: list, topic: str = 'the topic') -> dict:
    """The samples of consecutive SampleBlocks by channel name, in SI units, with their times.

    Parameters
    ----------
    blocks : list of mb_interfaces.msg.SampleBlock
        In the order received, all of one instrument.
    topic : str
        Named in the error.

    Returns
    -------
    dict of str to numpy.ndarray
        ``"t"``: simulated time of each sample [s], the block's stamp plus its index in the block over the sample
        rate; then one array per channel, under its name, in the unit the block gives for it.

    Raises
    ------
    SampleGap
        When a block's ``first_index`` is not the previous one's plus its sample count.
    """
    import numpy as np

    from mb_rig_common.stamps import stamp_s
    if not blocks:
        return {'t': np.zeros(0)}
    for a, b in zip(blocks, blocks[1:]):
        if b.first_index != a.first_index + a.samples_per_channel:
            raise SampleGap(f'{topic}: samples {a.first_index + a.samples_per_channel} to {b.first_index - 1} '
                            f'are missing (block at {stamp_s(b.header.stamp):.6f} s)')
    names = list(blocks[0].channel_names)
    data = [np.frombuffer(b.data, dtype=np.float64).reshape(len(names), b.samples_per_channel) for b in blocks]
    out = {'t': np.concatenate([stamp_s(b.header.stamp) + np.arange(b.samples_per_channel) / b.sample_rate_hz
                                for b in blocks])}
    for c, name in enumerate(names):
        out[name] = np.concatenate([d[c] for d in data])
    return out


class _UserSession(RigSession):
    """A :class:`RigSession` of the chosen node groups, whose driver node follows and paces the sensor topics."""

    def __init__(self, run_dir: Path, params: dict, node_params: dict, groups, analysis_params: dict, env: dict,
                 exclude: str):
        super().__init__(run_dir, 'rig', params, node_params, analysis_params,
                         {'preset': node_params['preset'], 'params': params}, env)
        self.groups = tuple(groups)
        self.exclude = re.compile(exclude)
        self.followed: dict[str, list] = {}
        self._last_look = 0.0
        self.closed = False

    def _open(self) -> None:
        from mb_rig_common import topics
        super()._open()
        self.followed[topics.EVENTS] = self.events
        for key, topic in topics.RESULTS.items():
            self.followed[topic] = self.results[key]
        self.follower = BlockFollower(self.node)
        self.sample_topics = [topics.sensor(n) for n in INSTRUMENTS] if 'instruments' in self.groups else []
        for topic in self.sample_topics:
            self.followed[topic] = self.follower.follow(topic)

    def start_nodes(self) -> None:
        if 'instruments' in self.groups:
            self.start('mb_sensors', 'instruments', params={'use_sim_time': True})
        if 'analyses' in self.groups:
            self.start_analysis_nodes(self.analysis_params)
        if 'recorder' in self.groups:
            self.start_recorder()
        consumers = tuple(n for g in self.groups for n in NODE_GROUPS[g])
        self.start_rotor_sim(consumers, also_paced=[self.node.get_fully_qualified_name()] if self.sample_topics
                             else [])
        self.wait_for_graph(consumers)

    def __exit__(self, *exc):
        if not self.closed:  # once: a start that failed has closed the session already
            self.closed = True
            super().__exit__(*exc)

    def discover(self) -> None:
        """Follow every topic on the graph not followed yet (and not excluded), with its publishers' QoS."""
        from mb_recording.ros_support import matching_qos, message_class
        self._last_look = time.monotonic()
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self.followed or self.exclude.search(topic) or len(types) != 1:
                continue
            publishers = self.node.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            qos = matching_qos(publishers, 1000)
            qos.depth = 1000  # a test reads every message it was sent, of a best-effort topic too
            received: list = []
            self.node.create_subscription(message_class(types[0]), topic, received.append, qos)
            self.followed[topic] = received

    def spin_until(self, predicate, timeout: float, what: str, may_have_ended=(), required: bool = True) -> bool:
        """:meth:`GraphDriver.spin_until`, following the topics that appear meanwhile (a look every 0.2 s)."""
        def done():
            if time.monotonic() - self._last_look > 0.2:
                self.discover()
            return predicate()
        return super().spin_until(done, timeout, what, may_have_ended, required)

    def run(self, seconds: float, timeout: float | None = None) -> float:
        """:meth:`RigSession.run`, then until this node has the blocks the instruments made of that time."""
        reached = super().run(seconds, timeout)
        from mb_rig_common.stamps import block_end_ns
        target_ns = round(reached * 1e9)

        def caught_up():
            return all(blocks and block_end_ns(blocks[-1]) >= target_ns - round(1e9 / blocks[-1].sample_rate_hz)
                       for blocks in (self.followed[t] for t in self.sample_topics))
        self.spin_until(caught_up, timeout or 60.0, f'the instruments\' blocks up to {reached:.4f} s')
        return reached


class Rig:
    """The ``rig`` fixture: one graph of the rig on a private ROS domain, driven and listened to by the test.

    Parameters
    ----------
    workdir : pathlib.Path
        Where the parameter files, logs and recordings go.
    domain : int
        The ROS domain of the graph.
    """

    def __init__(self, workdir: Path, domain: int):
        import os
        self.workdir, self.domain = Path(workdir), int(domain)
        self.env = dict(os.environ, ROS_DOMAIN_ID=str(self.domain), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                        PYTHONUNBUFFERED='1')
        self.session: _UserSession | None = None
        self._launched = 0

    # --- the graph --------------------------------------------------------------------------------------------
    def start(self, preset: str = 'wang2005', overrides: dict | None = None, start: str = 'rest',
              nodes=DEFAULT_NODES, mode: str = 'fast', analysis_params: dict | None = None,
              exclude: str = DEFAULT_EXCLUDE, block_duration_s: float = BLOCK_DURATION_S,
              pace_window_s: float = PACE_WINDOW_S) -> Rig:
        """Start rotor_sim (paused at simulated time 0) and the chosen nodes; collection starts here.

        Parameters
        ----------
        preset : str
            A preset name of mb_sim (``wang2005``, ...) or the path of a preset file.
        overrides : dict, optional
            Model parameters by their MODEL.md names, e.g. ``{"U": 2e-6}``.
        start : str
            The rotor's initial state: ``rest``, ``spinning`` or ``steady``.
        nodes : sequence of str
            ``rotor_sim`` and any of ``instruments``, ``analyses`` (damping_estimator, runout_analyzer,
            friction_analyzer in one process) and ``recorder``.
        mode : str
            ``fast`` (as fast as the slowest consumer takes it) or ``realtime``.
        analysis_params : dict, optional
            Parameters of the analysis nodes by node name, e.g. ``{"runout_analyzer": {"settle_s": 0.5}}``.
        exclude : str
            A regular expression of topics not to collect.
        block_duration_s, pace_window_s : float
            rotor_sim's block length and, in fast mode, how far it may run ahead of the slowest consumer [s].

        Returns
        -------
        Rig
            This fixture.

        Raises
        ------
        RigError
            A second start, an unknown node group, mode or start, or a preset or override mb_sim refuses (the
            message names the parameter).
        """
        from mb_sim.params import ParameterError, resolve_params
        from mb_sim.simulation import STARTS
        if self.session is not None:
            raise RigError('rig.start: the rig is already started (one graph per test)')
        groups = tuple(nodes)
        unknown = [g for g in groups if g not in NODE_GROUPS]
        if unknown or 'rotor_sim' not in groups:
            raise RigError(f'rig.start: nodes = {groups!r}: rotor_sim and any of {tuple(NODE_GROUPS)[1:]}')
        if mode not in MODES:
            raise RigError(f'rig.start: mode = {mode!r}: one of {MODES}')
        if start not in STARTS:
            raise RigError(f'rig.start: start = {start!r}: one of {STARTS}')
        try:
            params = resolve_params(preset, overrides)
        except (ParameterError, FileNotFoundError) as error:
            raise RigError(f'rig.start: {error}') from None
        node_params = {'mode': mode, 'start': start, 'preset': str(preset),
                       'block_duration_s': float(block_duration_s), 'pace_window_s': float(pace_window_s)}
        self.session = _UserSession(self.workdir, params, node_params, groups, analysis_params or {}, self.env,
                                    exclude)
        self.session.__enter__()
        return self

    def launch(self, package: str, executable: str, *args: str, params: dict | None = None, params_file=None,
               node_name: str | None = None):
        """Start ``ros2 run package executable args --ros-args ...`` on the rig's domain.

        Parameters
        ----------
        package, executable : str
            As ``ros2 run`` takes them: the launcher ``lib/<package>/<executable>`` of the ament prefix.
        *args : str
            Arguments before ``--ros-args``.
        params : dict, optional
            ``-p NAME:=VALUE`` for each item.
        params_file : path, optional
            A ROS parameters file.
        node_name : str, optional
            Renames the node (``-r __node:=NAME``).

        Returns
        -------
        subprocess.Popen
            The process; the fixture stops it at teardown.
        """
        session = self._started('launch')
        self._launched += 1
        return session.start(package, executable, *args, label=f'{package}_{executable}_{self._launched}',
                             params=params, params_file=params_file, node_name=node_name)

    def run(self, seconds: float, timeout: float | None = None) -> float:
        """Advance simulated time by ``seconds``; returns the simulated time reached.

        It returns once every consumer has processed that time and the fixture has every instrument block of it.

        Raises
        ------
        mb_campaigns.runner.Touchdown
            When the rotor touched down meanwhile.
        mb_campaigns.runner.CampaignFailure
            When a node ended or the time was not reached within ``timeout`` (default 60 s + 20 s per simulated
            second).
        """
        return self._started('run').run(seconds, timeout)

    def set(self, node: str = '/rotor_sim', **values) -> None:
        """Set parameters of a node of the graph (``rig.set(speed_hz=40.0)``); a refusal raises naming it."""
        self._started('set').set(node, **values)

    @property
    def time(self) -> float:
        """The simulated time the last :meth:`run` reached [s]."""
        return self.session.t if self.session is not None else 0.0

    # --- what the graph published -----------------------------------------------------------------------------
    def messages(self, topic: str) -> list:
        """The messages received on ``topic`` since :meth:`start`, in order.

        A topic that appears later (a launched node's output) is followed from when it appears on the graph.

        Raises
        ------
        RigError
            When nothing publishes on ``topic`` (or it is excluded).
        """
        session = self._started('messages')
        session.executor.spin_once(timeout_sec=0.0)
        session.discover()
        if topic not in session.followed:
            raise RigError(f'rig.messages: no messages on {topic}: it is '
                           + ('excluded' if session.exclude.search(topic) else 'not on the graph') +
                           f'; followed: {", ".join(sorted(session.followed))}')
        return list(session.followed[topic])

    def wait_for(self, topic: str, count: int = 1, timeout: float = 60.0) -> list:
        """The messages on ``topic`` once there are at least ``count`` (a CampaignFailure after ``timeout`` s)."""
        session = self._started('wait_for')
        session.spin_until(lambda: len(session.followed.get(topic, ())) >= count, timeout,
                           f'{count} messages on {topic}')
        return list(session.followed[topic])

    def collect(self, topic: str) -> dict:
        """The samples received on a SampleBlock topic since :meth:`start`: ``{"t": ..., channel: ...}``.

        See :func:`samples`: the times in s, every channel by its name in SI units; a gap is a
        :class:`SampleGap` (never filled).
        """
        return samples(self.messages(topic), topic)

    # --- the end ----------------------------------------------------------------------------------------------
    def log_tails(self, chars: int = LOG_TAIL_CHARS) -> str:
        """The end of each started process's log, under its name."""
        if self.session is None:
            return ''
        return '\n'.join(f'--- {name} (exit {proc.poll()}) ---\n{self.session.log_tail(name, chars)}'
                         for name, proc in self.session.processes)

    def close(self) -> None:
        """Stop every process the fixture started and leave the domain."""
        if self.session is not None:
            self.session.__exit__(None, None, None)

    def _started(self, what: str) -> _UserSession:
        if self.session is None:
            raise RigError(f'rig.{what}: call rig.start(...) first')
        return self.session


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A failed test of the ``rig`` fixture: its report quotes the tail of each node's log."""
    outcome = yield
    report = outcome.get_result()
    rig = getattr(item, 'funcargs', {}).get('rig')
    if report.failed and isinstance(rig, Rig) and rig.session is not None:
        report.sections.append(('rig node logs', rig.log_tails()))


@pytest.fixture
def rig(tmp_path, monkeypatch):
    """A virtual rig on a private ROS domain; start it with ``rig.start(...)``; stopped at teardown.

    Its parameter files, node logs and recordings are under ``tmp_path / "rig"``. Without an
    ``AMENT_PREFIX_PATH`` (a plain venv, not sourced), the launchers are looked up in this Python's prefix, where
    the ROS wheels and the rig lay the ament index.
    """
    import os
    import sys

    from mb_rig_common.domains import free_domain
    if not os.environ.get('AMENT_PREFIX_PATH'):
        monkeypatch.setenv('AMENT_PREFIX_PATH', sys.prefix)
    fixture = Rig(tmp_path / 'rig', free_domain())
    try:
        yield fixture
    finally:
        fixture.close()
