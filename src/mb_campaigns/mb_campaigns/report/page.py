"""What a report section is written with: the page of one run folder, its tables, figures, notes and recordings.

:class:`Page` reads ``results.json`` and the parameters of a run folder, loads its recordings once each and
gathers the HTML parts, the notes and the figures as a procedure's section adds them. A missing topic, window or
key gives a note, never an exception.
"""

from __future__ import annotations

import csv
import html
import io
import json
import re
from functools import cached_property
from pathlib import Path

import numpy as np

from mb_campaigns import forked
from mb_campaigns.report.records import Recording, Stream, load_recording
from mb_campaigns.report.values import number_or_none
from mb_rig_common import topics

__all__ = ["ACCELEROMETER", "HAMMER", "LASER", "LOAD_CELL", "TACHOMETER", "TORQUE_METER", "Page", "csv_text", "esc",
           "has_window", "table", "window_of"]

ACCELEROMETER = topics.sensor("accelerometer")
LASER = topics.sensor("laser_displacement")
TACHOMETER = topics.sensor("tachometer")
TORQUE_METER = topics.sensor("torque_meter")
HAMMER = topics.sensor("hammer_force")
LOAD_CELL = topics.sensor("load_cell")
BLOCK_TOPICS = {ACCELEROMETER, LASER, TACHOMETER, TORQUE_METER, HAMMER, LOAD_CELL}

CAMPBELL_MAX_RPM = 7000.0


def esc(value) -> str:
    """``value`` as HTML text."""
    return html.escape(str(value))


def note_markup(text: str) -> str:
    """A note of the report as HTML: in its place among the parts, and in the list of notes."""
    return f'<p class="note">{esc(text)}</p>'


def _plain(value) -> str:
    number = number_or_none(value)
    return f"{number:.4g}" if number is not None else str(value)


def has_window(item: dict) -> bool:
    """True when ``item`` gives a start and an end time."""
    return number_or_none(item.get("t_start_s")) is not None and number_or_none(item.get("t_end_s")) is not None


def _fmt(value) -> str:
    """Numbers to 4 significant figures, None as a dash, other things as text."""
    if value is None:
        return "&mdash;"
    if isinstance(value, bool):
        return esc(value)
    number = number_or_none(value)
    if number is not None:
        return f"{number:.4g}"
    if isinstance(value, dict):
        return esc(", ".join(f"{k} {_plain(v)}" for k, v in value.items()))
    if isinstance(value, (list, tuple)):
        return esc(", ".join(_plain(v) for v in value))
    return esc(value)


def table(headers: list[str], rows: list[list], row_classes: list[str] | None = None) -> str:
    """An HTML table: numbers right-aligned to 4 significant figures, None as a dash."""
    head = "".join(f"<th>{esc(h)}</th>" for h in headers)
    body = []
    for i, row in enumerate(rows):
        cls = f' class="{row_classes[i]}"' if row_classes and row_classes[i] else ""
        cells = "".join(f'<td class="num">{_fmt(c)}</td>' if number_or_none(c) is not None else f"<td>{_fmt(c)}</td>"
                        for c in row)
        body.append(f"<tr{cls}>{cells}</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def _csv_cell(value) -> str:
    """A table cell as CSV text: numbers at full precision, None empty, lists and dicts as the HTML shows them."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return str(value)
    number = number_or_none(value)
    if number is not None:
        return repr(number)
    if isinstance(value, dict):
        return ", ".join(f"{k} {_csv_cell(v)}" for k, v in value.items())
    if isinstance(value, (list, tuple)):
        return ", ".join(_csv_cell(v) for v in value)
    return str(value)


def csv_text(headers: list[str], rows: list[list]) -> str:
    """The CSV of a table: a header row, then one row per table row (:func:`_csv_cell` of each cell)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(headers)
    for row in rows:
        writer.writerow([_csv_cell(c) for c in row])
    return out.getvalue()


def window_of(windows: list[dict], label: str | None, time_s: float | None, index: int, kinds: tuple):
    """The window of a procedure step, or None.

    Looked for by label (exact, then contained in the window's label), then as the window of one of ``kinds``
    (a kind containing one of them) that starts nearest before ``time_s`` and holds it, then as the
    ``index``-th window of those kinds. When no window has one of the kinds, every window is a candidate.
    """
    usable = [w for w in windows if isinstance(w, dict) and has_window(w)]
    candidates = [w for w in usable if any(k in str(w.get("kind", "")) for k in kinds)] or usable
    if label:
        for window in usable:
            if window.get("label") == label:
                return window
        for window in candidates:
            if label in str(window.get("label", "")):
                return window
    if time_s is not None:
        holding = [w for w in candidates if w["t_start_s"] - 0.5 <= time_s < w["t_end_s"]]
        if holding:
            return min(holding, key=lambda w: abs(w["t_start_s"] - time_s))
    return candidates[index] if index < len(candidates) else None


class Page:
    """The report of one run folder while it is written: its data, its recordings, and the parts gathered.

    Parameters
    ----------
    run_dir : Path
        The run folder holding ``results.json`` (and, where it names relative paths, the recordings).

    Attributes
    ----------
    data : dict
        ``results.json`` (empty when it cannot be read).
    params : dict
        Every parameter for the model: the run's values over the defaults.
    parts, notes, figures, tables : list
        HTML parts in page order, the notes, the figure files and the table CSVs written (the figures and their
        parts once :meth:`draw_figures` has drawn them).
    """

    def __init__(self, run_dir: Path):
        self.run_dir = run_dir
        self.figure_dir = run_dir / "figures"
        self.table_dir = run_dir / "tables"
        self.tables: list[Path] = []
        self.parts: list[str] = []
        self.notes: list[str] = []
        self.figures: list[Path] = []
        self._pending: list[tuple] = []  # (index in parts, path, caption, draw) of the figures not drawn yet
        self.loaded: dict[str, Recording] = {}
        self.data = self._load_results()
        self.params = self._model_params()

    @property
    def results(self) -> dict:
        """The ``results`` object of results.json (empty when missing)."""
        return self.data.get("results") if isinstance(self.data.get("results"), dict) else {}

    # --- parts ------------------------------------------------------------------------------------------------
    def section(self, title: str, anchor: str | None = None) -> None:
        """A section heading; ``anchor`` gives it an id to link to."""
        self._section = anchor or title
        ident = f' id="{esc(anchor)}"' if anchor else ""
        self.parts.append(f"<h2{ident}>{esc(title)}</h2>")

    def text(self, text: str) -> None:
        self.parts.append(f"<p>{esc(text)}</p>")

    def raw(self, markup: str) -> None:
        self.parts.append(markup)

    def table(self, headers: list[str], rows: list[list], name: str | None = None) -> None:
        """Add :func:`table` of ``headers`` and ``rows``, written as CSV beside the report (:meth:`table_markup`)."""
        self.raw(self.table_markup(headers, rows, name))

    def table_markup(self, headers: list[str], rows: list[list], name: str | None = None,
                     row_classes: list[str] | None = None) -> str:
        """The HTML of a table with a link to its CSV, ``tables/<name>.csv`` in the run folder (written here).

        ``name`` defaults to the current section's; a name used before gets a number.
        """
        stem = re.sub(r"[^a-z0-9]+", "_", (name or getattr(self, "_section", "table")).lower()).strip("_") or "table"
        used = getattr(self, "_table_names", set())
        self._table_names = used
        unique, n = stem, 1
        while unique in used:
            n += 1
            unique = f"{stem}_{n}"
        used.add(unique)
        path = self.table_dir / f"{unique}.csv"
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(csv_text(headers, rows))
            self.tables.append(path)
            link = f'<p class="csv"><a href="tables/{esc(path.name)}">{esc(path.name)}</a></p>'
        except OSError as error:
            link = note_markup(f"table CSV not written: {error}")
        return table(headers, rows, row_classes) + link

    def note(self, text: str) -> None:
        self.notes.append(text)
        self.parts.append(note_markup(text))

    def figure(self, name: str, caption: str, draw) -> None:
        """A figure drawn with ``draw(path)`` at :meth:`draw_figures`, in its place among the parts.

        ``draw`` must do nothing but draw (it may run in another process); a failure becomes a note, not an
        exception.
        """
        self._pending.append((len(self.parts), self.figure_dir / f"{name}.png", caption, draw))
        self.parts.append("")  # the figure, or the note of its failure, once drawn

    def draw_figures(self) -> None:
        """Draw the figures added so far (:func:`draw_all`: two processes on a machine of two cores or more)."""
        pending, self._pending = self._pending, []
        errors = draw_all([(path, draw) for _, path, _, draw in pending])
        for (index, path, caption, _), error in zip(pending, errors):
            if error is None:
                self.figures.append(path)
                self.parts[index] = (f'<figure><img src="figures/{esc(path.name)}" alt="{esc(caption)}">'
                                     f"<figcaption>{esc(caption)}</figcaption></figure>")
            else:
                text = f"figure {path.stem} not drawn: {error}"
                self.notes.append(text)
                self.parts[index] = note_markup(text)

    # --- results.json -----------------------------------------------------------------------------------------
    def _load_results(self) -> dict:
        path = self.run_dir / "results.json"
        try:
            data = json.loads(path.read_text())
        except (OSError, ValueError) as error:
            self.note(f"results.json not readable ({error}); the report shows what the recording gives")
            return {}
        if not isinstance(data, dict):
            self.note("results.json does not hold an object")
            return {}
        return data

    def _model_params(self) -> dict:
        from mb_sim.params import default_params

        params = default_params()
        given = self.data.get("params")
        if not isinstance(given, dict) or not given:
            self.note("results.json gives no parameters: the wang2005 defaults are shown and used for the "
                      "linearised model")
            return params
        params.update({k: float(v) for k, v in given.items() if number_or_none(v) is not None})
        return params

    def recording_of(self, item: dict | None = None):
        """The recording of a procedure step: its own, else its run's (the bag folder), else the campaign's first."""
        item = item or {}
        if item.get("recording"):
            return item["recording"]
        for run in self.data.get("runs") or []:
            if (isinstance(run, dict) and run.get("label") == item.get("run", run.get("label"))
                    and run.get("recordings")):
                files = run["recordings"]
                return str(Path(files[0]).parent) if len(files) > 1 else files[0]
        return self.data.get("recording")

    # --- recordings -------------------------------------------------------------------------------------------
    def recording(self, path) -> Recording | None:
        """The recording at ``path``, loaded once (relative paths are taken from the run folder)."""
        if not path:
            return None
        candidate = Path(path)
        if not candidate.is_absolute() and not candidate.exists():
            candidate = self.run_dir / candidate
        key = str(candidate)
        if key not in self.loaded:
            recording = load_recording(candidate, BLOCK_TOPICS)
            for note in recording.notes:
                self.note(note)
            self.loaded[key] = recording
        return self.loaded[key]

    def stream(self, path, topic: str, purpose: str) -> Stream | None:
        """One topic of a recording, or None with a note saying what is missing for ``purpose``."""
        recording = self.recording(path)
        if recording is None:
            self.note(f"{purpose}: no recording named in results.json")
            return None
        stream = recording.streams.get(topic)
        if stream is None:
            self.note(f"{purpose}: topic {topic} is not in the recording {path}")
        return stream

    # --- the linearised model ---------------------------------------------------------------------------------
    @cached_property
    def campbell(self):
        """The Campbell diagram of the linearised model over 0 to CAMPBELL_MAX_RPM, or the ValueError it raised."""
        from mb_sim.linear import campbell

        try:
            return campbell(self.params, np.linspace(0.0, CAMPBELL_MAX_RPM / 60.0, 141))
        except ValueError as error:
            return error

    def critical_speeds_rpm(self) -> list:
        """The critical speeds of the linearised model [rpm] (none when it could not be evaluated)."""
        result = self.campbell
        return [] if isinstance(result, ValueError) else [60.0 * s for s in result.critical_speeds_hz]


#: Whether :func:`draw_all` may draw in a forked child (False: every figure in this process, e.g. for a test that
#: watches the draws).
PARALLEL_FIGURES = True


def _draw_one(path: Path, draw) -> str | None:
    """``draw(path)``; None, or what went wrong."""
    try:
        draw(path)
    except Exception as error:  # noqa: BLE001 - a figure that cannot be drawn must not lose the report
        return f"{type(error).__name__}: {error}"
    return None


def draw_all(jobs: list[tuple[Path, object]]) -> list[str | None]:
    """Run each ``draw(path)`` of ``jobs``; for each, None or what went wrong.

    A figure is CPU work in matplotlib (0.1-0.8 s) and a report draws 5 to 20: where the machine has a second core
    and a fork is safe (:func:`mb_campaigns.forked.available`), every other figure is drawn in a forked child, which
    has the data already and writes its failures to a file. If the child dies, its figures are drawn here.
    """
    import os
    import tempfile

    if not PARALLEL_FIGURES or len(jobs) < 2 or not forked.available() or (os.cpu_count() or 1) < 2:
        return [_draw_one(path, draw) for path, draw in jobs]
    theirs, mine = jobs[1::2], jobs[0::2]
    with tempfile.TemporaryDirectory(prefix="rig_figures_") as folder:
        said = Path(folder) / "errors.json"
        pid = forked.start(lambda: said.write_text(json.dumps([_draw_one(path, draw) for path, draw in theirs])))
        try:
            my_errors = [_draw_one(path, draw) for path, draw in mine]
        finally:  # the child is waited for however this ends
            code = forked.wait(pid)
        try:
            their_errors = json.loads(said.read_text()) if code == 0 else None
        except (OSError, ValueError):
            their_errors = None
    if not isinstance(their_errors, list) or len(their_errors) != len(theirs):
        their_errors = [_draw_one(path, draw) for path, draw in theirs]
    out = [None] * len(jobs)
    out[0::2], out[1::2] = my_errors, their_errors
    return out
