"""The ./rig entry point: bad calls are refused with exit 2 and a readable message; ros2-run look-ups work."""
import subprocess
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


def test_up_to_date_tree_spends_little_on_set_up():
    out = rig('--help')
    assert out.returncode == 0
    assert '[rig] installing' not in out.stderr and '[rig] building' not in out.stderr


@pytest.mark.parametrize('package', ['mb_interfaces', 'mb_rig_common', 'mb_sim', 'mb_sensors', 'mb_analysis',
                                     'mb_recording', 'mb_campaigns'])
def test_packages_resolve_in_the_venv(package):
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    prefix = Path(get_package_prefix(package)).resolve()
    assert prefix == (ROOT / '.venv').resolve()
    assert (Path(get_package_share_directory(package)) / 'package.xml').is_file()
