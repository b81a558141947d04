"""Every way a campaign ends stops every process it started: a touchdown is a result (exit 0, the point says so),
SIGTERM / SIGINT / SIGHUP stop the graph cleanly with the points so far in results.json and exit 128 + signal, and
even SIGKILL of the runner leaves no node behind (they end with it) and a readable recording."""
import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from harness import ROOT, next_domain_id

from mb_recording.reader import read_recording


def start_rig(*args) -> subprocess.Popen:
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id()), PYTHONUNBUFFERED='1')
    return subprocess.Popen([str(ROOT / 'rig'), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=env, start_new_session=True)


def wait_for_line(proc: subprocess.Popen, fragment: str, timeout: float = 240.0) -> list[str]:
    """Read the rig's stderr until a line holds ``fragment``; the lines read."""
    lines = []
    deadline = time.monotonic() + timeout
    for line in proc.stderr:
        lines.append(line)
        if fragment in line:
            return lines
        assert time.monotonic() < deadline, f'no line with {fragment!r} within {timeout} s:\n{"".join(lines)}'
    raise AssertionError(f'the rig ended (exit {proc.wait()}) before a line with {fragment!r}:\n{"".join(lines)}')


def run_dir_of(lines) -> Path:
    line = next(s for s in lines if '] campaign ' in s and ' on ' in s)  # "campaign NAME on PRESET: DIR"
    return Path(line.rsplit(': ', 1)[1].strip())


def nodes_of(run_dir: Path) -> list[str]:
    """The processes whose command line names the run folder (each node's parameters file is in it)."""
    out = subprocess.run(['pgrep', '-af', str(run_dir)], capture_output=True, text=True)
    return [line for line in out.stdout.splitlines() if 'pgrep' not in line]


def wait_until_no_node(run_dir: Path, timeout: float = 30.0) -> None:
    deadline = time.monotonic() + timeout
    while nodes_of(run_dir):
        assert time.monotonic() < deadline, f'nodes still running {timeout} s later: {nodes_of(run_dir)}'
        time.sleep(0.2)


@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT, signal.SIGHUP])
def test_a_signal_stops_the_graph_and_keeps_the_points_so_far(tmp_path, signum):
    proc = start_rig('campaign', 'speed-sweep', '--quick', '--out', str(tmp_path))
    lines = wait_for_line(proc, '[2/3]')  # the first point is done, the second under way
    run_dir = run_dir_of(lines)
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 128 + signum, ''.join(lines) + err
    assert f'rig: {signal.Signals(signum).name}: the graph stopped and the recording is closed' in err
    doc = json.loads((run_dir / 'results.json').read_text())
    assert doc['complete'] is False and doc['interrupted'] == signal.Signals(signum).name
    assert doc['points_done'] == 1 and doc['points'][0]['label'] == '3000 rpm'
    assert doc['points'][0]['result']['rro_pkpk_m'] > 0  # the measured point, as the analysis gave it
    recording = read_recording(Path(doc['recording']).parent)
    assert recording.damage.intact, recording.damage.summary()  # closed with its summary: nothing lost
    assert nodes_of(run_dir) == []


def test_sigkill_of_the_runner_leaves_no_node_and_a_readable_recording(tmp_path):
    proc = start_rig('campaign', 'runout', '--out', str(tmp_path))
    lines = wait_for_line(proc, '[1/1]')
    run_dir = run_dir_of(lines)
    assert nodes_of(run_dir)  # the graph is up
    deadline = time.monotonic() + 120
    while sum(f.stat().st_size for f in run_dir.glob('recording_*/*.mcap')) < 200_000:  # blocks are being written
        assert time.monotonic() < deadline and proc.poll() is None, 'the recording does not grow'
        time.sleep(0.2)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    wait_until_no_node(run_dir)  # each node got SIGTERM as its parent died, and shut down as on Ctrl-C
    (bag,) = run_dir.glob('recording_*')
    recording = read_recording(bag)
    assert any(m.topic == '/sensors/laser_displacement' for m in recording)
    assert recording.damage.intact, recording.damage.summary()  # the recorder closed it on its SIGTERM


def test_a_touchdown_is_a_result_of_its_point_and_the_campaign_goes_on(tmp_path):
    """An unbalance that touches down at once: the point reports it (time, plane, radial displacement), the run
    folder has its results.json and report saying so, exit 0."""
    proc = start_rig('campaign', 'runout', '--quick', '--set', 'U=5e-5', '--json', '--out', str(tmp_path))
    out, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err[-3000:]
    doc = json.loads(out)
    (td,) = doc['touchdowns']
    assert td['plane'] in ('upper', 'lower') and td['radial_m'] >= td['clearance_m'] > 0
    assert doc['complete'] is True and doc['results']['runout']['rro_um'] is None
    assert 'touchdown' in doc['results']['runout']['status']
    assert 'touchdown during' in Path(doc['report']).read_text()
