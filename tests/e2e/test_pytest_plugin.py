"""The ``rig`` pytest fixture as a user has it: a test file in a folder of its own, outside the rig's tests (no
conftest), run by ``python -m pytest``, so the installed ``pytest11`` entry point is what gives the fixture."""
import os
import subprocess
import sys
import textwrap

CLI_EXAMPLE = '''
from mb_interfaces.msg import RigEvent


def test_my_node_sees_the_1x(rig):
    rig.start(preset="wang2005", overrides={"U": 2e-6}, start="steady")
    rig.run(1.0)
    laser = rig.collect("/sensors/laser_displacement")
    assert laser["x"].size == 10000
    assert laser["t"][1] - laser["t"][0] == 1e-4
    events = rig.messages("/rig/events")
    assert RigEvent.RUN_STARTED in [e.type for e in events]
    print("PIDS", *[proc.pid for _, proc in rig.session.processes])
'''

FAILING = '''
def test_a_failing_assert(rig):
    rig.start(preset="wang2005", start="steady")
    rig.run(0.2)
    print("PIDS", *[proc.pid for _, proc in rig.session.processes])
    assert rig.collect("/sensors/laser_displacement")["x"].size == 1
'''

OWN_NODE = '''
from mb_interfaces.msg import RunoutHarmonics


def test_my_runout_analyzer(rig):
    rig.start(preset="wang2005", start="steady")
    rig.launch("mb_analysis", "runout_analyzer",
               params={"use_sim_time": True, "settle_s": 0.2, "record_revolutions": 10})
    rig.run(1.0)
    results = rig.wait_for("/analysis/runout", 1)
    assert results[0].status == RunoutHarmonics.OK, results[0].status_text
    assert abs(results[0].speed_hz - 60.5) < 0.5
    # later records may have come in meanwhile: what wait_for returned is where the messages begin
    assert rig.messages("/analysis/runout")[:len(results)] == results
'''

BAD_OVERRIDE = '''
def test_bad_override(rig):
    rig.start(preset="wang2005", overrides={"m": -1.0})
'''


def user_pytest(tmp_path, source: str, name: str = 'test_user.py') -> subprocess.CompletedProcess:
    """Run ``source`` as a user's test file in ``tmp_path`` with pytest, no conftest, no rig tests around."""
    folder = tmp_path / 'user_project'
    folder.mkdir(exist_ok=True)
    (folder / name).write_text(textwrap.dedent(source))
    env = {k: v for k, v in os.environ.items() if k != 'PYTEST_ADDOPTS'}
    return subprocess.run([sys.executable, '-m', 'pytest', '-q', '-s', '-p', 'no:cacheprovider', '--rootdir',
                           str(folder), str(folder / name)], cwd=folder, env=env, capture_output=True, text=True,
                          timeout=280)


def pids(output: str) -> list[int]:
    line = next(line for line in output.splitlines() if line.startswith('PIDS'))
    return [int(p) for p in line.split()[1:]]


def assert_all_ended(process_ids) -> None:
    for pid in process_ids:
        assert not os.path.exists(f'/proc/{pid}') or open(f'/proc/{pid}/stat').read().split()[2] == 'Z', pid


def test_the_cli_example_passes_and_leaves_no_process(tmp_path):
    out = user_pytest(tmp_path, CLI_EXAMPLE)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-2000:]
    assert '1 passed' in out.stdout
    started = pids(out.stdout)
    assert len(started) == 2  # instruments and rotor_sim
    assert_all_ended(started)


def test_a_failing_user_assert_quotes_the_node_logs(tmp_path):
    out = user_pytest(tmp_path, FAILING)
    assert out.returncode == 1, out.stdout[-4000:]
    assert 'rig node logs' in out.stdout
    assert '--- rotor_sim (exit None) ---' in out.stdout and '--- instruments (exit None) ---' in out.stdout
    assert_all_ended(pids(out.stdout))


def test_a_node_of_ones_own_is_heard_through_messages(tmp_path):
    out = user_pytest(tmp_path, OWN_NODE)
    assert out.returncode == 0, out.stdout[-6000:] + out.stderr[-2000:]


def test_a_bad_override_is_an_error_naming_the_parameter(tmp_path):
    out = user_pytest(tmp_path, BAD_OVERRIDE)
    assert out.returncode == 1
    assert 'RigError' in out.stdout and "'m'" in out.stdout, out.stdout[-3000:]
