"""Runout quantities of a turning shaft, one definition each, for the simulator and the analyses alike.

whole_revolutions     the whole-revolutions rule: how many, and which samples cover exactly them
order_fit             least-squares fit of the orders ``k`` (cos / sin of ``k theta``) against the shaft angle
synchronous_average   the record averaged over its revolutions, in bins of shaft angle
runout                RRO per axis (pk-pk of the synchronous average), RRO (root-sum-square of X and Y) and TIR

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

__all__ = ["REVOLUTION_TOLERANCE", "OrderFit", "Runout", "order_fit", "runout", "synchronous_average",
           "whole_revolutions"]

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
