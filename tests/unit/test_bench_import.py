"""./rig import: bad manifests exit 2 naming the file, column and row and write nothing; a good one gives the
recording's topics, events, rates, units and metadata."""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from mb_campaigns.bench_import import import_bench_data, instrument_inputs, tachometer_channels
from mb_recording.bench_data import BenchDataError, FileEntry, Stream, load_manifest, read_streams
from mb_recording.cdr import read_sample_block
from mb_recording.reader import read_recording
from mb_sensors.keyphasor import keyphasor_pulses

ROOT = Path(__file__).resolve().parents[2]
FS = 1000.0


def write_csv(path: Path, n: int = 400, rows: dict | None = None):
    t = np.arange(n) / FS
    columns = {'time_s': t, 'accel_x_g': 1e-3 * np.exp(-3 * t) * np.sin(2 * np.pi * 20 * t),
               'hammer_n': np.where(t < 0.003, 1.0, 0.0)}
    for (name, row), value in (rows or {}).items():
        columns[name] = columns[name].copy()
        columns[name][row - 1] = value
    lines = ['# operator: test', ','.join(columns)] + [','.join(repr(float(columns[c][i])) for c in columns)
                                                      for i in range(n)]
    path.write_text('\n'.join(lines) + '\n')


def manifest(folder: Path, **changes) -> Path:
    entry = {'path': 'hit.csv', 'instrument': 'accelerometer', 'columns': {'time': 'time_s', 'x': 'accel_x_g'},
             'scale': {'x': 9.8}}
    entry.update(changes)
    doc = {'name': 'bench-test', 'points': [{'label': 'hit', 'kind': 'impulse', 'speed_rpm': 0, 'files': [
        entry, {'path': 'hit.csv', 'instrument': 'hammer_force', 'columns': {'time': 'time_s', 'force': 'hammer_n'}}]}]}
    path = folder / 'manifest.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def rig_import(*args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / 'tools' / 'rig.py'), 'import', *map(str, args)],
                          capture_output=True, text=True, timeout=60)


@pytest.mark.parametrize('case,changes,rows,expected', [
    ('missing file', {'path': 'nowhere.csv'}, None, ('nowhere.csv', None, None)),
    ('missing column', {'columns': {'time': 'time_s', 'x': 'accel_z_g'}}, None, ('hit.csv', 'accel_z_g', None)),
    ('unknown instrument', {'instrument': 'seismometer'}, None, ('manifest.yaml', None, None)),
    ('unknown channel', {'columns': {'time': 'time_s', 'z': 'accel_x_g'}}, None,
     ('manifest.yaml', 'accel_x_g', None)),
    ('time backwards', {}, {('time_s', 120): 0.05}, ('hit.csv', 'time_s', 120)),
    ('nan', {}, {('accel_x_g', 77): float('nan')}, ('hit.csv', 'accel_x_g', 77)),
])
def test_bad_manifest_names_file_column_row_and_writes_nothing(tmp_path, case, changes, rows, expected):
    write_csv(tmp_path / 'hit.csv', rows=rows)
    path = manifest(tmp_path, **changes)
    with pytest.raises(BenchDataError) as caught:
        import_bench_data(path, tmp_path / 'out')
    file, column, row = expected
    assert Path(caught.value.file).name == file, case
    assert (caught.value.column, caught.value.row) == (column, row), case
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(['hit.csv', 'manifest.yaml']), case


def test_bad_manifest_exits_2_through_the_command_line(tmp_path):
    write_csv(tmp_path / 'hit.csv', rows={('accel_x_g', 33): float('nan')})
    done = rig_import(manifest(tmp_path), '--out', tmp_path / 'out', '--json')
    assert done.returncode == 2, done.stderr
    assert 'hit.csv' in done.stderr and "column 'accel_x_g'" in done.stderr and 'row 33' in done.stderr
    assert done.stdout == '' and not (tmp_path / 'out').exists()


def test_import_writes_the_rig_topics_events_and_metadata(tmp_path):
    write_csv(tmp_path / 'hit.csv')
    doc = import_bench_data(manifest(tmp_path), tmp_path / 'rec')
    reader = read_recording(doc['recording'])
    blocks, events = {}, []
    for message in reader:
        if message.topic.startswith('/sensors/'):
            blocks.setdefault(message.topic, []).append(read_sample_block(message.data))
        else:
            events.append(message)
    accel = blocks['/sensors/accelerometer']
    assert accel[0].channel_names == ['x'] and accel[0].units == ['m/s^2'] and accel[0].sample_rate_hz == FS
    x = np.concatenate([b.data for b in accel])
    t = np.arange(400) / FS
    np.testing.assert_allclose(x, 9.8e-3 * np.exp(-3 * t) * np.sin(2 * np.pi * 20 * t), rtol=1e-12, atol=1e-15)
    assert [b.first_index for b in accel] == list(range(0, 400, 100))
    config = {k: json.loads(v) for k, v in reader.metadata['mb_rig'].items()}
    assert config['manifest']['name'] == 'bench-test'
    assert next(iter(config['files'].values()))['comments'] == ['operator: test']
    (point,) = config['points']
    assert point['impulse_time_s'] == pytest.approx(point['t_start_s'], abs=1e-9)  # the blow starts at row 1
    assert point['hammer']['peak_force_n'] == 1.0
    assert point['hammer']['impulse_ns'] == pytest.approx(0.003)


def test_keyphasor_pulse_gives_the_tachometer_angle(tmp_path):
    fs, speed_hz = 10_000.0, 61.3
    t = np.arange(12_000) / fs
    truth = 2 * np.pi * speed_hz * t + 0.4
    volts = 5.0 * keyphasor_pulses(truth, None, 0.0, np.pi / 6) + np.random.default_rng(1).normal(0, 0.02, t.size)
    entry = FileEntry(tmp_path / 'x.tdms', 'tachometer', {'pulse': 'tach/kp'}, {})
    offset, channels = tachometer_channels(Stream(entry, fs, 0.0, {'pulse': volts}))
    angle = channels['angle']
    kept = truth[int(round(offset * fs)):][:angle.size]
    # from the mark: the true angle less its value at the first edge, to a small fraction of a revolution
    np.testing.assert_allclose(angle - angle[0], kept - kept[0], atol=2e-3 * 2 * np.pi)
    # each edge within 0.1 sample (the dead band), a period of 163 samples: the median speed within 1e-4
    assert np.median(channels['speed']) == pytest.approx(speed_hz, rel=1e-4)


def test_load_manifest_takes_the_rig_instruments(tmp_path):
    write_csv(tmp_path / 'hit.csv')
    loaded = load_manifest(manifest(tmp_path), instrument_inputs())
    (streams,) = read_streams(loaded)
    assert [s.entry.instrument for s in streams] == ['accelerometer', 'hammer_force']
    assert streams[0].rate_hz == pytest.approx(FS)


@pytest.mark.parametrize('dtype', ['int16', 'float32'])
def test_a_wav_file_gives_its_channels_by_index_at_its_own_rate(tmp_path, dtype):
    from scipy.io import wavfile
    fs, n = 8000, 800
    t = np.arange(n) / fs
    accel = np.exp(-3 * t) * np.sin(2 * np.pi * 20 * t)
    hammer = np.where(t < 0.002, 1.0, 0.0)
    frames = np.column_stack([accel, hammer])
    if dtype == 'int16':  # a DAQ's counts: the manifest's scale makes them SI
        frames = np.round(frames * 30000).astype(np.int16)
    wavfile.write(tmp_path / 'hit.wav', fs, frames.astype(dtype))
    scale = 1 / 30000 if dtype == 'int16' else 1.0
    doc = {'name': 'bench-wav', 'points': [{'label': 'hit', 'kind': 'impulse', 'speed_rpm': 0, 'files': [
        {'path': 'hit.wav', 'instrument': 'accelerometer', 'columns': {'x': '0'}, 'scale': {'x': 9.8 * scale}},
        {'path': 'hit.wav', 'instrument': 'hammer_force', 'columns': {'force': '1'}, 'scale': {'force': scale}}]}]}
    (tmp_path / 'manifest.yaml').write_text(yaml.safe_dump(doc))
    out = import_bench_data(tmp_path / 'manifest.yaml', tmp_path / 'rec')
    reader = read_recording(out['recording'])
    blocks = {}
    for message in reader:
        if message.topic.startswith('/sensors/'):
            blocks.setdefault(message.topic, []).append(read_sample_block(message.data))
    acc = blocks['/sensors/accelerometer']
    assert acc[0].sample_rate_hz == fs and acc[0].channel_names == ['x']  # the rate is the file's
    x = np.concatenate([b.data for b in acc])
    expected = 9.8 * (np.round(accel * 30000) / 30000 if dtype == 'int16' else accel.astype(np.float32))
    np.testing.assert_allclose(x, expected, rtol=1e-6, atol=1e-9)
    force = np.concatenate([b.data for b in blocks['/sensors/hammer_force']])
    assert force.max() == pytest.approx(1.0, rel=1e-4) and np.count_nonzero(force > 0.5) == 16  # 2 ms at 8 kHz
    config = {k: json.loads(v) for k, v in reader.metadata['mb_rig'].items()}
    (meta,) = config['files'].values()
    assert meta['format'] == 'wav' and meta['sample_rate_hz'] == fs and meta['dtype'] == dtype
