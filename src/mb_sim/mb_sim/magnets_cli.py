"""``./rig magnets``: bearing stiffness and axial force from the magnet geometry of a preset."""

from __future__ import annotations

import argparse
import json
import sys

from mb_sim.design.magnets import GEOMETRY_NAMES, METHODS, GeometryError, force_table, stiffness_from_geometry
from mb_sim.params import ParameterError, resolve_params


def _resolve(preset: str | None, overrides: list[str]) -> dict:
    """Parameter values of the preset with the ``NAME=VALUE`` overrides applied."""
    pairs = {}
    for item in overrides:
        name, sep, value = item.partition("=")
        if not sep or not name:
            raise ParameterError(f"--set {item!r}: must be NAME=VALUE")
        pairs[name] = value
    return dict(resolve_params(preset, pairs))


def magnets_command(argv: list[str] | None = None) -> int:
    """Run ``./rig magnets``; returns the exit code (0 ok, 2 bad input)."""
    parser = argparse.ArgumentParser(
        prog="rig magnets",
        description="Radial and axial stiffness and axial force of one magnetic bearing unit, computed from the "
                    "ring geometry by two independent methods, with the force table of Fig. 2-8.")
    parser.add_argument("--preset", default="wang2005", help="parameter preset (default wang2005)")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="override a parameter")
    parser.add_argument("--method", choices=METHODS, default="charge", help="method of the headline numbers")
    parser.add_argument("--no-table", action="store_true", help="skip the force table")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    try:
        params = _resolve(args.preset, args.set)
        stiffness = stiffness_from_geometry(params, method=args.method, compare=True)
        table = None if args.no_table else force_table(params, method=args.method, compare=True)
    except (ParameterError, GeometryError) as exc:
        print(f"rig magnets: {exc}", file=sys.stderr)
        return 2
    out = stiffness.to_dict()
    out["params"] = {name: params[name] for name in GEOMETRY_NAMES}
    if table is not None:
        out["force_table"] = table.to_dict()
    if args.json:
        print(json.dumps(out, default=float))
        return 0
    print(f"magnet bearing unit ({args.method}; Dz = {stiffness.dz_m:g} m)")
    print(f"  k_radial_n_per_m        {stiffness.k_radial_n_per_m:10.1f}  (one unit, slope at dx = 0)")
    print(f"  k_radial_rotor_n_per_m  {stiffness.k_radial_rotor_n_per_m:10.1f}  ({stiffness.units_per_rotor} units)")
    print(f"  k_axial_n_per_m         {stiffness.k_axial_n_per_m:10.1f}  (Earnshaw residual "
          f"{stiffness.earnshaw_residual:.2e})")
    print(f"  fz_n                    {stiffness.fz_n:10.4f}  (on the rotor, Z up)")
    for name, row in stiffness.comparison.items():
        other = [key for key in row if key not in (args.method, "relative_difference")][0]
        print(f"  {name:22s}  {args.method} {row[args.method]:.6g}  {other} {row[other]:.6g}  "
              f"relative difference {row['relative_difference']:.2e}" if row["relative_difference"] is not None
              else f"  {name:22s}  {args.method} {row[args.method]:.6g}  {other} {row[other]:.6g}")
    if table is not None:
        print(f"force table ({table.method}; {table.other_method} differs by at most "
              f"{table.max_relative_difference():.2e} of the largest force)")
        print("  Dz mm  " + " ".join(f"dx={d * 1e3:5.3f}mm" for d in table.displacements_m))
        for i, dz in enumerate(table.dz_values_m):
            print(f"  {dz * 1e3:5.2f} Fx " + " ".join(f"{f:11.4f}" for f in table.fx_n[i]))
            print("        Fz " + " ".join(f"{f:11.4f}" for f in table.fz_n[i]))
    return 0


if __name__ == "__main__":
    sys.exit(magnets_command(sys.argv[1:]))
