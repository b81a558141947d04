"""The campaign API, which the command line and the ``/run_procedure`` action server call.

``./rig campaign``, ``./rig demo``, ``./rig analyze`` (:mod:`.cli`) and the action server (:mod:`.server`) are
thin callers of it.

:func:`run_campaign` runs a campaign and writes its run folder ``<out>/<campaign>-<time>/`` with the MCAP
recording(s), ``results.json`` (keys of the CLI contract) and ``report.html``; :func:`analyze_recording` replays
a recording into fresh analysis nodes; :func:`summary_rows` gives the printed summary of either document.
"""

from __future__ import annotations

import datetime
import json
import random
import sys
import time
from pathlib import Path

from mb_campaigns.procedures import find_procedure, points, procedure_name
from mb_campaigns.replay_analysis import analyze_recording
from mb_campaigns.runner import CampaignRunner, available_campaigns, load_campaign
from mb_rig_common.numbers import json_safe

__all__ = ["analyze_recording", "available_campaigns", "new_run_dir", "random_domain", "run_campaign",
           "summary_rows"]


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


def random_domain(avoid: int | None = None) -> int:
    """A ROS domain id for a run's own graph: a random one in 100-199 (other than ``avoid``)."""
    return random.choice([d for d in range(100, 200) if d != avoid])


def _stderr(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def _windows(runner: CampaignRunner) -> list[dict]:
    """The window of simulated time of each point, with its label, kind and run."""
    return [{'label': p.label, 'kind': p.procedure, 't_start_s': p.t_start_s, 't_end_s': p.t_end_s,
             'run': p.settings.get('run')} for p in runner.points]


def run_campaign(name: str, preset: str | None, overrides: dict, out: Path, quick: bool, env: dict | None = None,
                 say=_stderr, on_point=None) -> tuple[dict, Path]:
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

    Returns
    -------
    tuple of (dict, Path)
        The results.json document (NaN-free) and the run folder.
    """
    from mb_sim.params import PARAMS, resolve_params  # here, not at the top: ./rig analyze runs without mb_sim

    campaign = load_campaign(name)
    procedure = procedure_name(campaign)
    preset = preset or campaign.get('preset') or 'wang2005'
    resolve_params(preset, overrides)  # bad --set or preset: exit 2 before anything starts
    run_dir = new_run_dir(out, campaign['name'])
    say(f"campaign {campaign['name']} on {preset}: {run_dir}")
    started = time.monotonic()
    runner = CampaignRunner(campaign, run_dir, preset, overrides, quick=quick, env=env, say=say, on_point=on_point)
    try:
        runner.run()
    finally:
        partial = {'campaign': campaign['name'], 'preset': preset, 'sessions': runner.sessions}
        (run_dir / 'sessions.json').write_text(json.dumps(partial, indent=1, default=str))
    main_params = runner.sessions[0]['params']
    recordings = [r for s in runner.sessions for r in s['recordings']]
    doc = {
        'campaign': campaign['name'], 'procedure': procedure, 'description': campaign.get('description', ''),
        'preset': preset, 'presets': [s['preset'] for s in runner.sessions], 'quick': quick,
        'started': datetime.datetime.now().isoformat(timespec='seconds'), 'wall_s': time.monotonic() - started,
        'params': main_params, 'assumed': [n for n in main_params if PARAMS[n].assumed],
        'overrides': overrides, 'results': runner.procedure.results(campaign, runner), 'windows': _windows(runner),
        'recording': recordings[0] if recordings else None, 'recordings': recordings,
        'report': str(run_dir / 'report.html'),
        'dropped_samples': sum(s['dropped_samples'] for s in runner.sessions),
        'runs': [{k: v for k, v in s.items() if k != 'params'} for s in runner.sessions],
    }
    try:
        from mb_campaigns.report import reported_values
        doc['reported_values'] = reported_values(procedure, doc['results'], main_params)
    except ImportError:
        doc['reported_values'] = []
    doc = json_safe(doc)  # what results.json, --json and the action's result carry: never NaN
    (run_dir / 'results.json').write_text(json.dumps(doc, indent=1))
    try:
        from mb_campaigns.report import build_report
        say('writing the report')
        build_report(run_dir)
    except ImportError:
        doc['report'] = None
    return doc, run_dir


def summary_rows(doc: dict) -> list[tuple[str, str]]:
    """The printed summary of a campaign's or an ``analyze`` document.

    A campaign's: its procedure's lines; an ``analyze`` document's: the runout and friction lines; then the
    dropped samples.
    """
    results = doc['results']
    name = doc.get('procedure') or doc.get('campaign')
    procedure = find_procedure(str(name)) if name else None
    if procedure is not None:
        rows = procedure.summary_rows(results)
    else:
        rows = points.runout_summary(results) + points.friction_summary(results)
    return rows + [('dropped samples', str(doc['dropped_samples']))]
