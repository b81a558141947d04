"""A runout sweep over one quantity (speed or unbalance), shared by the speed-sweep and unbalance-sweep procedures.

``results.runout`` of a sweep holds one value per point (``rro_um``, ``rro_x_um``, ``rro_y_um``,
``harmonics_um``) with the swept values beside them, and the points themselves.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from mb_campaigns.procedures import points
from mb_campaigns.report import figures
from mb_campaigns.report.values import number_or_none, row


@dataclass(frozen=True)
class Sweep:
    """What a sweep sweeps and the dissertation's curve of it.

    Attributes
    ----------
    swept : str
        The key of the swept value in a point (``speed_rpm`` or ``U_kg_m``).
    values_key : str
        The key of the list of swept values in ``results.runout``.
    title, xlabel, figure_title : str
        The section heading, the figure's x label and title.
    source : str
        Where the dissertation gives its curve.
    reference : tuple of (float, float)
        The dissertation's (swept value, RRO um pk-pk) points.
    anchor : str
        The id of the report section.
    at, quantity, note : callable
        ``at(value)`` names a swept value, ``quantity(at)`` a reported-values row, ``note(point, params)`` the
        rig's conditions of a point.
    bode : bool
        The sweep is over speed: the report draws the linear model's unbalance response through its points.
    """

    swept: str
    values_key: str
    title: str
    xlabel: str
    figure_title: str
    source: str
    reference: tuple
    anchor: str
    at: Callable
    quantity: Callable
    note: Callable
    bode: bool = False

    def procedure(self) -> tuple:
        """The members of a procedure module for this sweep.

        ``POINTS``, ``results``, ``summary_rows``, ``report`` and ``reported_values``, in that order.
        """
        return {'runout': points.drive_runout}, self.results, self.summary_rows, self.report, self.reported_values

    def results(self, campaign: dict, runner) -> dict:
        """``runout``: one value per point, the swept values beside them, and the points."""
        entries = points.runout_entries(runner)
        runout = {'rro_um': [e['rro_um'] for e in entries], 'points': entries,
                  self.values_key: [e[self.swept] for e in entries]}
        for key in ('rro_x_um', 'rro_y_um', 'harmonics_um'):
            runout[key] = [e.get(key) for e in entries]
        return {'runout': runout}

    @staticmethod
    def summary_rows(results: dict) -> list[tuple[str, str]]:
        """One line per point."""
        return points.runout_summary(results)

    def report(self, page) -> None:
        """The table of points, RRO against the swept value beside the dissertation's, each point's figures."""
        page.section(self.title, self.anchor)
        runout = page.results.get("runout")
        if not isinstance(runout, dict):
            page.note("results.json has no runout results")
            return
        rows = [p for p in runout.get("points", []) or [] if isinstance(p, dict)]
        if not rows:
            rows = [{self.swept: v, "rro_um": r}
                    for v, r in zip(runout.get(self.values_key) or [], runout.get("rro_um") or [])]
        points.runout_table(page, rows)
        plotted = [p for p in rows
                   if number_or_none(p.get(self.swept)) is not None and number_or_none(p.get("rro_um")) is not None]
        if plotted:
            def column(key):
                values = [number_or_none(p.get(key)) for p in plotted]
                return None if any(v is None for v in values) else values

            ones = [number_or_none((p.get("harmonics_um") or {}).get("1X")) for p in plotted]
            page.figure("sweep_rro", f"RRO (pk-pk) at each sweep point beside the dissertation's {self.source}",
                        lambda p: figures.sweep_figure(
                            column(self.swept), column("rro_um"), p, rro_x_um=column("rro_x_um"),
                            rro_y_um=column("rro_y_um"), harmonics_1x_um=None if None in ones else ones,
                            xlabel=self.xlabel, title=self.figure_title, reference=self.reference))
        else:
            page.note("no sweep point with both the swept value and an RRO; no sweep figure")
        if self.bode:
            self._bode(page, plotted)
        points.runout_point_figures(page, rows, "point")

    def _bode(self, page, plotted: list[dict]) -> None:
        """The unbalance response over the sweep's speeds (and down to rest) with the points and the dissertation's."""
        from mb_campaigns.report.rotordynamics import bode_section

        page.section("Unbalance response (Bode) through the sweep's points", f"{self.anchor}-bode")
        speeds = [number_or_none(p.get(self.swept)) for p in plotted] + [v for v, _ in self.reference]
        unbalance_deg = math.degrees(number_or_none(page.params.get("unbalance_phase")) or 0.0)

        def lag(point):
            phase = number_or_none((point.get("phases_x_deg") or {}).get("1X"))
            return None if phase is None else (unbalance_deg - phase) % 360.0

        rro = [{"speed_rpm": p.get(self.swept), "amplitude_um": p.get("rro_um"), "phase_lag_deg": lag(p)}
               for p in plotted]
        ones = [{"speed_rpm": p.get(self.swept), "amplitude_um": (p.get("harmonics_x_um") or {}).get("1X")}
                for p in plotted if (p.get("harmonics_x_um") or {}).get("1X") is not None]
        marks = {"rig RRO pk-pk (bench points)": ("rro", rro)}
        if ones:
            marks["rig 1X 0-pk along X (bench points)"] = ("1x", ones)
        bode_section(page, max_rpm=1.1 * max(s for s in speeds if s is not None), points=marks,
                     reference=self.reference, name="bode", title="unbalance response at the laser target")

    def _points(self, runout: dict) -> list[tuple[float, dict]]:
        """(swept value, point) pairs, from ``points`` or from the parallel lists."""
        given = [p for p in runout.get("points", []) or [] if isinstance(p, dict)]
        if given:
            return [(number_or_none(p.get(self.swept)), p) for p in given
                    if number_or_none(p.get(self.swept)) is not None]
        rro, values = runout.get("rro_um"), runout.get(self.values_key)
        if not isinstance(values, list) or not isinstance(rro, list):
            return []
        return [(number_or_none(v), {"rro_um": r}) for v, r in zip(values, rro) if number_or_none(v) is not None]

    def reported_values(self, results: dict, params: dict) -> list[dict]:
        """One row per point of the dissertation's curve, the rig's nearest sweep point (within 2 %) beside it."""
        found = self._points(results.get("runout") or {})
        rows = []
        for target, value in self.reference:
            close = [(abs(v - target), p) for v, p in found if abs(v - target) <= 0.02 * abs(target)]
            point = min(close, key=lambda item: item[0])[1] if close else None
            text = f"rig: no sweep point at {self.at(target)}" if point is None else self.note(point, params)
            rows.append(row((self.quantity(self.at(target)), value, "um pk-pk", self.source),
                            (point or {}).get("rro_um"), text))
        return rows
