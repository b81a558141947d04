"""A SampleBlock unpacked into one timestamped record per sample, decimated to a rate a viewer can plot.

Pure Python and numpy, no ROS: the view node feeds it the CDR bytes it receives (decoded by
:func:`mb_recording.cdr.read_sample_block`), and the tests check its records against the blocks they came from.
"""
from __future__ import annotations

import math

from mb_rig_common.stamps import NS, stamp_ns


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
