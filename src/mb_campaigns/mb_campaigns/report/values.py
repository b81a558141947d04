"""The rig's figures beside the dissertation's (MODEL.md, "Reported values to compare against").

Each row names the quantity, the rig's value, the dissertation's, the unit (saying pk-pk or 0-pk where the
quantity is an amplitude), the relative difference ``(rig - dissertation) / dissertation`` and a note on the
conditions. A row whose rig value is missing keeps the dissertation's value, with ``rig`` None and a note saying
why; nothing is ever NaN. The rig does not tune itself to these numbers: they are shown, not targets. Each
procedure module (:mod:`mb_campaigns.procedures`) holds its dissertation values and its rows; the first critical
speed is every campaign's.
"""

from __future__ import annotations

from mb_rig_common.numbers import finite_or_none

__all__ = ["CRITICAL_SPEED", "number_or_none", "relative_difference", "reported_values", "row"]

#: The dissertation's first critical speed: (quantity, value, unit, where it is given).
CRITICAL_SPEED = ("first critical speed", 1305.0, "rpm", "Chapter 2")


def number_or_none(value) -> float | None:
    """A finite float, or None (missing, boolean, non-numeric, NaN or infinite): JSON fields read safely."""
    if isinstance(value, bool):
        return None
    try:
        return finite_or_none(value)
    except (TypeError, ValueError):
        return None


def relative_difference(rig, dissertation) -> float | None:
    """``(rig - dissertation) / dissertation``, or None when either is missing or the reference is zero."""
    rig, dissertation = number_or_none(rig), number_or_none(dissertation)
    if rig is None or dissertation is None or dissertation == 0.0:
        return None
    return (rig - dissertation) / dissertation


def row(reference: tuple, rig, note: str = "", *, quantity: str | None = None) -> dict:
    """One row: ``reference`` = (quantity, dissertation value, unit, source), the rig's value and a note."""
    name, value, unit, source = reference
    rig = number_or_none(rig)
    return {"quantity": quantity or name, "rig": rig, "dissertation": value, "unit": unit,
            "relative_difference": relative_difference(rig, value), "note": f"{source}. {note}".strip(" .")}


def critical_rows(results: dict, params: dict) -> list[dict]:
    run_up = results.get("run_up") or {}
    rows = []
    if run_up:
        rows.append(row(CRITICAL_SPEED, run_up.get("peak_speed_rpm"),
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
    rows.append(row(CRITICAL_SPEED, first, note, quantity="first critical speed (linear model)"))
    return rows


def reported_values(campaign: str, results: dict, params: dict | None = None) -> list[dict]:
    """The rig's values beside the dissertation's for one campaign: its procedure's rows and the critical speed.

    Parameters
    ----------
    campaign : str
        A campaign name ("impulse", "runout", "speed-sweep", "bias-magnet", "mmb", ...); a name without a
        procedure gives the critical-speed rows only.
    results : dict
        The ``results`` object of ``results.json``; missing keys give rows with ``rig`` None.
    params : dict, optional
        The parameters of the main run (used for notes and for the linear critical speed).

    Returns
    -------
    list of dict
        Rows with ``quantity``, ``rig``, ``dissertation``, ``unit``, ``relative_difference`` and ``note``.
    """
    from mb_campaigns.procedures import find_procedure

    results = results or {}
    params = params or {}
    procedure = find_procedure(campaign)
    rows = procedure.reported_values(results, params) if procedure is not None else []
    return rows + critical_rows(results, params)
