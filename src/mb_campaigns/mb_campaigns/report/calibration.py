"""The report of a calibration (``./rig calibrate``): ``<folder>/report.html`` beside ``calibration.json``.

Measured against model before and after the fit, per point and quantity (a table, also ``tables/*.csv``, and a
figure per quantity); the fitted parameters with their 1-sigma and correlation; the confidence ellipse of every
pair of fitted parameters from the fit's covariance; and the calibrated model as every campaign report shows a
model: the Campbell diagram, the API 684 margins, the mode shapes and, where the measured set holds runout points
at the fitted unbalance, the unbalance response (Bode) through them, measured beside model.

A confidence ellipse of two parameters with covariance ``C`` (2 x 2, the fit's covariance restricted to them)
holds the pair with probability ``confidence`` when the fit's residuals are Gaussian and the model linear near
the solution: ``(p - p_fit)^T C^-1 (p - p_fit) <= q``, ``q`` the chi-square quantile with 2 degrees of freedom
at ``confidence``. Its semi-axes are ``sqrt(q lambda_i)`` along the eigenvectors of ``C`` (eigenvalues
``lambda_i``); at ``q = 1`` (39.3 %) they are the square roots of the eigenvalues themselves.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import stats

from mb_campaigns.report import figures, rotordynamics
from mb_campaigns.report.html import _STYLE, _campbell_section
from mb_campaigns.report.page import Page, esc, note_markup
from mb_campaigns.report.values import number_or_none

__all__ = ["CONFIDENCE", "Ellipse", "build_calibration_report", "confidence_ellipse", "ellipses"]

#: The confidence of the ellipses drawn (beside the 1-sigma one).
CONFIDENCE = 0.95

#: How each quantity is named on the figures and tables (amplitudes: pk-pk).
QUANTITIES = {"fn_hz": "natural frequency fn [Hz]", "zeta": "damping ratio zeta [-]", "rro_um": "RRO [um pk-pk]"}


@dataclass(frozen=True)
class Ellipse:
    """The confidence region of two fitted parameters (see the module notes)."""

    names: tuple[str, str]
    center: tuple[float, float]
    covariance: np.ndarray
    confidence: float
    scale: float                  # sqrt(q): q the chi-square quantile with 2 degrees of freedom at ``confidence``
    semi_axes: tuple[float, float]  # major, minor, in the parameters' units
    directions: np.ndarray         # columns: unit vectors of the major and minor axes
    correlation: float

    @property
    def angle_deg(self) -> float:
        """Angle of the major axis from the first parameter's axis [deg] (in the parameters' units)."""
        return float(np.degrees(np.arctan2(self.directions[1, 0], self.directions[0, 0])))

    def points(self, n: int = 181) -> np.ndarray:
        """``n`` points on the ellipse (2 x n), first parameter in row 0."""
        t = np.linspace(0.0, 2.0 * math.pi, n)
        unit = np.vstack([self.semi_axes[0] * np.cos(t), self.semi_axes[1] * np.sin(t)])
        return np.asarray(self.center)[:, None] + self.directions @ unit


def confidence_ellipse(names, center, covariance, confidence: float = CONFIDENCE) -> Ellipse:
    """The ``confidence`` ellipse of two parameters with 2 x 2 ``covariance`` about ``center``."""
    cov = np.asarray(covariance, dtype=float).reshape(2, 2)
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence = {confidence}: a probability between 0 and 1 (exclusive)")
    values, vectors = np.linalg.eigh(0.5 * (cov + cov.T))
    order = np.argsort(values)[::-1]
    values, vectors = np.clip(values[order], 0.0, None), vectors[:, order]
    scale = math.sqrt(float(stats.chi2.ppf(confidence, 2)))
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    correlation = float(cov[0, 1] / (std[0] * std[1])) if std.all() else float("nan")
    return Ellipse(tuple(names), (float(center[0]), float(center[1])), cov, confidence, scale,
                   (scale * math.sqrt(values[0]), scale * math.sqrt(values[1])), vectors, correlation)


def ellipses(doc: dict, confidence: float = CONFIDENCE) -> list[Ellipse]:
    """The ellipse of every pair of fitted parameters of a calibration document (its ``covariance``)."""
    fit = list(doc.get("fit") or [])
    cov = np.asarray(doc.get("covariance") or [], dtype=float)
    if cov.shape != (len(fit), len(fit)):
        return []
    values = [float(doc["params"][n]["value"]) for n in fit]
    out = []
    for i in range(len(fit)):
        for j in range(i + 1, len(fit)):
            sub = cov[np.ix_([i, j], [i, j])]
            out.append(confidence_ellipse((fit[i], fit[j]), (values[i], values[j]), sub, confidence))
    return out


class CalibrationPage(Page):
    """A :class:`Page` over a calibration folder: ``calibration.json``, the calibrated model's parameters."""

    def _load_results(self) -> dict:
        """What a campaign page reads (``params``: the calibrated model's); the document is :attr:`calibration`."""
        path = self.run_dir / "calibration.json"
        self.calibration = {}
        try:
            self.calibration = json.loads(path.read_text())
        except (OSError, ValueError) as error:
            self.note(f"calibration.json not readable ({error})")
            return {}
        return {"params": self.calibration.get("model_params") or {}, "results": {}}


def _residual_section(page: Page, doc: dict) -> None:
    page.section("Measured against model, before and after the fit", "residuals")
    page.text("Each measured quantity beside the model's value with the starting parameters (before) and the "
              "fitted ones (after), and the residuals (model - measured) / sigma; sigma is the measurement's "
              "1-sigma uncertainty. RRO is pk-pk over whole revolutions.")
    rows = []
    for r in doc.get("residuals") or []:
        sigma = number_or_none(r.get("sigma"))
        before = number_or_none(r.get("model_before"))
        rows.append([r.get("point"), QUANTITIES.get(r.get("quantity"), r.get("quantity")), r.get("measured"), sigma,
                     before, r.get("model"),
                     (before - r["measured"]) / sigma if before is not None and sigma else None, r.get("normalised"),
                     None if r.get("relative") is None else 100.0 * r["relative"]])
    page.table(["point", "quantity", "measured", "1-sigma", "model before", "model after",
                "residual before [sigma]", "residual after [sigma]", "(after - measured) / measured [%]"], rows,
               "residuals")
    page.figure("measured_model", "each measured quantity (black, with its 1-sigma bar) beside the model before "
                "the fit (open circles) and after it (filled), one panel per quantity",
                lambda p: figures.calibration_figure(doc.get("residuals") or [], QUANTITIES, p,
                                                     title="measured against model"))


def _parameter_section(page: Page, doc: dict) -> None:
    page.section("Fitted parameters", "parameters")
    fit = list(doc.get("fit") or [])
    rows = []
    for name in fit:
        p = doc["params"][name]
        value, std = number_or_none(p.get("value")), number_or_none(p.get("std"))
        rows.append([name, p.get("start"), value, std, p.get("unit"),
                     100.0 * std / abs(value) if value and std is not None else None])
    page.table(["parameter", "start", "fitted", "1-sigma", "unit", "1-sigma / fitted [%]"], rows, "fitted")
    corr = doc.get("correlation") or []
    page.text("Correlation of the fitted parameters (from the covariance (J^T J)^-1 of the weighted residuals): "
              "near +1 or -1, the measured set cannot tell the two apart.")
    page.table(["", *fit], [[name, *row] for name, row in zip(fit, corr)], "correlation")
    found = ellipses(doc)
    if not found:
        page.note("fewer than two fitted parameters (or no covariance): no confidence ellipse")
        return
    q = found[0].scale
    page.text(f"Confidence ellipses of each pair: {100 * CONFIDENCE:g} % (solid; semi-axes sqrt(q lambda) with "
              f"q = {q * q:.3f}, the chi-square quantile for 2 degrees of freedom) and 1-sigma (dashed; q = 1, "
              "semi-axes sqrt(lambda)), lambda the eigenvalues of the pair's covariance.")
    page.table(["parameters", "confidence [%]", "semi-major", "semi-minor", "major axis angle [deg]", "correlation"],
               [[f"{e.names[0]}, {e.names[1]}", 100.0 * e.confidence, e.semi_axes[0], e.semi_axes[1], e.angle_deg,
                 e.correlation] for e in found], "ellipses")
    one_sigma = ellipses(doc, float(stats.chi2.cdf(1.0, 2)))  # q = 1
    units = {n: doc["params"][n].get("unit", "") for n in fit}
    starts = {n: number_or_none(doc["params"][n].get("start")) for n in fit}
    page.figure("ellipses", f"confidence ellipses of the fitted parameters ({100 * CONFIDENCE:g} % solid, 1-sigma "
                "dashed), the fitted values (dots) and the starting values (crosses) where in view",
                lambda p: figures.ellipses_figure(found, one_sigma, starts, units, p, title="confidence ellipses"))


def _bode_section(page: Page, doc: dict) -> None:
    """The calibrated model's unbalance response through the runout points measured at the fitted unbalance."""
    runouts = [r for r in doc.get("residuals") or [] if r.get("quantity") == "rro_um"]
    speeds = {str(r.get("label")): s for r in doc.get("points") or [] if (s := number_or_none(r.get("speed_rpm")))}
    factors = {str(r.get("label")): number_or_none(r.get("U_factor")) for r in doc.get("points") or []}
    at_fitted = [r for r in runouts if factors.get(r["point"]) in (None, 1.0) and r["point"] in speeds]
    if not at_fitted:
        return
    page.section("Calibrated model: unbalance response (Bode) through the measured runout", "bode")
    marks = {"measured RRO pk-pk": ("rro", [{"speed_rpm": speeds[r["point"]], "amplitude_um": r["measured"]}
                                            for r in at_fitted])}
    rotordynamics.bode_section(page, max_rpm=1.1 * max(speeds[r["point"]] for r in at_fitted), points=marks,
                               name="bode", title="calibrated model: unbalance response at the laser target")


def build_calibration_report(folder) -> Path:
    """Write ``folder/report.html`` of the calibration in ``folder/calibration.json``; returns the report file.

    Figures go to ``folder/figures``, tables (as CSV) to ``folder/tables``.
    """
    folder = Path(folder)
    page = CalibrationPage(folder)
    doc = page.calibration
    body = len(page.parts)
    if doc:
        _residual_section(page, doc)
        _parameter_section(page, doc)
        _bode_section(page, doc)
    _campbell_section(page)
    rotordynamics.margins_section(page)
    rotordynamics.mode_shapes_section(page)
    page.draw_figures()
    sections = page.parts[body:]
    fit = ", ".join(doc.get("fit") or [])
    summary = page.table_markup(["item", "value"], [
        ["preset", doc.get("preset")], ["overrides", doc.get("overrides")], ["fitted", fit],
        ["measured set", doc.get("measured")], ["chi-square", doc.get("chi_square")],
        ["degrees of freedom", doc.get("dof")], ["p-value", doc.get("p_value")],
        ["consistent", doc.get("consistent")], ["model evaluations", doc.get("evaluations")],
        ["optimiser", doc.get("status")], ["set (for ./rig campaign --params-from)", doc.get("set")]], "summary")
    html = ["<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>mb-rig calibration report</title>"
            f"<style>{_STYLE}</style></head><body>", f"<h1>mb-rig calibration report: {esc(fit)}</h1>", summary,
            "<h2>Notes</h2>" + ("".join(note_markup(n) for n in page.notes)
                                if page.notes else "<p>none</p>"),
            f"<p>{esc(doc.get('notes', ''))}</p>", *sections,
            "<p>The Campbell diagram, the margins and the mode shapes are those of the calibrated model: the "
            "preset with the overrides and the fitted values.</p></body></html>"]
    path = folder / "report.html"
    path.write_text("\n".join(html))
    return path
