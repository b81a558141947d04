"""A SampleBlock unpacked into one timestamped record per sample, decimated to a rate a viewer can plot.

Pure Python and numpy, no ROS: the live view node (``mb_view``) feeds it the CDR bytes it receives (decoded by
:func:`mb_recording.cdr.read_sample_block`), :func:`write_view_file` writes the same records of a recording into
an MCAP file of their own (JSON, one channel ``/view/<instrument>`` each) for Foxglove's Plot panel, and the
tests check its records against the blocks they came from.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from mb_rig_common import topics
from mb_rig_common.stamps import NS, stamp_ns

VIEW_PREFIX = '/view/'
SAMPLE_BLOCK_TYPE = 'mb_interfaces/msg/SampleBlock'


def view_stride(sample_rate_hz: float, view_rate_hz: float) -> int:
    """Keep one sample in this many, so that at most about ``view_rate_hz`` samples per second remain.

    Parameters
    ----------
    sample_rate_hz : float
        The instrument's sample rate [Hz].
    view_rate_hz : float
        The rate wanted in the view [Hz]; at or above the sample rate every sample is kept.

    Returns
    -------
    int
        The stride, at least 1.
    """
    return max(1, math.ceil(sample_rate_hz / view_rate_hz - 1e-9))


def view_schema(sensor: str, channel_names, units) -> dict:
    """The JSON schema of an instrument's view records: its channels as numbers, each unit in the description.

    Parameters
    ----------
    sensor : str
        The instrument's name, e.g. ``laser_displacement``.
    channel_names, units : sequence of str
        One name and one SI unit per channel, as in the SampleBlock.

    Returns
    -------
    dict
        A JSON schema (``type: object``) titled ``mb_view/<sensor>`` with ``header`` (the sample's time as
        ``stamp.sec``, ``stamp.nsec`` and the frame), ``index`` (the sample's index in the instrument's
        stream) and one number per channel.
    """
    stamp = {'type': 'object', 'properties': {'sec': {'type': 'integer'}, 'nsec': {'type': 'integer'}}}
    properties = {
        'header': {'type': 'object', 'description': 'simulated time of the sample and the frame of the channels',
                   'properties': {'stamp': stamp, 'frame_id': {'type': 'string'}}},
        'index': {'type': 'integer', 'description': f'index of the sample in the {sensor} stream since its reset'},
    }
    for name, unit in zip(channel_names, units):
        properties[name] = {'type': 'number', 'description': f'{sensor} {name} [{unit}]'}
    return {'title': f'mb_view/{sensor}', 'type': 'object', 'description': f'{sensor}: one record per sample',
            'properties': properties}


def view_records(block, stride: int) -> list[tuple[int, dict]]:
    """The samples of a block whose stream index is a multiple of ``stride``, one record each.

    Parameters
    ----------
    block : SampleBlock or mb_recording.cdr.SampleBlockView
        The block (channel-major ``data``, ``header.stamp`` the time of its first sample).
    stride : int
        Keep the samples whose index ``first_index + i`` is a multiple of this (see :func:`view_stride`), so
        that consecutive blocks give one evenly spaced series.

    Returns
    -------
    list of (int, dict)
        ``(time_ns, record)`` per kept sample: the sample's simulated time in nanoseconds and the record of
        :func:`view_schema` (channel values exactly as in the block).
    """
    n = block.samples_per_channel
    start_ns = stamp_ns(block.header.stamp)
    names = list(block.channel_names)
    data = block.data
    records = []
    for i in range((-block.first_index) % stride, n, stride):
        t_ns = start_ns + round(i * 1e9 / block.sample_rate_hz)
        sec, nsec = divmod(t_ns, NS)
        record = {'header': {'stamp': {'sec': sec, 'nsec': nsec},
                             'frame_id': block.header.frame_id},
                  'index': block.first_index + i}
        for c, name in enumerate(names):
            record[name] = float(data[c * n + i])
        records.append((t_ns, record))
    return records


def write_view_file(recording, out_path, view_rate_hz: float = 200.0) -> dict[str, int]:
    """Write the view records of every instrument topic of ``recording`` into the MCAP file ``out_path``.

    Each ``/sensors/<instrument>`` SampleBlock stream becomes ``/view/<instrument>``: one JSON message per kept
    sample (:func:`view_records`, at most about ``view_rate_hz`` per second), log time the sample's simulated time,
    schema :func:`view_schema` (jsonschema). These are the channels the live view serves, so the shipped layout
    plots them from the file as it does live.

    Parameters
    ----------
    recording : str or Path
        A recording folder or ``.mcap`` file (as :func:`mb_recording.reader.read_recording` takes).
    out_path : str or Path
        The file written (replaced if it exists).
    view_rate_hz : float
        The rate of the records [Hz].

    Returns
    -------
    dict
        Records written per view topic.
    """
    from mcap.writer import Writer

    from mb_recording.cdr import read_sample_block
    from mb_recording.reader import read_recording
    if not view_rate_hz > 0:
        raise ValueError(f'view_rate_hz = {view_rate_hz!r}: a rate > 0 Hz')
    counts: dict[str, int] = {}
    channels: dict[str, int] = {}
    with open(out_path, 'wb') as stream:
        writer = Writer(stream)
        writer.start(profile='', library='mb-rig view records')
        for message in read_recording(recording):
            if not (message.topic.startswith(topics.SENSOR_PREFIX) and message.schema_name == SAMPLE_BLOCK_TYPE):
                continue
            block = read_sample_block(message.data)
            topic = VIEW_PREFIX + message.topic[len(topics.SENSOR_PREFIX):]
            if topic not in channels:
                schema = view_schema(block.sensor, block.channel_names, block.units)
                schema_id = writer.register_schema(name=schema['title'], encoding='jsonschema',
                                                   data=json.dumps(schema).encode())
                channels[topic] = writer.register_channel(topic=topic, message_encoding='json', schema_id=schema_id)
                counts[topic] = 0
            for t_ns, record in view_records(block, view_stride(block.sample_rate_hz, view_rate_hz)):
                writer.add_message(channels[topic], log_time=t_ns, publish_time=t_ns,
                                   data=json.dumps(record).encode())
                counts[topic] += 1
        writer.finish()
    return counts


def view_file_of(recording) -> Path:
    """Where a recording's view records go: ``<recording folder>_view.mcap`` beside the folder.

    Not inside it, so that the bag's own files stay those its metadata lists.
    """
    folder = Path(recording)
    folder = folder.parent if folder.suffix == '.mcap' else folder
    return folder.with_name(folder.name + '_view.mcap')

