"""One rule for non-finite numbers: JSON and results carry None, messages carry 0 (neither ever carries NaN)."""
from __future__ import annotations

import math


def finite_or_none(value):
    """The value as a float, or None when it is None, NaN or infinite (JSON has no NaN).

    >>> finite_or_none(float('nan')) is None
    True
    """
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def finite_or_zero(value) -> float:
    """A message field: the number, or 0.0 when it is None or not finite (messages never carry NaN)."""
    value = finite_or_none(value)
    return 0.0 if value is None else value


def json_safe(value):
    """A JSON document with every NaN and infinity (at any depth) replaced by None."""
    if isinstance(value, float):
        return finite_or_none(value)
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value
