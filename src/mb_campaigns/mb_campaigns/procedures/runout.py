"""RRO of the yoke bush at the preset's speed, with its order spectrum (Fig. 2-12 and 2-14)."""

from __future__ import annotations

from mb_campaigns.procedures import points

POINTS = {'runout': points.drive_runout}


def results(campaign: dict, runner) -> dict:
    """``runout``: the record of the point (of the first, with every point under ``points`` when more)."""
    return {'runout': points.runout_results(runner)}


def summary_rows(results: dict) -> list[tuple[str, str]]:
    """One line per runout point."""
    return points.runout_summary(results)


def report(page) -> None:
    """The runout table and each point's trace, orbit, trajectory and order spectrum."""
    points.runout_section(page, anchor="runout")


def reported_values(results: dict, params: dict) -> list[dict]:
    """The RRO beside the dissertation's 56 um simulated and 60 um measured."""
    return points.runout_values(results.get("runout") or {}, params)
