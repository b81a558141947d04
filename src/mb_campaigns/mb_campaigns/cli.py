"""``./rig campaign``, ``./rig demo`` and ``./rig analyze``: thin callers of the campaign API (:mod:`.api`).

A campaign run writes ``runs/<campaign>-<time>/`` with the MCAP recording(s), ``results.json`` (keys of the CLI
contract) and ``report.html``. Exit status: 0 success, 2 bad input, 1 failure.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import os
import signal
import sys
import time
from pathlib import Path

from mb_campaigns.api import (
    ReportWriter,
    analyze_recording,
    available_campaigns,
    run_campaign,
    summary_rows,
    write_analysis_report,
)
from mb_campaigns.runner import CampaignError, CampaignFailure, CampaignInterrupted, WarmGraph
from mb_rig_common.numbers import json_safe

DEMO_CAMPAIGNS = ('impulse', 'runout', 'speed-sweep', 'friction')


_T0 = time.monotonic()


def say(text: str) -> None:
    print(f'[rig {time.monotonic() - _T0:6.1f} s] {text}', file=sys.stderr, flush=True)


def print_table(title: str, rows) -> None:
    width = max(len(a) for a, _ in rows)
    print(title)
    for a, b in rows:
        print(f'  {a:<{width}}  {b}')


def choose_domain(requested: int | None) -> int:
    """The ROS domain of the run: ``--domain``, else ROS_DOMAIN_ID, else a free random one.

    So two runs on one machine never drive each other's nodes: a random domain is one discovery finds empty, and
    a pinned one that already holds a graph of the rig is refused (CampaignError, exit 2). It is set for every
    process the run starts.
    """
    from mb_rig_common.domains import DomainBusy, check_domain, free_domain
    try:
        if requested is None and not os.environ.get('ROS_DOMAIN_ID'):
            requested = free_domain()
        else:
            requested = int(os.environ['ROS_DOMAIN_ID']) if requested is None else requested
            if not 0 <= requested <= 232:
                raise CampaignError(f'--domain = {requested}: a ROS domain id from 0 to 232')
            check_domain(requested)
    except DomainBusy as error:
        raise CampaignError(str(error)) from None
    os.environ['ROS_DOMAIN_ID'] = str(requested)
    return requested


class StopOnSignal:
    """While in use, SIGINT, SIGTERM and SIGHUP ask the run to stop cleanly instead of killing it.

    :meth:`requested` is the runner's ``stop_requested``: the name of the first signal received, else None. The
    exit status of a run stopped so is 128 + the signal's number (130 for Ctrl-C, 143 for SIGTERM).
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)

    def __init__(self):
        self.received: int | None = None
        self._previous = {}

    def __enter__(self):
        for signum in self.SIGNALS:
            self._previous[signum] = signal.signal(signum, self._on_signal)
        return self

    def __exit__(self, *exc):
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)

    def _on_signal(self, signum, frame) -> None:
        if self.received is None:
            self.received = signum
            say(f'{signal.Signals(signum).name}: stopping the graph cleanly (the points so far are kept)')

    def requested(self) -> str | None:
        return None if self.received is None else signal.Signals(self.received).name

    @property
    def exit_status(self) -> int:
        return 128 + int(self.received or 0)


def common_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--preset', help='preset name or parameters file (default: the campaign\'s, else wang2005)')
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        help='override a parameter of MODEL.md (repeatable)')
    parser.add_argument('--params-from', type=Path, metavar='CALIBRATION.json',
                        help='the parameter set of a calibration (./rig calibrate: its overrides and fitted values, '
                        'the "set" list), under any --set')
    parser.add_argument('--out', type=Path, default=Path('runs'), help='folder for the run folders (default runs/)')
    parser.add_argument('--quick', action='store_true', help='short durations (the campaign file\'s quick values)')
    parser.add_argument('--json', action='store_true', help='print one JSON object on stdout and nothing else')
    parser.add_argument('--domain', type=int, help='ROS domain id of the run (default ROS_DOMAIN_ID if set, else a '
                        'free random one, printed)')
    parser.add_argument('--view-topics', action='store_true', help='also write the instrument samples unpacked as '
                        'the live view serves them (/view/*) beside each recording, for Foxglove\'s Plot panel')


def parse_overrides(items) -> dict:
    from mb_sim.params import parse_set_args
    return parse_set_args(items)


def campaign_overrides(args) -> dict:
    """The parameter values of a campaign: ``--params-from``'s calibrated set, then each ``--set`` over it."""
    overrides = {}
    if getattr(args, 'params_from', None) is not None:
        from mb_campaigns.calibrate import calibrated_overrides
        overrides = calibrated_overrides(args.params_from)
        say(f'parameters from {args.params_from}: ' + ', '.join(f'{k}={v:.6g}' for k, v in overrides.items()))
    return {**overrides, **parse_overrides(args.set)}


def campaign_command(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog='rig campaign', description='Run one test procedure through the ROS '
                                     'graph, recorded, analysed and reported.',
                                     epilog=f"campaigns: {', '.join(available_campaigns())}")
    parser.add_argument('name', help='campaign name or file')
    common_args(parser)
    args = parser.parse_args(argv)
    return execute([args.name], args)


def demo_command(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog='rig demo', description='The main job: the default campaigns ('
                                     f"{', '.join(DEMO_CAMPAIGNS)}) on the wang2005 preset, with reports.")
    common_args(parser)
    args = parser.parse_args(argv)
    args.preset = args.preset or 'wang2005'
    return execute(list(DEMO_CAMPAIGNS), args)


def execute(names: list[str], args) -> int:
    from mb_campaigns.calibrate import CalibrationError
    from mb_sim.params import ParameterError
    docs = []
    started = time.monotonic()
    # more than one campaign: each report is drawn while the next campaign runs
    reports = ReportWriter(say, background=len(names) > 1)
    try:
        with StopOnSignal() as stop, contextlib.ExitStack() as stack:
            overrides = campaign_overrides(args)
            say(f'ROS domain {choose_domain(args.domain)} (watch it with ROS_DOMAIN_ID='
                f'{os.environ["ROS_DOMAIN_ID"]})')
            # one graph for every campaign: each starts on the processes of the one before
            graph = stack.enter_context(WarmGraph(args.out, dict(os.environ)))
            for name in names:
                doc, run_dir = run_campaign(name, args.preset, overrides, args.out, args.quick, say=say,
                                            stop_requested=stop.requested, view_topics=args.view_topics,
                                            reports=reports, graph=graph)
                docs.append(doc)
                if not args.json:
                    print_table(f"\n{doc['campaign']} on {doc['preset']} ({doc['wall_s']:.0f} s): {run_dir}",
                                summary_rows(doc))
                    print(f"  report: {doc['report']}")
            graph.close()  # its processes stop while the last reports are drawn
            reports.wait()
    except (ParameterError, CampaignError, CalibrationError) as error:
        print(f'rig: {error}', file=sys.stderr)
        return 2
    except CampaignInterrupted as interrupted:
        kept = getattr(interrupted, 'doc', None)
        where = (f"{kept['points_done']} points kept in {interrupted.run_dir / 'results.json'}" if kept
                 else 'no point was complete; nothing to keep')
        print(f'rig: {interrupted.reason}: the graph stopped and the recording is closed; {where}', file=sys.stderr)
        return stop.exit_status
    except CampaignFailure as error:
        print(f'rig: campaign failed: {error}', file=sys.stderr)
        return 1
    finally:
        try:  # the reports of the campaigns done are whole, however the run ended
            reports.wait()
        except CampaignFailure as error:
            print(f'rig: {error}', file=sys.stderr)
    if args.json:
        print(json.dumps(docs[0] if len(docs) == 1 else {'campaigns': docs}))
    else:
        print(f'\n{len(docs)} campaign(s) in {time.monotonic() - started:.0f} s; dropped samples: '
              f"{sum(d['dropped_samples'] for d in docs)}")
    return 0


def analyze_command(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog='rig analyze', description='Replay a recording into the analysis nodes '
                                     'and print their results; results.json and report.html go to '
                                     '<recording>_analysis/ beside the recording.')
    parser.add_argument('recording', type=Path, help='an .mcap file or a recording folder')
    parser.add_argument('--json', action='store_true', help='print one JSON object on stdout and nothing else')
    parser.add_argument('--logs', type=Path, help='keep the nodes\' logs in this folder')
    parser.add_argument('--no-report', action='store_true', help='no report (its figures take a few seconds); '
                        '"report" is null')
    parser.add_argument('--domain', type=int, help='ROS domain id (default ROS_DOMAIN_ID if set, else a random one)')
    args = parser.parse_args(argv)
    if not args.recording.exists():
        print(f'rig analyze: {args.recording}: no such file or folder', file=sys.stderr)
        return 2
    try:
        choose_domain(args.domain)
        doc = analyze_recording(args.recording, say=say, work_dir=args.logs)
        doc = {**doc, 'report': None} if args.no_report else write_analysis_report(doc, say=say)
    except (CampaignError, OSError, ValueError) as error:  # a bad file: one line, exit 2
        print(f'rig analyze: {error}', file=sys.stderr)
        return 2
    except CampaignFailure as error:
        print(f'rig analyze: {error}', file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(json_safe(doc)))
    else:
        print_table(f'analysis of {args.recording}', summary_rows(doc))
        print(f"  report: {doc['report'] or 'not written (--no-report)'}")
    return 0


def import_command(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog='rig import', description='Measured bench data (a manifest of CSV, NI '
                                     'TDMS and WAV files) into one recording of the rig, for ./rig analyze.')
    parser.add_argument('manifest', type=Path, help='the manifest (YAML)')
    parser.add_argument('--out', type=Path, help='the recording folder to write (default <name>-recording beside '
                        'the manifest); it must not exist')
    parser.add_argument('--json', action='store_true', help='print one JSON object on stdout and nothing else')
    args = parser.parse_args(argv)
    from mb_campaigns.bench_import import import_bench_data
    from mb_recording.bench_data import BenchDataError
    try:
        doc = import_bench_data(args.manifest, args.out)
    except BenchDataError as error:
        print(f'rig import: {error}', file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(json_safe(doc)))
    else:
        print_table(f"imported {doc['name']}: {doc['recording']}",
                    [(f"{p['kind']} {p['label']}", f"{p['speed_rpm']:g} rpm, {p['t_start_s']:.3f}-{p['t_end_s']:.3f} s")
                     for p in doc['points']] + [('topics', ', '.join(doc['topics']))])
    return 0


def calibrate_command(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog='rig calibrate', description='Fit parameters of the model so that the '
                                     'measured test points, run on the model through the same analysis, give the '
                                     'measured results (least squares weighted by their uncertainties).')
    parser.add_argument('--preset', default='wang2005', help='the starting parameter set (default wang2005)')
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        help='override a parameter of MODEL.md (repeatable)')
    parser.add_argument('--fit', required=True, metavar='NAME[,NAME...]', help='the parameters to fit, e.g. k,c,U')
    parser.add_argument('--measured', required=True, type=Path, metavar='DIR_OR_RESULTS_JSON',
                        help='an imported recording (analysed first) or a results JSON with results.points')
    parser.add_argument('--out', type=Path, default=Path('runs'), help='folder of the calibration folder '
                        'calibration-<time>/ with calibration.json and report.html (default runs/)')
    parser.add_argument('--no-report', action='store_true', help='calibration.json only; "report" is null')
    parser.add_argument('--scheduler', default=None, metavar='ADDRESS',
                        help='run the model evaluations on this Dask scheduler (e.g. tcp://host:8786) instead of '
                        'in this process')
    parser.add_argument('--json', action='store_true', help='print one JSON object on stdout and nothing else')
    args = parser.parse_args(argv)
    from contextlib import nullcontext

    from mb_campaigns.api import write_calibration
    from mb_campaigns.calibrate import CalibrationError, calibrate, dask_client, measured_points
    from mb_sim.params import ParameterError
    from mb_sim.sweep import _Progress
    if not args.measured.exists():
        print(f'rig calibrate: --measured {args.measured}: no such file or folder', file=sys.stderr)
        return 2
    try:
        overrides = parse_overrides(args.set)
        if args.measured.is_dir():
            choose_domain(None)
        points = measured_points(args.measured, say=say)
        fit = [n.strip() for n in args.fit.split(',') if n.strip()]
        with (dask_client(args.scheduler) if args.scheduler else nullcontext()) as client, \
                _Progress(None, 'calibrating (model evaluations)') as bar:
            doc = calibrate(args.preset, overrides, fit, points, progress=lambda n: bar.advance(1), client=client)
    except (CalibrationError, ParameterError, CampaignError, OSError) as error:
        print(f'rig calibrate: {error}', file=sys.stderr)
        return 2
    except CampaignFailure as error:
        print(f'rig calibrate: {error}', file=sys.stderr)
        return 1
    doc['measured'] = str(args.measured)
    try:
        doc = write_calibration(doc, args.out, report=not args.no_report, say=say)
    except OSError as error:
        print(f'rig calibrate: --out {args.out}: {error}', file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(json_safe(doc)))
        return 0
    rows = [(name, f"{p['value']:.5g} +/- {p['std']:.2g} {p['unit']} (1-sigma; start {p['start']:.5g})")
            for name, p in doc['params'].items()]
    rows += [(f"{r['point']} {r['quantity']}", f"measured {r['measured']:.5g} +/- {r['sigma']:.2g}, model "
              f"{r['model']:.5g} ({r['normalised']:+.2f} sigma)" if r['model'] is not None else 'model: no result')
             for r in doc['residuals']]
    rows.append(('consistent', f"{'yes' if doc['consistent'] else 'NO'}: chi-square {doc['chi_square']:.3g} "
                 f"for {doc['dof']} degrees of freedom; {doc['evaluations']} model evaluations"))
    print_table(f"calibration of {', '.join(doc['fit'])} on {args.preset} to {args.measured} "
                '(rro_um: RRO pk-pk)', rows)
    print(f"  calibration: {doc['calibration']} (./rig campaign NAME --params-from it)")
    print(f"  report: {doc['report'] or 'not written (--no-report)'}")
    return 0


if __name__ == '__main__':
    sys.exit(campaign_command(sys.argv[1:]))
