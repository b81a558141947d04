"""Measured bench data: the manifest, and the CSV, NI TDMS and WAV files it names, read and checked.

Pure Python (numpy, scipy, yaml, npTDMS), no ROS. What an instrument is and which channels it has is the
caller's (:func:`load_manifest` takes the table), so this layer knows files, columns and rows only.

The manifest (YAML)::

    name: bench-A
    points:
      - label: hammer at rest
        kind: impulse                  # impulse | runout | friction
        speed_rpm: 0
        files:
          - path: hammer.csv           # relative to the manifest
            instrument: accelerometer
            columns: {time: time_s, x: accel_x_g, y: accel_y_g}
            scale: {x: 9.80665, y: 9.80665}        # SI value = column value x scale

A column is a CSV header name, a TDMS ``group/channel`` or a WAV channel index (``0``, ``1``, ...). Without a
``time`` column the sample rate is the file's (TDMS ``wf_increment``, WAV rate) or the entry's ``rate_hz``.
Every problem is a :class:`BenchDataError` naming the file, the column and the row (the 1-based data row: the
line after the header is row 1).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

#: The point kinds a manifest may name.
POINT_KINDS = ('impulse', 'runout', 'friction')

#: How far a time stamp may sit from the even grid of its column's mean rate [sample periods].
TIME_JITTER = 0.25


class BenchDataError(ValueError):
    """A bad manifest or data file: ``file``, ``column`` and ``row`` say where (None where they do not apply)."""

    def __init__(self, what: str, file=None, column: str | None = None, row: int | None = None):
        self.file, self.column, self.row, self.what = (str(file) if file is not None else None), column, row, what
        where = [p for p in (self.file, None if column is None else f'column {column!r}',
                             None if row is None else f'row {row}') if p]
        super().__init__(f"{', '.join(where)}: {what}" if where else what)


@dataclass
class FileEntry:
    """One ``files:`` entry of a point: which columns of which file are which channels of an instrument."""

    path: Path
    instrument: str
    columns: dict[str, str]
    scale: dict[str, float]
    rate_hz: float | None = None


@dataclass
class ManifestPoint:
    """One test point of the manifest, with its settings beyond label, kind, speed and files (``extra``)."""

    label: str
    kind: str
    speed_rpm: float
    files: list[FileEntry]
    extra: dict = field(default_factory=dict)


@dataclass
class Manifest:
    path: Path
    name: str
    points: list[ManifestPoint]
    document: dict


@dataclass
class Table:
    """The columns of one data file, their own sample rates where the file gives one, and its metadata."""

    path: Path
    format: str
    columns: dict[str, np.ndarray]
    rates: dict[str, float]
    metadata: dict


@dataclass
class Stream:
    """One file entry's channels in SI: evenly sampled from ``t0_s`` (the file's time) at ``rate_hz``."""

    entry: FileEntry
    rate_hz: float
    t0_s: float
    channels: dict[str, np.ndarray]

    @property
    def n(self) -> int:
        return len(next(iter(self.channels.values())))

    @property
    def t_end_s(self) -> float:
        return self.t0_s + self.n / self.rate_hz


def _number(value, what: str, file, low: float | None = None) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise BenchDataError(f'{what} = {value!r}: a number is needed', file) from None
    if not math.isfinite(number) or (low is not None and number <= low):
        raise BenchDataError(f'{what} = {value!r}: a finite number' + (f' > {low:g}' if low is not None else ''),
                             file)
    return number


def load_manifest(path: str | Path, instruments: dict[str, tuple[str, ...]]) -> Manifest:
    """Read and check a manifest (not yet the data files' contents).

    Parameters
    ----------
    instruments : dict
        Instrument name -> the channel names a file entry may give for it (``time`` is always allowed).

    Raises
    ------
    BenchDataError
        A missing or unreadable manifest or data file, a bad entry, an unknown instrument or channel.
    """
    path = Path(path)
    if not path.is_file():
        raise BenchDataError('no such manifest file', path)
    try:
        document = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise BenchDataError(f'not valid YAML: {error}', path) from None
    if not isinstance(document, dict) or not isinstance(document.get('points'), list) or not document['points']:
        raise BenchDataError("a manifest is a mapping with 'name' and a non-empty list 'points'", path)
    points = []
    for i, item in enumerate(document['points']):
        where = f'points[{i}]'
        if not isinstance(item, dict):
            raise BenchDataError(f'{where} is not a mapping', path)
        kind = item.get('kind')
        if kind not in POINT_KINDS:
            raise BenchDataError(f'{where}.kind = {kind!r}: one of {", ".join(POINT_KINDS)}', path)
        speed = _number(item.get('speed_rpm', 0.0), f'{where}.speed_rpm', path)
        if speed < 0 or (kind != 'impulse' and speed <= 0):
            raise BenchDataError(f'{where}.speed_rpm = {speed:g}: >= 0 rpm (> 0 for a {kind} point)', path)
        files = item.get('files')
        if not isinstance(files, list) or not files:
            raise BenchDataError(f'{where}.files: a non-empty list of file entries', path)
        entries = [_file_entry(path, f'{where}.files[{j}]', f, instruments) for j, f in enumerate(files)]
        extra = {k: v for k, v in item.items() if k not in ('label', 'kind', 'speed_rpm', 'files')}
        points.append(ManifestPoint(str(item.get('label') or f'{kind} {i + 1}'), kind, speed, entries, extra))
    labels = [p.label for p in points]
    if len(set(labels)) != len(labels):
        raise BenchDataError(f'point labels must differ: {labels}', path)
    return Manifest(path, str(document.get('name') or path.stem), points, document)


def _file_entry(manifest: Path, where: str, item, instruments) -> FileEntry:
    if not isinstance(item, dict) or not item.get('path'):
        raise BenchDataError(f"{where}: a mapping with 'path', 'instrument' and 'columns'", manifest)
    file = (manifest.parent / str(item['path'])).resolve()
    if not file.is_file():
        raise BenchDataError(f'no such file (named by {manifest.name} {where})', file)
    instrument = item.get('instrument')
    if instrument not in instruments:
        raise BenchDataError(f'{where}.instrument = {instrument!r}: one of {", ".join(sorted(instruments))}',
                             manifest)
    columns = item.get('columns')
    if not isinstance(columns, dict) or not columns:
        raise BenchDataError(f'{where}.columns: a mapping rig channel -> column', manifest)
    allowed = ('time', *instruments[instrument])
    for channel in columns:
        if channel not in allowed:
            raise BenchDataError(f'{where}.columns: {instrument} has no channel {channel!r}; its channels: '
                                 f'{", ".join(allowed)}', manifest, str(columns[channel]))
    if set(columns) == {'time'}:
        raise BenchDataError(f'{where}.columns names only the time', manifest)
    scale = item.get('scale') or {}
    if not isinstance(scale, dict) or any(k not in columns or k == 'time' for k in scale):
        raise BenchDataError(f'{where}.scale = {scale!r}: factors for channels of columns (not time)', manifest)
    scale = {k: _number(v, f'{where}.scale.{k}', manifest) for k, v in scale.items()}
    rate = item.get('rate_hz')
    rate = None if rate is None else _number(rate, f'{where}.rate_hz', manifest, low=0.0)
    return FileEntry(file, instrument, {str(k): str(v) for k, v in columns.items()}, scale, rate)


# --- the file formats -------------------------------------------------------------------------------------------
def read_table(path: Path) -> Table:
    """The columns of a ``.csv``, ``.tdms`` or ``.wav`` file (BenchDataError for another or a broken file)."""
    suffix = path.suffix.lower()
    readers = {'.csv': _read_csv, '.tdms': _read_tdms, '.wav': _read_wav}
    if suffix not in readers:
        raise BenchDataError(f'unknown file format {suffix!r}: one of .csv, .tdms, .wav', path)
    try:
        return readers[suffix](path)
    except BenchDataError:
        raise
    except Exception as error:  # a file the format's reader cannot parse
        raise BenchDataError(f'cannot read it as {suffix[1:].upper()}: {error}', path) from None


def _read_csv(path: Path) -> Table:
    """A header row of column names (after optional ``# key: value`` comment lines), then numbers."""
    comments, header, rows = [], None, []
    with open(path, newline='') as handle:
        lines = [line for line in handle]
    start = 0
    while start < len(lines) and lines[start].lstrip().startswith('#'):
        comments.append(lines[start].strip().lstrip('#').strip())
        start += 1
    reader = csv.reader(lines[start:])
    header = [name.strip() for name in next(reader, [])]
    if not header or any(not name for name in header):
        raise BenchDataError(f'line {start + 1} must be a header row of column names, got {header}', path)
    for row in reader:
        if row and any(cell.strip() for cell in row):
            rows.append(row)
    values = np.full((len(rows), len(header)), np.nan)
    for i, row in enumerate(rows):
        if len(row) != len(header):
            raise BenchDataError(f'{len(row)} cells where the header has {len(header)}', path, None, i + 1)
        for j, cell in enumerate(row):
            try:
                values[i, j] = float(cell)
            except ValueError:
                raise BenchDataError(f'{cell!r} is not a number', path, header[j], i + 1) from None
    metadata = {'format': 'csv', 'header': header, 'rows': len(rows), 'comments': comments}
    for text in comments:
        key, sep, value = text.partition(':')
        if sep and key.strip():
            metadata.setdefault('properties', {})[key.strip()] = value.strip()
    return Table(path, 'csv', {name: values[:, j] for j, name in enumerate(header)}, {}, metadata)


def _plain(value):
    """A TDMS property value as JSON-ready data."""
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    if isinstance(value, np.generic):
        return value.item()
    return str(value)


def _read_tdms(path: Path) -> Table:
    from nptdms import TdmsFile

    tdms = TdmsFile.read(path)
    columns, rates, channel_props = {}, {}, {}
    groups = {}
    for group in tdms.groups():
        groups[group.name] = {k: _plain(v) for k, v in group.properties.items()}
        for channel in group.channels():
            name = f'{group.name}/{channel.name}'
            columns[name] = np.asarray(channel[:], dtype=float)
            props = {k: _plain(v) for k, v in channel.properties.items()}
            channel_props[name] = props
            increment = channel.properties.get('wf_increment')
            if increment:
                rates[name] = 1.0 / float(increment)
    metadata = {'format': 'tdms', 'properties': {k: _plain(v) for k, v in tdms.properties.items()},
                'groups': groups, 'channels': channel_props}
    return Table(path, 'tdms', columns, rates, metadata)


def _read_wav(path: Path) -> Table:
    from scipy.io import wavfile

    rate, data = wavfile.read(path)
    data = data.reshape(len(data), -1)
    columns = {str(j): data[:, j].astype(float) for j in range(data.shape[1])}
    metadata = {'format': 'wav', 'sample_rate_hz': float(rate), 'channels': data.shape[1],
                'dtype': str(data.dtype), 'frames': int(data.shape[0])}
    return Table(path, 'wav', columns, {name: float(rate) for name in columns}, metadata)


# --- the streams of a point -------------------------------------------------------------------------------------
def _first_bad(values: np.ndarray) -> int | None:
    bad = np.flatnonzero(~np.isfinite(values))
    return int(bad[0]) if bad.size else None


def evenly_sampled(time: np.ndarray, file, column: str) -> tuple[float, float]:
    """(start [s], rate [Hz]) of a time column: finite, increasing and on an even grid within TIME_JITTER."""
    if time.size < 2:
        raise BenchDataError(f'{time.size} samples: at least two are needed', file, column)
    bad = _first_bad(time)
    if bad is not None:
        raise BenchDataError(f'time {time[bad]} is not a number', file, column, bad + 1)
    steps = np.diff(time)
    back = np.flatnonzero(steps <= 0.0)
    if back.size:
        i = int(back[0]) + 1
        raise BenchDataError(f'time goes backwards or stands still ({time[i - 1]!r} s, then {time[i]!r} s)', file,
                             column, i + 1)
    rate = (time.size - 1) / (time[-1] - time[0])
    off = np.abs(time - (time[0] + np.arange(time.size) / rate)) * rate
    worst = int(np.argmax(off))
    if off[worst] > TIME_JITTER:
        raise BenchDataError(f'time {time[worst]!r} s is {off[worst]:.2f} sample periods off the even grid of '
                             f'{rate:.6g} Hz: the rig takes evenly sampled data', file, column, worst + 1)
    return float(time[0]), float(rate)


def read_streams(manifest: Manifest, tables: dict | None = None) -> list[list[Stream]]:
    """Every point's file entries as :class:`Stream` objects in SI (the scale applied), checked.

    ``tables`` (path -> :class:`Table`) is filled with the files read, each once.

    Raises
    ------
    BenchDataError
        A missing column, a time column that goes backwards, stands still or is uneven, a NaN or a non-number,
        columns of unequal length, no sample rate.
    """
    tables = {} if tables is None else tables
    out = []
    for point in manifest.points:
        streams = []
        for entry in point.files:
            table = tables.get(entry.path) or tables.setdefault(entry.path, read_table(entry.path))
            for channel, column in entry.columns.items():
                if column not in table.columns:
                    raise BenchDataError(f'no such column (for {entry.instrument} channel {channel!r}); the file '
                                         f'has: {", ".join(table.columns)}', entry.path, column)
            lengths = {table.columns[c].size for c in entry.columns.values()}
            if len(lengths) != 1:
                raise BenchDataError(f'the columns {list(entry.columns.values())} differ in length '
                                     f'({sorted(lengths)})', entry.path)
            if 'time' in entry.columns:
                t0, rate = evenly_sampled(table.columns[entry.columns['time']], entry.path, entry.columns['time'])
            else:
                rates = {table.rates.get(c) for c in entry.columns.values()}
                rate = entry.rate_hz or (rates.pop() if len(rates) == 1 else None)
                if not rate:
                    raise BenchDataError(f'no time column and no sample rate for {entry.instrument}: give '
                                         "columns.time or rate_hz", entry.path, next(iter(entry.columns.values())))
                t0 = 0.0
            channels = {}
            for channel, column in entry.columns.items():
                if channel == 'time':
                    continue
                values = table.columns[column]
                bad = _first_bad(values)
                if bad is not None:
                    raise BenchDataError(f'{values[bad]} is not a number', entry.path, column, bad + 1)
                channels[channel] = values * entry.scale.get(channel, 1.0)
            streams.append(Stream(entry, float(rate), t0, channels))
        out.append(streams)
    return out
