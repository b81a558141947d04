"""Start-up figures of the rig, each beside the start of one Python process measured in the same run.

- ``process_start_s``: wall time of one fresh Python process of the rig's environment that imports rclpy, numpy,
  scipy (``optimize``, ``signal``), matplotlib (``pyplot``) and the rig's packages: what one process of the graph
  loads at most (median of three). The yardstick of the figures below, which are its multiples.
- ``graph_start_s``: a campaign's graph (the runout campaign's, started as the runner starts it: instruments,
  analyses, recorder and rotor_sim, each its own process) from the launch of its processes to the first block an
  analysis node has processed (its first ``/rig/progress`` report with ``blocks_processed > 0``); target
  <= 3 x ``process_start_s``. Its ``timeline`` says where the time goes: rclpy in the driver, the processes
  launched, each node discovered, the graph up (the recorder subscribed to every topic), the run started, each
  process's own start (from its launch to its first log line, the end of its node's constructor).
- ``campaign_first_s``, ``campaign_second_s``: two consecutive ``./rig campaign runout --quick`` (set-up done),
  whether the first after set-up is no slower than the second (numba's cache and the files warm).
- ``demo_wall_s``: ``./rig demo`` (set-up done), about two minutes; target <= 15 x ``process_start_s``.
"""
from __future__ import annotations

import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.ros_bench import ANALYSES, _figure, _log

ROOT = Path(__file__).resolve().parent.parent
RIG = ROOT / 'rig'
IMPORTS = ('import rclpy, numpy, scipy.optimize, scipy.signal, matplotlib; matplotlib.use("Agg"); '
           'import matplotlib.pyplot; '
           'import mb_rig_common, mb_sim, mb_sensors, mb_analysis, mb_recording, mb_campaigns')
GRAPH_TARGET, DEMO_TARGET = 3.0, 15.0


_process_start: list[float] = []


def process_start_s(repeats: int = 3) -> float:
    """Median wall time of ``repeats`` fresh processes importing :data:`IMPORTS` [s] (measured once per bench)."""
    if not _process_start:
        for _ in range(repeats):
            wall = time.perf_counter()
            subprocess.run([sys.executable, '-c', IMPORTS], check=True, cwd=ROOT)
            _process_start.append(time.perf_counter() - wall)
    return statistics.median(_process_start)


def process_figure() -> dict:
    """``process_start_s``."""
    value = process_start_s()
    return _figure('process_start_s', value, 's', note=f'median of {len(_process_start)} fresh processes: '
                   f'python -c {IMPORTS!r}', runs_s=[round(v, 3) for v in _process_start])


def _first_log_time(path: Path) -> float | None:
    """The time stamp of the first line of a node's log (ROS's ``[LEVEL] [epoch seconds] [node]: ...``)."""
    match = re.search(r'^\[\w+\] \[(\d+\.\d+)\]', path.read_text(errors='replace'), re.M) if path.exists() else None
    return float(match.group(1)) if match else None


def graph_timeline(timeout_s: float = 120.0) -> dict:
    """Start the runout campaign's graph as the runner does, run it to the first analysed block, stop it.

    Returns the times [s] from the launch of the processes (``launch`` on the steady clock): ``rclpy`` (the
    driver's context and node, before the launch), ``launched``, ``seen/<node>``, ``graph_up``,
    ``run_started``, ``first_block/<analysis node>``, ``own_start/<process>`` and ``stopped``.
    """
    from mb_campaigns.runner import CampaignRunner, RigSession, load_campaign
    from mb_rig_common.domains import free_domain

    marks: dict[str, float] = {}
    t0 = [0.0]

    def mark(name):
        marks.setdefault(name, time.monotonic() - t0[0])

    class TimedSession(RigSession):
        def _open(self):
            opened = time.monotonic()
            super()._open()
            marks['rclpy_s'] = time.monotonic() - opened
            t0[0] = time.monotonic()
            self.launch_epoch = time.time()

        def _on_progress(self, msg):
            super()._on_progress(msg)
            name = msg.node.lstrip('/')
            if name in ANALYSES and msg.blocks_processed > 0:
                mark(f'first_block/{name}')

        def wait_for_graph(self, consumers, timeout=90.0):
            mark('launched')
            wanted = set(consumers) | {'rotor_sim'}

            def everyone():
                names = set(self.node.get_node_names())
                for name in wanted & names:
                    mark(f'seen/{name}')
                return wanted <= names
            self.spin_until(everyone, timeout, f'nodes {sorted(wanted)}')
            super().wait_for_graph(consumers, timeout)
            mark('graph_up')

    env = {**os.environ, 'ROS_DOMAIN_ID': str(free_domain()), 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}
    with tempfile.TemporaryDirectory(prefix='mb_rig_bench_graph_') as folder:
        runner = CampaignRunner(load_campaign('runout'), Path(folder), 'wang2005', {}, quick=True, env=env,
                                say=lambda text: None)
        session = runner.session(0)
        session.__class__ = TimedSession
        with session:
            session.set(run_until_s=0.5, running=True)
            started = lambda: any(e.type == session.RigEvent.RUN_STARTED for e in session.events)  # noqa: E731
            session.spin_until(started, timeout_s, 'the RUN_STARTED event')
            mark('run_started')
            analysed = lambda: any(k.startswith('first_block/') for k in marks)  # noqa: E731
            session.spin_until(analysed, timeout_s, 'the first block processed by an analysis node')
            mark('first_block')
        mark('stopped')
        for label, _ in session.processes:
            own = _first_log_time(session.log_path(label))
            if own is not None:
                marks[f'own_start/{label}'] = own - session.launch_epoch
    return {k: round(v, 3) for k, v in marks.items()}


def graph_figure() -> dict:
    """``graph_start_s`` beside ``process_start_s``, with its timeline."""
    base = process_start_s()
    _log('graph_start: the runout campaign\'s graph up to its first analysed block')
    timeline = graph_timeline()
    value = timeline['first_block']
    return _figure('graph_start_s', value, 's', 'process_start_s', base, target=f'ratio <= {GRAPH_TARGET:g}',
                   met=value <= GRAPH_TARGET * base, timeline=timeline,
                   note='the runout campaign\'s graph (instruments, analyses, recorder, rotor_sim processes) from '
                        'their launch to the first block processed by an analysis node')


def campaign_figures(campaign: str = 'runout') -> list[dict]:
    """Two consecutive ``./rig campaign CAMPAIGN --quick``.

    The first beside ``process_start_s``, the second beside the first.
    """
    base = process_start_s()
    walls = []
    for i in range(2):
        _log(f'campaign {i + 1}/2: ./rig campaign {campaign} --quick')
        walls.append(_rig_wall(['campaign', campaign, '--quick']))
    return [_figure('campaign_first_s', walls[0], 's', 'process_start_s', base,
                    note=f'./rig campaign {campaign} --quick, the first of two in a row'),
            _figure('campaign_second_s', walls[1], 's', 'campaign_first_s', walls[0],
                    target='ratio >= 0.9 (the first no slower than the second)', met=walls[1] >= 0.9 * walls[0],
                    note=f'./rig campaign {campaign} --quick, the second of two in a row')]


def _rig_wall(args: list[str]) -> float:
    """Wall time of ``./rig ARGS --out TMP --json`` (the command must succeed) [s]."""
    with tempfile.TemporaryDirectory(prefix='mb_rig_bench_run_') as folder:
        wall = time.perf_counter()
        done = subprocess.run([str(RIG), *args, '--out', folder, '--json'], cwd=ROOT, capture_output=True, text=True)
        wall = time.perf_counter() - wall
    if done.returncode != 0:
        raise RuntimeError(f'./rig {" ".join(args)} exited {done.returncode}: {done.stderr[-1500:]}')
    json.loads(done.stdout)  # one JSON document: the run went through
    return wall


def demo_figure() -> dict:
    """``demo_wall_s``: ``./rig demo`` with set-up done, beside ``process_start_s``."""
    base = process_start_s()
    _log('demo: ./rig demo (about two minutes)')
    value = _rig_wall(['demo'])
    return _figure('demo_wall_s', value, 's', 'process_start_s', base, target=f'ratio <= {DEMO_TARGET:g}',
                   met=value <= DEMO_TARGET * base, note='./rig demo --out TMP --json, set-up done')
