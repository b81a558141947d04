"""Every installed node executable under lib/<pkg>/ starts (its node appears on the graph) and stops cleanly on
SIGINT, through the same launcher `ros2 run` uses."""
from pathlib import Path

from harness import executable

# executable -> node names it brings up
EXECUTABLES = {
    ('mb_sim', 'rotor_sim'): ['rotor_sim'],
    ('mb_sensors', 'accelerometer'): ['accelerometer'],
    ('mb_sensors', 'laser_displacement'): ['laser_displacement'],
    ('mb_sensors', 'torque_meter'): ['torque_meter'],
    ('mb_sensors', 'load_cell'): ['load_cell'],
    ('mb_sensors', 'tachometer'): ['tachometer'],
    ('mb_sensors', 'hammer_force'): ['hammer_force'],
    ('mb_sensors', 'instruments'): ['accelerometer', 'laser_displacement', 'torque_meter', 'load_cell',
                                    'tachometer', 'hammer_force'],
    ('mb_analysis', 'damping_estimator'): ['damping_estimator'],
    ('mb_analysis', 'runout_analyzer'): ['runout_analyzer'],
    ('mb_analysis', 'friction_analyzer'): ['friction_analyzer'],
    ('mb_analysis', 'analyses'): ['damping_estimator', 'runout_analyzer', 'friction_analyzer'],
    ('mb_analysis', 'vibration_monitor'): ['vibration_monitor'],
    ('mb_recording', 'recorder'): ['recorder'],
    ('mb_recording', 'replay'): ['replay'],
    ('mb_campaigns', 'procedures'): ['procedure_server'],
}


def slow_recording(folder: Path) -> Path:
    """Two /clock messages 600 s of log time apart: a replay at the recorded rate runs until it is stopped."""
    from rclpy.serialization import serialize_message
    from rosgraph_msgs.msg import Clock

    from mb_recording.writer import McapRecordingWriter
    with McapRecordingWriter(folder / 'slow') as writer:
        writer.add_topic('/clock', 'rosgraph_msgs/msg/Clock')
        for t in (1, 601):
            msg = Clock()
            msg.clock.sec = t
            writer.write('/clock', serialize_message(msg), t * 1_000_000_000, t * 1_000_000_000)
    return folder / 'slow'


def test_the_list_covers_every_installed_executable():
    installed = set()
    for package in ('mb_sim', 'mb_sensors', 'mb_analysis', 'mb_recording', 'mb_campaigns'):
        installed |= {(package, p.name) for p in executable(package, 'x').parent.iterdir()}
    assert installed == set(EXECUTABLES)


def test_every_executable_starts_and_stops_on_sigint(ros, tmp_path):
    """All at once, each in a namespace of its own (so that each one's nodes are told apart on the graph)."""
    procs = {}
    for i, (package, name) in enumerate(sorted(EXECUTABLES)):
        params = {'use_sim_time': True}
        if name == 'recorder':
            params['output'] = str(tmp_path / 'bag')
        if name == 'replay':
            params['recording'] = str(slow_recording(tmp_path))
        procs[(package, name)] = (f'/x{i}', ros.start(package, name, '--ros-args', '-r', f'__ns:=/x{i}',
                                                     params=params))

    def missing():
        up = {f"{ns.rstrip('/')}/{n}" for n, ns in ros.node.get_node_names_and_namespaces()}
        return {f'{ns}/{n}' for key, (ns, _) in procs.items() for n in EXECUTABLES[key]} - up
    ros.spin_until(lambda: not missing(), 120, 'every executable\'s nodes on the graph')
    for key, (_, proc) in procs.items():
        assert ros.stop(proc) == 0, (key, ros.log_of(proc))
