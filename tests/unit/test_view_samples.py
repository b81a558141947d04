"""mb_view without a graph: the unpacked samples of consecutive blocks, the tilt of the rotor marker, the layout."""
import json
import math
from pathlib import Path

import numpy as np
from mb_interfaces.msg import RotorState
from synthetic import sample_block

from mb_recording.view_records import view_records, view_schema, view_stride
from mb_sensors.models import INSTRUMENTS
from mb_view.foxglove_view import ROTOR_MARKERS, VIEW_PREFIX
from mb_view.markers import RotorGeometry, RotorMarkers, tilt_quaternion

LAYOUT = Path(__file__).resolve().parents[2] / 'src/mb_view/layouts/mb_rig.json'


def test_records_of_consecutive_blocks_are_one_evenly_spaced_series():
    rate, n = 10_000.0, 30
    x = np.arange(3 * n) * 1e-6
    blocks = [sample_block('laser_displacement', {'x': x[k * n:(k + 1) * n], 'y': -x[k * n:(k + 1) * n]}, rate, k * n)
              for k in range(3)]
    stride = view_stride(rate, 1000.0)
    assert stride == 10 and view_stride(1000.0, 200.0) == 5 and view_stride(100.0, 200.0) == 1
    records = [r for b in blocks for r in view_records(b, stride)]
    assert [rec['index'] for _, rec in records] == list(range(0, 3 * n, stride))
    for t_ns, rec in records:
        assert t_ns == round(rec['index'] / rate * 1e9)
        assert rec['header']['stamp'] == {'sec': t_ns // 10**9, 'nsec': t_ns % 10**9}
        assert (rec['x'], rec['y']) == (x[rec['index']], -x[rec['index']])
    # a stride that does not divide the block length still keeps every multiple of it
    odd = [rec['index'] for b in blocks for _, rec in view_records(b, 7)]
    assert odd == list(range(0, 3 * n, 7))


def test_schema_names_the_channels_with_their_units():
    schema = view_schema('tachometer', ['speed', 'angle'], ['Hz', 'rad'])
    assert schema['title'] == 'mb_view/tachometer' and schema['type'] == 'object'
    assert schema['properties']['speed'] == {'type': 'number', 'description': 'tachometer speed [Hz]'}
    assert '[rad]' in schema['properties']['angle']['description']


def test_rotor_marker_is_tilted_by_the_magnified_tilt():
    qx, qy, qz, qw = tilt_quaternion(0.0, 0.3)
    assert math.isclose(qy, math.sin(0.15)) and math.isclose(qw, math.cos(0.15)) and qx == qz == 0.0
    markers = RotorMarkers(RotorGeometry(exaggeration=100.0, trail_points=3))
    for k in range(5):
        markers.add_laser(k * 1e-6, 0.0)
    state = RotorState(tilt_x=1e-4)
    state.position.x, state.position.z = 2e-6, 0.012
    body, upper, lower, orbit = markers.array(state).markers
    assert math.isclose(body.pose.orientation.x, math.sin(1e-2 / 2)) and math.isclose(body.pose.position.x, 2e-4)
    assert math.isclose(upper.pose.position.z - lower.pose.position.z, 3.65e-3 + 7.85e-3)
    assert [round(p.x / 1e-4) for p in orbit.points] == [2, 3, 4]  # the last trail_points samples, magnified


def test_layout_plots_what_the_view_serves():
    layout = json.loads(LAYOUT.read_text())
    panels = layout['configById']
    state_fields = set(RotorState.get_fields_and_field_types())
    paths = [p['value'] for c in panels.values() for p in c.get('paths', [])]
    assert paths
    for path in paths:
        topic, field = path.rsplit('.', 1)
        if topic.startswith(VIEW_PREFIX):
            channels = [c.name for c in INSTRUMENTS[topic[len(VIEW_PREFIX):]].channels]
            assert field in channels, path
        else:
            assert topic == '/rig/state' and field in state_fields, path
    assert {'/view/laser_displacement', '/view/accelerometer', '/view/torque_meter', '/view/tachometer'} <= {
        p.rsplit('.', 1)[0] for p in paths}
    assert any(ROTOR_MARKERS in c.get('topics', {}) for c in panels.values())
    assert any(c.get('topicPath') == '/rig/events' for c in panels.values())

    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node['first']) + leaves(node['second'])
    assert sorted(leaves(layout['layout'])) == sorted(panels)


def test_a_recording_s_view_records_are_its_samples_at_the_view_rate(tmp_path):
    """write_view_file: every /sensors/* stream of a recording as /view/* JSON messages, the kept samples equal to
    the block values at their simulated times, at the view rate, readable by the mcap reader."""
    import array
    import json

    import numpy as np
    from mb_interfaces.msg import SampleBlock
    from mcap.reader import make_reader
    from rclpy.serialization import serialize_message

    from mb_recording.view_records import view_file_of, write_view_file
    from mb_recording.writer import McapRecordingWriter
    rate, n = 10_000.0, 500
    values = np.sin(np.arange(4 * n) * 0.01)
    with McapRecordingWriter(tmp_path / 'bag') as writer:
        writer.add_topic('/sensors/laser_displacement', 'mb_interfaces/msg/SampleBlock')
        for k in range(4):
            block = SampleBlock(sensor='laser_displacement', sample_rate_hz=rate, first_index=k * n,
                                channel_names=['x', 'y'], units=['m', 'm'], samples_per_channel=n,
                                resolution=[0.0, 0.0])
            block.header.stamp.sec, block.header.stamp.nanosec = divmod(k * n * 100_000, 1_000_000_000)
            block.data = array.array('d', np.concatenate([values[k * n:(k + 1) * n], -values[k * n:(k + 1) * n]]))
            writer.write('/sensors/laser_displacement', serialize_message(block), k * n * 100_000, k * n * 100_000)
    out = view_file_of(tmp_path / 'bag')
    assert out == tmp_path / 'bag_view.mcap'
    assert write_view_file(tmp_path / 'bag', out, view_rate_hz=200.0) == {'/view/laser_displacement': 40}
    with open(out, 'rb') as stream:
        reader = make_reader(stream)
        got = [(schema, channel, message) for schema, channel, message in reader.iter_messages()]
    assert {c.topic for _, c, _ in got} == {'/view/laser_displacement'}
    assert got[0][1].message_encoding == 'json' and got[0][0].encoding == 'jsonschema'
    for _, _, message in got:
        record = json.loads(message.data)
        i = record['index']
        assert i % 50 == 0  # 10 kHz to 200 Hz: every 50th sample
        assert record['x'] == values[i] and record['y'] == -values[i]
        assert message.log_time == i * 100_000  # the sample's simulated time [ns]
