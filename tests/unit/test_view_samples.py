"""mb_view without a graph: the unpacked samples of consecutive blocks, the tilt of the rotor marker, the layout."""
import json
import math
from pathlib import Path

import numpy as np
from mb_interfaces.msg import RotorState
from synthetic import sample_block

from mb_sensors.models import INSTRUMENTS
from mb_view.foxglove_view import ROTOR_MARKERS, VIEW_PREFIX
from mb_view.markers import RotorGeometry, RotorMarkers, tilt_quaternion
from mb_view.samples import view_records, view_schema, view_stride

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
