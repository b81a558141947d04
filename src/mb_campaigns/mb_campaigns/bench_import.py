"""``./rig import``: measured bench data into one recording of the rig's own layout.

The manifest and its files are read and checked by :mod:`mb_recording.bench_data`; here they become what a live
campaign records: the ``/sensors/<instrument>`` SampleBlock topics (the files' rates, the rig's channel names and
SI units), and ``/rig/events`` marking each test point as the campaign runner and rotor_sim do (a RESET at the
start of every point, SPEED_REACHED at its speed for a runout or friction point, IMPULSE_APPLIED at the hammer
blow of an impulse point), so that ``./rig analyze`` replays it into the same analysis nodes.

Time line: the points follow each other on the recording's time, point ``i`` from ``T_i`` (the first at
``LEAD_S``, each next ``GAP_S`` after the end of the one before); each instrument's sample indices restart at 0 in
every point, as after a reset of a live instrument.

A tachometer ``pulse`` column (a once-per-revolution keyphasor voltage) becomes the shaft angle by the
tachometer's own rule (:func:`mb_rig_common.keyphasor.shaft_angle_from_keyphasor`): its two levels are found from
the data (the medians below and above mid-swing), the channel is normalised to 0..1 and read as exactly 0 or 1
within ``PULSE_DEAD_BAND`` of the swing of a level (so noise on a level is no edge; an edge sample that close to a
level moves its edge by at most that fraction of a sample), and the edges are read from it; the angle holds from
the first to the last edge, so the tachometer covers that span.
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
from pathlib import Path

import numpy as np

from mb_analysis.damping import interpolated_peak
from mb_recording.bench_data import (
    BenchDataError,
    Manifest,
    Stream,
    load_manifest,
    read_streams,
)
from mb_recording.cdr import write_rig_event, write_sample_block
from mb_recording.schema import QosProfile
from mb_recording.writer import McapRecordingWriter
from mb_rig_common import topics
from mb_rig_common.keyphasor import shaft_angle_from_keyphasor
from mb_sensors.models import INSTRUMENTS

LEAD_S = 1.0
GAP_S = 1.0
BLOCK_S = 0.1
PULSE_DEAD_BAND = 0.1
SOURCE = '/bench_import'

# RigEvent types (mb_interfaces/msg/RigEvent.msg)
RUN_STARTED, RUN_FINISHED, SPEED_REACHED, IMPULSE_APPLIED, RESET = 0, 1, 2, 3, 6

BLOCK_QOS = QosProfile(depth=200, durability='transient_local')
EVENT_QOS = QosProfile(depth=100, durability='transient_local')


def instrument_inputs() -> dict[str, tuple[str, ...]]:
    """The channels a manifest may give per instrument: the rig's, and a tachometer's keyphasor ``pulse``."""
    table = {name: tuple(c.name for c in spec.channels) for name, spec in INSTRUMENTS.items()}
    table['tachometer'] = table['tachometer'] + ('pulse',)
    return table


def _units(instrument: str) -> dict[str, str]:
    return {c.name: c.unit for c in INSTRUMENTS[instrument].channels}


def keyphasor_levels(pulse: np.ndarray) -> np.ndarray:
    """A keyphasor voltage normalised to the tachometer's 0..1 box-car channel (see the module notes)."""
    mid = 0.5 * (float(np.min(pulse)) + float(np.max(pulse)))
    low, high = float(np.median(pulse[pulse <= mid])), float(np.median(pulse[pulse > mid]))
    level = np.clip((pulse - low) / (high - low), 0.0, 1.0)
    level[level < PULSE_DEAD_BAND] = 0.0
    level[level > 1.0 - PULSE_DEAD_BAND] = 1.0
    return level


def tachometer_channels(stream: Stream) -> tuple[float, dict[str, np.ndarray]]:
    """The tachometer's speed [Hz], angle [rad] and (from a pulse) keyphasor channels; (start offset [s], them).

    A pulse column gives the angle over its first to last edge: the offset is the time of the first sample kept.
    """
    given = stream.channels
    fs = stream.rate_hz
    column = stream.entry.columns
    if 'pulse' in given:
        pulse = given['pulse']
        if np.ptp(pulse) <= 0.0:
            raise BenchDataError('the keyphasor pulse never changes level', stream.entry.path, column['pulse'])
        keyphasor = keyphasor_levels(pulse)
        try:
            angle = shaft_angle_from_keyphasor(keyphasor, fs)
        except ValueError as error:
            raise BenchDataError(str(error), stream.entry.path, column['pulse']) from None
        known = np.flatnonzero(np.isfinite(angle))
        if known.size < 2:
            raise BenchDataError('fewer than two keyphasor edges: the shaft angle is not known anywhere',
                                 stream.entry.path, column['pulse'])
        keep = slice(int(known[0]), int(known[-1]) + 1)
        angle, keyphasor = angle[keep], keyphasor[keep]
        out = {'angle': angle, 'keyphasor': keyphasor}
        if 'speed' in given:
            out['speed'] = given['speed'][keep]
        else:
            out['speed'] = np.gradient(angle) * fs / (2.0 * math.pi)
        return keep.start / fs, {k: out[k] for k in ('speed', 'angle', 'keyphasor')}
    out = {}
    if 'angle' in given:
        out['angle'] = given['angle']
        out['speed'] = given.get('speed', np.gradient(given['angle']) * fs / (2.0 * math.pi))
    elif 'speed' in given:
        out['speed'] = given['speed']
        out['angle'] = 2.0 * math.pi * np.concatenate([[0.0], np.cumsum(given['speed'][:-1]) / fs])
    if 'keyphasor' in given:
        out['keyphasor'] = given['keyphasor']
    return 0.0, out


def hammer_blow(stream: Stream) -> dict:
    """Start [s, file time], peak [N], impulse [N s] and equivalent half-sine duration [s] of the blow.

    The peak is the vertex of the parabola through the largest sample and its neighbours
    (:func:`mb_analysis.damping.interpolated_peak`): a blow a few samples long has its crest between samples (a
    1 ms half-sine at 5 kHz: the largest sample is down to 95 % of the crest, the vertex within 0.4 %).
    """
    force = stream.channels['force']
    i_peak = int(np.argmax(force))
    peak = float(force[i_peak])
    if peak > 0.0:
        peak = interpolated_peak(force, i_peak, 1)[1]
    if peak <= 0.0:
        raise BenchDataError('no hammer blow: the force is never positive', stream.entry.path,
                             stream.entry.columns['force'])
    above = force > 0.05 * peak
    start = i_peak
    while start > 0 and above[start - 1]:
        start -= 1
    end = i_peak
    while end + 1 < force.size and above[end + 1]:
        end += 1
    impulse = float(np.sum(force[start:end + 1]) / stream.rate_hz)
    return {'start_s': stream.t0_s + start / stream.rate_hz, 'peak_force_n': peak, 'impulse_ns': impulse,
            'duration_s': math.pi * impulse / (2.0 * peak)}


class _Channel:
    """One instrument's samples of one point, placed on the recording's time."""

    def __init__(self, instrument: str, rate_hz: float, start_s: float, channels: dict[str, np.ndarray]):
        self.instrument, self.rate_hz, self.start_s, self.channels = instrument, rate_hz, start_s, channels

    def blocks(self):
        """(log time [ns], CDR bytes) of its SampleBlocks of BLOCK_S (log time: the block's end)."""
        spec = INSTRUMENTS[self.instrument]
        names = list(self.channels)
        units = [_units(self.instrument)[n] for n in names]
        data = np.vstack([self.channels[n] for n in names])
        step = max(1, int(round(BLOCK_S * self.rate_hz)))
        for first in range(0, data.shape[1], step):
            block = data[:, first:first + step]
            stamp = round((self.start_s + first / self.rate_hz) * 1e9)
            end = round((self.start_s + (first + block.shape[1]) / self.rate_hz) * 1e9)
            yield end, write_sample_block(stamp, spec.frame_id, self.instrument, spec.default_location, self.rate_hz,
                                          first, names, units, block, [0.0] * len(names))


def _event(stamp_s: float, kind: int, description: str, value: float = 0.0, unit: str = '', **details):
    ns = round(stamp_s * 1e9)
    return ns, write_rig_event(ns, kind, SOURCE, description, value, unit, details)


def plan(manifest: Manifest, streams: list[list[Stream]]) -> tuple[list[_Channel], list, list[dict], dict]:
    """The channels, events, point windows and analysis settings of the recording, all checked."""
    channels, events, windows = [], [_event(0.0, RUN_STARTED, 'bench data import: run started', 0.0, 's')], []
    t = LEAD_S
    impulse_after, impulse_before, runout_revs = [], [], []
    for point, point_streams in zip(manifest.points, streams):
        by_instrument: dict[str, list[Stream]] = {}
        for stream in point_streams:
            by_instrument.setdefault(stream.entry.instrument, []).append(stream)
        t0 = min(s.t0_s for s in point_streams)
        span = max(s.t_end_s for s in point_streams) - t0
        placed = {}
        for instrument, group in by_instrument.items():
            rates = {s.rate_hz for s in group}
            starts = {round(s.t0_s * s.rate_hz) for s in group}
            if len(group) > 1 and (len(rates) > 1 or len(starts) > 1 or len({s.n for s in group}) > 1):
                raise BenchDataError(f'point {point.label!r}: the channels of {instrument} come from entries of '
                                     'different rates, starts or lengths', group[1].entry.path)
            merged = {k: v for s in group for k, v in s.channels.items()}
            stream = Stream(group[0].entry, group[0].rate_hz, group[0].t0_s, merged)
            offset = 0.0
            if instrument == 'tachometer':
                offset, merged = tachometer_channels(stream)
            placed[instrument] = _Channel(instrument, stream.rate_hz, t + stream.t0_s - t0 + offset, merged)
        channels.extend(placed.values())
        speed_hz = point.speed_rpm / 60.0
        events.append(_event(t, RESET, f'point {point.label!r} ({point.kind}) starts at {t:.6f} s', t, 's'))
        window = {'label': point.label, 'kind': point.kind, 'speed_rpm': point.speed_rpm, 't_start_s': t,
                  't_end_s': t + span, **{k: v for k, v in point.extra.items() if k in ('set', 'hammer')}}
        if point.kind == 'impulse':
            if 'accelerometer' not in placed:
                raise BenchDataError(f'impulse point {point.label!r} has no accelerometer file', manifest.path)
            accel = placed['accelerometer']
            if 'hammer_force' in by_instrument:
                blow = hammer_blow(Stream(by_instrument['hammer_force'][0].entry, by_instrument['hammer_force'][0]
                                          .rate_hz, by_instrument['hammer_force'][0].t0_s,
                                          {'force': placed['hammer_force'].channels['force']}))
            elif 'impulse_time_s' in point.extra:
                blow = {'start_s': float(point.extra['impulse_time_s'])}
            else:
                x = next(iter(accel.channels.values()))
                blow = {'start_s': accel.start_s - t + t0 + int(np.argmax(np.abs(x - np.median(x)))) / accel.rate_hz}
            t_hit = t + blow['start_s'] - t0
            details = {'start_s': f'{t_hit:.9f}', **{k: f'{v:.9g}' for k, v in blow.items() if k != 'start_s'}}
            events.append(_event(t_hit, IMPULSE_APPLIED, f'hammer blow of point {point.label!r} at {t_hit:.6f} s',
                                 blow.get('impulse_ns', 0.0), 'N s' if 'impulse_ns' in blow else '', **details))
            window['impulse_time_s'] = t_hit
            window['hammer'] = {**window.get('hammer', {}), **{k: v for k, v in blow.items() if k != 'start_s'}}
            accel_end = accel.start_s + next(iter(accel.channels.values())).size / accel.rate_hz
            impulse_after.append(accel_end - t_hit - 2.0 / accel.rate_hz)
            impulse_before.append(t_hit - accel.start_s)
        else:
            if point.kind == 'runout':
                if 'laser_displacement' not in placed or 'tachometer' not in placed:
                    raise BenchDataError(f'runout point {point.label!r} needs laser_displacement and tachometer '
                                         'files', manifest.path)
                tacho = placed['tachometer']
                angle = tacho.channels['angle']
                speed_hz = float(np.mean(tacho.channels['speed']))
                laser = placed['laser_displacement']
                laser_end = laser.start_s + next(iter(laser.channels.values())).size / laser.rate_hz
                t_tacho = tacho.start_s + np.arange(angle.size) / tacho.rate_hz
                inside = (t_tacho >= laser.start_s) & (t_tacho <= laser_end)
                revs = abs(float(angle[inside][-1] - angle[inside][0])) / (2.0 * math.pi) if inside.any() else 0.0
                runout_revs.append(revs)
            elif 'torque_meter' not in placed:
                raise BenchDataError(f'friction point {point.label!r} has no torque_meter file', manifest.path)
            events.append(_event(t, SPEED_REACHED, f'speed {speed_hz:.3f} Hz of point {point.label!r}', speed_hz,
                                 'Hz'))
        windows.append(window)
        t += span + GAP_S
    events.append(_event(t, RUN_FINISHED, 'bench data import: end of the data', t, 's'))
    return channels, events, windows, _analysis_params(manifest, impulse_after, impulse_before, runout_revs, windows)


def _analysis_params(manifest, after, before, revolutions, windows) -> dict:
    """The analysis nodes' settings for the data: records as long as the shortest point allows."""
    doc = manifest.document
    params = {}
    if after:
        record = min(3.0, math.floor(min(after) * 1000.0) / 1000.0)
        if record < 0.05:
            raise BenchDataError(f'an impulse point holds {min(after):.3f} s after the blow: at least 0.05 s are '
                                 'needed', manifest.path)
        params['damping_estimator'] = {'record_s': record, 'pre_trigger_s': max(0.0, min(0.1, min(before))),
                                       'mass_kg': float(doc.get('mass_kg') or 0.0)}
    if revolutions:
        settle = float(doc.get('settle_s', 0.0))
        whole = int(min(revolutions) - 1.0 - settle * max(w['speed_rpm'] for w in windows) / 60.0)
        if whole < 1:
            raise BenchDataError(f'a runout point holds {min(revolutions):.1f} revolutions: at least two are needed',
                                 manifest.path)
        params['runout_analyzer'] = {'settle_s': settle, 'record_revolutions': min(30, whole)}
    frictions = [w for w in windows if w['kind'] == 'friction']
    if frictions:
        shortest = min(w['t_end_s'] - w['t_start_s'] for w in frictions)
        params['friction_analyzer'] = {'settle_s': 0.0, 'plateau_s': math.floor(shortest * 0.98 * 1000) / 1000}
    return params


def import_bench_data(manifest_path: Path, out: Path | None = None) -> dict:
    """Read, check and write one manifest's data as a recording; the summary (``--json``).

    Nothing is written unless every file and column checks out (BenchDataError otherwise).
    """
    manifest = load_manifest(manifest_path, instrument_inputs())
    tables = {}
    streams = read_streams(manifest, tables)
    files = {str(path): table.metadata for path, table in tables.items()}
    channels, events, windows, analysis = plan(manifest, streams)
    folder = Path(out) if out is not None else manifest.path.parent / f'{manifest.name}-recording'
    if folder.exists():
        raise BenchDataError('the output folder exists already: give another --out', folder)
    config = {'campaign': 'import', 'run': manifest.name, 'preset': None, 'source': 'bench data import',
              'params': {'m': float(manifest.document['mass_kg'])} if manifest.document.get('mass_kg') else {},
              'analysis_params': analysis, 'points': windows, 'block_duration_s': BLOCK_S,
              'manifest': manifest.document, 'manifest_path': str(manifest.path), 'files': files}
    messages = [(ns, 0, topics.EVENTS, data) for ns, data in events]
    for channel in channels:
        topic = topics.sensor(channel.instrument)
        messages += [(ns, 1, topic, data) for ns, data in channel.blocks()]
    messages.sort(key=lambda m: (m[0], m[1]))
    tmp = Path(tempfile.mkdtemp(prefix=f'.{folder.name}-', dir=folder.parent if folder.parent.exists() else None))
    try:
        staged = tmp / folder.name
        with McapRecordingWriter(staged, rig_config=json.loads(json.dumps(config, default=str))) as writer:
            writer.add_topic(topics.EVENTS, 'mb_interfaces/msg/RigEvent', [EVENT_QOS])
            for channel in channels:
                writer.add_topic(topics.sensor(channel.instrument), 'mb_interfaces/msg/SampleBlock', [BLOCK_QOS])
            for ns, _, topic, data in messages:
                writer.write(topic, data, ns, ns)
        folder.parent.mkdir(parents=True, exist_ok=True)
        shutil.move(str(staged), str(folder))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return {'recording': str(folder), 'name': manifest.name, 'points': windows,
            'topics': sorted({topics.sensor(c.instrument) for c in channels} | {topics.EVENTS}),
            'messages': len(messages), 'analysis_params': analysis}
