"""The layers: every package.xml lists what its package imports, and dependencies point one way (interfaces <-
mb_rig_common <- simulation, instruments, analysis, recording <- campaigns, view)."""
import ast
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[2] / 'src'
# an imported top-level module -> the package.xml key that provides it
KEYS = {'numpy': 'python3-numpy', 'scipy': 'python3-scipy', 'numba': 'python3-numba', 'yaml': 'python3-yaml',
        'matplotlib': 'python3-matplotlib', 'mpl_toolkits': 'python3-matplotlib', 'magpylib': 'python3-magpylib-pip',
        'dask': 'python3-dask', 'distributed': 'python3-distributed', 'rich': 'python3-rich', 'mcap': 'python3-mcap',
        'mcap_ros2': 'python3-mcap-ros2-support-pip', 'foxglove': 'python3-foxglove-sdk-pip',
        'pytest': 'python3-pytest', 'nptdms': 'python3-nptdms-pip'}
LAYER = {'mb_interfaces': 0, 'mb_rig_common': 1, 'mb_sim': 2, 'mb_sensors': 2, 'mb_analysis': 2, 'mb_recording': 2,
         'mb_campaigns': 3, 'mb_view': 3}
PACKAGES = ['mb_rig_common', 'mb_sim', 'mb_sensors', 'mb_analysis', 'mb_recording', 'mb_campaigns', 'mb_view']


def imported(package: str) -> set[str]:
    """Top-level modules the package's code imports (absolute imports only, itself and the standard library out)."""
    names = set()
    for path in (SRC / package / package).rglob('*.py'):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names |= {a.name.split('.')[0] for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names.add(node.module.split('.')[0])
    return {n for n in names if n != package and n not in sys.stdlib_module_names}


def declared(package: str) -> set[str]:
    manifest = ET.parse(SRC / package / 'package.xml').getroot()
    return {e.text for e in manifest.iter('exec_depend')}


@pytest.mark.parametrize('package', PACKAGES)
def test_package_xml_lists_what_the_package_imports(package):
    needed = {KEYS.get(name, name) for name in imported(package)}
    assert needed <= declared(package), f'{package}/package.xml lacks {sorted(needed - declared(package))}'


@pytest.mark.parametrize('package', PACKAGES)
def test_dependencies_point_one_way(package):
    rig = {name for name in imported(package) if name in LAYER}
    upward = {name for name in rig if LAYER[name] >= LAYER[package]}
    assert not upward, f'{package} (layer {LAYER[package]}) imports {sorted(upward)} of its layer or above'
