"""The ./rig entry point: bad calls are refused with exit 2 and a readable message; ros2-run look-ups work."""
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def rig(*args, timeout=120):
    return subprocess.run([str(ROOT / 'rig'), *args], capture_output=True, text=True, timeout=timeout)


def test_unknown_command_exits_2_naming_it():
    out = rig('frobnicate')
    assert out.returncode == 2
    assert "invalid choice: 'frobnicate'" in out.stderr


def test_no_command_exits_2_with_usage():
    out = rig()
    assert out.returncode == 2
    assert 'usage: rig' in out.stdout + out.stderr


def test_run_unknown_package_exits_2():
    out = rig('run', 'no_such_pkg', 'x')
    assert out.returncode == 2
    assert "package 'no_such_pkg' not found" in out.stderr


def test_run_unknown_executable_lists_the_real_ones():
    out = rig('run', 'mb_sim', 'no_such_exe')
    assert out.returncode == 2
    assert "no executable 'no_such_exe'" in out.stderr and 'rotor_sim' in out.stderr


def test_watching_commands_refuse_bad_input_with_2():
    assert rig('topic').returncode == 2
    assert rig('node', 'info').returncode == 2
    bad_topic = rig('topic', 'hz', '/rig/state/', '--timeout', '1')
    assert bad_topic.returncode == 2 and 'not a valid topic name' in bad_topic.stderr
    bad_port = rig('view', '--port', '70000')
    assert bad_port.returncode == 2 and 'port=70000' in bad_port.stderr


def test_layout_is_installed_with_mb_view():
    from ament_index_python.packages import get_package_share_directory
    assert (Path(get_package_share_directory('mb_view')) / 'layouts' / 'mb_rig.json').is_file()


def test_up_to_date_tree_spends_little_on_set_up():
    out = rig('--help')
    assert out.returncode == 0
    assert '[rig] installing' not in out.stderr and '[rig] building' not in out.stderr


@pytest.mark.parametrize('package', ['mb_interfaces', 'mb_rig_common', 'mb_sim', 'mb_sensors', 'mb_analysis',
                                     'mb_recording', 'mb_campaigns', 'mb_view'])
def test_packages_resolve_in_the_venv(package):
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    prefix = Path(get_package_prefix(package)).resolve()
    assert prefix == (ROOT / '.venv').resolve()
    assert (Path(get_package_share_directory(package)) / 'package.xml').is_file()


def test_analyze_refuses_bad_recordings_with_one_line_and_exit_2(tmp_path):
    """A folder without an .mcap, and a recording whose instrument topic holds a foreign type: exit 2, one line
    naming the file (and the topic and its type), no traceback."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String

    from mb_recording.writer import McapRecordingWriter
    (tmp_path / 'empty').mkdir()
    out = rig('analyze', str(tmp_path / 'empty'))
    assert out.returncode == 2 and 'holds no .mcap file' in out.stderr and 'Traceback' not in out.stderr
    with McapRecordingWriter(tmp_path / 'foreign') as writer:
        writer.add_topic('/sensors/accelerometer', 'std_msgs/msg/String')
        writer.write('/sensors/accelerometer', serialize_message(String(data='not a block')), 1, 1)
    out = rig('analyze', str(tmp_path / 'foreign'))
    assert out.returncode == 2 and 'Traceback' not in out.stderr, out.stderr
    assert "/sensors/accelerometer holds 'std_msgs/msg/String'" in out.stderr


@pytest.mark.parametrize('args,named', [
    (('campaign', 'runout', '--quick', '--set', 'm=-1'), "parameter 'm': value -1"),
    (('campaign', 'runout', '--domain', '999'), '--domain = 999: a ROS domain id from 0 to 232'),
    (('campaign', 'no-such-campaign'), "campaign 'no-such-campaign' not found"),
    (('modal', '--set', 'k=-5'), "parameter 'k': value -5"),
    (('simulate', '--set', 'dt=1e-12'), "parameter 'dt': value 1e-12 is out of range"),
    (('simulate', '--duration', '50000', '--set', 'dt=1e-8'), 'RK4 steps; the limit is 2e+09'),
])
def test_bad_input_exits_2_naming_the_parameter_and_the_value(args, named):
    out = rig(*args)
    assert out.returncode == 2, out.stderr[-2000:]
    assert named in out.stderr and 'Traceback' not in out.stderr


def test_modal_as_a_command_gives_the_linear_model():
    """``./rig modal --json``: the keys of the contract, the modes of mb_sim.linear at the speed asked for."""
    import json

    from mb_sim.linear import critical_speeds, modal
    from mb_sim.params import resolve_params
    out = rig('modal', '--preset', 'wang2005', '--speed-rpm', '3000', '--json')
    assert out.returncode == 0, out.stderr
    doc = json.loads(out.stdout)
    assert doc['speed_rpm'] == 3000
    params = resolve_params('wang2005')
    expected = sorted(m.frequency_hz for m in modal(params, 50.0).modes)
    assert sorted(m['frequency_hz'] for m in doc['modes']) == pytest.approx(expected, rel=1e-9)
    assert {m['whirl'] for m in doc['modes']} <= {'forward', 'backward', 'none'}
    assert doc['critical_speeds_rpm'][0] == pytest.approx(critical_speeds(params)[0] * 60.0, rel=1e-6)


def test_with_json_stdout_holds_what_python_prints_alone():
    """What a library writes on file descriptor 1 natively, and what a child process prints, go to stderr."""
    script = ('import os, subprocess, sys; sys.path.insert(0, "tools"); import rig; rig.stdout_for_python_alone(); '
              'os.write(1, b"native line\\n"); subprocess.run(["echo", "child line"]); print(\'{"a": 1}\')')
    out = subprocess.run([sys.executable, '-c', script], capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout == '{"a": 1}\n'
    assert out.stderr.splitlines() == ['native line', 'child line']


@pytest.mark.skipif(not Path('/dev/shm').is_dir(), reason='Fast DDS keeps its segments in /dev/shm on Linux')
def test_the_shared_memory_of_dead_processes_is_removed_and_a_live_ones_kept():
    """A segment is a file and its lock file ``_el``; a live owner holds the lock (Fast DDS's own convention)."""
    import fcntl
    import secrets
    sys.path.insert(0, str(ROOT / 'tools'))
    import rig
    shm = Path('/dev/shm')
    dead, live = (shm / f'fastrtps_{secrets.token_hex(8)}' for _ in range(2))
    for segment in (dead, live):
        segment.write_bytes(b'\0' * 4096)
        Path(f'{segment}_el').touch()
    try:
        with open(f'{live}_el') as lock:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)  # as the live owner does
            assert rig.clean_shared_memory() >= 1
            assert not dead.exists() and not Path(f'{dead}_el').exists()
            assert live.exists() and Path(f'{live}_el').exists()
    finally:
        for path in (dead, live, Path(f'{dead}_el'), Path(f'{live}_el')):
            path.unlink(missing_ok=True)
