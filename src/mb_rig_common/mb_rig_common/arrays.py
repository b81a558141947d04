"""Numpy arrays into the ``float64[]`` fields of the rig's messages (``array.array('d')``) with one copy."""
from __future__ import annotations

import array

import numpy as np


def float64_array(values) -> array.array:
    """``values`` (any shape, flattened in C order) as an ``array.array('d')``, the type rclpy takes for float64[].

    The bytes are copied once, straight from the array: going through ``tobytes()`` made a second copy of every
    sample block (a few hundred microseconds for a 0.2 s block of the 21 truth channels).
    """
    out = array.array('d')
    out.frombytes(np.ascontiguousarray(values, dtype=np.float64).reshape(-1).data.cast('B'))
    return out
