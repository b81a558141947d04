"""The tachometer's once-per-revolution keyphasor pulse channel (plain numpy, no ROS).

The angle rebuilt from such a channel (the rule the runout analysis and the import of bench files use when the
pulses are all they have) is :mod:`mb_rig_common.keyphasor`.

The pulse is high while the shaft angle, less the mark angle, lies within ``[0, width)`` modulo 2 pi (a notch or a
reflective strip of that angular width passing the probe). It is sampled by an integrating (box-car) input: sample
``n``, stamped at ``t_n = n / fs``, is the fraction of the interval ``(t_n - 1/fs, t_n]`` during which the pulse was
high. So the channel is 0 or 1 except on the samples of the edges, and a rising edge at ``t_e`` inside the
interval of sample ``n`` gives ``p_n = (t_n - t_e) fs``, from which the edge time follows exactly:
``t_e = (n - p_n) / fs``.
"""

from __future__ import annotations

import numpy as np

from mb_rig_common.keyphasor import TWO_PI


def _high_measure(u: np.ndarray, width: float) -> np.ndarray:
    """Angle, of the unwrapped travel from 0 to ``u``, during which the pulse is high [rad]."""
    return np.floor(u / TWO_PI) * width + np.minimum(np.mod(u, TWO_PI), width)


def keyphasor_pulses(angle: np.ndarray, previous_angle: float | None, mark: float, width: float) -> np.ndarray:
    """The box-car sampled keyphasor pulse for consecutive samples of the unwrapped shaft angle.

    Between two samples the angle is taken as linear in time (exact at a steady speed; at 60.5 Hz and 10 kHz a
    speed change of 1 % per second moves the edge by under 1e-8 of a revolution).

    Parameters
    ----------
    angle : ndarray, shape (n,)
        Unwrapped shaft angle at the sample instants [rad].
    previous_angle : float or None
        Angle of the sample before ``angle[0]``; None for the first sample of a stream, which then reads the
        pulse level at its instant.
    mark : float
        Shaft angle at which the pulse rises [rad].
    width : float
        Angular width of the pulse, in (0, 2 pi) [rad].

    Returns
    -------
    ndarray, shape (n,)
        Fraction of each sample interval during which the pulse was high, in [0, 1].
    """
    u = np.asarray(angle, dtype=float) - mark
    if u.size == 0:
        return u.copy()
    before = np.concatenate([[u[0] if previous_angle is None else previous_angle - mark], u[:-1]])
    travel = u - before
    level = (np.mod(u, TWO_PI) < width).astype(float)
    moving = travel != 0.0
    fraction = level
    fraction[moving] = (_high_measure(u[moving], width) - _high_measure(before[moving], width)) / travel[moving]
    return np.clip(fraction, 0.0, 1.0)
