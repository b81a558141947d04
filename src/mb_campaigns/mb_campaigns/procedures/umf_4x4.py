"""Chapter 2: the 2X and 3X runout of the unbalanced magnetic force of the 4:4 slot/pole motor.

The dissertation measured it (Fig. 2-12) and put it down to that force, which its own model leaves out. The
rig's model has it (off by default, mb_sim.elements.magnetic_force; the campaign file turns it on with assumed
amplitudes): the 1X-3X components through the bench (laser, synchronous average) are set beside those of the
model alone on the same parameters.
"""

from __future__ import annotations

from mb_campaigns.procedures import points
from mb_campaigns.report import figures
from mb_campaigns.report.values import number_or_none
from mb_sim.steady import simulate

POINTS = {'runout': points.drive_runout}

#: Rotor time of the model-alone run, from the steady orbit (the figures over its last third) [s].
MODEL_DURATION_S = 1.0


def results(campaign: dict, runner) -> dict:
    """``runout`` and ``umf_model``: the 0-pk 1X-3X of the laser target along X and Y from the model alone."""
    params = runner.sessions[0]['params']
    alone = simulate(params, duration_s=MODEL_DURATION_S, start='steady').to_dict()
    return {'runout': points.runout_results(runner),
            'umf_model': {'harmonics_x_um': alone['harmonics_um'], 'harmonics_y_um': alone['harmonics_y_um'],
                          'rro_um': alone['rro_um'], 'duration_s': MODEL_DURATION_S, 'start': 'steady',
                          'amplitude_kind': '0-pk of the laser-target displacement (mb_sim.steady.simulate, no '
                                            'sensors, no analysis node)'}}


def summary_rows(results: dict) -> list[tuple[str, str]]:
    """The runout line and the model-alone 2X / 3X beside it."""
    rows = points.runout_summary(results)
    model = (results.get('umf_model') or {}).get('harmonics_x_um') or {}
    bench = (results.get('runout') or {}).get('harmonics_x_um') or {}
    if model.get('2X') is not None and bench.get('2X') is not None:
        rows.append(('2X / 3X along X, bench (model alone)', f"2X {bench['2X']:.3f} ({model['2X']:.3f}), "
                     f"3X {bench['3X']:.3f} ({model['3X']:.3f}) um 0-pk"))
    return rows


def report(page) -> None:
    """The runout, the 1X-3X through the bench beside the model alone, and the point's figures."""
    page.section("Unbalanced magnetic force of the 4:4 motor: 2X and 3X runout", "umf-4x4")
    found = points.runout_points_of(page)
    points.runout_table(page, found)
    bench = (found[0].get("harmonics_x_um") or {}) if found else {}
    model = (page.results.get("umf_model") or {}).get("harmonics_x_um") or {}
    rows = []
    for order in ("1X", "2X", "3X"):
        b, m = number_or_none(bench.get(order)), number_or_none(model.get(order))
        rows.append([order, b, m, 100.0 * (b / m - 1.0) if b is not None and m else None])
    page.table(["order", "through the bench, X [um 0-pk]", "model alone, X [um 0-pk]",
                "(bench - model) / model [%]"], rows)
    params = page.params
    page.text(f"Force amplitudes assumed (the dissertation gives none): umf_2x {params.get('umf_2x')} N, "
              f"umf_3x {params.get('umf_3x')} N at l_umf {params.get('l_umf')} m from the CM.")
    if bench and model:
        page.figure("umf_orders", "1X, 2X and 3X of the laser target along X (0-pk): through the bench (laser, "
                    "runout_analyzer) beside the model alone on the same parameters",
                    lambda p: figures.order_bars_figure({"through the bench": bench, "model alone": model}, p,
                                                        title="2X / 3X runout of the unbalanced magnetic force",
                                                        ylabel="X amplitude 0-pk [um]"))
    else:
        page.note("results.json lacks the bench or the model-alone harmonics; no order comparison figure")
    points.runout_point_figures(page, found, "runout")


def reported_values(results: dict, params: dict) -> list[dict]:
    """The RRO beside the dissertation's 56 um simulated and 60 um measured (it gives no 2X / 3X values)."""
    return points.runout_values(results.get("runout") or {}, params)
