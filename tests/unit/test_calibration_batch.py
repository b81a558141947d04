"""The calibration's Jacobian columns are independent steady runs: evaluated as one batch on the batch integrator
they give the same fit as one after the other, to round-off."""
import pytest

from mb_campaigns import calibrate as cal
from mb_sim import steady
from mb_sim.params import resolve_params


def test_batched_calibration_equals_the_sequential_one(monkeypatch):
    monkeypatch.setattr(cal, 'RECORD_REVOLUTIONS', 12)  # short records: the equality does not need long ones
    monkeypatch.setattr(cal, 'SETTLE_S', 0.05)
    batches = []
    original = steady.simulate_batch

    def spy(params_list, **kwargs):
        batches.append(len(params_list))
        return original(params_list, **kwargs)
    monkeypatch.setattr(cal, 'simulate_batch', spy)
    truth = resolve_params('wang2005', {'k': 700.0, 'U': 1.25e-6})
    points = [{'label': f'{rpm:.0f} rpm', 'kind': 'runout', 'speed_rpm': rpm} for rpm in (2400.0, 4800.0)]
    measured = cal.model_values(truth, points)
    for p in points:
        p['rro_um'] = measured[(p['label'], 'rro_um')] * 1.01  # a little off the truth: a non-zero residual
    sequential = cal.calibrate('wang2005', {}, ['k', 'U'], points, batch=False)
    assert not batches
    batched = cal.calibrate('wang2005', {}, ['k', 'U'], points, batch=True)
    # every Jacobian: its 2 columns at the 2 points as one batch of 4 lanes
    assert batches and set(batches) <= {2, 4} and 4 in batches
    assert batched['evaluations'] == sequential['evaluations']
    for name in ('k', 'U'):
        for key in ('value', 'std'):
            assert batched['params'][name][key] == pytest.approx(sequential['params'][name][key], rel=1e-9)
    assert batched['cost'] == pytest.approx(sequential['cost'], rel=1e-6, abs=1e-12)
    assert [r['model'] for r in batched['residuals']] == pytest.approx([r['model'] for r in sequential['residuals']],
                                                                       rel=1e-9)
