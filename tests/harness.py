"""Integration-test harness for the ROS graph.

Each test gets its own ROS context on its own domain id (so parallel runs never hear each other), nodes started
in-process or as subprocesses through the same ``lib/<pkg>/<exe>`` launchers a user runs, and helpers that wait
for messages with a timeout. Everything is torn down when the test ends, pass or fail.
"""
from __future__ import annotations

import itertools
import os
import random
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from mb_campaigns.graph import executable, launch, stop  # noqa: F401 (executable: for the tests)
from mb_campaigns.pytest_plugin import BlockFollower
from mb_rig_common.domains import DRAWN_DOMAINS

ROOT = Path(__file__).resolve().parent.parent

# Fast DDS maps domain d to UDP ports 7400 + 250 d (+ offsets); the ids whose ports stay clear of Linux's ephemeral
# range (where any client socket may already hold a discovery port) are mb_rig_common.domains.DRAWN_DOMAINS. Each
# test run walks them in its own random order, so two runs on one machine rarely share a domain at one moment.
_domains = itertools.cycle(random.Random(os.getpid() ^ time.time_ns()).sample(DRAWN_DOMAINS, len(DRAWN_DOMAINS)))


def next_domain_id() -> int:
    return next(_domains)


MIN_WAIT_S = 120.0
RELIABLE_DEEP = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST)


class RosHarness:
    """One test's ROS world: a context on a private domain, a node in it, and the processes it started."""

    def __init__(self, domain_id: int):
        self.domain_id = domain_id
        self.env = dict(os.environ, ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                        PYTHONUNBUFFERED='1')
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(f'test_harness_{domain_id}', context=self.context)
        self.name = self.node.get_fully_qualified_name()
        self._blocks = None
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.processes: list[tuple[subprocess.Popen, Path]] = []
        self._logdir = Path(tempfile.mkdtemp(prefix='mb_rig_test_'))

    # --- processes -------------------------------------------------------------------------------------------
    def start(self, package: str, name: str, *args: str, params: dict | None = None, params_file=None,
              node_name: str | None = None) -> subprocess.Popen:
        """Start ``ros2 run package name`` as a subprocess: a parameters file, then -p NAME:=VALUE for each param."""
        log = self._logdir / f'{package}_{name}_{len(self.processes)}.log'
        proc = launch(package, name, *args, params=params, params_file=params_file, node_name=node_name,
                      env=self.env, log_path=log)
        self.processes.append((proc, log))
        return proc

    def log_of(self, proc: subprocess.Popen) -> str:
        for p, log in self.processes:
            if p is proc:
                return log.read_text(errors='replace')
        raise KeyError(proc)

    def stop(self, proc: subprocess.Popen, timeout: float = 10.0) -> int:
        """SIGINT, as Ctrl-C would; SIGKILL if it does not end in time. Returns the exit status."""
        return stop(proc, timeout)

    # --- waiting ---------------------------------------------------------------------------------------------
    def spin_until(self, predicate, timeout: float, what: str = 'condition') -> None:
        """Spin the harness node until predicate() is true; fail with a message naming what was awaited.

        A wait ends at its event; the timeout only bounds a failure, and is at least ``MIN_WAIT_S`` (on a loaded
        2-core machine a graph's start-up can take a minute).
        """
        timeout = max(timeout, MIN_WAIT_S)
        deadline = time.monotonic() + timeout
        while not predicate():
            for proc, log in self.processes:
                if proc.poll() is not None and proc.returncode not in (0, -signal.SIGINT):
                    raise AssertionError(f'a process ended with {proc.returncode} while waiting for {what}:\n'
                                         f'{log.read_text(errors="replace")[-3000:]}')
            if time.monotonic() > deadline:
                raise TimeoutError(f'timed out after {timeout} s waiting for {what}\n' + self.log_tails())
            self.executor.spin_once(timeout_sec=0.05)

    def log_tails(self, chars: int = 1500) -> str:
        """The end of every started process's log, for a failure's message."""
        return '\n'.join(f'--- {log.name} (exit {proc.poll()}):\n{log.read_text(errors="replace")[-chars:]}'
                         for proc, log in self.processes)

    def subscribe(self, msg_type, topic: str, qos: QoSProfile = RELIABLE_DEEP) -> list:
        """Subscribe and return the list the messages arrive in."""
        received: list = []
        self.node.create_subscription(msg_type, topic, received.append, qos)
        return received

    def subscribe_blocks(self, topic: str) -> list:
        """Subscribe to SampleBlocks and report progress on /rig/progress, so a fast-mode simulation paced with
        this harness (``self.name``) never outruns the test."""
        if self._blocks is None:
            self._blocks = BlockFollower(self.node)
        return self._blocks.follow(topic)

    def collect(self, msg_type, topic: str, count: int, timeout: float, qos: QoSProfile = RELIABLE_DEEP) -> list:
        """Wait for ``count`` messages on ``topic`` (fails on timeout) and return them."""
        received = self.subscribe(msg_type, topic, qos)
        self.spin_until(lambda: len(received) >= count, timeout, f'{count} messages on {topic}')
        return received

    def wait_for_service(self, client, timeout: float) -> None:
        self.spin_until(client.service_is_ready, timeout, f'service {client.srv_name}')

    def call(self, client, request, timeout: float = 10.0):
        self.wait_for_service(client, timeout)
        future = client.call_async(request)
        self.spin_until(future.done, timeout, f'a reply from {client.srv_name}')
        return future.result()

    def close(self) -> None:
        for proc, _ in self.processes:
            try:
                self.stop(proc, timeout=5.0)
            except ProcessLookupError:
                pass
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()
