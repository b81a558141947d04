"""``./rig simulate`` and ``./rig modal``: the physics alone, no ROS.

Exit codes: 0 success, 2 bad input (message on stderr naming what was wrong), 1 failure.  ``--json`` prints one
JSON object on stdout and nothing else.
"""

from __future__ import annotations

import argparse
import json
import sys

from .params import ParameterError, check_run_cost, parse_set_args, resolve_params


def _common(parser):
    parser.add_argument("--preset", default="wang2005", help="preset name in mb_sim/config or a YAML path")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="NAME=VALUE",
                        help="override one parameter (repeatable); names as in MODEL.md")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad usage as ParameterError (exit 2 through ``_run``)."""

    def error(self, message):
        raise ParameterError(f"{self.prog}: {message}")


def _run(body, argv):
    try:
        return body(argv)
    except ParameterError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except SystemExit as exit_:  # --help
        return int(exit_.code or 0)
    except Exception as error:  # the contract: failures exit 1 with a message, never a traceback on stdout
        print(f"failed: {type(error).__name__}: {error}", file=sys.stderr)
        return 1


def _simulate(argv):
    from .simulation import STARTS
    from .steady import simulate

    parser = _Parser(prog="rig simulate", description="Steady-state run of the rotor model (no ROS).")
    _common(parser)
    parser.add_argument("--duration", type=float, default=6.0, help="rotor time in seconds (default 6)")
    parser.add_argument("--start", choices=STARTS, default="steady",
                        help="initial condition: steady (the default: on the linear steady response, free of "
                             "start-up transients), spinning (centred at speed: its slow backward conical mode "
                             "still biases RRO after seconds) or rest")
    args = parser.parse_args(argv)
    params = resolve_params(args.preset, parse_set_args(args.overrides))
    if not (args.duration > 0 and args.duration < 1e5):
        raise ParameterError(f"--duration {args.duration!r}: must be a positive number of seconds below 1e5")
    check_run_cost(params, args.duration)
    result = simulate(params, duration_s=args.duration, start=args.start)
    summary = result.to_dict()
    summary["preset"] = args.preset
    summary["start"] = args.start
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"preset {args.preset}, speed {params['speed_hz'] * 60:.0f} rpm, U {params['U']:.3g} kg m, "
          f"{args.duration:g} s rotor time from {args.start} (rtf {summary['rtf']:.0f})")
    if result.touchdown is not None:
        print(result.touchdown.message())
        return 0
    print(f"{'RRO (pk-pk, rss of X and Y)':34s} {summary['rro_um']:10.3f} um")
    print(f"{'RRO_X (pk-pk)':34s} {summary['rro_x_um']:10.3f} um")
    print(f"{'RRO_Y (pk-pk)':34s} {summary['rro_y_um']:10.3f} um")
    print(f"{'TIR (raw pk-pk, rss of X and Y)':34s} {summary['tir_um']:10.3f} um")
    for order, value in summary["harmonics_um"].items():
        print(f"{order + ' (0-pk, laser X)':34s} {value:10.4f} um")
    print(f"{'drive torque (mean)':34s} {summary['drive_torque_nm']:10.3e} N m")
    if result.rub is not None:
        print(f"{'touchdown':34s} {'rub':>10s}: {result.rub.message()}")
    else:
        print(f"{'touchdown':34s} {'no':>10s}")
    return 0


def _modal(argv):
    from .linear import modal

    parser = _Parser(prog="rig modal", description="Linearised rotor model: modes and critical speeds.")
    _common(parser)
    parser.add_argument("--speed-rpm", type=float, default=None, help="spin speed (default the preset's speed_hz)")
    parser.add_argument("--pivot", choices=("sliding", "stuck"), default="sliding",
                        help="pivot condition of the linear model (default sliding: mu = 0, free translation)")
    args = parser.parse_args(argv)
    params = resolve_params(args.preset, parse_set_args(args.overrides))
    speed_hz = None
    if args.speed_rpm is not None:
        if not (0.0 <= args.speed_rpm <= 120000.0):
            raise ParameterError(f"--speed-rpm {args.speed_rpm!r}: allowed 0 to 120000 rpm")
        speed_hz = args.speed_rpm / 60.0
    result = modal(params, speed_hz=speed_hz, pivot=args.pivot)
    summary = result.to_dict()
    summary["preset"] = args.preset
    if args.json:
        print(json.dumps(summary))
        return 0
    print(f"preset {args.preset}, speed {summary['speed_rpm']:.0f} rpm, pivot {args.pivot}")
    print(f"{'mode':>4s} {'frequency [Hz]':>15s} {'zeta':>8s}  whirl")
    for i, mode in enumerate(result.modes, 1):
        print(f"{i:4d} {mode.frequency_hz:15.3f} {mode.zeta:8.4f}  {mode.whirl}")
    print("forward critical speeds [rpm]: " + (", ".join(f"{s:.0f}" for s in summary["critical_speeds_rpm"]) or "none"))
    return 0


def simulate_command(argv) -> int:
    """``./rig simulate`` entry point; returns the exit code."""
    return _run(_simulate, list(argv))


def modal_command(argv) -> int:
    """``./rig modal`` entry point; returns the exit code."""
    return _run(_modal, list(argv))


COMMANDS = {"simulate": simulate_command, "modal": modal_command}


def main(argv=None) -> int:
    """Dispatch ``["simulate", ...]`` or ``["modal", ...]``; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in COMMANDS:
        print(f"usage: rig {{{','.join(COMMANDS)}}} [options]", file=sys.stderr)
        return 2
    return COMMANDS[argv[0]](argv[1:])


if __name__ == "__main__":
    sys.exit(main())
