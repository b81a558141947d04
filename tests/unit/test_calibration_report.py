"""A calibration's report: measured beside the model before and after the fit, the fitted parameters' confidence
ellipses from the fit's covariance (semi-axes the square roots of its eigenvalues times sqrt(q), q the chi-square
quantile of 2 degrees of freedom), the calibrated model's Campbell diagram; its row in runs/index.html."""
import csv
import math

import numpy as np
import pytest
from scipy import stats

from mb_campaigns.api import write_calibration
from mb_campaigns.report import figures as report_figures
from mb_campaigns.report import page as report_page
from mb_campaigns.report.calibration import CONFIDENCE, confidence_ellipse, ellipses
from mb_sim.params import resolve_params

FIT = ['k', 'c', 'U']
STD = np.array([12.0, 0.02, 3e-8])
CORR = np.array([[1.0, 0.6, -0.3], [0.6, 1.0, 0.1], [-0.3, 0.1, 1.0]])


def calibration_doc():
    cov = CORR * np.outer(STD, STD)
    fitted = {'k': 700.0, 'c': 0.62, 'U': 1.3e-6}
    points = [{'label': 'hammer', 'kind': 'impulse'}, {'label': '3000 rpm', 'kind': 'runout', 'speed_rpm': 3000.0},
              {'label': '6000 rpm', 'kind': 'runout', 'speed_rpm': 6000.0}]
    residuals = [
        {'point': 'hammer', 'quantity': 'fn_hz', 'measured': 23.0, 'sigma': 0.03, 'model_before': 23.8,
         'model': 23.01, 'relative': 4e-4, 'normalised': 0.3},
        {'point': 'hammer', 'quantity': 'zeta', 'measured': 0.06, 'sigma': 1e-4, 'model_before': 0.066,
         'model': 0.06002, 'relative': 3e-4, 'normalised': 0.2},
        {'point': '3000 rpm', 'quantity': 'rro_um', 'measured': 54.0, 'sigma': 0.6, 'model_before': 50.0,
         'model': 54.2, 'relative': 4e-3, 'normalised': 0.33},
        {'point': '6000 rpm', 'quantity': 'rro_um', 'measured': 43.0, 'sigma': 0.6, 'model_before': 41.0,
         'model': 42.9, 'relative': -2e-3, 'normalised': -0.17}]
    return {'preset': 'wang2005', 'overrides': {}, 'fit': FIT,
            'params': {n: {'value': fitted[n], 'std': float(s), 'start': 1.0, 'unit': u}
                       for n, s, u in zip(FIT, STD, ('N/m', 'N s/m', 'kg m'))},
            'correlation': CORR.tolist(), 'covariance': cov.tolist(),
            'model_params': resolve_params('wang2005', fitted), 'points': points, 'residuals': residuals,
            'chi_square': 0.25, 'dof': 1, 'consistent': True, 'evaluations': 40, 'set': ['k=700', 'c=0.62',
                                                                                          'U=1.3e-06']}


def test_confidence_ellipse_axes_are_the_covariance_eigenvalues_roots():
    cov = np.array([[4.0, 1.5], [1.5, 1.0]])
    ellipse = confidence_ellipse(('a', 'b'), (10.0, -2.0), cov, 0.95)
    q = stats.chi2.ppf(0.95, 2)
    lam = np.sort(np.linalg.eigvalsh(cov))[::-1]
    assert ellipse.semi_axes == pytest.approx(tuple(np.sqrt(q * lam)), rel=1e-12)
    # at q = 1 the semi-axes are the eigenvalues' square roots
    assert confidence_ellipse(('a', 'b'), (0, 0), cov, stats.chi2.cdf(1.0, 2)).semi_axes == pytest.approx(
        tuple(np.sqrt(lam)), rel=1e-9)
    d = ellipse.points(37) - np.array([[10.0], [-2.0]])
    assert np.einsum('in,ij,jn->n', d, np.linalg.inv(cov), d) == pytest.approx(np.full(37, q), rel=1e-9)
    assert ellipse.correlation == pytest.approx(1.5 / 2.0)


def test_calibration_report_ellipses_match_the_covariance(tmp_path, monkeypatch):
    drawn = {}

    def fake_save(fig, path):  # the figures are laid out; only the PNG rendering is skipped (time)
        drawn[path.stem] = fig
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(b'\x89PNG\r\n\x1a\n')
        return path
    monkeypatch.setattr(report_figures, '_save', fake_save)
    monkeypatch.setattr(report_page, 'PARALLEL_FIGURES', False)  # the spy sees every draw in this process
    doc = write_calibration(calibration_doc(), tmp_path / 'runs', say=lambda text: None)
    folder = tmp_path / 'runs' / doc['report'].split('/')[-2]
    html = (folder / 'report.html').read_text()
    assert {'measured_model', 'ellipses', 'campbell', 'mode_shapes_rated', 'bode'} <= set(drawn)
    assert 'Linearised model: Campbell diagram' in html and 'calibrated model' in html
    cov = CORR * np.outer(STD, STD)
    q = stats.chi2.ppf(CONFIDENCE, 2)
    with open(folder / 'tables' / 'ellipses.csv') as handle:
        rows = list(csv.DictReader(handle))
    assert [r['parameters'] for r in rows] == ['k, c', 'k, U', 'c, U']
    for row, (i, j) in zip(rows, ((0, 1), (0, 2), (1, 2))):
        lam = np.sort(np.linalg.eigvalsh(cov[np.ix_([i, j], [i, j])]))[::-1]
        assert float(row['semi-major']) == pytest.approx(math.sqrt(q * lam[0]), rel=1e-9)
        assert float(row['semi-minor']) == pytest.approx(math.sqrt(q * lam[1]), rel=1e-9)
        assert float(row['correlation']) == pytest.approx(CORR[i, j], rel=1e-9)
    # the figure's outline of (k, c) is that ellipse
    (first, *_) = drawn['ellipses'].axes
    outline = np.vstack(first.lines[0].get_data())
    assert np.allclose(outline, ellipses(doc)[0].points(), rtol=1e-12)
    # before and after the fit, per point and quantity
    (fn_panel, *_) = drawn['measured_model'].axes
    assert [line.get_label() for line in fn_panel.lines][-2:] == ['model before the fit', 'model after the fit']
    index = (tmp_path / 'runs' / 'index.html').read_text()
    assert 'calibration' in index and 'k 700 +/- 12 N/m' in index
