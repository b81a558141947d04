"""Friction torque loss from 3000 to 6000 rpm (Fig. 2-16).

The drive torque that holds each speed, beside the ball-bearing motor's reference.
"""

from __future__ import annotations

from mb_analysis.friction import fit_friction_curve
from mb_campaigns.procedures import points
from mb_campaigns.report import figures
from mb_campaigns.report.values import number_or_none, row

POINTS = {'friction': points.drive_friction}

#: The dissertation's value: (quantity, value, unit, where it is given).
FRICTION_3840 = ("friction torque at 3840 rpm (dissertation: ball-bearing motor)", 4.209e-4, "N m", "Fig. 2-16")


def results(campaign: dict, runner) -> dict:
    """``friction``: the friction_analyzer's curve after the last point."""
    return {'friction': points.friction_results(runner)}


def summary_rows(results: dict) -> list[tuple[str, str]]:
    """The torque at each speed and the fitted line."""
    return points.friction_summary(results)


def friction_section(page, anchor: str | None = None) -> None:
    """The torque points, the fitted line and the reference, and the friction figure."""
    page.section("Friction torque against speed", anchor)
    friction = page.results.get("friction")
    if not isinstance(friction, dict):
        page.note("results.json has no friction results")
        return
    speeds, torques = friction.get("speeds_rpm") or [], friction.get("torques_nm") or []
    page.table(["speed [rpm]", "friction torque (mean) [N m]"], [list(r) for r in zip(speeds, torques)])
    reference = friction.get("reference") or {}
    page.table(["quantity", "value", "unit"], [
        ["slope", friction.get("slope_nm_per_rpm"), "N m/rpm"], ["intercept", friction.get("intercept_nm"), "N m"],
        ["ratio to the ball-bearing reference", friction.get("ratio_to_reference"), "-"],
        *[[f"reference {k}", v, ""] for k, v in reference.items()]])
    if len(speeds) < 2 or len(speeds) != len(torques):
        page.note("fewer than two friction points; no friction figure")
        return
    curve = fit_friction_curve(speeds, torques)
    page.figure("friction", "drive torque against speed with the least-squares line and the ball-bearing "
                "reference of Fig. 2-16 (4.209e-4 N m at 3840 rpm, line through the origin assumed)",
                lambda p: figures.friction_figure(curve, p, title="friction torque against speed"))


def report(page) -> None:
    """The friction section."""
    friction_section(page, "friction")


def reported_values(results: dict, params: dict) -> list[dict]:
    """The fitted torque at 3840 rpm beside the ball-bearing motor's 4.209e-4 N m."""
    friction = results.get("friction") or {}
    slope, intercept = number_or_none(friction.get("slope_nm_per_rpm")), number_or_none(friction.get("intercept_nm"))
    torque = slope * 3840.0 + intercept if slope is not None and intercept is not None else None
    ratio = number_or_none(friction.get("ratio_to_reference"))
    note = ("rig: the magnetic-bearing motor's fitted torque line at 3840 rpm; the dissertation finds the MB "
            "motor lower than the ball-bearing motor, both linear in speed")
    if ratio is not None:
        note += f"; rig / ball-bearing reference = {ratio:.3g}"
    return [row(FRICTION_3840, torque, note)]
