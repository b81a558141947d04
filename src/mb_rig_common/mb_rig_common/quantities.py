"""Runout quantities of a turning shaft, one definition each, for the simulator and the analyses alike.

whole_revolutions     the whole-revolutions rule: how many, and which samples cover exactly them
order_fit             least-squares fit of the orders ``k`` (cos / sin of ``k theta``) against the shaft angle
synchronous_average   the record averaged over its revolutions, in bins of shaft angle
runout                RRO per axis (pk-pk of the synchronous average), RRO (root-sum-square of X and Y) and TIR
whole_revolutions_rows, runout_rows, order_amplitudes_rows
                      ``whole_revolutions``, ``runout`` and the amplitudes of ``order_fit`` of many records at once
                      (rows of arrays)

RRO follows MODEL.md and the dissertation (section 2.4): ``RRO_x`` and ``RRO_y`` peak-to-peak over whole
revolutions of the repeatable part, the part that repeats every revolution, i.e. of the synchronous average;
``RRO = sqrt(RRO_x^2 + RRO_y^2)``. TIR (total indicated runout) is the peak-to-peak of the raw record over the
same revolutions, non-repeatable motion and sensor noise included.

Plain numpy, no ROS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = ["REVOLUTION_TOLERANCE", "OrderFit", "Runout", "order_amplitudes_rows", "order_fit", "runout",
           "runout_rows", "synchronous_average", "whole_revolutions", "whole_revolutions_rows"]

REVOLUTION_TOLERANCE = 1e-9
"""Fraction of a revolution by which an angle may miss a whole revolution and still count as reaching it."""


def whole_revolutions(theta) -> tuple[int, int]:
    """Whole revolutions of a record and the number of its first samples that cover exactly them.

    Each sample stands for the sample interval that starts at it, so a record of ``n`` samples covers the angle
    from ``theta[0]`` to one step past ``theta[n - 1]``. The whole revolutions start at the first sample; the
    samples that cover them are those turned less than ``2 pi revs`` from it. A record cut to those samples
    covers the same whole revolutions again (the rule is idempotent).

    Parameters
    ----------
    theta : array_like
        Shaft angle [rad] at each sample, monotonic (either sense of rotation), unwrapped.

    Returns
    -------
    revs : int
        Whole revolutions (0 when the record covers less than one).
    n : int
        Samples covering them, from the first (0 when ``revs`` is 0).

    Examples
    --------
    >>> whole_revolutions(2 * np.pi * np.arange(10) / 4)   # 4 samples per revolution, 2.5 revolutions
    (2, 8)
    >>> whole_revolutions(2 * np.pi * np.arange(8) / 4)
    (2, 8)
    """
    theta = np.asarray(theta, dtype=float).ravel()
    if theta.size < 2:
        return 0, 0
    turned = np.abs(theta - theta[0])
    covered = turned[-1] + (turned[-1] - turned[-2])
    revs = int(math.floor(covered / (2.0 * math.pi) + REVOLUTION_TOLERANCE))
    if revs < 1:
        return 0, 0
    n = int(np.searchsorted(turned, 2.0 * math.pi * (revs - REVOLUTION_TOLERANCE), side="left"))
    return revs, n


@dataclass(frozen=True)
class OrderFit:
    """Least-squares fit ``x = mean + sum_k (a_k cos(k theta) + b_k sin(k theta))`` of one or more signals.

    Attributes
    ----------
    orders : tuple of int
        The orders ``k``, in fit order.
    mean : float or ndarray (m,)
        Constant term, per signal.
    cos, sin : ndarray (K,) or (K, m)
        ``a_k`` and ``b_k`` per order (rows) and signal (columns for a 2-D signal).
    amplitude_sigma : ndarray (K,) or (K, m)
        1-sigma uncertainty of each amplitude from the fit residual.
    residual_rms : float or ndarray (m,)
        RMS of the residual (with the degrees of freedom of the fit).
    """

    orders: tuple
    mean: np.ndarray
    cos: np.ndarray
    sin: np.ndarray
    amplitude_sigma: np.ndarray
    residual_rms: np.ndarray

    @property
    def amplitudes(self) -> np.ndarray:
        """0-pk amplitude ``A_k = hypot(a_k, b_k)`` per order (and signal)."""
        return np.hypot(self.cos, self.sin)

    @property
    def phases_deg(self) -> np.ndarray:
        """Phase ``phi_k`` [deg] of ``A_k cos(k theta + phi_k)``: ``A cos(phi) = a``, ``A sin(phi) = -b``."""
        return np.degrees(np.arctan2(-self.sin, self.cos))


def order_fit(theta, signal, orders) -> OrderFit:
    """Fit the orders ``orders`` of ``signal`` against the shaft angle ``theta`` by linear least squares.

    Fitting against the angle keeps the samples as measured: a slowly varying speed needs no resampling, and over
    whole revolutions the orders are exact functions of the angle (no leakage); with a constant speed and uniform
    sampling the fit reduces to the DFT bins of the record.

    Parameters
    ----------
    theta : array_like (n,)
        Shaft angle [rad] at each sample.
    signal : array_like (n,) or (n, m)
        One signal, or ``m`` signals as columns sharing the fit.
    orders : iterable of int
        The orders ``k`` (1 = once per revolution).

    Returns
    -------
    OrderFit
    """
    theta = np.asarray(theta, dtype=float).ravel()
    x = np.asarray(signal, dtype=float)
    orders = tuple(int(k) for k in orders)
    columns = [np.ones_like(theta)]
    for k in orders:
        columns += [np.cos(k * theta), np.sin(k * theta)]
    basis = np.array(columns)
    # normal equations: a small square system, far cheaper than an SVD-based lstsq for thousands of samples, and
    # well conditioned because the columns are nearly orthogonal over whole revolutions
    gram_inverse = np.linalg.inv(basis @ basis.T)
    coefficients = gram_inverse @ (basis @ x)
    residual = x - basis.T @ coefficients
    dof = max(theta.size - basis.shape[0], 1)
    residual_var = np.sum(residual * residual, axis=0) / dof
    variance = np.diag(gram_inverse)
    pair_variance = 0.5 * (variance[1::2] + variance[2::2])
    sigma = np.sqrt(np.multiply.outer(pair_variance, residual_var))
    return OrderFit(orders=orders, mean=coefficients[0], cos=coefficients[1::2], sin=coefficients[2::2],
                    amplitude_sigma=sigma, residual_rms=np.sqrt(residual_var))


def synchronous_average(signal, theta) -> np.ndarray:
    """The record averaged over its whole revolutions, in equal bins of shaft angle.

    The revolution is cut into ``floor(n / revs)`` bins (the whole number of samples per revolution, so that no
    bin is narrower than a sample step), centred on multiples of ``2 pi / bins`` from the first sample's angle,
    and each bin holds the mean of the samples whose angle falls in it. With a whole number of samples per
    revolution each sample sits at a bin centre, so that every bin averages one sample of every revolution.

    Parameters
    ----------
    signal : array_like (n,)
    theta : array_like (n,)
        Shaft angle [rad] at each sample (see ``whole_revolutions``).

    Returns
    -------
    ndarray
        The mean of each bin that holds a sample, in angle order from the first sample's angle.

    Raises
    ------
    ValueError
        The record covers less than one whole revolution.
    """
    theta = np.asarray(theta, dtype=float).ravel()
    values = np.asarray(signal, dtype=float).ravel()
    revs, n = whole_revolutions(theta)
    if revs < 1:
        raise ValueError("synchronous_average: the record covers less than one whole revolution")
    bins = max(1, n // revs)
    phase = np.mod(np.abs(theta[:n] - theta[0]), 2.0 * math.pi)
    index = np.rint(phase * (bins / (2.0 * math.pi))).astype(int) % bins
    counts = np.bincount(index, minlength=bins)
    sums = np.bincount(index, weights=values[:n], minlength=bins)
    return sums[counts > 0] / counts[counts > 0]


@dataclass(frozen=True)
class Runout:
    """RRO and TIR of a measured point over whole revolutions (the signals' unit; pk-pk throughout).

    Attributes
    ----------
    rro_x, rro_y : float
        Pk-pk of the synchronous average of X and of Y.
    rro : float
        ``hypot(rro_x, rro_y)``.
    tir_x, tir_y : float
        Pk-pk of the raw X and Y records over the same revolutions.
    tir : float
        ``hypot(tir_x, tir_y)``.
    revolutions, samples : int
        Whole revolutions and the samples covering them.
    """

    rro_x: float
    rro_y: float
    rro: float
    tir_x: float
    tir_y: float
    tir: float
    revolutions: int
    samples: int


def runout(x, y, theta) -> Runout:
    """RRO and TIR of a point from its X and Y displacement over the whole revolutions of the record.

    Parameters
    ----------
    x, y : array_like (n,)
        Displacement along X and Y.
    theta : array_like (n,)
        Shaft angle [rad] at each sample.

    Returns
    -------
    Runout

    Raises
    ------
    ValueError
        Lengths differ, or the record covers less than one whole revolution.
    """
    xa = np.asarray(x, dtype=float).ravel()
    ya = np.asarray(y, dtype=float).ravel()
    theta = np.asarray(theta, dtype=float).ravel()
    if not xa.size == ya.size == theta.size:
        raise ValueError(f"runout: x, y and theta must have the same length, got {xa.size}, {ya.size}, "
                         f"{theta.size}")
    revs, n = whole_revolutions(theta)
    rro_x = float(np.ptp(synchronous_average(xa, theta)))
    rro_y = float(np.ptp(synchronous_average(ya, theta)))
    tir_x = float(np.ptp(xa[:n]))
    tir_y = float(np.ptp(ya[:n]))
    return Runout(rro_x=rro_x, rro_y=rro_y, rro=math.hypot(rro_x, rro_y), tir_x=tir_x, tir_y=tir_y,
                  tir=math.hypot(tir_x, tir_y), revolutions=revs, samples=n)


def _rows(theta, lengths):
    """Rows of angles as floats and the record lengths as ints, checked against each other."""
    theta = np.asarray(theta, dtype=float)
    lengths = np.asarray(lengths, dtype=np.int64)
    if theta.ndim != 2 or lengths.shape != theta.shape[:1] or np.any((lengths < 0) | (lengths > theta.shape[1])):
        raise ValueError(f"records as rows: theta of shape (m, L) and m lengths from 0 to L, got {theta.shape} and "
                         f"{lengths.shape}")
    return theta, lengths


def whole_revolutions_rows(theta, lengths) -> tuple[np.ndarray, np.ndarray]:
    """``whole_revolutions`` of many records at once: row ``i`` of ``theta`` (m, L) cut to ``lengths[i]`` samples.

    Returns
    -------
    revs, n : ndarray of int (m,)
        As ``whole_revolutions`` gives them row by row.
    """
    theta, lengths = _rows(theta, lengths)
    return _whole_revolutions_rows(theta, lengths)[:2]


def _whole_revolutions_rows(theta, lengths):
    """``whole_revolutions_rows`` and the angle turned from each record's first sample."""
    turned = np.abs(theta - theta[:, :1])
    revs = np.zeros(theta.shape[0], dtype=np.int64)
    n = np.zeros(theta.shape[0], dtype=np.int64)
    rows = np.flatnonzero(lengths >= 2)
    last = turned[rows, lengths[rows] - 1]
    covered = last + (last - turned[rows, lengths[rows] - 2])
    whole = np.floor(covered / (2.0 * math.pi) + REVOLUTION_TOLERANCE)
    for i, r in zip(rows.tolist(), whole.tolist()):
        if r >= 1:
            revs[i] = int(r)
            n[i] = np.searchsorted(turned[i, :lengths[i]], 2.0 * math.pi * (int(r) - REVOLUTION_TOLERANCE),
                                   side="left")
    return revs, n, turned


def runout_rows(x, y, theta, lengths) -> Runout:
    """``runout`` of many records at once: row ``i`` of ``x``, ``y``, ``theta`` (m, L) cut to ``lengths[i]`` samples.

    The synchronous averages of all records are taken by one ``bincount`` over their bins laid end to end, which
    adds each bin's samples in the same order as ``synchronous_average``: the figures equal those of ``runout``
    row by row, bit for bit.

    Returns
    -------
    Runout
        Its fields are arrays over the records.

    Raises
    ------
    ValueError
        A record covers less than one whole revolution.
    """
    theta, lengths = _rows(theta, lengths)
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    revs, n, turned = _whole_revolutions_rows(theta, lengths)
    if np.any(revs < 1):
        raise ValueError(f"runout_rows: records {np.flatnonzero(revs < 1).tolist()} cover less than one whole "
                         f"revolution")
    inside = np.arange(theta.shape[1]) < n[:, None]
    bins = np.maximum(1, n // revs)
    offsets = np.concatenate(([0], np.cumsum(bins)[:-1]))
    # fmod: np.mod of synchronous_average for these non-negative angles, bit for bit, at half the cost
    phase = np.fmod(turned, 2.0 * math.pi)
    index = np.rint(phase * (bins / (2.0 * math.pi))[:, None]).astype(int) % bins[:, None]
    flat = (index + offsets[:, None])[inside]
    counts = np.bincount(flat, minlength=int(bins.sum()))
    filled = counts > 0

    def synchronous_ptp(values):
        sums = np.bincount(flat, weights=values[inside], minlength=counts.size)
        mean = np.divide(sums, counts, out=np.zeros(counts.size), where=filled)
        return (np.maximum.reduceat(np.where(filled, mean, -np.inf), offsets)
                - np.minimum.reduceat(np.where(filled, mean, np.inf), offsets))

    def ptp(values):
        return np.where(inside, values, -np.inf).max(axis=1) - np.where(inside, values, np.inf).min(axis=1)

    rro_x, rro_y = synchronous_ptp(xa), synchronous_ptp(ya)
    tir_x, tir_y = ptp(xa), ptp(ya)
    def rss(a, b):
        return np.array([math.hypot(u, v) for u, v in zip(a.tolist(), b.tolist())])

    return Runout(rro_x=rro_x, rro_y=rro_y, rro=rss(rro_x, rro_y), tir_x=tir_x, tir_y=tir_y, tir=rss(tir_x, tir_y),
                  revolutions=revs, samples=n)


def order_amplitudes_rows(theta, signals, lengths, orders) -> np.ndarray:
    """0-pk amplitudes ``order_fit(theta, signals, orders).amplitudes`` of many records at once.

    Parameters
    ----------
    theta : array_like (m, L)
        Shaft angle [rad] of each record, row ``i`` cut to its first ``lengths[i]`` samples.
    signals : sequence of array_like (m, L)
        The ``k`` signals of the records, sharing the fit.
    lengths : array_like of int (m,)
    orders : iterable of int

    Returns
    -------
    ndarray (m, K, k)
        Per record, order (in ``orders`` order) and signal. The cosines and sines of every record are evaluated as
        one array, the small normal equations record by record with the operations of ``order_fit``: the
        amplitudes equal ``order_fit``'s bit for bit.
    """
    theta, lengths = _rows(theta, lengths)
    orders = tuple(int(k) for k in orders)
    signals = [np.asarray(signal, dtype=float) for signal in signals]
    basis = np.empty((theta.shape[0], 1 + 2 * len(orders), theta.shape[1]))
    basis[:, 0] = 1.0
    for j, k in enumerate(orders):
        basis[:, 1 + 2 * j], basis[:, 2 + 2 * j] = np.cos(k * theta), np.sin(k * theta)
    amplitudes = np.empty((theta.shape[0], len(orders), len(signals)))
    for i, n in enumerate(lengths.tolist()):
        rows = np.ascontiguousarray(basis[i, :, :n])
        x = np.column_stack([signal[i, :n] for signal in signals])
        coefficients = np.linalg.inv(rows @ rows.T) @ (rows @ x)
        amplitudes[i] = np.hypot(coefficients[1::2], coefficients[2::2])
    return amplitudes
