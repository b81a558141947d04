"""The campaign API, which the command line and the ``/run_procedure`` action server call.

``./rig campaign``, ``./rig demo``, ``./rig analyze`` (:mod:`.cli`) and the action server (:mod:`.server`) are
thin callers of it.

:func:`run_campaign` runs a campaign and writes its run folder ``<out>/<campaign>-<time>/`` with the MCAP
recording(s), ``results.json`` (keys of the CLI contract) and ``report.html``; :func:`analyze_recording` replays
a recording into fresh analysis nodes and :func:`write_analysis_report` writes its ``results.json`` and
``report.html`` into :func:`analysis_folder`, beside the recording; :func:`summary_rows` gives the printed summary
of either document.
"""

from __future__ import annotations

import datetime
import json
import sys
import time
from pathlib import Path

from mb_campaigns import forked
from mb_campaigns.procedures import find_procedure, points, procedure_name
from mb_campaigns.replay_analysis import analyze_recording
from mb_campaigns.runner import CampaignFailure, CampaignInterrupted, CampaignRunner, available_campaigns, load_campaign
from mb_rig_common.numbers import json_safe

__all__ = ["ReportWriter", "analysis_folder", "analyze_recording", "available_campaigns", "campaign_cost",
           "new_run_dir", "run_campaign", "summary_rows", "write_analysis_report", "write_calibration",
           "write_report"]


def new_run_dir(out: Path, name: str) -> Path:
    """A new folder ``out/<name>-<time>`` (with a suffix when one of that second exists)."""
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    run_dir = out / f'{name}-{stamp}'
    suffix = 1
    while run_dir.exists():
        suffix += 1
        run_dir = out / f'{name}-{stamp}-{suffix}'
    run_dir.mkdir(parents=True)
    return run_dir


def _stderr(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def _windows(runner: CampaignRunner) -> list[dict]:
    """The window of simulated time of each point, with its label, kind and run (and touchdown, if any)."""
    return [{'label': p.label, 'kind': p.procedure, 't_start_s': p.t_start_s, 't_end_s': p.t_end_s,
             'run': p.settings.get('run'), **({'touchdown': p.touchdown} if p.touchdown else {})}
            for p in runner.points]


def _touchdowns(runner: CampaignRunner) -> list[dict]:
    """Every point at which the rotor touched down: its label, run, and the touchdown's time, plane and gap."""
    return [{'label': p.label, 'run': p.settings.get('run'), **p.touchdown} for p in runner.points if p.touchdown]


def campaign_cost(name: str, preset: str | None, overrides: dict, quick: bool) -> tuple[float, float]:
    """What campaign ``name`` asks for before it runs: its simulated seconds and the RK4 steps they take.

    Each run's points at that run's ``dt`` (its preset, its ``set:`` and ``overrides``).
    """
    from mb_sim.params import resolve_params

    campaign = load_campaign(name)
    preset = preset or campaign.get('preset') or 'wang2005'
    runner = CampaignRunner(campaign, Path('.'), preset, overrides, quick=quick)
    seconds = steps = 0.0
    for run in campaign['runs']:
        params = resolve_params(run.get('preset') or preset, {**(run.get('set') or {}), **overrides})
        run_s = sum(points.simulated_seconds(runner, point, params) for point in run['points'])
        seconds += run_s
        steps += run_s / params['dt']
    return seconds, steps


def run_campaign(name: str, preset: str | None, overrides: dict, out: Path, quick: bool, env: dict | None = None,
                 say=_stderr, on_point=None, stop_requested=None, view_topics: bool = False,
                 reports=None, graph=None) -> tuple[dict, Path]:
    """Run campaign ``name`` and write its run folder.

    Parameters
    ----------
    name : str
        A campaign name (:func:`available_campaigns`) or a campaign file.
    preset : str or None
        The preset of the runs that name none (None: the campaign's, else wang2005).
    overrides : dict
        Parameter values by name (MODEL.md names) over every run's.
    out : Path
        The folder the run folder is made in.
    quick : bool
        The campaign file's short ``quick`` durations.
    env : dict, optional
        The environment of the graph's processes (its ROS_DOMAIN_ID is the run's domain; default this process's).
    say : callable
        Takes the progress lines (default: stderr).
    on_point : callable, optional
        ``on_point(index, total, label, sim_time_s)``, called as each point starts.
    stop_requested : callable, optional
        Returns None to go on, or why to stop; checked while the graph runs.
    view_topics : bool
        Also write each recording's instrument samples unpacked as the live view serves them (``/view/*``, one
        JSON message per sample) into ``<recording>_view.mcap`` beside it, listed under ``view_recordings``.
    reports : ReportWriter, optional
        Writes the report (and the runs index) while the caller goes on, e.g. with the next campaign; its
        ``wait()`` says when every report is written. Default: written before this returns.
    graph : mb_campaigns.runner.WarmGraph, optional
        The graph to run on, kept up for the caller's next campaign (its ``output_root`` holds ``out``). Default:
        one for this campaign's runs, stopped when it ends.

    Returns
    -------
    tuple of (dict, Path)
        The results.json document (NaN-free) and the run folder.

    Raises
    ------
    CampaignInterrupted
        When ``stop_requested`` said to stop: the graph has stopped, the recordings are closed, and results.json
        holds the points so far (``"complete": false``); the exception's ``doc`` and ``run_dir`` are those.
    """
    from mb_sim.params import resolve_params  # here, not at the top: ./rig analyze runs without mb_sim

    campaign = load_campaign(name)
    procedure = procedure_name(campaign)
    preset = preset or campaign.get('preset') or 'wang2005'
    resolve_params(preset, overrides)  # bad --set or preset: exit 2 before anything starts
    run_dir = new_run_dir(out, campaign['name'])
    say(f"campaign {campaign['name']} on {preset}: {run_dir}")
    started = time.monotonic()
    runner = CampaignRunner(campaign, run_dir, preset, overrides, quick=quick, env=env, say=say, on_point=on_point,
                            stop_requested=stop_requested, graph=graph)
    try:
        runner.run()
    except CampaignInterrupted as interrupted:
        # the graph has stopped and the recording is closed: keep every point measured so far
        if runner.sessions:
            doc = _document(campaign, procedure, preset, quick, overrides, started, run_dir, runner, complete=False)
            doc['interrupted'] = interrupted.reason
            (run_dir / 'results.json').write_text(json.dumps(doc, indent=1))
            interrupted.doc, interrupted.run_dir = doc, run_dir
        if reports is not None:  # the previous campaign's report, and its index, before this index
            try:
                reports.wait()
            except CampaignFailure as error:
                say(str(error))
        _rebuild_index(out, say)
        raise
    finally:
        partial = {'campaign': campaign['name'], 'preset': preset, 'sessions': runner.sessions}
        (run_dir / 'sessions.json').write_text(json.dumps(partial, indent=1, default=str))
    doc = _document(campaign, procedure, preset, quick, overrides, started, run_dir, runner, complete=True)
    if view_topics:
        from mb_recording.view_records import view_file_of, write_view_file
        doc['view_recordings'] = []
        for recording in doc['recordings']:
            view = view_file_of(recording)
            write_view_file(recording, view)
            doc['view_recordings'].append(str(view))
    (run_dir / 'results.json').write_text(json.dumps(doc, indent=1))
    if not report_available():
        doc['report'] = None
    (reports or ReportWriter(say, background=False)).submit(run_dir, out)
    return doc, run_dir


def report_available() -> bool:
    """Whether the report package (matplotlib) is installed."""
    try:
        import mb_campaigns.report  # noqa: F401
    except ImportError:
        return False
    return True


def write_report(run_dir: Path, out: Path, say=_stderr, index: bool = True) -> None:
    """``report.html`` of a run folder (when the report package is installed), then (``index``) ``out/index.html``."""
    if report_available():
        from mb_campaigns.report import build_report
        say('writing the report')
        build_report(run_dir)
    if index:
        _rebuild_index(Path(out), say)


class ReportWriter:
    """Writes campaign reports; with ``background``, each in a child process while the caller goes on.

    A report is CPU work in matplotlib (2-6 s a campaign) that needs nothing of the graph: ``./rig demo`` draws one
    campaign's figures while the next campaign runs. Each child (:mod:`mb_campaigns.forked`) is forked once its
    campaign's recording is closed, at a lower priority than the graph (``REPORT_NICE``), so that it takes the time the
    graph leaves; at most ``MAX_PENDING`` are drawn at once. It writes the report and exits, and a Ctrl-C leaves it to
    finish; the runs index is rebuilt once every report is written (:meth:`wait`). Without ``background``, or where a
    fork is not safe (:func:`mb_campaigns.forked.available`), the report is written in this process before
    :meth:`submit` returns.
    """

    MAX_PENDING = 2
    REPORT_NICE = 5

    def __init__(self, say=_stderr, background: bool = True):
        self.say, self.background = say, background
        self.pending: list[tuple[int, Path]] = []  # (pid, run folder) of the reports being written
        self.out: Path | None = None  # the folder whose index is to be rebuilt once they are

    def submit(self, run_dir: Path, out: Path) -> None:
        """Write the report of ``run_dir`` (a failure of one written before is raised here)."""
        if not (self.background and forked.available()):
            self.wait()
            write_report(run_dir, out, self.say)
            return
        while len(self.pending) >= self.MAX_PENDING:
            self._wait_one()
        self.pending.append((forked.start(lambda: write_report(run_dir, out, self.say, index=False),
                                          keep_interrupts=False, nice=self.REPORT_NICE), run_dir))
        self.out = Path(out)

    def _wait_one(self) -> None:
        (pid, run_dir) = self.pending.pop(0)
        code = forked.wait(pid)
        if code != 0:
            raise CampaignFailure(f'the report of {run_dir} was not written (exit {code}); its traceback is above')

    def wait(self) -> None:
        """Until every report being written is done, then the runs index.

        A CampaignFailure names a run folder whose report failed; the others are still waited for.
        """
        failure = None
        while self.pending:
            try:
                self._wait_one()
            except CampaignFailure as error:
                failure = failure or error
        if self.out is not None:
            out, self.out = self.out, None
            _rebuild_index(out, self.say)
        if failure is not None:
            raise failure


def analysis_folder(recording: Path) -> Path:
    """Where ``./rig analyze`` writes its report: ``<recording>_analysis/`` beside the recording.

    ``<recording>`` is the recording folder's name, or the .mcap file's without its suffix.
    """
    recording = Path(recording)
    name = recording.name[:-len('.mcap')] if recording.suffix == '.mcap' else recording.name
    return recording.parent / f'{name}_analysis'


def write_analysis_report(doc: dict, folder: Path | None = None, say=_stderr) -> dict:
    """``results.json`` and ``report.html`` of an ``analyze`` document in ``folder`` (default :func:`analysis_folder`).

    The report is a campaign's (:func:`mb_campaigns.report.build_report`) with the sections and figures of the
    point kinds the recording holds (the ``measured`` procedure, :mod:`mb_campaigns.procedures.measured`).
    Returns the document with ``report`` (the report's path, None when the report package is not installed) and
    what the report reads: ``procedure``, ``campaign``, ``windows`` (the recording's points), ``started``.
    """
    recording = Path(doc['recording'])
    folder = Path(folder) if folder is not None else analysis_folder(recording)
    folder.mkdir(parents=True, exist_ok=True)
    config = doc.get('config') or {}
    doc = {**doc, 'campaign': config.get('campaign') or 'analysis', 'procedure': 'measured',
           'preset': config.get('preset'), 'windows': config.get('points') or [],
           'started': datetime.datetime.now().isoformat(timespec='seconds'),
           'recording': str(recording.resolve()), 'report': str(folder / 'report.html')}
    doc = json_safe(doc)
    (folder / 'results.json').write_text(json.dumps(doc, indent=1))
    try:
        from mb_campaigns.report import build_report
        say(f'writing the report: {folder / "report.html"}')
        build_report(folder)
    except ImportError:
        doc['report'] = None
    return doc


def write_calibration(doc: dict, out: Path, report: bool = True, say=_stderr) -> dict:
    """A calibration's folder ``out/calibration-<time>/``: ``calibration.json`` and (``report``) ``report.html``.

    Returns the document with ``calibration`` (the JSON's path) and ``report`` (None without one); ``out``'s
    index of runs is rebuilt.
    """
    folder = new_run_dir(Path(out), 'calibration')
    doc = json_safe({**doc, 'started': datetime.datetime.now().isoformat(timespec='seconds'),
                     'calibration': str(folder / 'calibration.json'),
                     'report': str(folder / 'report.html') if report else None})
    (folder / 'calibration.json').write_text(json.dumps(doc, indent=1))
    if report:
        try:
            from mb_campaigns.report.calibration import build_calibration_report
            say(f'writing the report: {folder / "report.html"}')
            build_calibration_report(folder)
        except ImportError:
            doc['report'] = None
    _rebuild_index(Path(out), say)
    return doc


def _rebuild_index(out: Path, say) -> None:
    """``out/index.html`` over every run folder (a failure is said, never raised: the run is written)."""
    try:
        from mb_campaigns.report.index import build_index
        build_index(out)
    except ImportError:
        return
    except OSError as error:
        say(f'runs index not written: {error}')


def _document(campaign: dict, procedure: str, preset: str, quick: bool, overrides: dict, started: float,
              run_dir: Path, runner: CampaignRunner, complete: bool) -> dict:
    """The results.json document of the points the runner has (all of them when ``complete``), NaN-free."""
    from mb_sim.params import PARAMS

    main_params = runner.sessions[0]['params']
    recordings = [r for s in runner.sessions for r in s['recordings']]
    try:
        results = runner.procedure.results(campaign, runner)
    except (KeyError, IndexError, TypeError, ValueError) as error:
        if complete:
            raise
        results = {'error': f'the points so far do not make the procedure\'s results: {error!r}'}
    results = {**results, 'rotordynamics': _rotordynamics(main_params)}
    doc = {
        'campaign': campaign['name'], 'procedure': procedure, 'description': campaign.get('description', ''),
        'preset': preset, 'presets': [s['preset'] for s in runner.sessions], 'quick': quick,
        'started': datetime.datetime.now().isoformat(timespec='seconds'), 'wall_s': time.monotonic() - started,
        'params': main_params, 'assumed': [n for n in main_params if PARAMS[n].assumed],
        'overrides': overrides, 'results': results, 'windows': _windows(runner),
        'complete': complete, 'points_done': len(runner.points), 'touchdowns': _touchdowns(runner),
        'points': [p.to_dict() for p in runner.points],
        'recording': recordings[0] if recordings else None, 'recordings': recordings,
        'report': str(run_dir / 'report.html'),
        'dropped_samples': sum(s['dropped_samples'] for s in runner.sessions),
        'runs': [{k: v for k, v in s.items() if k != 'params'} for s in runner.sessions],
    }
    try:
        from mb_campaigns.report import reported_values
        doc['reported_values'] = reported_values(procedure, doc['results'], main_params) if complete else []
    except ImportError:
        doc['reported_values'] = []
    return json_safe(doc)  # what results.json, --json and the action's result carry: never NaN


def _rotordynamics(params: dict) -> dict:
    """The linear model's critical-speed margins (API 684) and modes for results.json, or why they are missing."""
    try:
        from mb_sim.rotordynamics import rotordynamic_summary
        return rotordynamic_summary(params)
    except (ImportError, ValueError) as error:
        return {'status': f'not evaluated: {error}', 'critical_speeds': []}


def _analyze_rows(doc: dict) -> list[tuple[str, str]]:
    """The lines of an ``analyze`` document.

    Every damping estimate, every runout record, the friction curve, and whether the replay gave the live results
    again (for each analysis that has results at all).
    """
    results = doc['results']
    rows = []
    for i, d in enumerate((results.get('damping') or {}).get('estimates', []), 1):
        if d.get('status') != 0:
            rows.append((f'damping estimate {i}', d.get('status_text') or 'no result'))
            continue
        mass = f", k {d['k_n_per_m']:.0f} N/m, c {d['c_ns_per_m']:.3f} N s/m" if d.get('mass_kg') else ''
        rows.append((f'damping estimate {i}', f"zeta {d['zeta']:.4f} +/- {d['zeta_uncertainty']:.2g}, fn "
                     f"{d['fn_hz']:.2f} Hz{mass} ({d['peaks_used']} peaks)"))
    runout = results.get('runout') or {}
    rows += points.runout_summary({'runout': {'points': runout.get('all') or [runout]}} if runout else {})
    if runout and runout.get('records') is not None:
        rows.append(('runout records', f"{runout['records_ok']} complete of {runout['records']}"))
    friction = results.get('friction')
    if friction:
        rows += points.friction_summary({'friction': {**friction, 'ratio_to_reference': None}}) or [
            ('friction', friction.get('status') or 'no curve')]
    equal = doc.get('replay_equals_live') or {}
    rows.append(('replay equals live', ', '.join(f'{k} {"yes" if v else "NO"}' for k, v in equal.items()
                                                 if v is not None) or 'no results to compare'))
    return rows


def summary_rows(doc: dict) -> list[tuple[str, str]]:
    """The printed summary of a campaign's or an ``analyze`` document.

    A campaign's: its procedure's lines; an ``analyze`` document's: the runout and friction lines; then the
    dropped samples.
    """
    results = doc['results']
    name = doc.get('procedure') or doc.get('campaign')
    procedure = find_procedure(str(name)) if name else None
    if 'replay_equals_live' in doc:  # an ``analyze`` document: what its --json holds, whatever the campaign
        rows = _analyze_rows(doc)
    elif procedure is not None:
        rows = procedure.summary_rows(results)
    else:
        rows = points.runout_summary(results) + points.friction_summary(results)
    for td in doc.get('touchdowns') or []:
        rows.append((f"touchdown at {td['label']}", f"{td['plane']} bearing at {td['time_s']:.4f} s: radial "
                     f"{td['radial_m'] * 1e6:.1f} um reached the clearance; the next point started from a reset"))
    if doc.get('complete') is False:
        rows.append(('incomplete', f"{doc.get('interrupted', 'cut short')}: {doc.get('points_done')} points kept"))
    return rows + [('dropped samples', str(doc['dropped_samples']))]
