"""The rig's figures beside the dissertation's (MODEL.md, "Reported values to compare against").

Each row names the quantity, the rig's value, the dissertation's, the unit (saying pk-pk or 0-pk where the
quantity is an amplitude), the relative difference ``(rig - dissertation) / dissertation`` and a note on the
conditions. A row whose rig value is missing keeps the dissertation's value, with ``rig`` None and a note saying
why; nothing is ever NaN. The rig does not tune itself to these numbers: they are shown, not targets.
"""

from __future__ import annotations

import math

__all__ = ["CH5_VIBRATION_MG", "DISSERTATION", "RRO_BY_SPEED", "RRO_BY_UNBALANCE", "number_or_none",
           "relative_difference", "reported_values"]

#: Dissertation values, by key: (quantity, value, unit, where it is given).
DISSERTATION = {
    "fn_hz": ("natural frequency (impulse test, sliding pivot)", 23.5, "Hz", "Table 2-1 / section 2.3"),
    "zeta": ("damping ratio (impulse test, log decrement)", 0.0655, "-", "Table 2-1 / section 2.3"),
    "k_n_per_m": ("radial stiffness of the rotor, k = m wn^2", 1548.0, "N/m", "Table 2-1"),
    "damper_zeta_measured": ("damping ratio with the damping device, measured", 0.1401, "-", "Chapter 3"),
    "damper_zeta_computed": ("damping ratio with the damping device, computed (eqs. 44-45)", 0.1170, "-",
                             "Chapter 3, eqs. 44-45"),
    "damper_fn_measured": ("natural frequency with the damping device, measured", 21.75, "Hz", "Chapter 3"),
    "damper_fn_computed": ("natural frequency with the damping device, computed (eqs. 44-45)", 19.0, "Hz",
                           "Chapter 3, eqs. 44-45"),
    "damper_ratio": ("damping ratio with the device / without it", 214.0, "%", "Chapter 3"),
    "rro_sim": ("RRO at 60.5 Hz (dissertation's simulation)", 56.0, "um pk-pk", "Fig. 2-12"),
    "rro_measured": ("RRO at 60.5 Hz (dissertation's measurement)", 60.0, "um pk-pk", "section 2.4"),
    "critical_speed": ("first critical speed", 1305.0, "rpm", "Chapter 2"),
    "mmb_vibration_lower": ("radial vibration of the MMB motor below the MBB motor's (pk-pk, housing on a free "
                            "table, 1850 rpm)", 21.0, "%", "Chapter 5, Fig. 5-10 (5.954 and 4.668 mG pk-pk)"),
    "mbb_vibration_pkpk": ("radial vibration of the MBB motor (housing, 1850 rpm)", 5.954, "mG pk-pk",
                           "Chapter 5, Fig. 5-10"),
    "mmb_vibration_pkpk": ("radial vibration of the MMB motor (housing, 1850 rpm)", 4.668, "mG pk-pk",
                           "Chapter 5, Fig. 5-10"),
    "mmb_friction_max": ("friction torque loss of the MMB motor (dissertation: under this value)", 1.93e-4, "N m",
                         "Chapter 5 (peak at Z_gap 0.3 mm), Fig. 5-9"),
    "mbb_friction_1850": ("friction torque loss of the MBB motor at 1850 rpm (dissertation: above the MMB's)",
                          1.93e-4, "N m", "Chapter 5, Fig. 5-9: the MBB motor higher than the MMB motor"),
    "bias_magnet_ratio": ("radial vibration at 62 Hz with the bias magnet / without it", 89.0, "%",
                          "Chapter 4, Fig. 4-8 (0.197 G pk-pk with it)"),
    "friction_3840": ("friction torque at 3840 rpm (dissertation: ball-bearing motor)", 4.209e-4, "N m",
                      "Fig. 2-16"),
}

#: Chapter 5 radial vibration (pk-pk) of the two motors on a free table [mG] (Fig. 5-10), by run label.
CH5_VIBRATION_MG = {"MBB": DISSERTATION["mbb_vibration_pkpk"][1], "MMB": DISSERTATION["mmb_vibration_pkpk"][1]}

#: RRO [um pk-pk] against speed [rpm] at the default unbalance (Fig. 2-13).
RRO_BY_SPEED = ((3000.0, 64.0), (4500.0, 51.0), (6000.0, 47.0))

#: RRO [um pk-pk] against unbalance [kg m] at 3000 rpm (Fig. 2-15).
RRO_BY_UNBALANCE = ((1.0e-6, 40.2), (2.0e-6, 87.4), (3.0e-6, 134.0))

_DAMPER_NOTE = ("MODEL.md: the numbers of eqs. 44-45 (k = 1288 N/m, c = 0.2 N s/m per plane) give zeta near "
                "0.015, not the 0.1170 printed; the rig computes what the equations give")


def number_or_none(value) -> float | None:
    """A finite float, or None (missing, boolean, non-numeric, NaN or infinite): JSON fields read safely."""
    if isinstance(value, bool) or value is None:
        return None
    try:
        number = float(value)
    except (TypeError, ValueError):
        return None
    return number if math.isfinite(number) else None


def relative_difference(rig, dissertation) -> float | None:
    """``(rig - dissertation) / dissertation``, or None when either is missing or the reference is zero."""
    rig, dissertation = number_or_none(rig), number_or_none(dissertation)
    if rig is None or dissertation is None or dissertation == 0.0:
        return None
    return (rig - dissertation) / dissertation


def _row(key: str, rig, note: str = "", *, quantity: str | None = None, sweep: tuple | None = None):
    """One row; ``sweep`` = (quantity, dissertation value, unit, source) for the sweep rows, else ``key``'s."""
    name, value, unit, source = sweep or DISSERTATION[key]
    rig = number_or_none(rig)
    return {"quantity": quantity or name, "rig": rig, "dissertation": value, "unit": unit,
            "relative_difference": relative_difference(rig, value), "note": f"{source}. {note}".strip(" .")}


def _is_damper(case: dict) -> bool:
    return "damper" in str(case.get("preset", "")) or "damper" in str(case.get("label", ""))


def _base_case(cases: list[dict]) -> dict | None:
    """The impulse case the dissertation's identification is compared with: no damper, pivot free (mu = 0)."""
    plain = [c for c in cases if not _is_damper(c)]
    free = [c for c in plain if number_or_none(c.get("mu")) == 0.0]
    return (free or plain or [None])[0]


def _damping_rows(damping: dict) -> list[dict]:
    cases = [c for c in damping.get("cases", []) or [] if isinstance(c, dict)]
    base = _base_case(cases)
    source = damping if number_or_none(damping.get("zeta")) is not None else (base or {})
    label = f"case {source.get('label')}" if source is not damping and source.get("label") else "main case"
    cond = (f"rig: {label}, log decrement of the accelerometer decay; the dissertation's identification assumes "
            "the pivot free to slide (mu = 0)")
    rows = [_row("fn_hz", source.get("fn_hz"), cond), _row("zeta", source.get("zeta"), cond),
            _row("k_n_per_m", source.get("k_n_per_m"), cond)]
    geometry = damping.get("k_geometry_n_per_m")
    if geometry is not None:
        rows.append(_row("k_n_per_m", geometry, "rig: two bearing units from the ring geometry (equivalent-charge "
                         "model, ideal rigid magnetisation); it differs from the identified value, see the note "
                         "on the stiffness", quantity="radial stiffness from magnet geometry (rotor)"))
    damper = next((c for c in cases if _is_damper(c)), None)
    if damper is None:
        return rows
    linear = damper.get("linear") or {}
    pivot = linear.get("pivot", "?")
    measured = f"rig: case {damper.get('label', '')}, log decrement of the recorded decay"
    computed = f"rig: linearised model ({pivot} pivot) of the damper preset. {_DAMPER_NOTE}"
    base_zeta = number_or_none((base or {}).get("zeta")) or number_or_none(damping.get("zeta"))
    damper_zeta = number_or_none(damper.get("zeta"))
    ratio = 100.0 * damper_zeta / base_zeta if damper_zeta is not None and base_zeta else None
    rows += [_row("damper_zeta_measured", damper_zeta, measured),
             _row("damper_zeta_computed", linear.get("zeta"), computed),
             _row("damper_fn_measured", damper.get("fn_hz"), measured),
             _row("damper_fn_computed", linear.get("fn_hz"), computed),
             _row("damper_ratio", ratio, "rig: measured zeta of the damper case over that of the case without it")]
    return rows


def _points(runout: dict, swept: str) -> list[tuple[float, dict]]:
    """(swept value, point) pairs of a sweep, from ``points`` or from the parallel lists."""
    points = [p for p in runout.get("points", []) or [] if isinstance(p, dict)]
    if points:
        return [(number_or_none(p.get(swept)), p) for p in points if number_or_none(p.get(swept)) is not None]
    rro = runout.get("rro_um")
    values = runout.get("speeds_rpm") if swept == "speed_rpm" else runout.get("U_kg_m")
    if not isinstance(values, list) or not isinstance(rro, list):
        return []
    return [(number_or_none(v), {"rro_um": r}) for v, r in zip(values, rro) if number_or_none(v) is not None]


def _nearest(points, target: float, rel_tol: float = 0.02):
    close = [(abs(v - target), p) for v, p in points if abs(v - target) <= rel_tol * abs(target)]
    return min(close, key=lambda item: item[0])[1] if close else None


def _sweep_rows(runout: dict, campaign: str, params: dict) -> list[dict]:
    by_speed = campaign == "speed-sweep"
    swept, table, figure = ("speed_rpm", RRO_BY_SPEED, "Fig. 2-13") if by_speed else (
        "U_kg_m", RRO_BY_UNBALANCE, "Fig. 2-15")
    points = _points(runout, swept)
    rows = []
    for target, value in table:
        at = f"{target:g} rpm" if by_speed else f"U = {target:g} kg m"
        point = _nearest(points, target)
        if point is None:
            note = f"rig: no sweep point at {at}"
        else:
            note = f"rig: U = {params.get('U', '?')} kg m" if by_speed else f"rig: at {point.get('speed_rpm', '?')} rpm"
        quantity = f"RRO at {at}" if by_speed else f"RRO at {at} (3000 rpm)"
        rows.append(_row("", (point or {}).get("rro_um"), note, sweep=(quantity, value, "um pk-pk", figure)))
    return rows


def _runout_rows(runout: dict, params: dict) -> list[dict]:
    speed = number_or_none(params.get("speed_hz"))
    harmonics = runout.get("harmonics_um") or {}
    parts = ", ".join(f"{k} {number_or_none(v):.3g}" for k, v in harmonics.items() if number_or_none(v) is not None)
    note = f"rig at {speed:g} Hz" if speed is not None else "rig speed unknown"
    if parts:
        note += f"; rig harmonics (0-pk radial, um): {parts}; the dissertation's RRO is dominated by 1X"
    rro = runout.get("rro_um")
    rro = rro if not isinstance(rro, list) else None
    return [_row("rro_sim", rro, note), _row("rro_measured", rro, note)]


# Why the rig's ratio is near 100 % (numbers of the bias_magnet_ch4 preset at 62 Hz): the absorber adds at most
# k_ab^2 / (omega c_a) = 51^2 / (390 x 0.295) = 23 N/m at the shaft top against the rotor's dynamic stiffness
# m omega^2 - 2k = 9.2e3 N/m, and the magnet's own axial stiffness (|k_z| <= 110 N/m over the stated gaps)
# would tune the 38 g magnet to 8.6 Hz at most, not 62 Hz.
_BIAS_NOTE = ("rig: 100 RRO with / RRO without (pk-pk at the laser target). In the rig the change comes from the "
              "bias pull lowering the pivot load; the tuned magnet adds under 23 N/m at the shaft top against the "
              "rotor's 9.2e3 N/m dynamic stiffness at 62 Hz, and the magnet's own axial stiffness (at most 110 N/m) "
              "cannot tune it to 62 Hz, so the dissertation's mechanism is not reproduced from its geometry")


def _bias_magnet_rows(runout: dict) -> list[dict]:
    """The with / without ratio of the bias-magnet campaign: its first point has the magnet, its second not."""
    points = runout.get("points") or []
    with_magnet, without = ((number_or_none(p.get("rro_um")) for p in points[:2]) if len(points) >= 2
                            else (None, None))
    ratio = 100.0 * with_magnet / without if with_magnet is not None and without else None
    return [_row("bias_magnet_ratio", ratio, _BIAS_NOTE)]


def _critical_row(results: dict, params: dict) -> list[dict]:
    run_up = results.get("run_up") or {}
    rows = []
    if run_up:
        rows.append(_row("critical_speed", run_up.get("peak_speed_rpm"),
                         "rig: speed of the 1X amplitude peak in the run-up",
                         quantity="first critical speed (run-up 1X peak)"))
    linear = run_up.get("linear_critical_speeds_rpm")
    first = number_or_none(linear[0]) if isinstance(linear, list) and linear else None
    note = "rig: linearised model, sliding pivot (first forward crossing of the 1X line)"
    if first is None and params:
        try:
            from mb_sim.linear import critical_speeds
            from mb_sim.params import default_params

            given = {k: v for k, v in params.items() if number_or_none(v) is not None}
            speeds = critical_speeds(default_params() | given)
            first = 60.0 * speeds[0] if speeds else None
            if first is None:
                note = "rig: the linearised model has no critical speed below 30000 rpm"
        except (ImportError, ValueError) as error:
            note = f"rig: linearised model not evaluated ({error})"
    rows.append(_row("critical_speed", first, note, quantity="first critical speed (linear model)"))
    return rows


def _friction_rows(friction: dict) -> list[dict]:
    slope, intercept = number_or_none(friction.get("slope_nm_per_rpm")), number_or_none(friction.get("intercept_nm"))
    torque = slope * 3840.0 + intercept if slope is not None and intercept is not None else None
    ratio = number_or_none(friction.get("ratio_to_reference"))
    note = ("rig: the magnetic-bearing motor's fitted torque line at 3840 rpm; the dissertation finds the MB "
            "motor lower than the ball-bearing motor, both linear in speed")
    if ratio is not None:
        note += f"; rig / ball-bearing reference = {ratio:.3g}"
    return [_row("friction_3840", torque, note)]


def _motor_rows(comparison: dict) -> list[dict]:
    motors = comparison.get("motors") or {}
    rows = []
    lower = comparison.get("lower_pct") or {}
    note = ("rig: 100 (1 - MMB / MBB) of the housing acceleration pk-pk (force on the stator over the assumed "
            "housing + table mass); 1X 0-pk {:.3g} %, RMS {:.3g} %; the unbalance U wz^2 is the same in both "
            "motors and both run below their first critical speed, so the rig's motors transmit about the same "
            "force: it does not reproduce the measured difference").format(
        number_or_none(lower.get("zero_pk_1x")) or float("nan"), number_or_none(lower.get("rms")) or float("nan"))
    rows.append(_row("mmb_vibration_lower", lower.get("pkpk"), note))
    for label, key in (("MBB", "mbb_vibration_pkpk"), ("MMB", "mmb_vibration_pkpk")):
        housing = (motors.get(label) or {}).get("housing_vibration") or {}
        rows.append(_row(key, housing.get("pkpk_mg"),
                         f"rig: housing + table mass {housing.get('housing_mass_kg')} kg assumed (the absolute "
                         "value scales with 1 / mass; the dissertation does not weigh its table)"))
    rated = comparison.get("friction_1850_nm") or {}
    rows.append(_row("mmb_friction_max", rated.get("MMB"),
                     "rig: MMB motor at 1850 rpm through the torque meter (pivot (2/3) mu N a_c; the magnetic "
                     "coupling drag of the dissertation's dragging torque is not modelled)"))
    mbb_note = ("rig: MBB motor at 1850 rpm, Palmgren M0 + M1 of two assumed 681 bearings (no seal or shield "
                "drag)")
    if rated.get("MMB") is not None and rated.get("MBB") is not None:
        mbb_note += f"; rig MBB / MMB = {rated['MBB'] / rated['MMB']:.3g} (the dissertation finds it above 1)"
    rows.append(_row("mbb_friction_1850", rated.get("MBB"), mbb_note))
    return rows


def reported_values(campaign: str, results: dict, params: dict | None = None) -> list[dict]:
    """The rig's values beside the dissertation's for one campaign.

    Parameters
    ----------
    campaign : str
        "impulse", "runout", "speed-sweep", "unbalance-sweep", "friction", "run-up", "bias-magnet", "mmb" ...
    results : dict
        The ``results`` object of ``results.json`` (keys ``damping``, ``runout``, ``friction``, ``run_up``);
        missing keys give rows with ``rig`` None.
    params : dict, optional
        The parameters of the main run (used for notes and for the linear critical speed).

    Returns
    -------
    list of dict
        Rows with ``quantity``, ``rig``, ``dissertation``, ``unit``, ``relative_difference`` and ``note``.
    """
    results = results or {}
    params = params or {}
    rows: list[dict] = []
    if campaign == "impulse" or "damping" in results:
        rows += _damping_rows(results.get("damping") or {})
    runout = results.get("runout") or {}
    if campaign in ("speed-sweep", "unbalance-sweep"):
        rows += _sweep_rows(runout, campaign, params)
    elif campaign == "bias-magnet":
        rows += _bias_magnet_rows(runout)
    elif campaign == "runout" or (runout and not isinstance(runout.get("rro_um"), list) and "motors" not in results):
        rows += _runout_rows(runout, params)
    if "motors" in results:
        rows += _motor_rows(results.get("motors") or {})
    elif campaign == "friction" or "friction" in results:
        rows += _friction_rows(results.get("friction") or {})
    rows += _critical_row(results, params)
    return rows
