"""Every campaign file resolves to its procedure module, which defines what a procedure holds; a campaign whose
procedure is missing, or whose point is of a kind its procedure does not drive, is refused by name."""
from pathlib import Path

import pytest

from mb_campaigns.procedures import MEMBERS, find_procedure, module_name, procedure_for, procedure_name
from mb_campaigns.runner import CAMPAIGN_DIR, CampaignError, available_campaigns, load_campaign

EXPECTED = {'impulse', 'runout', 'speed-sweep', 'unbalance-sweep', 'friction', 'run-up', 'bias-magnet', 'mmb', 'fan',
            'umf-4x4'}


def test_the_campaign_files_are_those_expected():
    assert set(available_campaigns()) >= EXPECTED


@pytest.mark.parametrize('name', available_campaigns())
def test_every_campaign_resolves_to_its_procedure_module(name):
    campaign = load_campaign(name)
    module = procedure_for(campaign)
    assert module.__name__ == module_name(procedure_name(campaign))
    assert Path(module.__file__).stem == procedure_name(campaign).replace('-', '_')
    for member in MEMBERS:
        assert hasattr(module, member), member
    kinds = {p['procedure'] for run in campaign['runs'] for p in run['points']}
    assert kinds <= set(module.POINTS)
    for kind in kinds:
        assert callable(module.POINTS[kind])


def test_the_procedure_key_names_the_module_and_defaults_to_the_name():
    assert procedure_name({'name': 'speed-sweep'}) == 'speed-sweep'
    assert procedure_name({'name': 'my-sweep', 'procedure': 'speed-sweep'}) == 'speed-sweep'
    assert module_name('umf-4x4') == 'mb_campaigns.procedures.umf_4x4'
    assert find_procedure('no-such-procedure') is None
    assert find_procedure('points') is None  # a shared module is not a procedure


def test_a_campaign_naming_another_procedure_uses_it(tmp_path):
    text = (CAMPAIGN_DIR / 'runout.yaml').read_text().replace('name: runout', 'name: my-runout')
    path = tmp_path / 'my-runout.yaml'
    path.write_text(text + 'procedure: runout\n')
    campaign = load_campaign(str(path))
    assert campaign['name'] == 'my-runout' and procedure_for(campaign).__name__ == 'mb_campaigns.procedures.runout'


def test_a_missing_procedure_or_a_kind_it_does_not_drive_is_refused(tmp_path):
    path = tmp_path / 'nothing.yaml'
    path.write_text('name: nothing\nruns:\n  - points:\n      - {procedure: runout}\n')
    with pytest.raises(CampaignError, match='mb_campaigns.procedures.nothing'):
        load_campaign(str(path))
    path.write_text('name: friction\nruns:\n  - points:\n      - {procedure: impulse}\n')
    with pytest.raises(CampaignError, match=r"points\[0\].procedure = 'impulse'.*'friction'"):
        load_campaign(str(path))
