"""``./rig bench``: the JSON contract of CLI.md on the quickest figure, and a clear refusal of an unknown name."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
KEYS = {'name', 'value', 'unit', 'baseline_name', 'baseline_value', 'ratio'}


def rig_bench(*args):
    return subprocess.run([sys.executable, str(ROOT / 'tools' / 'rig.py'), 'bench', *args], cwd=ROOT,
                          capture_output=True, text=True, timeout=120)


def test_model_rtf_json_has_the_contract_keys_and_ratio_is_value_over_baseline():
    done = rig_bench('--only', 'model_rtf', '--json', '--model-s', '0.5')
    assert done.returncode == 0, done.stderr
    figures = json.loads(done.stdout)['figures']  # stdout is the JSON object and nothing else
    assert [f['name'] for f in figures] == ['model_rtf']
    figure = figures[0]
    assert KEYS <= set(figure)
    assert figure['value'] > 0 and figure['baseline_value'] > 0
    assert figure['ratio'] == pytest.approx(figure['value'] / figure['baseline_value'], rel=1e-12)


def test_unknown_figure_exits_2_naming_it_and_the_valid_ones():
    for option in ('--only', '--skip'):
        done = rig_bench(option, 'model_rtf,nope')
        assert done.returncode == 2
        assert option in done.stderr and 'nope' in done.stderr and 'ros_fast_rtf' in done.stderr
        assert 'graph_start_s' in done.stderr and done.stdout == ''


def test_table_shows_each_target_and_whether_it_is_met():
    sys.path.insert(0, str(ROOT))
    from bench.run import _table
    figures = [{'name': 'a', 'value': 2.0, 'unit': 's', 'baseline_name': 'b', 'baseline_value': 1.0, 'ratio': 2.0,
                'target': 'ratio <= 3', 'met': True},
               {'name': 'c', 'value': 4.0, 'unit': 's', 'baseline_name': 'b', 'baseline_value': 1.0, 'ratio': 4.0,
                'target': 'ratio <= 3', 'met': False, 'limit': 'at most 2.5 here'},
               {'name': 'd', 'value': 1.0, 'unit': None, 'baseline_name': None, 'baseline_value': None, 'ratio': None}]
    lines = _table(figures).splitlines()
    assert lines[0].split()[-1] == 'target'
    assert lines[1].endswith('ratio <= 3: met') and lines[2].endswith('ratio <= 3: NOT met (at most 2.5 here)')
    assert lines[3].split() == ['d', '1', '-', '-', '-']  # no baseline, no ratio, no target
