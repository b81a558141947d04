"""``./rig bench``: the rig's performance figures, each beside its baseline measured in the same run.

Prints a table, or with ``--json`` one object ``{"figures": [...]}`` (keys of CLI.md: name, value, unit,
baseline_name, baseline_value, ratio = value / baseline_value or null). Progress goes to stderr.
"""
from __future__ import annotations

import argparse
import json
import signal
import sys
import time

from bench import model_bench, recording_bench, ros_bench, startup_bench

# group -> (figure names it yields, function of the parsed options returning the figure dicts)
GROUPS = {
    'model_rtf': (['model_rtf'], lambda o: [model_bench.model_rtf(duration_s=o.model_s)]),
    'batch_speedup': (['batch_speedup', 'batch_kernel_speedup', 'batch_end_to_end_vs_kernel', 'batch_speedup_vs_limit',
                       'batch_kernel_speedup_vs_limit'], lambda o: model_bench.batch_speedup()),
    'recorder': (['recorder_msgs_per_s', 'recorder_mb_per_s', 'recorder_small_block_mb_per_s'],
                 lambda o: recording_bench.recorder_figures()),
    'replay': (['replay_rtf'], lambda o: [ros_bench.replay_figure(rotor_s=o.replay_s, block_s=o.replay_block_s)]),
    'ros_fast': (['ros_fast_rtf', 'ros_fast_dropped_samples'],
                 lambda o: ros_bench.fast_figures(rotor_s=o.fast_s, block_s=o.fast_block_s,
                                                  window_s=o.fast_window_s)),
    'ros_realtime': (['ros_realtime_rtf', 'ros_realtime_dropped_samples', 'ros_realtime_cpu_percent'],
                     lambda o: ros_bench.realtime_figures(wall_s=o.realtime_s)),
    'process_start': (['process_start_s'], lambda o: [startup_bench.process_figure()]),
    'graph_start': (['graph_start_s'], lambda o: [startup_bench.graph_figure()]),
    'campaigns': (['campaign_first_s', 'campaign_second_s'], lambda o: startup_bench.campaign_figures()),
    'demo': (['demo_wall_s'], lambda o: [startup_bench.demo_figure()]),
}
NAMES = [name for names, _ in GROUPS.values() for name in names]


def _positive(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f'{text}: must be a number > 0')
    return value


def _table(figures: list[dict]) -> str:
    def number(v):
        return '-' if v is None else f'{v:.4g}' if isinstance(v, float) else str(v)

    def target(f):
        if not f.get('target'):
            return ''
        limit = f" ({f['limit']})" if f.get('limit') else ''
        return f"{f['target']}: {'met' if f.get('met') else 'NOT met'}{limit}"
    rows = [('figure', 'value', 'unit', 'baseline', 'ratio', 'target' if any(f.get('target') for f in figures) else '')]
    for f in figures:
        baseline = '-' if f['baseline_value'] is None else f"{number(f['baseline_value'])} ({f['baseline_name']})"
        rows.append((f['name'], number(f['value']), f['unit'] or '-', baseline, number(f['ratio']), target(f)))
    widths = [max(len(r[i]) for r in rows) for i in range(5)]
    return '\n'.join(('  '.join(c.ljust(w) for c, w in zip(r[:5], widths)) + '  ' + r[5]).rstrip() for r in rows)


def _stop_on_sigterm(signum, frame):
    raise KeyboardInterrupt  # so the graph is torn down by the figures' finally blocks


def bench_command(argv: list[str]) -> int:
    """Run the figures (all, or those named by --only) and print them."""
    parser = argparse.ArgumentParser(prog='rig bench', description=__doc__.split('\n\n')[0],
                                     epilog=f'figures: {", ".join(NAMES)}')
    parser.add_argument('--json', action='store_true', help='print one JSON object on stdout')
    parser.add_argument('--only', metavar='NAME[,NAME]', help='run only these figures')
    parser.add_argument('--skip', metavar='NAME[,NAME]',
                        help='leave these figures out (e.g. demo_wall_s: ./rig demo, about two minutes)')
    parser.add_argument('--realtime-s', type=_positive, default=60.0,
                        help='wall time of the realtime run [s] (default 60)')
    parser.add_argument('--fast-s', type=_positive, default=60.0,
                        help='rotor time of the fast-mode run [s] (default 60; the run in the campaigns\' blocks '
                             'beside it: 20 at most)')
    parser.add_argument('--fast-block-s', type=_positive, default=ros_bench.FAST_BLOCK_S,
                        help=f'rotor_sim block_duration_s in the fast-mode run [s] '
                             f'(default {ros_bench.FAST_BLOCK_S:g})')
    parser.add_argument('--fast-window-s', type=_positive, default=ros_bench.FAST_WINDOW_S,
                        help=f'rotor_sim pace_window_s in the fast-mode run [s] (default {ros_bench.FAST_WINDOW_S:g})')
    parser.add_argument('--replay-s', type=_positive, default=10.0,
                        help='rotor time recorded and replayed for replay_rtf [s] (default 10)')
    parser.add_argument('--replay-block-s', type=_positive, default=None,
                        help='rotor_sim block_duration_s of the recording replayed for replay_rtf [s] '
                             '(default: the campaigns\' blocks)')
    parser.add_argument('--model-s', type=_positive, default=6.0,
                        help='rotor time of each model_rtf run [s] (default 6)')
    options = parser.parse_args(argv)
    wanted = NAMES
    for option, given in (('--only', options.only), ('--skip', options.skip)):
        if given is None:
            continue
        names = [n.strip() for n in given.split(',') if n.strip()]
        unknown = [n for n in names if n not in NAMES]
        if unknown or not names:
            print(f"rig bench: {option} {given!r}: unknown figure(s) {', '.join(unknown) or '(none given)'}; "
                  f"valid: {', '.join(NAMES)}", file=sys.stderr)
            return 2
        wanted = names if option == '--only' else [n for n in wanted if n not in names]
    signal.signal(signal.SIGTERM, _stop_on_sigterm)
    figures, failed = [], False
    for group, (names, run) in GROUPS.items():
        if not any(n in wanted for n in names):
            continue
        print(f'bench: {group} ...', file=sys.stderr, flush=True)
        start = time.monotonic()
        try:
            produced = run(options)
        except Exception as error:  # one figure failing must not hide the others
            failed = True
            print(f'bench: {group} failed: {type(error).__name__}: {error}', file=sys.stderr, flush=True)
            produced = [{'name': n, 'value': None, 'unit': None, 'baseline_name': None, 'baseline_value': None,
                         'ratio': None, 'error': f'{type(error).__name__}: {error}'} for n in names]
        print(f'bench: {group} done in {time.monotonic() - start:.1f} s', file=sys.stderr, flush=True)
        figures += [f for f in produced if f['name'] in wanted]
    print(json.dumps({'figures': figures}, indent=1) if options.json else _table(figures))
    return 1 if failed else 0
