"""The report's rotordynamics parts: the unbalance response (Bode), the API 684 margins and the mode shapes.

The numbers come from :mod:`mb_sim.rotordynamics` on the run's parameters (``results.rotordynamics`` when
results.json has it); this module lays them out as tables (each also a CSV) and figures.
"""

from __future__ import annotations

import numpy as np

from mb_campaigns.report import figures
from mb_campaigns.report.page import Page, csv_text, esc
from mb_campaigns.report.values import number_or_none

__all__ = ["bode_section", "margins_section", "mode_shapes_section", "rotordynamic_summary_of"]


def rotordynamic_summary_of(page: Page) -> dict:
    """``results.rotordynamics``, else computed from the run's parameters (a note when it cannot be)."""
    given = page.results.get("rotordynamics")
    if isinstance(given, dict) and given.get("critical_speeds") is not None and given.get("status") == "ok":
        return given
    from mb_sim.rotordynamics import rotordynamic_summary

    try:
        return rotordynamic_summary(page.params)
    except ValueError as error:
        page.note(f"critical-speed margins not evaluated: {error}")
        return {"critical_speeds": [], "status": str(error)}


def _rated_rpm(page: Page) -> float | None:
    speed_hz = number_or_none(page.params.get("speed_hz"))
    return None if speed_hz is None else 60.0 * speed_hz


def margins_section(page: Page) -> None:
    """Per forward critical speed: response peak, half-power points, AF, separation margin beside API 684's."""
    page.section("Critical speeds: amplification factor and separation margin (API 684)", "api-684")
    summary = rotordynamic_summary_of(page)
    page.text("Amplification factor by the half-power method (API 684: AF = N_c1 / (N_2 - N_1), N_1 and N_2 where "
              "the 1X amplitude (0-pk, X, at the laser target) is the peak's 1/sqrt(2)), on the linearised model's "
              "unbalance response with the run's unbalance. Separation margin = |N_c1 - N_rated| / N_rated, the "
              "rated speed being the run's speed_hz. Required by API 684 (API 617's rule): none when AF < 2.5; "
              "else min(16, 17 (1 - 1/(AF - 1.5))) % for a critical speed below the operating speed, "
              "min(26, 10 + 17 (1 - 1/(AF - 1.5))) % above it. Pivot friction enters as the equivalent viscous "
              "damper at the contact, which depends on the amplitude (the run's U); the mu = 0 rows are the "
              "bearings' damping alone.")
    rows = []
    for entry in summary.get("critical_speeds") or []:
        lower, upper = (entry.get("half_power_speeds_rpm") or [None, None])[:2]
        rows.append([entry.get("critical_speed_rpm"), entry.get("conditions"), entry.get("peak_speed_rpm"), lower,
                     upper, entry.get("amplification_factor"), entry.get("rated_speed_rpm"),
                     entry.get("separation_margin_percent"), entry.get("required_separation_margin_percent"),
                     entry.get("meets_api_684"), entry.get("status")])
    if not rows:
        page.note("the linearised model has no forward critical speed below 30000 rpm")
        return
    page.table(["critical speed (linear, forward) [rpm]", "conditions", "1X response peak N_c1 [rpm]",
                "N_1 [rpm]", "N_2 [rpm]", "amplification factor", "rated speed [rpm]", "separation margin [%]",
                "API 684 required [%]", "meets API 684", "status"], rows, "api_684_margins")


def mode_shapes_section(page: Page) -> None:
    """Mode shapes at rest and at the rated speed: table of stations' orbits and the ROSS-style figure."""
    from mb_sim.rotordynamics import mode_shapes

    page.section("Mode shapes (linearised model, sliding pivot)", "mode-shapes")
    page.text("Each mode as the whirl orbit of the rotor axis at the bearing planes, the pivot (shaft end), the "
              "laser target and the CM, scaled so that the largest orbit's semi-major axis is 1. At rest the modes "
              "are degenerate pairs (no gyroscopic coupling): each is shown once, moving in the X-Z plane.")
    rated = number_or_none(page.params.get("speed_hz"))
    for label, speed, name in (("at rest", 0.0, "rest"), (f"at the rated speed {60.0 * (rated or 0.0):.0f} rpm",
                                                           rated, "rated")):
        if speed is None:
            continue
        try:
            shapes = mode_shapes(page.params, speed)
        except ValueError as error:
            page.note(f"mode shapes {label} not evaluated: {error}")
            continue
        rows = []
        for i, shape in enumerate(shapes, 1):
            for station in shape.stations:
                z, x, _ = shape.stations[station]
                major, minor = shape.semi_axes(station)
                rows.append([i, shape.frequency_hz, shape.zeta, shape.whirl, shape.kind, station, z * 1e3, major,
                             minor, float(np.degrees(np.angle(x))) if abs(x) > 1e-9 else None,
                             shape.station_whirl(station)])
        page.raw(f"<h3>{esc(label)}</h3>")
        page.table(["mode", "frequency [Hz]", "zeta", "whirl", "kind", "station", "height above CM [mm]",
                    "orbit semi-major (scaled)", "orbit semi-minor (scaled)", "phase of X [deg]",
                    "station whirl"], rows, f"mode_shapes_{name}")
        page.figure(f"mode_shapes_{name}", f"mode shapes {label}: whirl orbits of the rotor axis at the stations "
                    "(blue), the axis at one instant (red, dots), a quarter period later (green crosses)",
                    lambda p, shapes=shapes, label=label: figures.mode_shapes_figure(
                        shapes, p, title=f"mode shapes {label}"))


def _grid_hz(max_rpm: float, critical_rpm: list) -> np.ndarray:
    """Speeds for a Bode curve: even over 0 to ``max_rpm``, denser around each critical speed."""
    grid = [np.linspace(0.0, max_rpm / 60.0, 301)]
    for speed in critical_rpm:
        if speed < max_rpm:
            grid.append(np.linspace(0.8 * speed / 60.0, 1.4 * speed / 60.0, 121))
    return np.unique(np.concatenate(grid))


def bode_section(page: Page, *, max_rpm: float, points: dict, reference=None, amplitude: str = "rro",
                 name: str = "bode", title: str = "unbalance response") -> None:
    """The linear model's unbalance response over 0 to ``max_rpm`` with the bench's points on the same axes.

    ``points``: label -> (kind, list of dicts with ``speed_rpm``, ``amplitude_um`` and optionally
    ``phase_lag_deg``), kind "rro" (1X RRO pk-pk) or "1x" (1X 0-pk along X). ``amplitude`` says which model
    amplitudes the figure draws ("rro": both). Writes the curve as ``tables/<name>_curve.csv`` and a table of
    the points beside the model at their speeds.
    """
    from mb_sim.rotordynamics import unbalance_response

    critical = [number_or_none(c.get("critical_speed_rpm"))
                for c in rotordynamic_summary_of(page).get("critical_speeds") or []]
    critical = sorted({c for c in critical if c is not None})
    grid = _grid_hz(max_rpm, critical)
    params = page.params
    try:
        mu = params.get("mu", 0.0)
        curves = {f"pivot friction mu = {mu:g}": unbalance_response(params, grid)} if mu > 0 else {}
        curves["mu = 0"] = unbalance_response(params, grid, friction=False)
    except ValueError as error:
        page.note(f"unbalance response not evaluated: {error}")
        return
    main = next(iter(curves.values()))
    rows = []
    for label, (kind, entries) in points.items():
        speeds = [number_or_none(e.get("speed_rpm")) for e in entries]
        at = unbalance_response(params, [s / 60.0 for s in speeds if s is not None]) if any(
            s is not None for s in speeds) else None
        k = 0
        for entry, speed in zip(entries, speeds):
            if speed is None:
                continue
            model = (at.rro_pkpk_m[k] if kind == "rro" else at.amplitude_x_0pk_m[k]) * 1e6
            measured = number_or_none(entry.get("amplitude_um"))
            difference = None if measured is None or not model else 100.0 * (measured - model) / model
            rows.append([label, "1X RRO pk-pk" if kind == "rro" else "1X 0-pk along X", speed, measured, model,
                         difference, entry.get("phase_lag_deg"), float(at.phase_lag_deg[k])])
            k += 1
    if rows:
        page.table(["points", "amplitude", "speed [rpm]", "bench [um]", "model [um]",
                    "(bench - model) / model [%]", "bench phase lag [deg]", "model phase lag [deg]"], rows,
                   f"{name}_points")
    curve_path = page.table_dir / f"{name}_curve.csv"
    try:
        curve_path.parent.mkdir(parents=True, exist_ok=True)
        headers = ["speed [rpm]"]
        columns = [main.speeds_hz * 60.0]
        for label, curve in curves.items():
            headers += [f"1X 0-pk X [um] ({label})", f"1X RRO pk-pk [um] ({label})", f"phase lag [deg] ({label})"]
            columns += [curve.amplitude_x_0pk_m * 1e6, curve.rro_pkpk_m * 1e6, curve.phase_lag_deg]
        curve_path.write_text(csv_text(headers, np.column_stack(columns).tolist()))
        page.raw(f'<p class="csv">model curve: <a href="tables/{esc(curve_path.name)}">{esc(curve_path.name)}</a>'
                 "</p>")
    except OSError as error:
        page.note(f"curve CSV not written: {error}")
    if "beyond clearance" in main.status:
        page.note("the linear unbalance response reaches the bearing clearance at some speeds of the curve: the "
                  "nonlinear model touches down there")
    marks = {label: ([number_or_none(e.get("speed_rpm")) for e in entries],
                     [number_or_none(e.get("amplitude_um")) for e in entries],
                     [number_or_none(e.get("phase_lag_deg")) for e in entries], marker)
             for (label, (_, entries)), marker in zip(points.items(), ("o", "d", "s", "^"))}
    page.figure(name, f"{title}: the linearised model's 1X response to the run's unbalance at the laser target "
                f"(solid: the run's pivot friction; dashed: mu = 0), the bench's points, forward critical speeds "
                "and the rated speed marked; phase lag of X behind the unbalance",
                lambda p: figures.bode_figure(curves, p, title=title, points=marks, reference=reference,
                                              critical_rpm=critical, rated_rpm=_rated_rpm(page),
                                              amplitude=amplitude))
