"""The fast SampleBlock reader decodes exactly what rclpy serialises."""
import array

import numpy as np
import pytest
from mb_interfaces.msg import SampleBlock
from numpy.testing import assert_array_equal
from rclpy.serialization import deserialize_message, serialize_message

from mb_recording.cdr import SpanReader, read_sample_block, read_sample_block_span
from mb_rig_common.stamps import block_end_ns, stamp_ns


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


def test_block_span_reads_what_rclpy_serialises_whatever_the_strings_alignment():
    """Every string length 0-8 (each shifts the alignment of what follows) and 0-3 channels."""
    rng = np.random.default_rng(5)
    for k in range(60):
        lengths = rng.integers(0, 9, size=3)
        channels = int(rng.integers(0, 4))
        samples = int(rng.integers(0, 50))
        msg = SampleBlock(sensor='s' * lengths[1], location='l' * lengths[2], sample_rate_hz=float(rng.uniform(1, 2e4)),
                          first_index=int(rng.integers(0, 2**62)),
                          channel_names=['c' * int(n) for n in rng.integers(0, 9, size=channels)],
                          units=['u' * int(n) for n in rng.integers(0, 9, size=channels)], samples_per_channel=samples)
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(rng.integers(0, 2**31)), int(rng.integers(0, 10**9))
        msg.header.frame_id = 'f' * lengths[0]
        msg.data = array.array('d', rng.normal(size=channels * samples).tobytes())
        span = read_sample_block_span(serialize_message(msg))
        assert (span.header.stamp.sec, span.header.stamp.nanosec) == (msg.header.stamp.sec, msg.header.stamp.nanosec)
        assert (span.sample_rate_hz, span.first_index, span.samples_per_channel) == (
            msg.sample_rate_hz, msg.first_index, samples), k
        assert block_end_ns(span) == block_end_ns(msg)
    with pytest.raises(ValueError):
        read_sample_block_span(serialize_message(msg)[:20])


def test_span_reader_follows_a_stream_whose_strings_change():
    """The offsets of the block before are used only while the bytes up to them repeat: checked against rclpy.

    The blocks switch at random between layouts whose strings differ in length (other offsets) or only in their
    letters (the same offsets, other bytes), and the stamp, rate, index and length change in every block.
    """
    rng = np.random.default_rng(11)
    layouts = [('', 'laser', ['x', 'y'], ['m', 'm']), ('', 'laser', ['x', 'y', 'z'], ['m', 'm', 'm']),
               ('stator', 'lasex', ['x', 'y'], ['m', 'm']), ('', 'laser', ['p', 'q'], ['V', 'V']),
               ('', 'laser', ['x', 'yy'], ['m', 'm'])]
    reader = SpanReader()
    for k in range(200):
        frame_id, sensor, channels, units = layouts[int(rng.integers(0, len(layouts)))] if k % 3 else layouts[0]
        samples = int(rng.integers(0, 40))
        msg = SampleBlock(sensor=sensor, location='bush', sample_rate_hz=float(rng.uniform(1, 2e4)),
                          first_index=int(rng.integers(0, 2**62)), channel_names=channels, units=units,
                          samples_per_channel=samples)
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(rng.integers(0, 2**31)), int(rng.integers(0, 10**9))
        msg.header.frame_id = frame_id
        msg.data = array.array('d', rng.normal(size=len(channels) * samples).tobytes())
        data = serialize_message(msg)
        decoded = deserialize_message(data, SampleBlock)
        assert reader.read(data) == (stamp_ns(decoded.header.stamp), decoded.sample_rate_hz, decoded.first_index,
                                     decoded.samples_per_channel), k
    marked = SampleBlock(sensor='laser', channel_names=['x'], units=['m'], samples_per_channel=0x0A0B0C0D)
    data = serialize_message(marked)
    assert reader.read(data)[3] == 0x0A0B0C0D
    with pytest.raises(ValueError):  # the bytes compared match; the length after them is cut in half
        reader.read(data[:data.index(bytes.fromhex('0d0c0b0a')) + 2])
    with pytest.raises(ValueError):
        SpanReader().read(data[:20])


def test_truncated_payload_is_refused():
    msg = SampleBlock(channel_names=['x'], units=['m'], samples_per_channel=3)
    msg.data = array.array('d', [1.0, 2.0, 3.0])
    with pytest.raises(ValueError):
        read_sample_block(serialize_message(msg)[:-20])


def test_sample_block_writer_gives_what_rclpy_reads():
    from mb_recording.cdr import write_sample_block
    values = np.arange(6.0).reshape(2, 3) * 1e-6
    msg = SampleBlock(sensor='laser_displacement', location='yoke_bush', sample_rate_hz=5000.0, first_index=42,
                      channel_names=['x', 'y'], units=['m', 'm'], samples_per_channel=3)
    msg.header.stamp.sec, msg.header.stamp.nanosec = 3, 5
    msg.header.frame_id = 'stator'
    msg.data = array.array('d', values.ravel().tobytes())
    msg.resolution = array.array('d', [5e-7, 5e-7])
    data = write_sample_block(3_000_000_005, 'stator', 'laser_displacement', 'yoke_bush', 5000.0, 42, ['x', 'y'],
                              ['m', 'm'], values, [5e-7, 5e-7])
    assert deserialize_message(data, SampleBlock) == msg
    assert len(data) == len(serialize_message(msg))  # the same layout (rclpy leaves its padding bytes unset)


def test_rig_event_writer_gives_what_rclpy_reads():
    from mb_interfaces.msg import RigEvent

    from mb_recording.cdr import write_rig_event
    msg = RigEvent(type=RigEvent.IMPULSE_APPLIED, source='/bench_import', description='hammer blow', value=1e-3,
                   value_unit='N s', keys=['start_s', 'peak_force_n'], values=['1.5', '2'])
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1, 500_000_000
    data = write_rig_event(1_500_000_000, RigEvent.IMPULSE_APPLIED, '/bench_import', 'hammer blow', 1e-3, 'N s',
                           {'start_s': 1.5, 'peak_force_n': 2})
    assert deserialize_message(data, RigEvent) == msg
    assert len(data) == len(serialize_message(msg))
    empty = RigEvent(type=RigEvent.RUN_STARTED)
    assert deserialize_message(write_rig_event(0, RigEvent.RUN_STARTED, '', ''), RigEvent) == empty
