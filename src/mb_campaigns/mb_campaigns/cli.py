"""``./rig campaign``, ``./rig demo`` and ``./rig analyze``.

A campaign run writes ``runs/<campaign>-<time>/`` with the MCAP recording(s), ``results.json`` (keys of the CLI
contract) and ``report.html``. Exit status: 0 success, 2 bad input, 1 failure.
"""
from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import sys
import time
from pathlib import Path

from mb_campaigns.runner import CampaignError, CampaignFailure, CampaignRunner, available_campaigns, load_campaign

DEMO_CAMPAIGNS = ('impulse', 'runout', 'speed-sweep', 'friction')
UM = 1e6


_T0 = time.monotonic()


def say(text: str) -> None:
    print(f'[rig {time.monotonic() - _T0:6.1f} s] {text}', file=sys.stderr, flush=True)


def new_run_dir(out: Path, name: str) -> Path:
    stamp = datetime.datetime.now().strftime('%Y%m%d-%H%M%S')
    run_dir = out / f'{name}-{stamp}'
    suffix = 1
    while run_dir.exists():
        suffix += 1
        run_dir = out / f'{name}-{stamp}-{suffix}'
    run_dir.mkdir(parents=True)
    return run_dir


# --- results.json from the points -------------------------------------------------------------------------------
def runout_entry(result: dict) -> dict:
    """The runout_analyzer's RunoutHarmonics as the CLI's keys (um; RRO pk-pk, harmonics 0-pk radial)."""
    orders = result['orders']
    radial = dict(zip(orders, result['amplitude_radial_0pk_m']))
    return {
        'rro_um': result['rro_pkpk_m'] * UM, 'rro_x_um': result['rro_x_pkpk_m'] * UM,
        'rro_y_um': result['rro_y_pkpk_m'] * UM,
        'harmonics_um': {f'{k}X': radial[k] * UM for k in orders},
        'harmonics_x_um': {f'{k}X': a * UM for k, a in zip(orders, result['amplitude_x_0pk_m'])},
        'harmonics_y_um': {f'{k}X': a * UM for k, a in zip(orders, result['amplitude_y_0pk_m'])},
        'phases_x_deg': {f'{k}X': p for k, p in zip(orders, result['phase_x_deg'])},
        'speed_rpm': result['speed_hz'] * 60.0, 'revolutions': result['revolutions'],
        'amplitude_kind': 'rro_*: pk-pk over whole revolutions; harmonics_*: 0-pk',
    }


def damping_entry(point, params_by_run: dict) -> dict:
    from mb_sim import linear
    r = point.result or {}
    entry = {'label': point.label, 'preset': point.settings['preset'], 'mu': point.settings.get('mu'),
             'impulse_time_s': point.t_start_s, 'status': r.get('status_text') or 'no result'}
    ok = r.get('status') == 0
    for key in ('zeta', 'zeta_uncertainty', 'fn_hz', 'fn_hz_uncertainty', 'fd_hz', 'delta', 'k_n_per_m',
                'c_ns_per_m', 'peaks_used', 'zeta_half_power', 'fn_half_power_hz'):
        entry[key] = r.get(key) if ok else None
    params = {**params_by_run[point.settings['run']], **{k: v for k, v in point.settings.items()
                                                         if k in params_by_run[point.settings['run']]}}
    pivot = 'sliding' if params['mu'] == 0.0 else 'stuck'
    modes = linear.modal(params, 0.0, pivot=pivot).modes
    if ok:
        mode = min(modes, key=lambda m: abs(m.frequency_hz - r['fn_hz']))
        entry['linear'] = {'pivot': pivot, 'fn_hz': mode.frequency_hz, 'zeta': mode.zeta,
                           'zeta_error': r['zeta'] / mode.zeta - 1.0, 'fn_error': r['fn_hz'] / mode.frequency_hz - 1.0,
                           'valid': pivot == 'sliding',
                           'note': 'the linear model with the pivot free to slide, as the dissertation\'s '
                                   'identification k = m wn^2 assumes' if pivot == 'sliding' else
                                   'mu > 0 at rest: the pivot sticks or stick-slips, so the decay is not that of a '
                                   'linear system; compared with the pinned-pivot model for reference'}
    return entry


def assemble(campaign: dict, runner: CampaignRunner) -> dict:
    points = runner.points
    params_by_run = {s['label']: s['params'] for s in runner.sessions}
    results: dict = {}
    windows = [{'label': p.label, 'kind': p.procedure, 't_start_s': p.t_start_s, 't_end_s': p.t_end_s,
                'run': p.settings.get('run')} for p in points]
    impulses = [p for p in points if p.procedure == 'impulse']
    if impulses:
        cases = [damping_entry(p, params_by_run) for p in impulses]
        main = cases[0]
        results['damping'] = {k: main.get(k) for k in ('zeta', 'fn_hz', 'k_n_per_m', 'c_ns_per_m')}
        results['damping']['case'] = main['label']
        results['damping']['cases'] = cases
        from mb_sim.model.magnets import stiffness_from_geometry
        geometry = stiffness_from_geometry(params_by_run[impulses[0].settings['run']], compare=False)
        # the dissertation's first item of future work: the stiffness its rings give, beside the identified one
        results['damping']['k_geometry_n_per_m'] = geometry.k_radial_rotor_n_per_m
        results['damping']['k_geometry_note'] = (
            'two bearing units from the ring geometry (rigid, uniform magnetisation at Br); the identified k = m wn^2 '
            'is the translational mode of the whole rotor, which also carries the pivot and the motor magnet')
    runouts = [p for p in points if p.procedure == 'runout']
    if runouts:
        entries = []
        for p in runouts:
            params = params_by_run[p.settings['run']]
            entry = runout_entry(p.result) if p.result else {'rro_um': None, 'status': 'no complete record'}
            entry.update({'label': p.label, 't_start_s': p.t_start_s, 't_end_s': p.t_end_s,
                          'speed_rpm': p.settings.get('speed_hz', params['speed_hz']) * 60.0,
                          'U_kg_m': p.settings.get('U', params['U'])})
            entries.append(entry)
        sweep = campaign.get('sweep')
        if sweep:
            results['runout'] = {'rro_um': [e['rro_um'] for e in entries], 'points': entries}
            if sweep == 'speed':
                results['runout']['speeds_rpm'] = [e['speed_rpm'] for e in entries]
            else:
                results['runout']['U_kg_m'] = [e['U_kg_m'] for e in entries]
            for key in ('rro_x_um', 'rro_y_um', 'harmonics_um'):
                results['runout'][key] = [e.get(key) for e in entries]
        else:
            results['runout'] = entries[0] if len(entries) == 1 else {**entries[0], 'points': entries}
    frictions = [p for p in points if p.procedure == 'friction']
    if frictions:
        # the curve of the first run holding friction points (a comparison campaign has one curve per run)
        first_run = frictions[0].settings.get('run')
        last = [p for p in frictions if p.settings.get('run') == first_run][-1].result or {}
        results['friction'] = {
            'speeds_rpm': last.get('speeds_rpm', []), 'torques_nm': last.get('torques_nm', []),
            'torque_std_err_nm': last.get('torque_std_err_nm', []),
            'slope_nm_per_rpm': last.get('slope_nm_per_rpm') if last.get('status') == 0 else None,
            'intercept_nm': last.get('intercept_nm') if last.get('status') == 0 else None,
            'slope_uncertainty': last.get('slope_uncertainty'), 'intercept_uncertainty': last.get('intercept_uncertainty'),
            'reference': {'name': last.get('reference_name'), 'slope_nm_per_rpm': last.get('reference_slope_nm_per_rpm'),
                          'intercept_nm': last.get('reference_intercept_nm'),
                          'speed_rpm': last.get('reference_speed_rpm')},
            'ratio_to_reference': last.get('ratio_to_reference'), 'status': last.get('status_text')}
    runups = [p for p in points if p.procedure == 'run-up']
    if runups:
        from mb_sim import linear
        p = runups[0]
        stream = [runout_entry(r) for r in p.stream]
        speeds = [e['speed_rpm'] for e in stream]
        amps = [e['harmonics_um'].get('1X') for e in stream]
        peak = speeds[max(range(len(amps)), key=lambda i: amps[i])] if amps else None
        params = params_by_run[p.settings['run']]
        results['run_up'] = {'speeds_rpm': speeds, 'amplitude_1x_um': amps, 'peak_speed_rpm': peak,
                             'amplitude_kind': '0-pk radial 1X at the laser target',
                             'linear_critical_speeds_rpm': [s * 60.0 for s in
                                                            linear.critical_speeds(params, max_speed_hz=100.0)]}
    if campaign.get('housing_vibration') is not None:
        results['motors'] = motor_comparison(campaign, runner)
    return {'results': results, 'windows': windows}


def motor_comparison(campaign: dict, runner: CampaignRunner) -> dict:
    """Per run (motor): housing vibration (model alone, mb_sim.model.housing), RRO and friction through the graph,
    the Palmgren / pivot model loss at each friction speed; and the MMB-vs-MBB percentages.
    """
    from mb_campaigns.report.values import CH5_VIBRATION_MG, DISSERTATION
    from mb_sim.model.housing import housing_vibration
    from mb_sim.model.motor import friction_torque
    from mb_sim.params import pivot_load
    settings = dict(campaign.get('housing_vibration') or {})
    if runner.quick:
        settings.update((campaign.get('quick') or {}).get('housing_vibration') or {})
    motors = {}
    for session in runner.sessions:
        label, params = session['label'], session['params']
        points = [p for p in runner.points if p.settings.get('run') == label]
        housing = housing_vibration(params, duration_s=float(settings.get('duration_s', 1.0))).to_dict()
        runout = next((runout_entry(p.result) for p in points if p.procedure == 'runout' and p.result), None)
        friction = [p for p in points if p.procedure == 'friction']
        curve = (friction[-1].result or {}) if friction else {}
        speeds = curve.get('speeds_rpm', [])
        model = [friction_torque(params, 2.0 * math.pi * rpm / 60.0, pivot_load(params)) for rpm in speeds]
        motors[label] = {
            'preset': session['preset'], 'housing_vibration': housing,
            'rro_um': runout and runout['rro_um'], 'harmonics_um': runout and runout['harmonics_um'],
            'friction': {'speeds_rpm': speeds, 'torques_nm': curve.get('torques_nm', []),
                         'model_torque_nm': model,
                         'model': 'spin loss of the model: (2/3) mu N a_c + rolling_torque + b_v wz (the MBB\'s '
                                  'rolling_torque and b_v from Palmgren, mb_sim.model.ball_bearing)'},
            'dissertation_vibration_pkpk_mg': CH5_VIBRATION_MG.get(label)}
    out = {'motors': motors, 'dissertation_lower_pct': DISSERTATION['mmb_vibration_lower'][1],
           'dissertation_note': 'Fig. 5-10: MBB 5.954 mG, MMB 4.668 mG pk-pk (21.6 %; the text says 21 %)'}
    if {'MMB', 'MBB'} <= set(motors):
        mmb, mbb = motors['MMB']['housing_vibration'], motors['MBB']['housing_vibration']
        out['lower_pct'] = {kind: 100.0 * (1.0 - mmb[key] / mbb[key]) for kind, key in
                            (('pkpk', 'pkpk_m_s2'), ('zero_pk_1x', 'zero_pk_1x_m_s2'), ('rms', 'rms_m_s2'))}
        out['lower_pct_note'] = ('MMB vs MBB housing vibration, % lower = 100 (1 - MMB / MBB); negative: the MMB '
                                 'motor vibrates more')
        rated = [(s, t) for m in ('MMB', 'MBB') for s, t in
                 zip(motors[m]['friction']['speeds_rpm'], motors[m]['friction']['torques_nm'])
                 if abs(s - 1850.0) < 5.0]
        if len(rated) == 2:
            out['friction_1850_nm'] = {'MMB': rated[0][1], 'MBB': rated[1][1]}
    return out


def run_campaign(name: str, preset: str | None, overrides: dict, out: Path, quick: bool, env: dict | None = None,
                 say=say, on_point=None) -> tuple[dict, Path]:
    """Run campaign ``name`` and write its run folder; its results.json document and the folder.

    ``env`` is the environment of the graph's processes (its ROS_DOMAIN_ID is the run's domain; default this
    process's), ``say`` takes the progress lines, ``on_point`` is passed to :class:`CampaignRunner`.
    """
    from mb_sim.params import PARAMS, resolve_params
    campaign = load_campaign(name)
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
    assembled = assemble(campaign, runner)
    main_params = runner.sessions[0]['params']
    recordings = [r for s in runner.sessions for r in s['recordings']]
    doc = {
        'campaign': campaign['name'], 'description': campaign.get('description', ''), 'preset': preset,
        'presets': [s['preset'] for s in runner.sessions], 'quick': quick,
        'started': datetime.datetime.now().isoformat(timespec='seconds'), 'wall_s': time.monotonic() - started,
        'params': main_params, 'assumed': [n for n in main_params if PARAMS[n].assumed],
        'overrides': overrides, **assembled,
        'recording': recordings[0] if recordings else None, 'recordings': recordings,
        'report': str(run_dir / 'report.html'),
        'dropped_samples': sum(s['dropped_samples'] for s in runner.sessions),
        'runs': [{k: v for k, v in s.items() if k != 'params'} for s in runner.sessions],
    }
    try:
        from mb_campaigns.report import reported_values
        doc['reported_values'] = reported_values(campaign['name'], doc['results'], main_params)
    except ImportError:
        doc['reported_values'] = []
    doc = finite(doc)  # what results.json, --json and the action's result carry: never NaN
    (run_dir / 'results.json').write_text(json.dumps(doc, indent=1))
    try:
        from mb_campaigns.report import build_report
        say('writing the report')
        build_report(run_dir)
    except ImportError:
        doc['report'] = None
    return doc, run_dir


def finite(value):
    """JSON-safe: NaN and infinities become None."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: finite(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [finite(v) for v in value]
    return value


# --- printing ---------------------------------------------------------------------------------------------------
def summary_rows(doc: dict) -> list[tuple[str, str]]:
    rows = []
    r = doc['results']
    for case in r.get('damping', {}).get('cases', []):
        if case.get('zeta') is None:
            rows.append((f"damping, {case['preset']}, {case['label']}", case['status']))
            continue
        lin = case.get('linear', {})
        rows.append((f"damping, {case['preset']}, {case['label']}",
                     f"zeta {case['zeta']:.4f} (linear {lin.get('pivot')} {lin.get('zeta', float('nan')):.4f}), "
                     f"fn {case['fn_hz']:.2f} Hz (linear {lin.get('fn_hz', float('nan')):.2f}), "
                     f"k {case['k_n_per_m']:.0f} N/m, c {case['c_ns_per_m']:.3f} N s/m"))
    if r.get('damping', {}).get('k_geometry_n_per_m') is not None:
        rows.append(('radial stiffness from the ring geometry', f"{r['damping']['k_geometry_n_per_m']:.0f} N/m "
                     '(two bearing units; the dissertation identifies 1548 N/m)'))
    ro = r.get('runout')
    if ro:
        for p in ro.get('points', [ro]):
            if p.get('rro_um') is None:
                rows.append((f"runout {p.get('label', '')}", p.get('status', 'no result')))
                continue
            rows.append((f"runout {p.get('label', '')} ({p['speed_rpm']:.0f} rpm, U {p['U_kg_m']:.2g} kg m)",
                         f"RRO {p['rro_um']:.1f} um pk-pk (x {p['rro_x_um']:.1f}, y {p['rro_y_um']:.1f}); "
                         f"1X {p['harmonics_um']['1X']:.2f}, 2X {p['harmonics_um']['2X']:.3f}, "
                         f"3X {p['harmonics_um']['3X']:.3f} um 0-pk"))
    fr = r.get('friction')
    if fr and fr.get('slope_nm_per_rpm') is not None:
        pts = ', '.join(f'{s:.0f} rpm {t:.3e}' for s, t in zip(fr['speeds_rpm'], fr['torques_nm']))
        rows.append(('friction torque [N m]', pts))
        rows.append(('friction line', f"{fr['slope_nm_per_rpm']:.3e} N m/rpm x rpm + {fr['intercept_nm']:.3e} N m; "
                     f"{fr['ratio_to_reference']:.3f} x the ball-bearing motor at 3840 rpm"))
    mo = r.get('motors')
    if mo:
        for label, motor in mo['motors'].items():
            h = motor['housing_vibration']
            rows.append((f'housing vibration {label} ({h["speed_rpm"]:.0f} rpm, M {h["housing_mass_kg"]:g} kg)',
                         f'{h["pkpk_mg"]:.4f} mG pk-pk, {h["zero_pk_1x_mg"]:.4f} mG 1X 0-pk, {h["rms_mg"]:.4f} mG RMS'
                         + (f' (dissertation {motor["dissertation_vibration_pkpk_mg"]} mG pk-pk)'
                            if motor.get('dissertation_vibration_pkpk_mg') else '')))
            f = motor['friction']
            rows.append((f'friction torque loss {label} [N m]', ', '.join(
                f'{s:.0f} rpm {t:.3e} (model {m:.3e})' for s, t, m in
                zip(f['speeds_rpm'], f['torques_nm'], f['model_torque_nm']))))
        if mo.get('lower_pct'):
            lp = mo['lower_pct']
            rows.append(('MMB vs MBB vibration, % lower', f"pk-pk {lp['pkpk']:.1f} %, 1X {lp['zero_pk_1x']:.1f} %, "
                         f"RMS {lp['rms']:.1f} % (dissertation {mo['dissertation_lower_pct']:g} % pk-pk)"))
    ru = r.get('run_up')
    if ru and ru.get('peak_speed_rpm') is not None:
        rows.append(('run-up', f"1X peak at {ru['peak_speed_rpm']:.0f} rpm; linear critical speeds "
                     f"{', '.join(f'{s:.0f}' for s in ru['linear_critical_speeds_rpm'])} rpm"))
    rows.append(('dropped samples', str(doc['dropped_samples'])))
    return rows


def print_table(title: str, rows) -> None:
    width = max(len(a) for a, _ in rows)
    print(title)
    for a, b in rows:
        print(f'  {a:<{width}}  {b}')


def random_domain(avoid: int | None = None) -> int:
    """A ROS domain id for a run's own graph: a random one in 100-199 (other than ``avoid``)."""
    import random
    return random.choice([d for d in range(100, 200) if d != avoid])


def choose_domain(requested: int | None) -> int:
    """The ROS domain of the run: ``--domain``, else ROS_DOMAIN_ID, else a random one in 100-199, so that two
    runs on one machine never drive each other's nodes. It is set for every process the run starts.
    """
    if requested is None:
        requested = int(os.environ['ROS_DOMAIN_ID']) if os.environ.get('ROS_DOMAIN_ID') else random_domain()
    if not 0 <= requested <= 232:
        raise CampaignError(f'--domain = {requested}: a ROS domain id from 0 to 232')
    os.environ['ROS_DOMAIN_ID'] = str(requested)
    return requested


def common_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument('--preset', help='preset name or parameters file (default: the campaign\'s, else wang2005)')
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        help='override a parameter of MODEL.md (repeatable)')
    parser.add_argument('--out', type=Path, default=Path('runs'), help='folder for the run folders (default runs/)')
    parser.add_argument('--quick', action='store_true', help='short durations (the campaign file\'s quick values)')
    parser.add_argument('--json', action='store_true', help='print one JSON object on stdout and nothing else')
    parser.add_argument('--domain', type=int, help='ROS domain id of the run (default ROS_DOMAIN_ID if set, else a '
                        'free random one, printed)')


def parse_overrides(items) -> dict:
    from mb_sim.params import parse_set_args
    return parse_set_args(items)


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
    from mb_sim.params import ParameterError
    docs = []
    started = time.monotonic()
    try:
        overrides = parse_overrides(args.set)
        say(f'ROS domain {choose_domain(args.domain)} (watch it with ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]})')
        for name in names:
            doc, run_dir = run_campaign(name, args.preset, overrides, args.out, args.quick)
            docs.append(doc)
            if not args.json:
                print_table(f"\n{doc['campaign']} on {doc['preset']} ({doc['wall_s']:.0f} s): {run_dir}",
                            summary_rows(doc))
                print(f"  report: {doc['report']}")
    except (ParameterError, CampaignError) as error:
        print(f'rig: {error}', file=sys.stderr)
        return 2
    except CampaignFailure as error:
        print(f'rig: campaign failed: {error}', file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(docs[0] if len(docs) == 1 else {'campaigns': docs}))
    else:
        print(f'\n{len(docs)} campaign(s) in {time.monotonic() - started:.0f} s; dropped samples: '
              f"{sum(d['dropped_samples'] for d in docs)}")
    return 0


def analyze_command(argv: list[str]) -> int:
    from mb_campaigns.replay_analysis import analyze_recording
    parser = argparse.ArgumentParser(prog='rig analyze', description='Replay a recording into the analysis nodes '
                                     'and print their results.')
    parser.add_argument('recording', type=Path, help='an .mcap file or a recording folder')
    parser.add_argument('--json', action='store_true', help='print one JSON object on stdout and nothing else')
    parser.add_argument('--logs', type=Path, help='keep the nodes\' logs in this folder')
    parser.add_argument('--domain', type=int, help='ROS domain id (default ROS_DOMAIN_ID if set, else a random one)')
    args = parser.parse_args(argv)
    if not args.recording.exists():
        print(f'rig analyze: {args.recording}: no such file or folder', file=sys.stderr)
        return 2
    try:
        choose_domain(args.domain)
        doc = analyze_recording(args.recording, say=say, work_dir=args.logs)
    except CampaignError as error:
        print(f'rig analyze: {error}', file=sys.stderr)
        return 2
    except CampaignFailure as error:
        print(f'rig analyze: {error}', file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(finite(doc)))
    else:
        print_table(f'analysis of {args.recording}', summary_rows(doc))
    return 0


if __name__ == '__main__':
    sys.exit(campaign_command(sys.argv[1:]))
