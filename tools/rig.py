"""The rig's command line (run through ``./rig``, which prepares the environment first).

Each command lives in the package it belongs to; this file only dispatches. Exit status: 0 success, 2 bad
input (with a message naming what was wrong), 1 failure.
"""
from __future__ import annotations

import argparse
import importlib
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# command -> (module, function, one-line help). Each function takes the remaining argv and returns an exit code.
COMMANDS = {
    'demo': ('mb_campaigns.cli', 'demo_command',
             'the main job: the default campaigns on the wang2005 preset through the ROS graph, with a report'),
    'simulate': ('mb_sim.cli', 'simulate_command', 'the physics alone, no ROS: steady-state summary of one run'),
    'modal': ('mb_sim.cli', 'modal_command', 'the linearised model: modes and critical speeds'),
    'magnets': ('mb_sim.magnets_cli', 'magnets_command', 'bearing stiffness and axial force from magnet geometry'),
    'campaign': ('mb_campaigns.cli', 'campaign_command',
                 'one test procedure through the ROS graph, recorded, analysed, reported'),
    'analyze': ('mb_campaigns.cli', 'analyze_command',
                'replay a recording into the analysis nodes and print their results'),
    'import': ('mb_campaigns.cli', 'import_command',
               'measured bench data (CSV, NI TDMS, WAV through a manifest) into one recording of the rig'),
    'calibrate': ('mb_campaigns.cli', 'calibrate_command',
                  'fit parameters of the model to measured results (least squares weighted by uncertainties)'),
    'sweep': ('mb_sim.sweep', 'sweep_command', 'parameter grids and Monte Carlo tolerances on the batch integrator'),
    'bench': ('bench.run', 'bench_command', 'performance figures, each beside its baseline measured in the same run'),
    'view': ('mb_view.foxglove_view', 'view_command',
             'the Foxglove WebSocket server over the running rig (default 127.0.0.1:8765), until Ctrl-C'),
    'topic': ('mb_view.topic_tools', 'topic_command', 'ros2 topic list|echo|hz without ros2cli'),
    'node': ('mb_view.topic_tools', 'node_command', 'ros2 node list without ros2cli'),
}


def lint() -> int:
    """The lint of the ROS 2 anchors (ament_flake8, ament_pep257) as the pinned ruff of ruff.toml."""
    print('[rig] ruff check (ruff.toml)', file=sys.stderr, flush=True)
    return subprocess.call([sys.executable, '-m', 'ruff', 'check', '--no-cache', str(ROOT)], cwd=ROOT)


def clean_shared_memory() -> int:
    """Remove the Fast DDS shared-memory segments and ports of processes that died: ``fastdds shm clean``.

    A process killed with SIGKILL leaves its segment in /dev/shm (RAM, up to the 16 MB of the rig's profiles
    each). The tests kill some on purpose (a runner, a node that does not stop in time): 269 such segments, 2.2 GB,
    had gathered on one machine, and a participant then failed to open its shared-memory port. Fast DDS's tool
    removes only the files whose lock no live process holds. Returns how many segments it removed (0 when the
    tool is missing).
    """
    tool = Path(sys.executable).parent / 'fastdds'
    if not tool.is_file():
        return 0
    out = subprocess.run([str(tool), 'shm', 'clean'], capture_output=True, text=True)
    found = re.search(r'(\d+) zombie segments cleaned', out.stdout)
    removed = int(found.group(1)) if found else 0
    if removed:
        print(f'[rig] removed {removed} Fast DDS shared-memory segments of dead processes (fastdds shm clean)',
              file=sys.stderr, flush=True)
    return removed


def test_command(argv: list[str]) -> int:
    """Run the whole test suite (what .ci/run calls): the lint, then pytest; extra arguments go to pytest.

    With test paths among the arguments only those run, without the lint. The exit status is pytest's, or 1
    when pytest passed and the lint did not.
    """
    paths = [a for a in argv if not a.startswith('-') and Path(a.split('::')[0]).exists()]
    lint_status = 0 if paths else lint()
    cmd = [sys.executable, '-m', 'pytest', '-q'] + ([] if paths else [str(ROOT / 'tests')]) + argv
    clean_shared_memory()  # what runs killed before left
    status = subprocess.call(cmd, cwd=ROOT)
    clean_shared_memory()  # what the tests killed on purpose left
    if status == 0 and lint_status != 0:
        print('[rig] the tests passed but ruff found the problems above', file=sys.stderr)
        return 1
    return status


def run_command(argv: list[str]) -> int:
    """What ``ros2 run PKG EXE [ARGS...]`` does: find lib/PKG/EXE under the package's prefix and run it."""
    parser = argparse.ArgumentParser(prog='rig run', description=run_command.__doc__)
    parser.add_argument('package')
    parser.add_argument('executable')
    parser.add_argument('args', nargs=argparse.REMAINDER, help='passed through, --ros-args included')
    args = parser.parse_args(argv)
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        prefix = Path(get_package_prefix(args.package))
    except PackageNotFoundError:
        print(f"rig run: package '{args.package}' not found in AMENT_PREFIX_PATH "
              f"({os.environ.get('AMENT_PREFIX_PATH', '')})", file=sys.stderr)
        return 2
    exe = prefix / 'lib' / args.package / args.executable
    if not (exe.is_file() and os.access(exe, os.X_OK)):
        found = sorted(p.name for p in (prefix / 'lib' / args.package).glob('*')) if (
            prefix / 'lib' / args.package).is_dir() else []
        print(f"rig run: no executable '{args.executable}' in package '{args.package}'; "
              f"it has: {', '.join(found) or 'none'}", file=sys.stderr)
        return 2
    os.execv(str(exe), [str(exe)] + args.args)


def stdout_for_python_alone() -> None:
    """Keep this process's stdout for what Python prints on it (with ``--json``: the document alone).

    File descriptor 1 is pointed at stderr, so that what a library writes there natively goes to stderr (Fast DDS
    logs its errors on stdout unless a profiles file says otherwise: a user's own file need not), and so do the
    outputs of the processes this one starts; ``sys.stdout`` writes to the original stdout.
    """
    sys.stdout.flush()
    original = os.dup(1)
    os.dup2(2, 1)
    sys.stdout = os.fdopen(original, 'w', buffering=1 if sys.stdout.line_buffering else -1,
                           encoding=sys.stdout.encoding, errors=sys.stdout.errors)


def main(argv: list[str]) -> int:
    sys.path.insert(0, str(ROOT))  # for bench/
    parser = argparse.ArgumentParser(
        prog='rig', description='mb-rig: a ROS 2 virtual test bench for spindle motors on passive magnetic '
        'bearings. Set-up is automatic on every call.',
        epilog='Every command takes --help. Start with ./rig demo and ./rig test.')
    sub = parser.add_subparsers(dest='command', metavar='COMMAND', required=True)
    sub.add_parser('test', help='the whole test suite (what .ci/run calls)', add_help=False)
    sub.add_parser('run', help='what ros2 run PKG EXE does: run an installed node executable', add_help=False)
    for name, (_, _, text) in COMMANDS.items():
        sub.add_parser(name, help=text, add_help=False)
    if not argv or argv[0] in ('-h', '--help'):
        parser.print_help()
        return 0 if argv else 2
    args, rest = parser.parse_known_args(argv[:1])
    rest = argv[1:]
    if args.command == 'test':
        return test_command(rest)
    if args.command == 'run':
        return run_command(rest)
    module_name, function, _ = COMMANDS[args.command]
    if '--json' in rest:
        stdout_for_python_alone()
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        if exc.name and module_name.startswith(exc.name):
            print(f'rig {args.command}: not available in this version of the rig ({module_name} is missing)',
                  file=sys.stderr)
            return 1
        raise
    return int(getattr(module, function)(rest) or 0)


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
