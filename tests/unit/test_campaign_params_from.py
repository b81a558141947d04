"""`./rig campaign NAME --params-from CALIBRATION.json` runs the calibrated parameter set: the calibration's
overrides and fitted values (its `set` list, exact), under any `--set`; a file that is not a calibration's exits 2."""
import json

import pytest

from mb_campaigns import cli
from mb_sim.params import resolve_params


@pytest.fixture
def captured(monkeypatch):
    seen = {}

    def fake_run_campaign(name, preset, overrides, out, quick, **kwargs):
        seen.update(name=name, overrides=overrides,
                    params=resolve_params(preset or 'wang2005', overrides))  # as the runner resolves each run's
        return {'campaign': name, 'overrides': overrides, 'dropped_samples': 0}, out
    monkeypatch.setattr(cli, 'run_campaign', fake_run_campaign)
    monkeypatch.setattr(cli, 'choose_domain', lambda requested: 17)
    monkeypatch.setenv('ROS_DOMAIN_ID', '17')
    return seen


def test_campaign_runs_the_calibrated_set(tmp_path, captured, capsys):
    fitted = {'k': 701.2345678901234, 'c': 0.6187654321, 'U': 1.3456789e-6}
    calibration = tmp_path / 'calibration.json'
    calibration.write_text(json.dumps({'fit': list(fitted), 'overrides': {'mu': 0.0},
                                       'set': [f'{n}={v!r}' for n, v in fitted.items()],
                                       'params': {n: {'value': v, 'std': 0.0} for n, v in fitted.items()}}))
    assert cli.campaign_command(['speed-sweep', '--params-from', str(calibration), '--json']) == 0
    assert captured['name'] == 'speed-sweep'
    for name, value in fitted.items():
        assert captured['params'][name] == value  # the fitted values themselves, not rounded
    assert captured['params']['mu'] == 0.0
    assert json.loads(capsys.readouterr().out)['overrides'] == {'mu': 0.0, **fitted}
    # --set over the calibrated set
    assert cli.campaign_command(['runout', '--params-from', str(calibration), '--set', 'k=800', '--json']) == 0
    assert captured['params']['k'] == 800.0 and captured['params']['c'] == fitted['c']


@pytest.mark.parametrize('content, said', [('{"fit": ["k"]}', '"set" list'), ('not json', 'not a readable JSON'),
                                           ('{"set": ["k=-5"]}', 'k')])
def test_params_from_a_bad_file_exits_2(tmp_path, captured, capsys, content, said):
    path = tmp_path / 'bad.json'
    path.write_text(content)
    assert cli.campaign_command(['runout', '--params-from', str(path)]) == 2
    err = capsys.readouterr().err
    assert f'--params-from {path}' in err and said in err and not captured
