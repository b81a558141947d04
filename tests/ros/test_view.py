"""mb_view on a live rig: the Foxglove view seen by a Foxglove-protocol client, and the topic tools of ./rig."""
import json
import re
import shutil
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from mb_interfaces.msg import SampleBlock
from rclpy.serialization import deserialize_message
from visualization_msgs.msg import MarkerArray

from mb_recording.schema import message_definition
from mb_recording.view_records import view_stride
from mb_rig_common.stamps import stamp_ns

ROOT = Path(__file__).resolve().parents[2]
PRESET = ROOT / 'src/mb_sim/config/wang2005.yaml'
INSTRUMENTS = ['/accelerometer', '/laser_displacement', '/torque_meter', '/load_cell', '/tachometer',
               '/hammer_force']
LASER = '/sensors/laser_displacement'
CHECK_WS = Path('/work/shared/tools/foxglove-check')


def start_rig(ros):
    """rotor_sim in real time on the steady orbit, started once the instruments and the harness are ready."""
    ros.start('mb_sensors', 'instruments', params={'use_sim_time': True})
    pace = '[' + ','.join(INSTRUMENTS + [ros.name]) + ']'
    ros.start('mb_sim', 'rotor_sim', params={'mode': 'realtime', 'start': 'steady', 'pace_with': pace},
              params_file=PRESET)


class FoxgloveClient:
    """A minimal client of the Foxglove WebSocket protocol (serverInfo, advertise, subscribe, message data)."""

    def __init__(self, ws, ros):
        self.ws = ws
        self.ros = ros
        self.server_info = None
        self.channels = {}       # topic -> advertised channel
        self.subscribed = {}     # subscription id -> topic
        self.messages = {}       # topic -> [(log_time_ns, payload)]

    def pump(self, timeout: float = 0.05) -> None:
        """Receive one frame (or none within ``timeout``) and file it; let the harness node take its messages."""
        self.ros.executor.spin_once(timeout_sec=0)
        try:
            frame = self.ws.recv(timeout=timeout)
        except TimeoutError:
            return
        if isinstance(frame, str):
            msg = json.loads(frame)
            if msg['op'] == 'serverInfo':
                self.server_info = msg
            elif msg['op'] == 'advertise':
                self.channels.update({ch['topic']: ch for ch in msg['channels']})
            return
        if frame[0] == 1:  # message data: opcode, subscription id, log time, payload
            sub_id, log_time = struct.unpack_from('<IQ', frame, 1)
            self.messages.setdefault(self.subscribed[sub_id], []).append((log_time, bytes(frame[13:])))

    def until(self, predicate, timeout: float, what: str) -> None:
        deadline = time.monotonic() + timeout
        while not predicate():
            if time.monotonic() > deadline:
                raise TimeoutError(f'timed out after {timeout} s waiting for {what}; advertised: {list(self.channels)}')
            self.pump()

    def subscribe(self, topics) -> None:
        subscriptions = []
        for topic in topics:
            sub_id = len(self.subscribed) + 1
            self.subscribed[sub_id] = topic
            subscriptions.append({'id': sub_id, 'channelId': self.channels[topic]['id']})
        self.ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subscriptions}))



def connect(url: str):
    """A WebSocket connection offering the Foxglove subprotocols (a context manager)."""
    from websockets.sync.client import connect
    return connect(url, subprotocols=['foxglove.sdk.v1', 'foxglove.websocket.v1'], open_timeout=30, max_size=None)


def start_view(ros, **params):
    """foxglove_view on a free port of 127.0.0.1; returns its process and URL (from its start-up log line)."""
    view = ros.start('mb_view', 'foxglove_view', params={'port': 0, **params})
    found = []

    def listening():
        found[:] = re.findall(r'Foxglove WebSocket server on (ws://127\.0\.0\.1:\d+)', ros.log_of(view))
        return bool(found)
    ros.spin_until(listening, 60, 'the view to listen')
    return view, found[0]


def test_view_serves_raw_topics_unpacked_samples_and_markers(ros):
    blocks = ros.subscribe_blocks(LASER)
    view, url = start_view(ros, view_rate_hz=200.0)
    start_rig(ros)
    ros.spin_until(lambda: blocks, 120, 'the first laser block')
    with connect(url) as ws:
        client = FoxgloveClient(ws, ros)
        view_topic = '/view/laser_displacement'
        wanted = [LASER, view_topic, '/view/rotor']
        client.until(lambda: all(t in client.channels for t in wanted), 90, f'advertisements of {wanted}')
        assert client.server_info['name'] == 'mb-rig'
        assert client.ws.subprotocol in ('foxglove.sdk.v1', 'foxglove.websocket.v1')
        client.subscribe(wanted)
        client.until(lambda: len(client.messages.get(view_topic, [])) >= 200 and client.messages.get(LASER)
                     and client.messages.get('/view/rotor'), 90, '200 laser samples, blocks and markers')
        ros.spin_until(lambda: blocks and blocks[-1].first_index + blocks[-1].samples_per_channel
                       > json.loads(client.messages[view_topic][-1][1])['index'], 30, 'the same blocks over ROS')
    assert ros.stop(view) in (0, -signal.SIGINT)

    # the raw topic: the ros2msg schema rosbag2 records, and the CDR bytes of the blocks the harness received
    raw = client.channels[LASER]
    assert (raw['encoding'], raw['schemaEncoding'], raw['schemaName']) == (
        'cdr', 'ros2msg', 'mb_interfaces/msg/SampleBlock')
    assert raw['schema'] == message_definition('mb_interfaces/msg/SampleBlock')
    by_index = {b.first_index: b for b in blocks}
    for log_time, payload in client.messages[LASER]:
        block = deserialize_message(payload, SampleBlock)
        assert log_time == stamp_ns(block.header.stamp)
        if block.first_index in by_index:
            assert np.array_equal(block.data, by_index[block.first_index].data)

    # the unpacked samples: a JSON schema naming the channels with their units, and the same values at the same times
    unpacked = client.channels[view_topic]
    assert (unpacked['encoding'], unpacked['schemaEncoding']) == ('json', 'jsonschema')
    schema = json.loads(unpacked['schema'])
    assert '[m]' in schema['properties']['x']['description'] and '[m]' in schema['properties']['y']['description']
    records = [(t, json.loads(p)) for t, p in client.messages[view_topic]]
    stride = view_stride(blocks[0].sample_rate_hz, 200.0)
    assert stride == 50
    starts = sorted(by_index)
    checked = 0
    for log_time, record in records:
        assert record['index'] % stride == 0
        first = max((s for s in starts if s <= record['index']), default=None)
        block = by_index.get(first)
        if block is None or record['index'] >= first + block.samples_per_channel:
            continue  # a sample of a block the harness did not keep
        i = record['index'] - first
        t_ns = stamp_ns(block.header.stamp) + round(i * 1e9 / block.sample_rate_hz)
        assert log_time == t_ns
        assert record['header']['stamp'] == {'sec': t_ns // 10**9, 'nsec': t_ns % 10**9}
        data = np.frombuffer(block.data, dtype=np.float64).reshape(2, -1)
        assert (record['x'], record['y']) == (data[0, i], data[1, i])
        checked += 1
    assert checked >= 100, checked
    assert any(r['x'] != 0.0 for _, r in records)  # the steady orbit, not a rotor at rest

    # the rotor markers
    assert client.channels['/view/rotor']['schemaName'] == 'visualization_msgs/msg/MarkerArray'
    markers = deserialize_message(client.messages['/view/rotor'][-1][1], MarkerArray)
    assert [m.ns for m in markers.markers] == ['rotor', 'upper_bearing', 'lower_bearing', 'orbit']
    assert len(markers.markers[-1].points) > 10


@pytest.mark.skipif(shutil.which('node') is None or shutil.which('npm') is None or not CHECK_WS.is_dir(),
                    reason='node, npm or the shared foxglove-check script is not on this machine')
def test_foxglove_check_script_decodes_every_channel(ros, tmp_path):
    check = tmp_path / 'foxglove-check'
    shutil.copytree(CHECK_WS, check, ignore=shutil.ignore_patterns('node_modules'))
    installed = subprocess.run(['npm', 'install', '--no-audit', '--no-fund'], cwd=check, capture_output=True,
                               text=True, timeout=600)
    if installed.returncode != 0:
        pytest.skip(f'npm install failed (offline?): {installed.stderr[-500:]}')
    blocks = ros.subscribe_blocks(LASER)
    view, url = start_view(ros)
    start_rig(ros)
    ros.spin_until(lambda: blocks, 120, 'the first laser block')
    out = subprocess.run(['node', 'check-ws.mjs', url, '5'], cwd=check, capture_output=True, text=True, timeout=120)
    report = json.loads(out.stdout)
    # on a failure, what the view did meanwhile too (which topics it served when, what it logged)
    assert report['ok'], (report, ros.log_of(view)[-3000:])
    for topic in (LASER, '/view/laser_displacement', '/view/rotor', '/rig/state'):
        assert report['decoded'].get(topic, 0) > 0, (topic, report, ros.log_of(view)[-3000:])


def rig_tool(ros, *args, **popen):
    """``./rig ARGS --domain N`` (through tools/rig.py in this environment)."""
    return subprocess.Popen([sys.executable, str(ROOT / 'tools' / 'rig.py'), *args, '--domain', str(ros.domain_id)],
                            env=ros.env, text=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True, **popen)


def test_topic_tools_on_a_running_rig(ros):
    blocks = ros.subscribe_blocks(LASER)
    start_rig(ros)
    ros.spin_until(lambda: len(blocks) >= 2, 90, 'laser blocks')

    # all at once (each is a process of its own, as a user's shells would be), then each one's answer
    bad = rig_tool(ros, 'topic', 'echo', 'not a topic')
    state = rig_tool(ros, 'topic', 'echo', '/rig/state', '--once', '--timeout', '60')
    laser = rig_tool(ros, 'topic', 'echo', LASER, '--once', '--timeout', '60')
    listing = rig_tool(ros, 'topic', 'list', '--timeout', '60', '--spin-time', '3')
    nodes = rig_tool(ros, 'node', 'list', '--timeout', '60', '--spin-time', '3')

    assert bad.wait(60) == 2 and 'not a valid topic name' in bad.stderr.read()

    out, err = state.communicate(timeout=120)
    assert state.returncode == 0, err
    fields = yaml_doc(out)
    assert fields['header']['frame_id'] == 'stator' and fields['speed_hz'] > 0
    assert set(fields) >= {'position', 'tilt_x', 'tilt_y', 'orientation', 'touchdown'}

    out, err = laser.communicate(timeout=120)
    assert laser.returncode == 0, err
    summary = yaml_doc(out)
    assert summary['sensor'] == 'laser_displacement'
    # a block of the 10 kHz laser: one of those received (the first is shorter by the DAQ filter's delay)
    assert summary['samples_per_channel'] in {b.samples_per_channel for b in blocks}
    assert summary['channels']['x']['unit'] == 'm'
    assert summary['channels']['x']['min'] <= summary['channels']['x']['mean'] <= summary['channels']['x']['max']
    assert len(out.splitlines()) < 40  # a summary, not the samples

    out, _ = listing.communicate(timeout=120)
    assert '/rig/state [mb_interfaces/msg/RotorState]' in out.splitlines()
    out, _ = nodes.communicate(timeout=120)
    assert {'/rotor_sim', '/accelerometer', '/laser_displacement'} <= set(out.splitlines())

    # alone, once the others have ended: their start-up would hold the real-time rig back, then let it catch up.
    # The catch-up comes as a burst in hz's first second or two, so the rate is the one over its last 60 messages
    # (3 s at 20 blocks/s), read at its 6th report: a rate over every message since its start still read 21.4
    # against 20 at the 5th (30.6, 24.0, 22.5, 21.8, 21.4)
    hz = rig_tool(ros, 'topic', 'hz', LASER, '--timeout', '60', '--window', '60')
    expected = blocks[-1].sample_rate_hz / blocks[-1].samples_per_channel
    rates = []
    try:
        for line in hz.stdout:
            rates += [float(r) for r in re.findall(r'^average rate: ([0-9.]+)', line)]
            if len(rates) >= 6:
                break
    finally:
        hz.send_signal(signal.SIGINT)
        assert hz.wait(30) == 0
    assert len(rates) >= 6, hz.stderr.read()
    assert abs(rates[-1] - expected) < 0.05 * expected, (rates, expected)


def yaml_doc(text: str) -> dict:
    import yaml
    return yaml.safe_load(text.split('---')[0])
