"""Chapter 4: radial runout at 62 Hz with the bias magnet above the shaft and without it.

The magnet is a vibration absorber tuned to the running speed, with its upward pull; the ratio of the two RRO
values is set beside the dissertation's 89 % (Fig. 4-8).

The campaign's first run has the magnet, its second not: the ratio is read in that order.
"""

from __future__ import annotations

from mb_campaigns.procedures import points
from mb_campaigns.report import figures
from mb_campaigns.report.values import number_or_none, row

POINTS = {'runout': points.drive_runout}

#: The dissertation's value: (quantity, value, unit, where it is given).
BIAS_MAGNET_RATIO = ("radial vibration at 62 Hz with the bias magnet / without it", 89.0, "%",
                     "Chapter 4, Fig. 4-8 (0.197 G pk-pk with it)")

# Why the rig's ratio is near 100 % (numbers of the bias_magnet_ch4 preset at 62 Hz): the absorber adds at most
# k_ab^2 / (omega c_a) = 51^2 / (390 x 0.295) = 23 N/m at the shaft top against the rotor's dynamic stiffness
# m omega^2 - 2k = 9.2e3 N/m, and the magnet's own axial stiffness (|k_z| <= 110 N/m over the stated gaps)
# would tune the 38 g magnet to 8.6 Hz at most, not 62 Hz.
_BIAS_NOTE = ("rig: 100 RRO with / RRO without (pk-pk at the laser target). In the rig the change comes from the "
              "bias pull lowering the pivot load; the tuned magnet adds under 23 N/m at the shaft top against the "
              "rotor's 9.2e3 N/m dynamic stiffness at 62 Hz, and the magnet's own axial stiffness (at most 110 N/m) "
              "cannot tune it to 62 Hz, so the dissertation's mechanism is not reproduced from its geometry")


def ratio_pct(runout: dict) -> float | None:
    """100 RRO with the magnet / RRO without it: the first two points of ``results.runout``, in that order."""
    found = runout.get("points") or []
    with_magnet, without = ((number_or_none(p.get("rro_um")) for p in found[:2]) if len(found) >= 2
                            else (None, None))
    return 100.0 * with_magnet / without if with_magnet is not None and without else None


def results(campaign: dict, runner) -> dict:
    """``runout`` (both points) and ``bias_magnet``: their ratio beside the dissertation's."""
    runout = points.runout_results(runner)
    return {'runout': runout,
            'bias_magnet': {'ratio_pct': ratio_pct(runout), 'dissertation_ratio_pct': BIAS_MAGNET_RATIO[1],
                            'ratio_kind': '100 RRO with the magnet / RRO without it, pk-pk at the laser target'}}


def summary_rows(results: dict) -> list[tuple[str, str]]:
    """Both runout points and the ratio."""
    rows = points.runout_summary(results)
    ratio = (results.get('bias_magnet') or {}).get('ratio_pct')
    if ratio is not None:
        rows.append(('RRO with / without the bias magnet', f'{ratio:.1f} % (dissertation {BIAS_MAGNET_RATIO[1]:g} %)'))
    return rows


def report(page) -> None:
    """Both points, their ratio beside the 89 %, their orbits and orders side by side, each point's figures."""
    page.section("Bias magnet (Chapter 4): runout with and without the magnet", "bias-magnet")
    found = points.runout_points_of(page)
    points.runout_table(page, found)
    runout = page.results.get("runout") if isinstance(page.results.get("runout"), dict) else {}
    page.table(["quantity", "rig", "dissertation", "unit"],
               [["RRO with the magnet / without it", ratio_pct(runout), BIAS_MAGNET_RATIO[1], "%"]])
    page.text(_BIAS_NOTE)
    analysed = points.runout_point_figures(page, found, "runout")
    if len(analysed) >= 2:
        harmonics = {points.point_label(p): p.get("harmonics_um") or {} for p in found}
        page.figure("bias_magnet_runout", "laser-target orbits at 62 Hz with the bias magnet and without it, each "
                    "over its own whole revolutions, and their 1X-3X radial amplitudes (0-pk, runout_analyzer)",
                    lambda p: figures.runout_comparison_figure(analysed, harmonics, p,
                                                               title="runout with and without the bias magnet"))
    else:
        page.note("fewer than two runout points analysed; no with / without figure")


def reported_values(results: dict, params: dict) -> list[dict]:
    """The with / without ratio beside the dissertation's 89 %."""
    return [row(BIAS_MAGNET_RATIO, ratio_pct(results.get("runout") or {}), _BIAS_NOTE)]
