"""A bench computer has instruments, analysis and a recorder but no simulator: with ``mb_sim`` made unimportable,
the instrument, analysis, recorder and replay processes come up on the graph, and the analyses give the known
answer of a replayed recording (a synthetic hammer test of a single-degree-of-freedom oscillator)."""
import os
import subprocess
import sys

import pytest
from mb_interfaces.msg import DampingEstimate
from numpy.testing import assert_allclose
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from synthetic import FN, MASS, ZETA, damping_items

from mb_recording.reader import read_recording
from mb_recording.schema import QosProfile
from mb_recording.writer import McapRecordingWriter

RESULT_QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
BLOCKS = QosProfile(depth=200, reliability='reliable', durability='transient_local')
ANALYSES = ['/damping_estimator', '/runout_analyzer', '/friction_analyzer']
INSTRUMENTS = ['accelerometer', 'laser_displacement', 'torque_meter', 'load_cell', 'tachometer', 'hammer_force']


@pytest.fixture
def no_sim_env(ros, tmp_path):
    """The harness's environment with a package ``mb_sim`` first on the path that refuses to be imported."""
    stub = tmp_path / 'no_sim' / 'mb_sim'
    stub.mkdir(parents=True)
    (stub / '__init__.py').write_text('raise ImportError("mb_sim is not installed on this bench computer")\n')
    env = dict(ros.env, PYTHONPATH=os.pathsep.join([str(stub.parent), ros.env.get('PYTHONPATH', '')]))
    check = subprocess.run([sys.executable, '-c', 'import mb_sim'], env=env, capture_output=True, text=True)
    assert check.returncode != 0 and 'not installed on this bench computer' in check.stderr
    ros.env = env
    return env


def synthetic_recording(folder):
    """The hammer test as a recording: accelerometer and hammer blocks and the IMPULSE_APPLIED event."""
    with McapRecordingWriter(folder) as writer:
        writer.add_topic('/sensors/accelerometer', 'mb_interfaces/msg/SampleBlock', [BLOCKS])
        writer.add_topic('/sensors/hammer_force', 'mb_interfaces/msg/SampleBlock', [BLOCKS])
        writer.add_topic('/rig/events', 'mb_interfaces/msg/RigEvent',
                         [QosProfile(depth=100, reliability='reliable', durability='transient_local')])
        for t, topic, msg in sorted(damping_items(), key=lambda item: (item[0], item[1] is not None)):
            ns = int(round(t * 1e9))
            writer.write(topic or '/rig/events', serialize_message(msg), ns, ns)
    return folder


def test_instruments_analyses_recorder_and_replay_run_without_mb_sim(ros, no_sim_env, tmp_path):
    source = synthetic_recording(tmp_path / 'source')
    instruments = ros.start('mb_sensors', 'instruments', params={'use_sim_time': True})
    analyses = ros.start('mb_analysis', 'analyses', params={'use_sim_time': True, 'record_s': 2.0,
                                                            'mass_kg': MASS})
    recorder = ros.start('mb_recording', 'recorder', params={'use_sim_time': True, 'output': str(tmp_path / 'bag')})
    wanted = set(INSTRUMENTS) | {a.strip('/') for a in ANALYSES} | {'recorder'}
    ros.spin_until(lambda: wanted <= set(ros.node.get_node_names()), 90, f'nodes {sorted(wanted)}')
    results = ros.subscribe(DampingEstimate, '/analysis/damping', RESULT_QOS)
    replay = ros.start('mb_recording', 'replay', params={
        'use_sim_time': True, 'recording': str(source), 'rate': 0.0, 'pace_with': ['/damping_estimator', '/recorder'],
        'wait_for_matched': 2, 'match_timeout': 60.0})  # the analysis and the recorder on every topic
    ros.spin_until(lambda: results, 120, 'a damping result of the replayed recording')
    assert replay.wait(timeout=60) == 0, ros.log_of(replay)[-2000:]
    msg = results[0]
    assert msg.status == DampingEstimate.OK, msg.status_text
    # (the other analyses hear none of their inputs in this recording: the replay paces with the damping estimator,
    # and with the recorder, so that every replayed block is written before the recorder is stopped)
    # the oscillator's known answer (the same tolerances as the analysis node test on a live feed)
    assert_allclose(msg.zeta, ZETA, rtol=0.03)
    assert_allclose(msg.fn_hz, FN, rtol=0.01)
    for proc in (instruments, analyses):
        assert proc.poll() is None, ros.log_of(proc)[-2000:]
    assert ros.stop(recorder) == 0, ros.log_of(recorder)[-2000:]
    recorded = {m.topic for m in read_recording(tmp_path / 'bag')}
    assert {'/sensors/accelerometer', '/sensors/hammer_force', '/rig/events'} <= recorded
    for proc in (instruments, analyses, recorder, replay):
        assert 'Traceback' not in ros.log_of(proc)
