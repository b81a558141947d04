"""A bench data set written from a run of the model with parameters the fit does not know (CSV and TDMS, g, mV,
um and a 0-5 V keyphasor pulse, datasheet noise) is imported, its recorded streams analysed by the functions the
analysis nodes call, and calibrated: k, c and U come back within 5 %, 10 % and 5 %, their 3-sigma covering the
truth."""
import math

import numpy as np
import pytest

from mb_analysis.damping import log_decrement
from mb_analysis.runout import runout_figures
from mb_campaigns.bench_example import write_bench_set
from mb_campaigns.bench_import import import_bench_data
from mb_campaigns.calibrate import calibrate
from mb_recording.cdr import read_sample_block
from mb_recording.reader import read_recording
from mb_sim.params import resolve_params

SECRET = {'k': 655.0, 'c': 0.61, 'U': 1.37e-6}


def streams(recording):
    """Each sensor topic's samples and start per point window, as the nodes assemble them (by first_index)."""
    out = {}
    for message in read_recording(recording):
        if message.topic.startswith('/sensors/'):
            b = read_sample_block(message.data)
            t0 = b.header.stamp.sec + b.header.stamp.nanosec * 1e-9
            data = b.data.reshape(len(b.channel_names), b.samples_per_channel)
            for name, row in zip(b.channel_names, data):
                out.setdefault(message.topic, []).append((t0, b.sample_rate_hz, name, row))
    return out


def window(blocks, channel, t_start, t_end):
    rows = [(t0, fs, r) for t0, fs, name, r in blocks if name == channel and t_start - 1e-9 <= t0 <= t_end]
    return rows[0][0], rows[0][1], np.concatenate([r for _, _, r in rows])


def test_bench_set_calibrates_back_to_its_parameters(tmp_path):
    params = resolve_params('wang2005', SECRET)
    manifest = write_bench_set(tmp_path / 'bench', params)
    doc = import_bench_data(manifest, tmp_path / 'rec')
    blocks = streams(doc['recording'])
    points = []
    for w in doc['points']:
        if w['kind'] == 'impulse':
            t0, fs, x = window(blocks['/sensors/accelerometer'], 'x', w['t_start_s'], w['t_end_s'])
            pre = doc['analysis_params']['damping_estimator']['pre_trigger_s']
            i = int(round((w['impulse_time_s'] - pre - t0) * fs))
            result = log_decrement(x[i:], fs, params['m'])
            assert result.ok, result.status_text
            points.append({'label': w['label'], 'kind': 'impulse', 'set': w['set'], 'hammer': w['hammer'],
                           'fn_hz': result.fn_hz, 'fn_hz_uncertainty': result.fn_hz_uncertainty,
                           'zeta': result.zeta, 'zeta_uncertainty': result.zeta_uncertainty})
            # the blow as the import read it from the hammer channel (0.5 N, 1 ms half-sine)
            assert w['hammer']['peak_force_n'] == pytest.approx(0.5, rel=0.02)
            assert w['hammer']['duration_s'] == pytest.approx(1e-3, rel=0.05)
        else:
            tl, fs, x = window(blocks['/sensors/laser_displacement'], 'x', w['t_start_s'], w['t_end_s'])
            _, _, y = window(blocks['/sensors/laser_displacement'], 'y', w['t_start_s'], w['t_end_s'])
            ta, fa, angle = window(blocks['/sensors/tachometer'], 'angle', w['t_start_s'], w['t_end_s'])
            i0 = int(round((ta - tl) * fs))
            n = int(np.searchsorted(angle - angle[0], 2 * math.pi * 30))
            result = runout_figures(x[i0:i0 + n], y[i0:i0 + n], fs, shaft_angle=angle[:n])
            assert result.ok, result.status_text
            points.append({'label': w['label'], 'kind': 'runout', 'speed_rpm': w['speed_rpm'],
                           'rro_um': result.rro_pkpk * 1e6})
    fit = calibrate('wang2005', {}, ['k', 'c', 'U'], points)
    for name, tolerance in (('k', 0.05), ('c', 0.10), ('U', 0.05)):
        value, std = fit['params'][name]['value'], fit['params'][name]['std']
        assert value == pytest.approx(SECRET[name], rel=tolerance), name
        assert abs(value - SECRET[name]) <= 3.0 * std, (name, value, std)
    assert fit['consistent'], fit['residuals']
    assert len(fit['correlation']) == 3 and fit['evaluations'] > 3
