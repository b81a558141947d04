"""Friction torque loss against speed: a straight line fitted by least squares, compared with a reference.

Section 2.4 measures the torque loss at 3000, 4000, 5000 and 6000 rpm with a torque meter of 1e-5 N m accuracy and
finds it linear in speed for both the magnetic-bearing and the ball-bearing motor (Fig. 2-16).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from mb_analysis.damping import axes_or_new
from mb_rig_common.numbers import finite_or_none

__all__ = ["FrictionStatus", "ReferenceCurve", "BALL_BEARING_FIG_2_16", "FrictionCurve", "fit_friction_curve"]


class FrictionStatus(enum.IntEnum):
    """Outcome of a friction fit; the values are those of ``mb_interfaces/msg/FrictionCurve``."""

    OK = 0
    TOO_FEW_POINTS = 1
    GAP = 2


@dataclass(frozen=True)
class ReferenceCurve:
    """A reference torque line ``T = slope * rpm + intercept`` [N m], compared at ``speed_rpm``."""

    name: str
    slope_nm_per_rpm: float
    intercept_nm: float
    speed_rpm: float
    source: str

    def torque_nm(self, rpm):
        """Reference torque [N m] at the speed(s) given [rpm]."""
        return self.slope_nm_per_rpm * np.asarray(rpm, dtype=float) + self.intercept_nm


# The dissertation gives one number for the ball-bearing motor, 4.209e-4 N m at the rated 3840 rpm, and says the
# loss grows linearly with speed. A line needs a second fact: we assume it passes through the origin (no loss at
# standstill), i.e. a purely speed-proportional (viscous) loss. Only the point at 3840 rpm is the dissertation's.
BALL_BEARING_FIG_2_16 = ReferenceCurve(
    name="ball_bearing_fig_2_16", slope_nm_per_rpm=4.209e-4 / 3840.0, intercept_nm=0.0, speed_rpm=3840.0,
    source="Fig. 2-16 / section 2.4: 4.209e-4 N m at 3840 rpm; line through the origin assumed")


@dataclass
class FrictionCurve:
    """Fitted torque line ``T = slope * rpm + intercept`` with 1-sigma uncertainties, and its reference ratio."""

    status: FrictionStatus
    status_text: str
    speeds_rpm: np.ndarray = field(default_factory=lambda: np.zeros(0))
    torques_nm: np.ndarray = field(default_factory=lambda: np.zeros(0))
    torque_std_err_nm: np.ndarray | None = None
    slope_nm_per_rpm: float | None = None
    slope_uncertainty: float | None = None
    intercept_nm: float | None = None
    intercept_uncertainty: float | None = None
    r_squared: float | None = None
    reference: ReferenceCurve | None = None
    ratio_to_reference: float | None = None
    ratio_uncertainty: float | None = None

    @property
    def ok(self) -> bool:
        """True when the fit succeeded."""
        return self.status == FrictionStatus.OK

    def torque_nm(self, rpm):
        """Fitted torque [N m] at the speed(s) given [rpm]."""
        return self.slope_nm_per_rpm * np.asarray(rpm, dtype=float) + self.intercept_nm

    def to_dict(self) -> dict:
        """JSON-safe summary (None where a number is unknown)."""
        ref = self.reference
        return {
            "status": self.status.name,
            "status_text": self.status_text,
            "speeds_rpm": [float(v) for v in self.speeds_rpm],
            "torques_nm": [float(v) for v in self.torques_nm],
            "torque_std_err_nm": None if self.torque_std_err_nm is None
            else [float(v) for v in self.torque_std_err_nm],
            "slope_nm_per_rpm": finite_or_none(self.slope_nm_per_rpm),
            "slope_uncertainty": finite_or_none(self.slope_uncertainty),
            "intercept_nm": finite_or_none(self.intercept_nm),
            "intercept_uncertainty": finite_or_none(self.intercept_uncertainty),
            "r_squared": finite_or_none(self.r_squared),
            "reference_name": ref.name if ref else None,
            "reference_slope_nm_per_rpm": ref.slope_nm_per_rpm if ref else None,
            "reference_intercept_nm": ref.intercept_nm if ref else None,
            "reference_speed_rpm": ref.speed_rpm if ref else None,
            "reference_source": ref.source if ref else None,
            "ratio_to_reference": finite_or_none(self.ratio_to_reference),
            "ratio_uncertainty": finite_or_none(self.ratio_uncertainty),
        }

    def plot_friction(self, ax=None):
        """Measured points with error bars, the fitted line and the reference line, torque in N m."""
        ax = axes_or_new(ax)
        ax.errorbar(self.speeds_rpm, self.torques_nm, yerr=self.torque_std_err_nm, fmt="o", label="measured")
        lo = 0.0
        hi = max(float(np.max(self.speeds_rpm, initial=0.0)), self.reference.speed_rpm if self.reference else 0.0)
        rpm = np.linspace(lo, 1.05 * hi, 50)
        if self.ok:
            ax.plot(rpm, self.torque_nm(rpm), label=f"fit: {self.slope_nm_per_rpm:.3g} N m/rpm x rpm "
                                                    f"+ {self.intercept_nm:.3g} N m")
        if self.reference is not None:
            ax.plot(rpm, self.reference.torque_nm(rpm), "--", label=self.reference.name)
            ax.plot([self.reference.speed_rpm], [self.reference.torque_nm(self.reference.speed_rpm)], "k^")
        ax.set_xlabel("speed [rpm]")
        ax.set_ylabel("friction torque [N m]")
        ax.legend(fontsize="small")
        return ax


def fit_friction_curve(speeds_rpm, torques_nm, torque_std=None,
                       reference: ReferenceCurve | None = BALL_BEARING_FIG_2_16) -> FrictionCurve:
    """Least-squares line through friction torque against speed.

    Parameters
    ----------
    speeds_rpm : array_like
        Speeds [rpm].
    torques_nm : array_like
        Mean friction torque at each speed [N m].
    torque_std : array_like or float, optional
        1-sigma of each torque [N m]. When given the fit is weighted and the covariance uses these sigmas as
        absolute; otherwise the covariance is scaled by the residual variance (needs three points or more).
    reference : ReferenceCurve or None
        Line compared with; ``ratio_to_reference`` is fitted torque / reference torque at its ``speed_rpm``.

    Returns
    -------
    FrictionCurve
    """
    rpm = np.asarray(speeds_rpm, dtype=float).ravel()
    torque = np.asarray(torques_nm, dtype=float).ravel()
    if rpm.size != torque.size:
        raise ValueError(f"speeds_rpm and torques_nm must have the same length, got {rpm.size} and {torque.size}")
    std = None
    if torque_std is not None:
        std = np.broadcast_to(np.asarray(torque_std, dtype=float), rpm.shape).copy()
        if np.any(~np.isfinite(std)) or np.any(std <= 0.0):
            raise ValueError(f"torque_std must be positive and finite N m, got {torque_std!r}")
    base = dict(speeds_rpm=rpm, torques_nm=torque, torque_std_err_nm=std, reference=reference)
    if np.any(~np.isfinite(rpm)) or np.any(~np.isfinite(torque)):
        return FrictionCurve(status=FrictionStatus.GAP, status_text="a speed or torque is missing (not finite)",
                             **base)
    if np.unique(rpm).size < 2:
        return FrictionCurve(status=FrictionStatus.TOO_FEW_POINTS,
                             status_text=f"{np.unique(rpm).size} distinct speeds: a line needs two", **base)
    w = np.ones_like(rpm) if std is None else 1.0 / std**2
    design = np.column_stack([rpm, np.ones_like(rpm)])
    normal = design.T @ (design * w[:, None])
    cov = np.linalg.inv(normal)
    slope, intercept = cov @ (design.T @ (w * torque))
    resid = torque - (slope * rpm + intercept)
    dof = rpm.size - 2
    if std is None:
        # Unweighted: the scatter of the points is the only noise estimate.
        cov = cov * (float(resid @ resid) / dof) if dof > 0 else None
    ss_tot = float(np.sum((torque - torque.mean()) ** 2))
    r2 = 1.0 - float(resid @ resid) / ss_tot if ss_tot > 0.0 else None
    out = FrictionCurve(status=FrictionStatus.OK, status_text="ok", slope_nm_per_rpm=float(slope),
                        intercept_nm=float(intercept), r_squared=r2, **base)
    if cov is not None:
        out.slope_uncertainty = math.sqrt(cov[0, 0])
        out.intercept_uncertainty = math.sqrt(cov[1, 1])
    if reference is not None:
        ref_torque = float(reference.torque_nm(reference.speed_rpm))
        fitted = float(out.torque_nm(reference.speed_rpm))
        out.ratio_to_reference = fitted / ref_torque
        if cov is not None:
            g = np.array([reference.speed_rpm, 1.0])
            out.ratio_uncertainty = math.sqrt(float(g @ cov @ g)) / abs(ref_torque)
    return out
