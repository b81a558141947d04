"""`./rig import` of a bench data set (CSV and TDMS) and `./rig analyze` of the recording, as a user runs them: the
same results keys as a simulated campaign's, one entry per point in manifest order, through the analysis nodes;
then `./rig calibrate` on that JSON."""
import json
import os
import subprocess

import pytest
from harness import ROOT, next_domain_id

from mb_campaigns.bench_example import write_bench_set
from mb_sim.params import resolve_params


def rig(*args, timeout=300):
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id()))
    out = subprocess.run([str(ROOT / 'rig'), *map(str, args), '--json'], capture_output=True, text=True, env=env,
                         timeout=timeout)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout)


def test_import_then_analyze_gives_one_result_per_point(tmp_path):
    params = resolve_params('wang2005', {'k': 720.0, 'c': 0.65, 'U': 1.2e-6})
    manifest = write_bench_set(tmp_path / 'bench', params, speeds_rpm=(3000.0, 6000.0), record_s=0.8, decay_s=2.0)
    imported = rig('import', manifest, '--out', tmp_path / 'rec')
    assert [p['label'] for p in imported['points']] == ['hammer at rest', '3000 rpm', '6000 rpm']
    doc = rig('analyze', imported['recording'], '--no-report')  # the report: tests/unit/test_analysis_report.py
    results = doc['results']
    assert {'damping', 'runout'} <= results.keys() and doc['dropped_samples'] == 0
    assert {'zeta', 'fn_hz', 'k_n_per_m', 'c_ns_per_m'} <= results['damping'].keys()
    assert {'rro_um', 'harmonics_um'} <= results['runout'].keys()
    labels = [p['label'] for p in results['points']]
    assert labels == ['hammer at rest', '3000 rpm', '6000 rpm']
    impulse, *runouts = results['points']
    assert impulse['status'] == 'ok' and impulse['fn_hz'] == pytest.approx(23.0, rel=0.05)
    # k = m wn^2 of the translational mode: within 5 % of the two planes' 1440 N/m
    assert impulse['k_n_per_m'] == pytest.approx(1440.0, rel=0.05)
    for point, rpm in zip(runouts, (3000.0, 6000.0)):
        assert point['status'] == 'ok' and point['measured_speed_rpm'] == pytest.approx(rpm, rel=1e-4)
        assert 20.0 < point['rro_um'] < 120.0 and {'1X', '2X', '3X'} <= point['harmonics_um'].keys()
    assert results['runout']['rro_um'] == [p['rro_um'] for p in runouts]
    (tmp_path / 'measured.json').write_text(json.dumps(doc))
    fit = rig('calibrate', '--preset', 'wang2005', '--fit', 'k,c,U', '--measured', tmp_path / 'measured.json',
              '--out', tmp_path / 'runs', '--no-report')
    assert fit['params']['k']['value'] == pytest.approx(720.0, rel=0.05)
    assert fit['params']['U']['value'] == pytest.approx(1.2e-6, rel=0.05)
    assert {r['point'] for r in fit['residuals']} == set(labels)
