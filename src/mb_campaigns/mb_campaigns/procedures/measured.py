"""The report of an analysed recording (``./rig analyze``): each kind of point it holds in its campaign's section.

No campaign file names this procedure: ``./rig analyze`` writes ``results.json`` with ``"procedure":
"measured"`` beside the recording (:func:`mb_campaigns.api.write_analysis_report`) and the report is built from
it as a campaign's is. ``results.points`` (one entry per point of an imported recording, in manifest order) say
which sections it gets, with the figures the campaigns that measure those points draw:

``impulse`` points
    the impulse campaign's section: each point's decay with its log-decrement peaks and its spectrum, from the
    hammer blow to the end of the point;
``runout`` points
    one: the runout campaign's (trace and orbit, 3-D trajectory, order spectrum); several at more than one
    speed: the speed sweep's (RRO against speed, the unbalance response through the points, each point's
    figures); several at one speed, each with its unbalance (``set: {U: ...}``): the unbalance sweep's;
``friction`` points
    the friction campaign's (torque against speed with the fitted line).

The Campbell diagram, the API 684 margins, the mode shapes and the record overview follow, as in every report.
A recording without point windows (a campaign's recording, replayed) gets the tables of its results; its own
run folder's report draws the figures.
"""

from __future__ import annotations

from mb_campaigns.procedures import friction, impulse, points, runout, speed_sweep, unbalance_sweep
from mb_campaigns.report.values import number_or_none

#: No point kind is driven: the points were measured elsewhere.
POINTS: dict = {}


def results(campaign: dict, runner) -> dict:
    """Not a campaign's procedure: an analysed recording's results are ``./rig analyze``'s (nothing to add)."""
    return {}


def _points(results: dict, kind: str) -> list[dict]:
    return [p for p in results.get("points") or [] if isinstance(p, dict) and p.get("kind") == kind]


def runout_procedure(results: dict):
    """The procedure whose runout section the runout points of ``results`` get (see the module notes)."""
    found = _points(results, "runout") or (results.get("runout") or {}).get("all") or []
    speeds = {round(s, 3) for s in (number_or_none(p.get("speed_rpm")) for p in found) if s is not None}
    if len(found) > 1 and len(speeds) > 1:
        return speed_sweep
    if len(found) > 1 and all(number_or_none(p.get("U_kg_m")) is not None for p in found):
        return unbalance_sweep
    return runout


def summary_rows(results: dict) -> list[tuple[str, str]]:
    """One line per point: zeta, fn, k, c of an impulse point, RRO and orders of a runout point; the friction line."""
    rows = []
    for p in _points(results, "impulse"):
        if p.get("zeta") is None:
            rows.append((f"impulse {p.get('label')}", str(p.get("status"))))
            continue
        mass = (f", k {p['k_n_per_m']:.0f} N/m, c {p['c_ns_per_m']:.3f} N s/m" if number_or_none(
            p.get("k_n_per_m")) else "")
        rows.append((f"impulse {p.get('label')}", f"zeta {p['zeta']:.4f} +/- {p['zeta_uncertainty']:.2g}, fn "
                     f"{p['fn_hz']:.2f} Hz{mass}"))
    runouts = _points(results, "runout")
    if runouts:
        rows += points.runout_summary({"runout": {"points": runouts}})
    if results.get("friction"):
        rows += points.friction_summary({"friction": {**results["friction"], "ratio_to_reference": None}})
    return rows


def _with_decay_windows(page) -> None:
    """Each impulse point's decay window: from the hammer blow (``impulse_time_s``) to the end of the point.

    The campaign's impulse windows start at the blow; an imported point's starts at its RESET, before it.
    """
    windows = []
    for window in page.data.get("windows") or []:
        if isinstance(window, dict) and window.get("kind") == "impulse" and number_or_none(
                window.get("impulse_time_s")) is not None:
            window = {**window, "t_start_s": window["impulse_time_s"]}
        windows.append(window)
    page.data["windows"] = windows


def report(page) -> None:
    """The impulse, runout and friction sections of the point kinds the recording holds (module notes)."""
    found = page.results
    if not (page.data.get("windows") or []):
        page.note("the recording names no point windows (a campaign's recording, replayed): the tables show the "
                  "analysis results; the figures of the points are in the campaign's own report")
    page.note("the linearised model (Campbell diagram, margins, mode shapes, unbalance response) is that of the "
              "parameters in results.json (the defaults where the bench data give none: ./rig calibrate fits "
              "them to the data)")
    _with_decay_windows(page)
    impulses = _points(found, "impulse") or found.get("damping")
    if impulses:
        impulse.report(page)
    if _points(found, "runout") or (found.get("runout") or {}).get("all"):
        runout_procedure(found).report(page)
    if found.get("friction"):
        friction.report(page)
    if not (impulses or found.get("runout") or found.get("friction")):
        page.note("the analysis gave no impulse, runout or friction result")


def reported_values(results: dict, params: dict) -> list[dict]:
    """The measured values beside the dissertation's, as each campaign's section sets them."""
    rows = []
    if results.get("damping"):
        rows += impulse.reported_values(results, params)
    if results.get("runout"):
        rows += runout_procedure(results).reported_values(results, params)
    if results.get("friction"):
        rows += friction.reported_values(results, params)
    return rows
