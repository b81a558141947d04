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


def test_calibration_on_a_dask_cluster_equals_the_one_in_this_process(monkeypatch):
    distributed = pytest.importorskip('distributed')
    monkeypatch.setattr(cal, 'RECORD_REVOLUTIONS', 12)
    monkeypatch.setattr(cal, 'SETTLE_S', 0.05)
    truth = resolve_params('wang2005', {'k': 700.0, 'U': 1.25e-6})
    points = [{'label': f'{rpm:.0f} rpm', 'kind': 'runout', 'speed_rpm': rpm} for rpm in (2400.0, 4800.0)]
    measured = cal.model_values(truth, points)
    for p in points:
        p['rro_um'] = measured[(p['label'], 'rro_um')] * 1.01
    here = cal.calibrate('wang2005', {}, ['k', 'U'], points, batch=False)
    # workers as threads of this process, so that the shortened records above hold there too
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, cal.dask_client(cluster.scheduler_address) as c:
        remote = cal.calibrate('wang2005', {}, ['k', 'U'], points, client=c)
        ran = set(cluster.scheduler.task_prefixes)  # what the cluster ran: the model evaluations
    assert 'run_runout' in ran, ran
    assert remote['evaluations'] == here['evaluations']
    for name in ('k', 'U'):
        assert remote['params'][name]['value'] == pytest.approx(here['params'][name]['value'], rel=1e-9)
    with pytest.raises(cal.CalibrationError, match='--scheduler tcp://127.0.0.1:1: cannot reach'):
        cal.dask_client('tcp://127.0.0.1:1', timeout='1s')
