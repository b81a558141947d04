"""The shaft angle from a once-per-revolution keyphasor pulse: the tachometer's rule (plain numpy, no ROS).

One definition for the instrument's tests, the import of bench files and the runout analysis.

The pulse is high while the shaft angle, less the mark angle, lies within ``[0, width)`` modulo 2 pi (a notch or a
reflective strip of that angular width passing the probe). It is sampled by an integrating (box-car) input: sample
``n``, stamped at ``t_n = n / fs``, is the fraction of the interval ``(t_n - 1/fs, t_n]`` during which the pulse was
high. So the channel is 0 or 1 except on the samples of the edges, and a rising edge at ``t_e`` inside the
interval of sample ``n`` gives ``p_n = (t_n - t_e) fs``, from which the edge time follows exactly:
``t_e = (n - p_n) / fs``. (``mb_sensors.keyphasor.keyphasor_pulses`` forms such a channel.)
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def keyphasor_edge_times(pulses: np.ndarray, fs: float) -> np.ndarray:
    """Times of the rising edges of a box-car sampled keyphasor channel [s, from sample 0].

    A rising edge is a sample above 0 after a sample at 0; its time is ``(n - p_n) / fs``.

    Raises
    ------
    ValueError
        If a pulse is narrower than two samples (an edge sample not followed by a full sample): the box-car
        values then do not tell the edge time.
    """
    p = np.asarray(pulses, dtype=float)
    n = np.flatnonzero((p[1:] > 0.0) & (p[:-1] == 0.0)) + 1
    if n.size and n[-1] == p.size - 1:
        n = n[:-1]  # the last sample: whether its pulse is wide enough is not known yet
    if np.any(p[n + 1] < 1.0):
        raise ValueError("keyphasor pulse narrower than two samples: widen it or sample faster")
    return (n - p[n]) / fs


def shaft_angle_from_keyphasor(pulses: np.ndarray, fs: float) -> np.ndarray:
    """Shaft angle rebuilt from a keyphasor pulse channel by the tachometer's rule.

    Between two consecutive rising edges the angle grows linearly by 2 pi; at the k-th edge it is ``2 pi k``. The
    angle is measured from the keyphasor mark (the angle at the first edge is 0) and unwrapped.

    Parameters
    ----------
    pulses : ndarray, shape (n,)
        The tachometer's ``keyphasor`` channel (box-car sampled, see the module notes).
    fs : float
        Its sample rate [Hz].

    Returns
    -------
    ndarray, shape (n,)
        Angle at each sample instant [rad]; NaN before the first and after the last edge, where no pair of
        edges brackets the sample.
    """
    edges = keyphasor_edge_times(pulses, fs)
    t = np.arange(np.asarray(pulses).size) / fs
    angle = np.full(t.size, np.nan)
    if edges.size < 2:
        return angle
    inside = (t >= edges[0]) & (t <= edges[-1])
    angle[inside] = TWO_PI * np.interp(t[inside], edges, np.arange(edges.size, dtype=float))
    return angle
