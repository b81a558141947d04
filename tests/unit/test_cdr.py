"""The fast SampleBlock reader decodes exactly what rclpy serialises."""
import array

import numpy as np
import pytest
from mb_interfaces.msg import SampleBlock
from numpy.testing import assert_array_equal
from rclpy.serialization import serialize_message

from mb_recording.cdr import read_sample_block


@pytest.mark.parametrize('frame_id,sensor', [('', 'x'), ('stator', 'laser_displacement'), ('abc', '')])
def test_sample_block_round_trip(frame_id, sensor):
    rng = np.random.default_rng(3)
    msg = SampleBlock(sensor=sensor, location='yoke_bush', sample_rate_hz=10_000.0, first_index=123456789012,
                      channel_names=['x', 'y'], units=['m', 'm'], samples_per_channel=5)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 7, 250_000_000
    msg.header.frame_id = frame_id
    values = rng.normal(size=10)
    msg.data = array.array('d', values.tobytes())
    msg.resolution = array.array('d', [5e-7, 5e-7])
    view = read_sample_block(serialize_message(msg))
    assert (view.header.stamp.sec, view.header.stamp.nanosec, view.header.frame_id) == (7, 250_000_000, frame_id)
    assert (view.sensor, view.location, view.sample_rate_hz, view.first_index) == (sensor, 'yoke_bush', 1e4,
                                                                                   123456789012)
    assert (view.channel_names, view.units, view.samples_per_channel) == (['x', 'y'], ['m', 'm'], 5)
    assert_array_equal(view.data, values)
    assert_array_equal(view.resolution, [5e-7, 5e-7])


def test_truncated_payload_is_refused():
    msg = SampleBlock(channel_names=['x'], units=['m'], samples_per_channel=3)
    msg.data = array.array('d', [1.0, 2.0, 3.0])
    with pytest.raises(ValueError):
        read_sample_block(serialize_message(msg)[:-20])
