"""The report ``./rig analyze`` writes of an imported recording has the figures of the campaigns that measure its
points: the impulse campaign's decay and spectrum, the speed sweep's RRO, unbalance response and point figures,
and every report's Campbell diagram, mode shapes and record overview."""
import json

import pytest

from mb_campaigns.api import analysis_folder, write_analysis_report
from mb_campaigns.bench_example import write_bench_set
from mb_campaigns.bench_import import import_bench_data
from mb_campaigns.report import build_report
from mb_campaigns.report import figures as report_figures
from mb_sim.params import resolve_params

pytest.importorskip("mb_interfaces.msg")


def analyze_doc(imported, params):
    """An ``analyze`` document of the imported recording as the replay gives it (results of each point)."""
    entries = []
    for w in imported['points']:
        entry = {k: w[k] for k in ('label', 'kind', 'speed_rpm', 't_start_s', 't_end_s')}
        if w['kind'] == 'impulse':
            entry.update(status='ok', impulse_time_s=w['impulse_time_s'], zeta=0.06, zeta_uncertainty=1e-4,
                         fn_hz=23.0, fn_hz_uncertainty=0.01, k_n_per_m=1400.0, c_ns_per_m=0.6, peaks_used=20)
        else:
            entry.update(status='ok', rro_um=50.0, rro_x_um=35.0, rro_y_um=35.0, measured_speed_rpm=w['speed_rpm'],
                         harmonics_um={'1X': 17.0, '2X': 0.1, '3X': 0.05}, harmonics_x_um={'1X': 17.0},
                         phases_x_deg={'1X': 10.0})
        entries.append(entry)
    impulse, runouts = entries[0], entries[1:]
    results = {'points': entries, 'damping': {**{k: impulse[k] for k in ('zeta', 'fn_hz', 'k_n_per_m',
                                                                          'c_ns_per_m')}, 'cases': [impulse]},
               'runout': {'points': runouts, 'rro_um': [p['rro_um'] for p in runouts],
                          'speeds_rpm': [p['speed_rpm'] for p in runouts]}}
    config = {'campaign': 'import', 'run': 'bench-model', 'preset': None, 'points': imported['points']}
    return {'recording': imported['recording'], 'config': config, 'params': {'m': params['m']},
            'results': results, 'dropped_samples': 0, 'replay_equals_live': {'damping': None}}


def figure_names(folder):
    return {p.stem for p in (folder / 'figures').glob('*.png')}


def campaign_report(folder, procedure, results, windows, recording, params):
    folder.mkdir()
    (folder / 'results.json').write_text(json.dumps({
        'campaign': procedure, 'procedure': procedure, 'preset': 'wang2005', 'params': params, 'results': results,
        'windows': windows, 'recording': recording, 'dropped_samples': 0}))
    build_report(folder)
    return figure_names(folder)


def test_analyze_report_has_the_campaign_reports_figures(tmp_path, monkeypatch):
    # every figure is laid out as the report draws it; only the PNG rendering (most of a report's time) is skipped
    monkeypatch.setattr(report_figures, '_save', lambda fig, path: path.parent.mkdir(parents=True, exist_ok=True)
                        or path.write_bytes(b'\x89PNG\r\n\x1a\n') and path)
    params = resolve_params('wang2005', {})
    manifest = write_bench_set(tmp_path / 'bench', params, speeds_rpm=(3000.0, 6000.0), record_s=0.5, decay_s=1.5)
    imported = import_bench_data(manifest, tmp_path / 'rec')
    doc = write_analysis_report(analyze_doc(imported, params))
    folder = analysis_folder(tmp_path / 'rec')
    assert folder == tmp_path / 'rec_analysis' and doc['report'] == str(folder / 'report.html')
    html = (folder / 'report.html').read_text()
    assert '<h2 id="impulse">' in html and '<h2 id="speed-sweep">' in html
    assert json.loads((folder / 'results.json').read_text())['procedure'] == 'measured'
    got = figure_names(folder)

    # the campaigns' reports of the same points in the same recording
    results = doc['results']
    impulse, runouts = results['points'][0], results['points'][1:]
    hit = imported['points'][0]
    impulse_figures = campaign_report(
        tmp_path / 'impulse', 'impulse', {'damping': results['damping']},
        [{'label': hit['label'], 'kind': 'impulse', 't_start_s': hit['impulse_time_s'], 't_end_s': hit['t_end_s']}],
        doc['recording'], {'m': params['m']})
    sweep_figures = campaign_report(
        tmp_path / 'sweep', 'speed-sweep', {'runout': results['runout']},
        [{k: p[k] for k in ('label', 'kind', 't_start_s', 't_end_s')} for p in runouts], doc['recording'],
        {'m': params['m']})
    assert {'impulse_1_decay', 'impulse_1_spectrum', 'sweep_rro', 'bode', 'point_1_orders', 'point_2_time_orbit',
            'campbell', 'mode_shapes_rest', 'mode_shapes_rated', 'timeline'} <= got
    assert got == impulse_figures | sweep_figures
    assert impulse['label'] in html and 'figure impulse_1_decay not drawn' not in html
