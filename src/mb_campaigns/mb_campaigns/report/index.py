"""``runs/index.html``: one row per run folder, its campaign, preset, date, key results and a link to its report.

:func:`build_index` lists every folder of the runs directory: those with a ``results.json`` with the lines of
the printed summary (the procedure's ``summary_rows``) and the first critical speed's amplification factor and
separation margin; a calibration's (``calibration.json``) with its fitted values; those without either (a run
under way, or one killed before it wrote it) say so. The campaign API rebuilds it after each run and each
calibration. The table is also ``runs/index.csv``.
"""

from __future__ import annotations

import json
from pathlib import Path

from mb_campaigns.report.page import csv_text, esc
from mb_campaigns.report.values import number_or_none

__all__ = ["build_index", "index_rows"]

HEADERS = ["run folder", "campaign", "preset", "date", "complete", "key results", "report"]


def _key_results(doc: dict) -> list[str]:
    """The summary lines of a results.json document, and the first critical speed's AF and margin."""
    from mb_campaigns.procedures import find_procedure

    results = doc.get("results") if isinstance(doc.get("results"), dict) else {}
    lines = []
    procedure = find_procedure(str(doc.get("procedure") or doc.get("campaign") or ""))
    if procedure is not None:
        try:
            lines = [f"{label}: {text}" for label, text in procedure.summary_rows(results)]
        except (KeyError, IndexError, TypeError, ValueError, AttributeError) as error:
            lines = [f"summary not readable: {error}"]
    criticals = (results.get("rotordynamics") or {}).get("critical_speeds") or []
    for entry in criticals[:1]:
        af, margin = number_or_none(entry.get("amplification_factor")), number_or_none(
            entry.get("separation_margin_percent"))
        speed = number_or_none(entry.get("peak_speed_rpm") or entry.get("critical_speed_rpm"))
        required = number_or_none(entry.get("required_separation_margin_percent"))
        lines.append("first critical " + (f"{speed:.0f} rpm" if speed is not None else "?") + ": AF "
                     + (f"{af:.2f}" if af is not None else "n/a") + ", separation margin "
                     + (f"{margin:.1f} %" if margin is not None else "n/a") + " (API 684 asks "
                     + (f"{required:.1f} %" if required is not None else "n/a") + ")")
    dropped = doc.get("dropped_samples")
    if dropped is not None:
        lines.append(f"dropped samples: {dropped}")
    return lines


def _calibration_row(folder: Path, link: str) -> list:
    """The row of a calibration folder (``calibration.json``): its fitted values with their 1-sigma."""
    try:
        doc = json.loads((folder / "calibration.json").read_text())
        params = doc.get("params") or {}
        lines = [f"{name} {p['value']:.5g} +/- {p['std']:.2g} {p.get('unit', '')} (1-sigma)".rstrip()
                 for name, p in params.items()]
        lines.append(f"consistent: {'yes' if doc.get('consistent') else 'no'} (chi-square "
                     f"{number_or_none(doc.get('chi_square')) or 0.0:.3g}, {doc.get('dof')} degrees of freedom)")
    except (OSError, ValueError, KeyError, TypeError) as error:
        return [folder.name, "calibration", None, None, None, [f"calibration.json not readable: {error}"], link]
    return [folder.name, "calibration", doc.get("preset"), doc.get("started"), True, lines, link]


def index_rows(runs_dir) -> list[list]:
    """One row per folder of ``runs_dir`` (see :data:`HEADERS`), newest first by folder name's time stamp."""
    runs_dir = Path(runs_dir)
    rows = []
    folders = [p for p in runs_dir.iterdir() if p.is_dir()] if runs_dir.is_dir() else []
    for folder in sorted(folders, key=lambda p: (p.stat().st_mtime, p.name), reverse=True):
        report = folder / "report.html"
        link = f"{folder.name}/report.html" if report.is_file() else f"{folder.name}/"
        if not (folder / "results.json").exists() and (folder / "calibration.json").is_file():
            rows.append(_calibration_row(folder, link))
            continue
        try:
            doc = json.loads((folder / "results.json").read_text())
            if not isinstance(doc, dict):
                raise ValueError("results.json does not hold an object")
        except (OSError, ValueError) as error:
            reason = "no results.json (under way, or stopped before writing it)" if isinstance(
                error, FileNotFoundError) else f"results.json not readable: {error}"
            rows.append([folder.name, None, None, None, None, [reason], link])
            continue
        rows.append([folder.name, doc.get("campaign"), doc.get("preset"), doc.get("started"), doc.get("complete"),
                     _key_results(doc), link])
    return rows


def build_index(runs_dir) -> Path:
    """Write ``runs_dir/index.html`` (and ``index.csv``) listing every run folder; returns the HTML file."""
    runs_dir = Path(runs_dir)
    runs_dir.mkdir(parents=True, exist_ok=True)
    rows = index_rows(runs_dir)
    body = []
    for row in rows:
        cells = [esc(v) if v is not None else "&mdash;" for v in row[:5]]
        lines = "<br>".join(esc(line) for line in row[5])
        body.append("<tr>" + "".join(f"<td>{c}</td>" for c in cells) + f"<td>{lines}</td>"
                    f'<td><a href="{esc(row[6])}">{esc(row[6])}</a></td></tr>')
    head = "".join(f"<th>{esc(h)}</th>" for h in HEADERS)
    html = ("<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>mb-rig runs</title><style>"
            "body { font-family: sans-serif; margin: 2em; color: #222; } table { border-collapse: collapse; "
            "font-size: 0.9em; } th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: left; "
            "vertical-align: top; } th { background: #eee; }</style></head><body>"
            f"<h1>mb-rig runs in {esc(runs_dir.resolve())}</h1><p>{len(rows)} run folders, newest first; "
            'the table as <a href="index.csv">index.csv</a>.</p>'
            f"<table><tr>{head}</tr>{''.join(body)}</table></body></html>")
    (runs_dir / "index.csv").write_text(csv_text(HEADERS, [r[:5] + ["; ".join(r[5]), r[6]] for r in rows]))
    path = runs_dir / "index.html"
    path.write_text(html)
    return path
