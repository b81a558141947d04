"""The test procedures: one module each, found by name.

A campaign file names its procedure with ``procedure:`` (default: the campaign's name); the module is
``mb_campaigns.procedures.<name>`` with ``-`` read as ``_`` (``bias-magnet`` -> :mod:`.bias_magnet`). Adding a
campaign touches only its module and its campaign file. A procedure module holds:

``POINTS``
    the point kinds its campaign's runs may hold: kind -> ``drive(runner, session, point, params, preset,
    run_label) -> PointResult``, how one point is driven on the session (shared kinds in :mod:`.points`).
``results(campaign, runner) -> dict``
    the ``results`` object of results.json from the runner's points and sessions.
``summary_rows(results) -> list of (str, str)``
    its lines of the printed summary.
``report(page) -> None``
    its report section and figures, on a :class:`mb_campaigns.report.page.Page`.
``reported_values(results, params) -> list of dict``
    its values beside the dissertation's (rows of :func:`mb_campaigns.report.values.row`).
"""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["MEMBERS", "find_procedure", "module_name", "procedure_for", "procedure_name"]

#: What a procedure module defines.
MEMBERS = ("POINTS", "results", "summary_rows", "report", "reported_values")


def procedure_name(campaign: dict) -> str:
    """The procedure a campaign file names (``procedure:``), else the campaign's name."""
    return str(campaign.get("procedure") or campaign["name"])


def module_name(procedure: str) -> str:
    """The module of a procedure: ``mb_campaigns.procedures.<name>``, ``-`` read as ``_``."""
    return f"{__name__}.{procedure.replace('-', '_')}"


def find_procedure(procedure: str) -> ModuleType | None:
    """The module of ``procedure``, or None when there is none (or it lacks one of :data:`MEMBERS`)."""
    try:
        module = importlib.import_module(module_name(procedure))
    except ModuleNotFoundError as error:
        if error.name != module_name(procedure):
            raise  # the module exists but something it imports does not
        return None
    return module if all(hasattr(module, member) for member in MEMBERS) else None


def procedure_for(campaign: dict) -> ModuleType:
    """The procedure module of a campaign file; a ValueError naming it when there is none."""
    name = procedure_name(campaign)
    module = find_procedure(name)
    if module is None:
        raise ValueError(f"campaign {campaign['name']!r}: no procedure module {module_name(name)} defining "
                         f"{', '.join(MEMBERS)}")
    return module
