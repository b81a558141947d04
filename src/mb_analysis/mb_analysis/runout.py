"""Radial runout (RRO) over whole revolutions and its order spectrum.

The order model is ``x(t) = c + sum_k A_k cos(k theta(t) + phi_k)`` with ``theta`` the shaft angle, ``A_k`` 0-pk
and ``phi_k`` in degrees, fitted against the measured angle (tachometer or the simulation's spin angle) over the
samples of a whole number of revolutions; the residual gives each amplitude's uncertainty, from which an order is
declared significant (2X and 3X are reported when present and not invented when absent).

RRO follows the dissertation (section 2.4) and MODEL.md: ``RRO_x`` and ``RRO_y`` peak-to-peak over the whole
revolutions of the repeatable part (the synchronous average) and ``RRO = sqrt(RRO_x^2 + RRO_y^2)``; the
peak-to-peak of the raw record is kept as ``tir_x_pkpk``/``tir_y_pkpk`` (total indicated runout). The
whole-revolutions rule, the order fit, the synchronous average and RRO / TIR are those of
``mb_rig_common.quantities``, which the simulator's summary (``./rig simulate``) uses too.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from mb_analysis.damping import axes_or_new, finite_or_none
from mb_rig_common.quantities import order_fit, runout, whole_revolutions

__all__ = ["RunoutStatus", "OrderSpectrum", "RunoutResult", "order_spectrum", "runout_figures"]

DEFAULT_ORDERS = (1, 2, 3, 4, 5, 6)


class RunoutStatus(enum.IntEnum):
    """Outcome of a runout analysis; the values are those of ``mb_interfaces/msg/RunoutHarmonics``."""

    OK = 0
    TOO_SHORT = 1
    GAP = 2
    NO_SPEED = 3


@dataclass
class OrderSpectrum:
    """Order amplitudes (0-pk, the signal's unit) and phases [deg] of one signal, keyed by order k.

    ``amplitudes[k]`` and ``phases_deg[k]`` follow ``x = mean + sum_k A_k cos(k theta + phi_k)``;
    ``amplitude_uncertainty[k]`` is the 1-sigma of ``A_k`` from the fit residual, ``noise_floor`` the amplitude
    above which an order counts as ``significant``.
    """

    status: RunoutStatus
    status_text: str
    orders: tuple[int, ...] = ()
    amplitudes: dict[int, float] = field(default_factory=dict)
    phases_deg: dict[int, float] = field(default_factory=dict)
    amplitude_uncertainty: dict[int, float] = field(default_factory=dict)
    cos_coefficients: dict[int, float] = field(default_factory=dict, repr=False)
    sin_coefficients: dict[int, float] = field(default_factory=dict, repr=False)
    significant: tuple[int, ...] = ()
    noise_floor: float = 0.0
    mean: float = 0.0
    residual_rms: float = 0.0
    speed_hz: float = 0.0
    revolutions: int = 0
    samples_used: int = 0

    @property
    def ok(self) -> bool:
        """True when the fit succeeded."""
        return self.status == RunoutStatus.OK

    def to_dict(self, scale: float = 1.0) -> dict:
        """JSON-safe summary; amplitudes multiplied by ``scale`` (e.g. 1e6 for um), keyed "1X", "2X", ..."""
        return {
            "status": self.status.name,
            "status_text": self.status_text,
            "orders": list(self.orders),
            "amplitudes_0pk": {f"{k}X": finite_or_none(a * scale) for k, a in self.amplitudes.items()},
            "phases_deg": {f"{k}X": finite_or_none(p) for k, p in self.phases_deg.items()},
            "amplitude_uncertainty": {f"{k}X": finite_or_none(u * scale)
                                      for k, u in self.amplitude_uncertainty.items()},
            "significant": [f"{k}X" for k in self.significant],
            "noise_floor_0pk": finite_or_none(self.noise_floor * scale),
            "speed_hz": finite_or_none(self.speed_hz),
            "revolutions": int(self.revolutions),
        }

    def plot_spectrum(self, ax=None, scale: float = 1.0, unit: str = ""):
        """Bar chart of the order amplitudes with the significance floor."""
        ax = axes_or_new(ax)
        ks = list(self.orders)
        amps = [self.amplitudes.get(k, 0.0) * scale for k in ks]
        colors = ["C0" if k in self.significant else "0.7" for k in ks]
        ax.bar(ks, amps, color=colors)
        ax.axhline(self.noise_floor * scale, color="k", ls="--", lw=0.8, label="significance floor")
        ax.set_xticks(ks, [f"{k}X" for k in ks])
        ax.set_xlabel("order")
        ax.set_ylabel(f"amplitude 0-pk {unit}".strip())
        ax.legend(fontsize="small")
        return ax


def shaft_angle_of(n_samples: int, sample_rate: float, speed_hz=None, shaft_angle=None) -> np.ndarray | None:
    """Unwrapped shaft angle [rad] per sample: the measured one when given, else ``2 pi speed_hz t``.

    Returns None when neither gives a positive rotation.
    """
    if shaft_angle is not None:
        theta = np.unwrap(np.asarray(shaft_angle, dtype=float).ravel())
        if theta.size != n_samples:
            raise ValueError(f"shaft_angle must have one value per sample ({n_samples}), got {theta.size}")
        if theta.size and theta[-1] < theta[0]:
            theta = -theta  # the order model does not depend on the sense of rotation
        return theta
    if speed_hz is None:
        return None
    speed = float(speed_hz)
    if not math.isfinite(speed) or speed <= 0.0:
        return None
    return 2.0 * math.pi * speed * np.arange(n_samples) / float(sample_rate)


def _fit_orders(signals, theta: np.ndarray, orders, sample_rate: float, significance: float,
                min_amplitude: float) -> list[OrderSpectrum]:
    """The order spectrum of each of ``signals`` (equal lengths) against ``theta``, from one fit sharing its basis."""
    fit = order_fit(theta, np.column_stack(signals), orders)
    amplitude, phase, sigma = fit.amplitudes, fit.phases_deg, fit.amplitude_sigma
    duration = (theta.size - 1) / sample_rate  # the angle advances over n - 1 sample intervals
    speed = float((theta[-1] - theta[0]) / (2.0 * math.pi * duration)) if duration else 0.0
    spectra = []
    for c in range(len(signals)):
        amplitudes = {k: float(amplitude[j, c]) for j, k in enumerate(orders)}
        unc = {k: float(sigma[j, c]) for j, k in enumerate(orders)}
        # An order of pure noise has a Rayleigh amplitude: P(A > s sigma) = exp(-s^2 / 2), 4e-6 for s = 5.
        floor = max(significance * max(unc.values()), min_amplitude)
        spectra.append(OrderSpectrum(
            status=RunoutStatus.OK, status_text="ok", orders=tuple(orders), amplitudes=amplitudes,
            phases_deg={k: float(phase[j, c]) for j, k in enumerate(orders)}, amplitude_uncertainty=unc,
            cos_coefficients={k: float(fit.cos[j, c]) for j, k in enumerate(orders)},
            sin_coefficients={k: float(fit.sin[j, c]) for j, k in enumerate(orders)},
            significant=tuple(k for k in orders if amplitudes[k] > floor), noise_floor=floor,
            mean=float(fit.mean[c]), residual_rms=float(fit.residual_rms[c]), speed_hz=speed,
            samples_used=int(theta.size)))
    return spectra


def _check_orders(orders) -> tuple[int, ...]:
    orders = tuple(int(k) for k in orders)
    if not orders or any(k < 1 for k in orders) or len(set(orders)) != len(orders):
        raise ValueError(f"orders must be distinct integers >= 1, got {orders!r}")
    return orders


def _check_rate(sample_rate) -> float:
    fs = float(sample_rate)
    if not math.isfinite(fs) or fs <= 0.0:
        raise ValueError(f"sample_rate must be a finite positive number of Hz, got {sample_rate!r}")
    return fs


def _record_status(arrays, theta, fs, orders, gaps):
    """Status of a record before fitting, and the whole-revolution sample count."""
    if gaps > 0 or any(not np.all(np.isfinite(a)) for a in arrays):
        return RunoutStatus.GAP, f"record has a gap ({gaps} gaps reported or missing samples)", 0, 0
    if theta is None or theta.size < 2 or theta[-1] <= theta[0]:
        return RunoutStatus.NO_SPEED, "no shaft angle and no positive speed_hz: the shaft does not turn", 0, 0
    if not np.all(np.diff(theta) > 0.0):
        return RunoutStatus.NO_SPEED, "the shaft angle does not increase at every sample", 0, 0
    revs, n = whole_revolutions(theta)
    # Each order needs a few samples per period of its highest order (Nyquist and a margin).
    if revs < 1 or n < 4 * max(orders) + 3:
        return RunoutStatus.TOO_SHORT, (f"{(theta[-1] - theta[0]) / (2 * math.pi):.3g} revolutions "
                                        f"({theta.size} samples): fewer than one whole revolution "
                                        "resolving the orders asked"), revs, n
    return RunoutStatus.OK, "ok", revs, n


def order_spectrum(signal, sample_rate: float, speed_hz: float | None = None, shaft_angle=None,
                   orders=DEFAULT_ORDERS, *, significance: float = 5.0, min_amplitude: float = 0.0,
                   gaps: int = 0) -> OrderSpectrum:
    """Order amplitudes (0-pk) and phases of a signal over its whole revolutions.

    Parameters
    ----------
    signal : array_like
        Equally spaced samples (NaN marks a gap).
    sample_rate : float
        Samples per second [Hz].
    speed_hz : float, optional
        Constant spin speed [Hz], used when no shaft angle is given (phases then refer to the first sample).
    shaft_angle : array_like, optional
        Measured shaft angle [rad] at each sample (wrapped or not); preferred over ``speed_hz``.
    orders : iterable of int
        Orders k fitted together (1 = once per revolution).
    significance : float
        An order is significant when its amplitude exceeds ``significance`` times its 1-sigma uncertainty.
    min_amplitude : float
        Smallest amplitude ever called significant (e.g. the sensor's resolution), the signal's unit.
    gaps : int
        Gaps already detected by the caller (any gives status GAP).

    Returns
    -------
    OrderSpectrum
    """
    fs = _check_rate(sample_rate)
    orders = _check_orders(orders)
    x = np.asarray(signal, dtype=float).ravel()
    theta = shaft_angle_of(x.size, fs, speed_hz, shaft_angle)
    status, text, revs, n = _record_status([x], theta, fs, orders, gaps)
    if status != RunoutStatus.OK:
        return OrderSpectrum(status=status, status_text=text, orders=orders, revolutions=revs)
    result = _fit_orders([x[:n]], theta[:n], orders, fs, significance, min_amplitude)[0]
    result.revolutions = revs
    return result


@dataclass
class RunoutResult:
    """RRO (pk-pk) of a measured point along X and Y over whole revolutions, with the order spectra.

    ``rro_*_pkpk`` are pk-pk of the synchronous average, ``tir_*_pkpk`` of the raw record, each with the
    root-sum-square of X and Y (``mb_rig_common.quantities.runout``). Lengths are in the signals' unit (metres in
    the rig). ``radial_amplitudes[k]`` is the 0-pk radial displacement of order k: the semi-major axis of that
    order's orbit, i.e. the orbit radius for a circular one.
    """

    status: RunoutStatus
    status_text: str
    rro_x_pkpk: float = 0.0
    rro_y_pkpk: float = 0.0
    rro_pkpk: float = 0.0
    tir_x_pkpk: float = 0.0
    tir_y_pkpk: float = 0.0
    tir_pkpk: float = 0.0
    speed_hz: float = 0.0
    revolutions: int = 0
    x_spectrum: OrderSpectrum | None = None
    y_spectrum: OrderSpectrum | None = None
    radial_amplitudes: dict[int, float] = field(default_factory=dict)
    forward_amplitudes: dict[int, float] = field(default_factory=dict)
    backward_amplitudes: dict[int, float] = field(default_factory=dict)
    significant: tuple[int, ...] = ()
    sample_rate_hz: float = 0.0
    x: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    y: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)

    @property
    def ok(self) -> bool:
        """True when the analysis succeeded."""
        return self.status == RunoutStatus.OK

    def to_dict(self) -> dict:
        """JSON-safe summary in um (``rro_*_um`` pk-pk, ``harmonics_um`` 0-pk radial), None where unknown."""
        um = 1e6
        ok = self.ok

        def per_order(values):
            return {f"{k}X": finite_or_none(v * um) for k, v in values.items()}

        return {
            "status": self.status.name,
            "status_text": self.status_text,
            "rro_um": finite_or_none(self.rro_pkpk * um) if ok else None,
            "rro_x_um": finite_or_none(self.rro_x_pkpk * um) if ok else None,
            "rro_y_um": finite_or_none(self.rro_y_pkpk * um) if ok else None,
            "tir_um": finite_or_none(self.tir_pkpk * um) if ok else None,
            "tir_x_um": finite_or_none(self.tir_x_pkpk * um) if ok else None,
            "tir_y_um": finite_or_none(self.tir_y_pkpk * um) if ok else None,
            "harmonics_um": per_order(self.radial_amplitudes),
            "harmonics_x_um": per_order(self.x_spectrum.amplitudes) if self.x_spectrum else {},
            "harmonics_y_um": per_order(self.y_spectrum.amplitudes) if self.y_spectrum else {},
            "phases_x_deg": self.x_spectrum.to_dict()["phases_deg"] if self.x_spectrum else {},
            "phases_y_deg": self.y_spectrum.to_dict()["phases_deg"] if self.y_spectrum else {},
            "forward_um": per_order(self.forward_amplitudes),
            "backward_um": per_order(self.backward_amplitudes),
            "significant": [f"{k}X" for k in self.significant],
            "speed_hz": finite_or_none(self.speed_hz) if ok else None,
            "revolutions": int(self.revolutions),
        }

    def _time(self):
        return np.arange(self.x.size) / self.sample_rate_hz if self.sample_rate_hz else np.zeros(0)

    def plot_time(self, ax=None):
        """X and Y displacement [um] against time over the whole revolutions analysed."""
        ax = axes_or_new(ax)
        t = self._time()
        ax.plot(t, self.x * 1e6, lw=0.8, label=f"X (RRO_x {self.rro_x_pkpk * 1e6:.1f} um pk-pk)")
        ax.plot(t, self.y * 1e6, lw=0.8, label=f"Y (RRO_y {self.rro_y_pkpk * 1e6:.1f} um pk-pk)")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("displacement [um]")
        ax.set_title(f"RRO {self.rro_pkpk * 1e6:.1f} um pk-pk (root-sum-square)")
        ax.legend(fontsize="small")
        return ax

    def plot_orbit(self, ax=None):
        """Orbit Y against X [um]."""
        ax = axes_or_new(ax)
        ax.plot(self.x * 1e6, self.y * 1e6, lw=0.6)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("X [um]")
        ax.set_ylabel("Y [um]")
        return ax

    def plot_spectrum(self, ax=None):
        """Amplitude spectrum [um 0-pk] of the radial displacement against order, the fitted orders marked."""
        ax = axes_or_new(ax)
        n = self.x.size
        if n and self.speed_hz > 0:
            z = (self.x - self.x.mean()) + 1j * (self.y - self.y.mean())
            spec = np.fft.fft(z) / n
            freqs = np.fft.fftfreq(n, 1.0 / self.sample_rate_hz)
            pos = freqs >= 0
            amp = np.abs(spec[pos]) + np.abs(spec[::-1][pos])  # forward + backward: 0-pk radial
            ax.plot(freqs[pos] / self.speed_hz, amp * 1e6, lw=0.8, label="spectrum")
        ks = sorted(self.radial_amplitudes)
        ax.plot(ks, [self.radial_amplitudes[k] * 1e6 for k in ks], "o", label="order fit")
        for k in self.significant:
            ax.axvline(k, color="0.8", lw=0.6, zorder=0)
        ax.set_xlim(0, max(ks, default=6) + 1)
        ax.set_xlabel("order [-] (1X = spin speed)")
        ax.set_ylabel("radial amplitude 0-pk [um]")
        ax.legend(fontsize="small")
        return ax


def runout_figures(x, y, sample_rate: float, speed_hz: float | None = None, shaft_angle=None,
                   orders=DEFAULT_ORDERS, *, significance: float = 5.0, min_amplitude: float = 0.0,
                   gaps: int = 0) -> RunoutResult:
    """RRO figures of a measured point from its X and Y displacement over whole revolutions.

    Parameters are those of :func:`order_spectrum`, with ``x`` and ``y`` the two displacements [m].

    Returns
    -------
    RunoutResult
        ``rro_x_pkpk``, ``rro_y_pkpk`` peak-to-peak and ``rro_pkpk`` their root-sum-square; per order the 0-pk
        radial amplitude (semi-major axis of the order's orbit) and its forward and backward circular parts.
    """
    fs = _check_rate(sample_rate)
    orders = _check_orders(orders)
    xa = np.asarray(x, dtype=float).ravel()
    ya = np.asarray(y, dtype=float).ravel()
    if xa.size != ya.size:
        raise ValueError(f"x and y must have the same length, got {xa.size} and {ya.size}")
    theta = shaft_angle_of(xa.size, fs, speed_hz, shaft_angle)
    status, text, revs, n = _record_status([xa, ya], theta, fs, orders, gaps)
    if status != RunoutStatus.OK:
        return RunoutResult(status=status, status_text=text, revolutions=revs, sample_rate_hz=fs)
    xs, ys = _fit_orders([xa[:n], ya[:n]], theta[:n], orders, fs, significance, min_amplitude)
    xs.revolutions = ys.revolutions = revs
    radial, forward, backward = {}, {}, {}
    for k in orders:
        # z = x + j y of order k = F e^{j k theta} + B e^{-j k theta}; the orbit's semi-major axis is |F| + |B|.
        zc = complex(xs.cos_coefficients[k], ys.cos_coefficients[k])
        zs = complex(xs.sin_coefficients[k], ys.sin_coefficients[k])
        forward[k] = abs(zc - 1j * zs) / 2.0
        backward[k] = abs(zc + 1j * zs) / 2.0
        radial[k] = forward[k] + backward[k]
    significant = tuple(k for k in orders if k in xs.significant or k in ys.significant)
    figures = runout(xa[:n], ya[:n], theta[:n])
    return RunoutResult(status=RunoutStatus.OK, status_text="ok", rro_x_pkpk=figures.rro_x, rro_y_pkpk=figures.rro_y,
                        rro_pkpk=figures.rro, tir_x_pkpk=figures.tir_x, tir_y_pkpk=figures.tir_y,
                        tir_pkpk=figures.tir, speed_hz=xs.speed_hz, revolutions=revs,
                        x_spectrum=xs, y_spectrum=ys, radial_amplitudes=radial, forward_amplitudes=forward,
                        backward_amplitudes=backward, significant=significant, sample_rate_hz=fs,
                        x=xa[:n], y=ya[:n])
