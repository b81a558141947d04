"""The campaign report: ``run_dir/report.html`` with its PNG figures in ``run_dir/figures/``.

:func:`build_report` reads ``results.json`` and the recording(s) a campaign wrote and writes one self-contained
HTML page (inline style, figures referenced relatively): the summary, the notes, the rig's values beside the
dissertation's, the section of the campaign's procedure (:mod:`mb_campaigns.procedures`: it re-runs the analyses
on the recorded instrument signals inside the procedure's windows only to draw them; the numbers in the tables
are the campaign's), the Campbell diagram, the record overview, the windows and the parameters. A missing topic,
window or key gives a note in the report, never an exception.
"""

from __future__ import annotations

from pathlib import Path

from mb_campaigns.report import figures, rotordynamics
from mb_campaigns.report.page import (
    ACCELEROMETER,
    CAMPBELL_MAX_RPM,
    HAMMER,
    LASER,
    TACHOMETER,
    TORQUE_METER,
    Page,
    esc,
    has_window,
    note_markup,
)
from mb_campaigns.report.values import number_or_none, reported_values

__all__ = ["build_report"]

_STYLE = """
body { font-family: sans-serif; margin: 2em; max-width: 1200px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em 0; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }
th { background: #eee; }
td.num { text-align: right; font-family: monospace; }
tr.assumed td { background: #fff4d6; }
.note { background: #fdecea; border-left: 4px solid #c0392b; padding: 0.3em 0.8em; margin: 0.3em 0; }
figure { margin: 1em 0; } figcaption { font-size: 0.9em; color: #444; }
img { max-width: 100%; border: 1px solid #ddd; }
p.csv { font-size: 0.8em; margin: -1.2em 0 1.5em 0; }
"""


def _campbell_section(page: Page) -> None:
    """The Campbell diagram and critical speeds of the linearised model."""
    page.section("Linearised model: Campbell diagram")
    result = page.campbell
    if isinstance(result, ValueError):
        page.note(f"linearised model not evaluated: {result}")
        return
    page.table(["quantity", "value", "unit"], [
        ["critical speeds (forward, sliding pivot)", page.critical_speeds_rpm() or None, "rpm"],
        ["dissertation's first critical speed", 1305.0, "rpm"]])
    speed_hz = number_or_none(page.params.get("speed_hz"))
    page.figure("campbell", f"Campbell diagram over 0-{CAMPBELL_MAX_RPM:.0f} rpm with the 1X line "
                "(sliding pivot); red dots: critical speeds",
                lambda p: figures.campbell_figure(result, p, title="Campbell diagram",
                                                  operating_rpm=speed_hz * 60.0 if speed_hz else None))


def _timeline_section(page: Page) -> None:
    """One overview figure per run of the campaign (each run has its own recording and time axis)."""
    data = page.data
    runs = [r for r in data.get("runs") or [] if isinstance(r, dict) and r.get("recordings")] or [{}]
    for i, run in enumerate(runs):
        name = run.get("label", "")
        recording = page.recording(page.recording_of({"run": name} if name else None))
        if recording is None or not recording.streams:
            page.note(f"run {name}: no instrument stream could be read from the recording; no overview")
            continue
        panels = []
        for topic, ylabel, scale in ((ACCELEROMETER, "acceleration, inst. [m/s^2]", 1.0),
                                     (LASER, "laser, inst. [um]", 1e6),
                                     (TACHOMETER, "speed [rpm]", 60.0), (TORQUE_METER, "drive torque [N m]", 1.0),
                                     (HAMMER, "hammer, inst. [N]", 1.0)):
            stream = recording.streams.get(topic)
            if stream is not None:
                channels = {k: v * scale for k, v in stream.channels.items()
                            if not (topic == TACHOMETER and k != "speed")}
                panels.append((ylabel, stream.times_s, channels))
        windows = [w for w in data.get("windows") or []
                   if isinstance(w, dict) and has_window(w) and w.get("run", name) == name]
        title = f"record overview, run {name}" if name else "record overview"
        page.figure("timeline" if len(runs) == 1 else f"timeline_{i + 1}",
                    f"{title}: instrument signals over simulated time (instantaneous values), the analysis "
                    "windows shaded, rig events as vertical lines",
                    lambda p: figures.timeline_figure(panels, windows, recording.events, p, title=title))


# -- tables --------------------------------------------------------------------------------------------------------

def _reported_table(page: Page, rows: list[dict]) -> str:
    table_rows = [[r.get("quantity"), r.get("rig"), r.get("dissertation"), r.get("unit"),
                   None if r.get("relative_difference") is None else 100.0 * r["relative_difference"],
                   r.get("note")] for r in rows]
    return page.table_markup(["quantity", "rig", "dissertation", "unit", "(rig - dissertation) / dissertation [%]",
                              "note"], table_rows, "reported_values")


def _parameter_table(page: Page, data: dict, params: dict) -> str:
    from mb_sim.params import PARAMS

    given = data.get("params") if isinstance(data.get("params"), dict) and data.get("params") else params
    assumed = set(data.get("assumed") or [])
    rows, classes = [], []
    for name, value in given.items():
        spec = PARAMS.get(name)
        flagged = name in assumed or bool(spec and spec.assumed)
        rows.append([name, value, spec.unit if spec else "?", spec.source if spec else "not in the parameter table",
                     "ASSUMED" if flagged else "", spec.description if spec else ""])
        classes.append("assumed" if flagged else "")
    return page.table_markup(["parameter", "value", "unit", "source", "assumed", "description"], rows, "parameters",
                             classes)


def _windows_table(page: Page, data: dict) -> str:
    rows = [[w.get("label"), w.get("kind"), w.get("t_start_s"), w.get("t_end_s")]
            for w in data.get("windows") or [] if isinstance(w, dict)]
    return page.table_markup(["step", "kind", "start [s]", "end [s]"], rows, "windows")


def build_report(run_dir) -> Path:
    """Write ``run_dir/report.html`` and its figures (``run_dir/figures/*.png``) for one campaign run.

    Parameters
    ----------
    run_dir : str or Path
        The run folder holding ``results.json`` (and, where it names relative paths, the recordings).

    Returns
    -------
    Path
        The report file.
    """
    from mb_campaigns.procedures import find_procedure

    run_dir = Path(run_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    page = Page(run_dir)
    data = page.data
    campaign = str(data.get("campaign", "unknown"))
    name = str(data.get("procedure") or campaign)

    for td in data.get("touchdowns") or []:
        page.note(f"touchdown during {td.get('label')} (run {td.get('run')}): {td.get('description')}; the point "
                  "has no analysis result and the next point started from a reset")
    if data.get("complete") is False:
        page.note(f"the campaign was cut short ({data.get('interrupted')}): {data.get('points_done')} points kept")
    body_start = len(page.parts)
    procedure = find_procedure(name)
    if procedure is None:
        page.note(f"campaign {campaign!r} is not one the report knows; only the common parts are shown")
    else:
        procedure.report(page)
    _campbell_section(page)
    rotordynamics.margins_section(page)
    rotordynamics.mode_shapes_section(page)
    if data.get("recording"):
        page.section("Record overview")
        _timeline_section(page)
    else:
        page.note("results.json names no recording; no figures from recorded signals")
    page.draw_figures()
    sections = page.parts[body_start:]

    summary = page.table_markup(["item", "value"], [
        ["campaign", campaign], ["preset", data.get("preset")], ["presets", data.get("presets")],
        ["started", data.get("started")], ["wall time [s]", data.get("wall_s")],
        ["recordings", data.get("recordings") or data.get("recording")],
        ["dropped samples", data.get("dropped_samples")]], "summary")
    rows = reported_values(name, page.results, page.params)
    reported = _reported_table(page, rows)
    windows, parameters = _windows_table(page, data), _parameter_table(page, data, page.params)
    html = [f"<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>mb-rig {esc(campaign)} report</title>"
            f"<style>{_STYLE}</style></head><body>",
            f"<h1>mb-rig campaign report: {esc(campaign)}</h1>", summary,
            "<h2>Notes</h2>" + ("".join(note_markup(n) for n in page.notes)
                                if page.notes else "<p>none</p>"),
            "<h2>Reported values: rig beside the dissertation</h2>",
            "<p>The dissertation's figures disagree with each other in places (64 um at 3000 rpm in Fig. 2-13, "
            "40.2 um at the same speed in Fig. 2-15); the rig does not tune itself to any of them.</p>",
            reported, *sections,
            "<h2>Procedure windows (simulated time)</h2>", windows,
            "<h2>Parameters used</h2><p>Rows marked ASSUMED are values the dissertation does not give.</p>",
            parameters, "</body></html>"]
    path = run_dir / "report.html"
    path.write_text("\n".join(html))
    return path
