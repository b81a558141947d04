"""Every mb_interfaces type goes from one process to another intact."""
import subprocess
import sys
from pathlib import Path

from interface_samples import as_plain, fill, message_types, msg_dir
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def test_every_type_crosses_processes_intact(ros):
    types = message_types()
    root = msg_dir()  # every definition file: a message, a service's request and response, an action's three
    assert len(types) == (len(list(root.glob('msg/*.msg'))) + 2 * len(list(root.glob('srv/*.srv')))
                          + 3 * len(list(root.glob('action/*.action'))))
    inboxes = {name: ros.subscribe(cls, f'/interfaces/{name}', LATCHED) for name, cls in types}
    proc = subprocess.Popen([sys.executable, str(Path(__file__).with_name('publish_interfaces.py'))], env=ros.env)
    ros.processes.append((proc, Path('/dev/null')))
    ros.spin_until(lambda: all(inboxes.values()), 60, 'one message of every mb_interfaces type')
    for name, cls in types:
        assert as_plain(inboxes[name][0]) == as_plain(fill(cls())), name


def test_every_message_is_documented():
    """Each field of each .msg has a comment in its paragraph: the interface is the rig's public contract."""
    for path in sorted((msg_dir() / 'msg').glob('*.msg')):
        commented = False
        for line in path.read_text().splitlines():
            stripped = line.strip()
            if not stripped:
                commented = False  # a blank line starts a new paragraph
            elif stripped.startswith('#'):
                commented = True
            elif '=' not in stripped:  # a field (constants' names say what they are)
                assert commented, f'{path.name}: field "{stripped}" has no comment in its paragraph'
