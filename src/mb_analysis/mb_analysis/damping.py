"""Damping identified from a free decay by the logarithmic decrement.

The dissertation's impulse test (sections 2.3 and 3.3) strikes the rotor at rest, records the radial
acceleration and computes ``zeta = delta / (omega_n tau_d)`` from two successive peaks. This module fits the
decrement over every usable peak of both signs instead of two, which is the same estimator with its noise averaged:

* the fit starts after the impulse (the largest sample is the trigger, and the half-cycle holding it is skipped)
  and stops at the first peak under ``noise_factor`` times the in-band noise floor;
* each peak is located to a fraction of a sample by a least-squares parabola over a twelfth of a cycle;
* ``ln|peak|`` is regressed against peak time (slope ``-sigma``), and peak time against half-cycle number
  (slope ``tau_d / 2``), both by least squares whose covariance gives the 1-sigma uncertainties;
* ``delta = sigma tau_d`` and the exact ``zeta = delta / sqrt(4 pi^2 + delta^2)`` (no small-damping
  approximation), ``f_n = f_d / sqrt(1 - zeta^2)``.

Mode isolation. When the spectrum of the decay shows a second mode (the free-sliding rotor's conical and
cylindrical modes beat, 6.7 Hz and 23.8 Hz), a zero-phase Butterworth band-pass is put around the dominant
spectral peak, with edges at the geometric means between it and its neighbours. A damped complex exponential is an
eigenfunction of any linear time-invariant filter, so once the filter's own transient has died the band-passed
decay keeps its exact decay rate and frequency: only the filter's settling time after the impulse and before the
end of the record is discarded (computed from the filter's slowest pole). With one mode only a zero-phase
low-pass well above it removes broadband noise, by the same argument without distortion. A damped-sinusoid fit
would do the same job but is nonlinear and needs a starting guess per mode; the filter keeps the dissertation's
peak-based method and its uncertainty readable.

Heavy damping. Above zeta of about 0.15 a decay has few peaks above the noise (zeta 0.29 leaves three or four),
and the peak regressions lose their precision. Where fewer than ``fit_below_peaks`` peaks (but two at least) are
usable, the decay is fitted in the time domain instead: ``A exp(-sigma t) cos(omega_d t + phi) + c`` over the
band-limited record by nonlinear least squares (``scipy.optimize.least_squares``), started from the spectrum's
peak and the decrement of the peaks there are; zeta and f_n follow from sigma and omega_d exactly, the
uncertainties from the fit's Jacobian. ``DampingResult.method`` says which estimate was used.

Envelope. Viscous damping gives an exponential envelope (ln|peak| linear in time); Coulomb friction, as the pivot's
stick-slip at rest, gives a linear one (|peak| linear in time, falling by 4 F / k per cycle). When a straight line
fits the peaks much better than an exponential does, the status is NOT_EXPONENTIAL: no zeta is presented as if the
decay were linear.

Bad records (gaps, too short, no decay, too few peaks) return a result with a status and zeros/None, never NaN
and never an exception; bad arguments raise ``ValueError`` naming the argument.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from mb_rig_common.numbers import finite_or_none

__all__ = ["DampingStatus", "DampingResult", "log_decrement", "zeta_from_delta"]


class DampingStatus(enum.IntEnum):
    """Outcome of a decay fit; the values are those of ``mb_interfaces/msg/DampingEstimate``."""

    OK = 0
    TOO_SHORT = 1
    NO_DECAY = 2
    GAP = 3
    NOT_ENOUGH_PEAKS = 4
    NOT_EXPONENTIAL = 5


def zeta_from_delta(delta: float) -> float:
    """Damping ratio from the logarithmic decrement per cycle, exactly: ``delta / sqrt(4 pi^2 + delta^2)``."""
    return float(delta / math.sqrt(4.0 * math.pi**2 + delta**2))


@dataclass
class DampingResult:
    """Damping ratio and natural frequency of the dominant mode of a free decay.

    Numbers are ``None`` when the status is not OK (or, for ``k_n_per_m`` and ``c_ns_per_m``, when no mass was
    given). Frequencies in Hz, ``delta`` per cycle, ``span_s`` the time covered by the peaks used.
    """

    status: DampingStatus
    status_text: str
    method: str = "log_decrement"
    zeta: float | None = None
    zeta_uncertainty: float | None = None
    fn_hz: float | None = None
    fn_hz_uncertainty: float | None = None
    fd_hz: float | None = None
    delta: float | None = None
    delta_uncertainty: float | None = None
    peaks_used: int = 0
    span_s: float = 0.0
    fit_start_s: float | None = None
    dominant_hz: float | None = None
    band_hz: tuple[float, float] | None = None
    noise_floor: float | None = None
    mass_kg: float | None = None
    k_n_per_m: float | None = None
    k_uncertainty: float | None = None
    c_ns_per_m: float | None = None
    c_uncertainty: float | None = None
    sample_rate_hz: float = 0.0
    signal: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    analysed_signal: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    peak_times_s: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    peak_values: np.ndarray = field(default_factory=lambda: np.zeros(0), repr=False)
    fit_log_amplitude: tuple[float, float] | None = field(default=None, repr=False)

    @property
    def ok(self) -> bool:
        """True when the fit succeeded."""
        return self.status == DampingStatus.OK

    def to_dict(self) -> dict:
        """JSON-safe summary (no NaN: missing numbers are None)."""
        out = {
            "status": self.status.name,
            "status_code": int(self.status),
            "status_text": self.status_text,
            "method": self.method,
            "peaks_used": int(self.peaks_used),
            "span_s": float(self.span_s),
            "band_hz": None if self.band_hz is None else [float(b) for b in self.band_hz],
        }
        for name in ("zeta", "zeta_uncertainty", "fn_hz", "fn_hz_uncertainty", "fd_hz", "delta",
                     "delta_uncertainty", "fit_start_s", "dominant_hz", "noise_floor", "mass_kg", "k_n_per_m",
                     "k_uncertainty", "c_ns_per_m", "c_uncertainty"):
            out[name] = finite_or_none(getattr(self, name))
        return out

    def plot_decay(self, ax=None):
        """Plot the record, the analysed (filtered) decay, the peaks used and the fitted envelope."""
        ax = axes_or_new(ax)
        t = np.arange(self.signal.size) / self.sample_rate_hz if self.sample_rate_hz else np.zeros(0)
        ax.plot(t, self.signal, color="0.7", lw=0.8, label="record")
        if self.analysed_signal.size:
            ax.plot(t, self.analysed_signal, lw=0.9, label="analysed (dominant mode)")
        if self.peak_times_s.size:
            ax.plot(self.peak_times_s, self.peak_values, "o", ms=3, label="peaks used")
        if self.fit_log_amplitude is not None and self.peak_times_s.size:
            tt = np.linspace(self.peak_times_s[0], self.peak_times_s[-1], 200)
            env = np.exp(self.fit_log_amplitude[0] + self.fit_log_amplitude[1] * tt)
            ax.plot(tt, env, "k--", lw=0.8, label="fitted envelope")
            ax.plot(tt, -env, "k--", lw=0.8)
        ax.set_xlabel("time [s]")
        ax.set_ylabel("signal")
        title = f"zeta = {self.zeta:.4f}, fn = {self.fn_hz:.2f} Hz" if self.ok else self.status_text
        ax.set_title(title)
        ax.legend(loc="upper right", fontsize="small")
        return ax

    def plot_fit(self, ax=None):
        """Plot ln|peak| against time with the fitted line (the log-decrement regression)."""
        ax = axes_or_new(ax)
        if self.peak_times_s.size:
            ax.plot(self.peak_times_s, np.log(np.abs(self.peak_values)), "o", ms=3, label="ln|peak|")
        if self.fit_log_amplitude is not None and self.peak_times_s.size:
            a, b = self.fit_log_amplitude
            ax.plot(self.peak_times_s, a + b * self.peak_times_s, "k--", label="least-squares line")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("ln|peak|")
        ax.legend(fontsize="small")
        return ax


def axes_or_new(ax):
    """The axes given, or new ones on a fresh figure (matplotlib imported here, Agg backend, headless)."""
    if ax is None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        _, ax = plt.subplots()
    return ax


def _failed(status: DampingStatus, text: str, x: np.ndarray, fs: float, mass_kg) -> DampingResult:
    return DampingResult(status=status, status_text=text, signal=x, sample_rate_hz=fs, mass_kg=mass_kg)


def settling_samples(sos: np.ndarray, sample_rate: float, tolerance: float = 1e-2) -> int:
    """Samples for the transient of a filter to fall to ``tolerance`` of its start, from its slowest pole."""
    from scipy import signal as sps
    _, poles, _ = sps.sos2zpk(sos)
    decay_per_sample = float(np.min(-np.log(np.abs(poles))))
    return int(math.ceil(math.log(1.0 / tolerance) / decay_per_sample))


def _spectrum_peaks(y: np.ndarray, fs: float, f_min: float, f_max: float, prominence: float):
    """Zero-padded magnitude spectrum of a decay and its local maxima inside [f_min, f_max].

    No taper: a decay that reaches the noise floor has no truncation leakage, and a taper would weigh the
    late, slowly decaying modes over the early dominant one.
    """
    from scipy import signal as sps
    n_fft = 1 << int(math.ceil(math.log2(max(y.size, 16)) + 3))
    mag = np.abs(np.fft.rfft(y, n_fft))
    freqs = np.fft.rfftfreq(n_fft, 1.0 / fs)
    inside = (freqs >= f_min) & (freqs <= f_max)
    masked = np.where(inside, mag, 0.0)
    # Prominence and a margin over the median (the noise's level) keep the ripple of noise and of the hammer's
    # broadband pulse from counting as modes.
    floor = 4.0 * float(np.median(mag[inside])) if np.any(inside) else 0.0
    idx, _ = sps.find_peaks(masked, prominence=prominence * float(np.max(masked)), height=floor)
    return freqs, mag, idx


def interpolated_peak(y: np.ndarray, i: int, half_width: int) -> tuple[float, float]:
    """Sub-sample offset and value of the extremum near sample i: least-squares parabola over i +/- half_width.

    A window of about a twelfth of a cycle averages the noise over several samples; its small bias against a
    true cosine is the same fraction of every peak of a decay (each half-cycle is a scaled copy of the previous
    one), so it cancels in the decrement and in the peak spacing.
    """
    lo, hi = max(i - half_width, 0), min(i + half_width, y.size - 1)
    if hi - lo < 2:
        return 0.0, float(y[i])
    k = np.arange(lo, hi + 1) - i
    c2, c1, c0 = np.polyfit(k, y[lo:hi + 1], 2)
    if c2 == 0.0 or np.sign(c2) == np.sign(y[i]):
        return 0.0, float(y[i])
    p = min(max(-c1 / (2.0 * c2), -half_width), half_width)
    return float(p), float(c0 + c1 * p + c2 * p * p)


def _weighted_line(x: np.ndarray, y: np.ndarray, w: np.ndarray):
    """Least-squares line y = a + b x with weights w; returns (a, b), covariance scaled by the residuals."""
    design = np.column_stack([np.ones_like(x), x]) * np.sqrt(w)[:, None]
    rhs = y * np.sqrt(w)
    coef, *_ = np.linalg.lstsq(design, rhs, rcond=None)
    dof = max(x.size - 2, 1)
    resid = rhs - design @ coef
    scale = float(resid @ resid) / dof
    cov = np.linalg.inv(design.T @ design) * scale
    return coef, cov


def log_decrement(signal, sample_rate: float, mass_kg: float | None = None, *, trigger_index: int | None = None,
                  isolate: str = "auto", band_hz: tuple[float, float] | None = None, noise_rms: float | None = None,
                  noise_factor: float = 8.0, min_peaks: int = 4, second_mode_ratio: float = 0.1,
                  gaps: int = 0, fit_below_peaks: int = 8) -> DampingResult:
    """Damping ratio and natural frequency of the dominant mode of a free decay (impulse test).

    Parameters
    ----------
    signal : array_like
        The record (acceleration, velocity or displacement: the decrement does not depend on which), equally
        spaced. NaN samples mark a gap (as :class:`mb_analysis.blocks.BlockAssembler` fills them).
    sample_rate : float
        Samples per second [Hz].
    mass_kg : float, optional
        Modal mass; when given, ``k = m wn^2`` and ``c = zeta 2 m wn`` are reported.
    trigger_index : int, optional
        Sample of the impulse; default the largest deviation from the pre-impulse level.
    isolate : {"auto", "bandpass", "none"}
        Mode isolation: "auto" band-passes around the dominant mode only when a second spectral peak higher
        than ``second_mode_ratio`` times the dominant one is present.
    band_hz : (float, float), optional
        Band-pass edges [Hz] forced by the caller (implies band-pass).
    noise_rms : float, optional
        RMS noise of the analysed signal; default estimated from the pre-impulse part, else from the record's end.
    noise_factor : float
        Peaks below ``noise_factor * noise_rms`` end the fit.
    min_peaks : int
        Fewest peaks (of both signs) accepted.
    second_mode_ratio : float
        Spectral peak prominence, relative to the dominant peak, above which another mode counts as present.
    gaps : int
        Gaps already detected in the record by the caller (any gap gives status GAP).
    fit_below_peaks : int
        With fewer usable peaks than this (heavy damping), the damped-sinusoid fit replaces the peak regressions.

    Returns
    -------
    DampingResult
    """
    from scipy import signal as sps  # here, not at import: a node process that never fits starts faster
    fs = float(sample_rate)
    if not math.isfinite(fs) or fs <= 0.0:
        raise ValueError(f"sample_rate must be a finite positive number of Hz, got {sample_rate!r}")
    if mass_kg is not None and (not math.isfinite(float(mass_kg)) or float(mass_kg) <= 0.0):
        raise ValueError(f"mass_kg must be a positive mass in kg or None, got {mass_kg!r}")
    if isolate not in ("auto", "bandpass", "none"):
        raise ValueError(f"isolate must be 'auto', 'bandpass' or 'none', got {isolate!r}")
    if noise_factor <= 0.0:
        raise ValueError(f"noise_factor must be > 0, got {noise_factor!r}")
    if min_peaks < 3:
        raise ValueError(f"min_peaks must be at least 3, got {min_peaks!r}")
    mass = None if mass_kg is None else float(mass_kg)
    x = np.asarray(signal, dtype=float).ravel()

    if gaps > 0 or not np.all(np.isfinite(x)):
        n_bad = int(np.count_nonzero(~np.isfinite(x)))
        return _failed(DampingStatus.GAP, f"record has a gap ({gaps} gaps reported, {n_bad} missing samples)",
                       x, fs, mass)
    if x.size < 32:
        return _failed(DampingStatus.TOO_SHORT, f"record has {x.size} samples, fewer than 32", x, fs, mass)

    level = float(np.median(x))
    trigger = int(np.argmax(np.abs(x - level))) if trigger_index is None else int(trigger_index)
    if not 0 <= trigger < x.size:
        raise ValueError(f"trigger_index must be inside the record (0..{x.size - 1}), got {trigger_index!r}")
    peak_dev = abs(x[trigger] - level)
    # The pre-impulse part (before the response first reaches 5 % of its peak) gives offset and noise.
    above = np.nonzero(np.abs(x[: trigger + 1] - level) > 0.05 * peak_dev)[0]
    onset = int(above[0]) if above.size else trigger
    pre = x[: max(onset - 2, 0)]
    has_pre = pre.size >= 32
    post_len = x.size - trigger
    if post_len < 32:
        return _failed(DampingStatus.TOO_SHORT, f"only {post_len} samples after the impulse", x, fs, mass)
    offset = float(np.median(pre)) if has_pre else float(np.mean(x[x.size - max(post_len // 4, 8):]))
    y = x - offset

    # The spectrum starts at the first sign change after the trigger, leaving the hammer's pulse out, and ends
    # a quarter of the decay's length after the response last stands out of the raw noise.
    flips = np.nonzero(np.signbit(y[trigger + 1:]) != np.signbit(y[trigger]))[0]
    free = trigger + 1 + int(flips[0]) if flips.size else trigger
    raw_noise = float(np.std(pre)) if has_pre else float(np.sqrt(np.mean(y[x.size - max(post_len // 5, 16):] ** 2)))
    loud = np.nonzero(np.abs(y[free:]) > noise_factor * raw_noise)[0]
    end = min(x.size, free + int(1.25 * (loud[-1] + 1))) if loud.size else x.size
    post_duration = post_len / fs
    freqs, mag, idx = _spectrum_peaks(y[free:end], fs, 2.0 / post_duration, 0.45 * fs, second_mode_ratio)
    if idx.size == 0:
        return _failed(DampingStatus.NO_DECAY, "no mode stands out of the noise in the spectrum of the "
                       f"{post_duration:.3g} s after the impulse (above {2.0 / post_duration:.3g} Hz)", x, fs, mass)
    i_dom = int(idx[np.argmax(mag[idx])])
    f_dom = float(freqs[i_dom])
    others = [float(freqs[i]) for i in idx if max(freqs[i] / f_dom, f_dom / freqs[i]) > 1.3]

    # Band-pass around the dominant mode when another one beats with it, otherwise a low-pass for noise.
    nyq = 0.5 * fs
    if band_hz is not None:
        lo, hi = float(band_hz[0]), float(band_hz[1])
        if not 0.0 < lo < hi < nyq:
            raise ValueError(f"band_hz must satisfy 0 < low < high < {nyq:g} Hz, got {band_hz!r}")
        use_band = True
    else:
        use_band = isolate == "bandpass" or (isolate == "auto" and bool(others))
        below = [f for f in others if f < f_dom]
        above_f = [f for f in others if f > f_dom]
        lo = math.sqrt(f_dom * max(below)) if below else 0.5 * f_dom
        hi = math.sqrt(f_dom * min(above_f)) if above_f else 2.0 * f_dom
        hi = min(hi, 0.9 * nyq)
    if use_band:
        sos = sps.butter(4, [lo, hi], btype="bandpass", fs=fs, output="sos")
        band = (lo, hi)
        bandwidth = hi - lo
    else:
        bandwidth = min(5.0 * f_dom, 0.8 * nyq)
        sos = sps.butter(4, bandwidth, btype="lowpass", fs=fs, output="sos")
        band = None
    ya = sps.sosfiltfilt(sos, y)
    settle = settling_samples(sos, fs)

    if noise_rms is not None:
        noise = float(noise_rms)
    elif has_pre and pre.size - settle >= 32:
        noise = float(np.std(ya[: pre.size - settle]))
    else:
        tail = ya[x.size - max(post_len // 5, 16):]
        noise = float(np.sqrt(np.mean(tail**2)))
    threshold = noise_factor * max(noise, np.finfo(float).tiny)

    half_period = fs / (2.0 * f_dom)
    start = trigger + settle
    stop = x.size - settle
    if stop - start < 3 * half_period:
        return _failed(DampingStatus.TOO_SHORT, f"fewer than 1.5 cycles of {f_dom:.3g} Hz remain after the impulse"
                       f" and the filter settling ({settle / fs:.3g} s)", x, fs, mass)
    seg = ya[start:stop]
    if np.max(np.abs(seg)) < threshold:
        return _failed(DampingStatus.NO_DECAY, f"no response above the noise floor ({threshold:.3g}) after the "
                       "impulse", x, fs, mass)

    # Half-cycles between zero crossings; the first (partial) one is skipped, spurious short ones ignored.
    crossings = np.nonzero(np.signbit(seg[1:]) != np.signbit(seg[:-1]))[0] + 1
    half_width = max(1, int(round(fs / (12.0 * f_dom))))
    times, values = [], []
    for a, b in zip(crossings[:-1], crossings[1:]):
        if b - a < 0.3 * half_period:
            continue
        i = a + int(np.argmax(np.abs(seg[a:b])))
        p, value = interpolated_peak(seg, i, half_width)
        if abs(value) < threshold:
            break
        times.append((start + i + p) / fs)
        values.append(value)
    times = np.asarray(times)
    values = np.asarray(values)
    base = dict(signal=x, analysed_signal=ya, sample_rate_hz=fs, mass_kg=mass, peak_times_s=times,
                peak_values=values, dominant_hz=f_dom, band_hz=band, noise_floor=threshold,
                peaks_used=int(times.size), span_s=float(times[-1] - times[0]) if times.size else 0.0)
    linear = _linear_envelope(times, values, noise)
    if linear is not None:
        return DampingResult(status=DampingStatus.NOT_EXPONENTIAL,
                             status_text=f"the peaks fall on a straight line ({linear:.3g} per second of the first "
                                         "peak), not an exponential: Coulomb friction (stick-slip), no linear zeta",
                             **base)
    if 2 <= times.size < fit_below_peaks:  # a decay seen over at least one half-cycle above the noise
        # the filtered noise is correlated over nyq / bandwidth samples: that many fewer independent ones
        fitted = _fit_damped_sinusoid(seg, fs, start, f_dom, times, values, threshold, noise, nyq / bandwidth)
        if fitted is not None:
            return _from_rates(fitted, base, mass, f"ok: damped-sinusoid fit ({times.size} peaks above the noise)")
    if times.size < min_peaks:
        return DampingResult(status=DampingStatus.NOT_ENOUGH_PEAKS,
                             status_text=f"{times.size} peaks above the noise floor ({threshold:.3g}), "
                                         f"fewer than {min_peaks}", **base)

    # Both the error of ln|p| and that of the peak time go as noise / |p|: weight by the squared inverse.
    weights = 1.0 / ((noise / np.abs(values)) ** 2 + 1e-6)
    # Peak time against half-cycle number: slope tau_d / 2.
    half_cycles = np.round((times - times[0]) * 2.0 * f_dom)
    (t0, half_td), cov_t = _weighted_line(half_cycles, times, weights)
    # ln|peak| against time: slope -sigma.
    log_amp = np.log(np.abs(values))
    (a0, slope), cov_a = _weighted_line(times, log_amp, weights)
    sigma = -float(slope)
    sigma_unc = math.sqrt(max(cov_a[1, 1], 0.0))
    if not sigma > 2.0 * sigma_unc or half_td <= 0.0:
        return DampingResult(status=DampingStatus.NO_DECAY,
                             status_text=f"amplitude does not decay: decay rate {sigma:.3g} +/- {sigma_unc:.2g} 1/s",
                             fit_log_amplitude=(float(a0), float(slope)), **base)

    fd = 1.0 / (2.0 * half_td)
    fd_unc = fd * math.sqrt(max(cov_t[1, 1], 0.0)) / half_td
    return _from_rates(_Rates(sigma, sigma_unc, fd, fd_unc, float(times[0]), (float(a0), float(slope))), base,
                       mass, "ok")


@dataclass
class _Rates:
    """A decay's rate sigma [1/s] and damped frequency [Hz] with their 1-sigma uncertainties."""

    sigma: float
    sigma_unc: float
    fd: float
    fd_unc: float
    start_s: float
    log_amplitude: tuple[float, float]
    method: str = "log_decrement"


def _from_rates(rates: _Rates, base: dict, mass, text: str) -> DampingResult:
    """The result of a decay rate and a damped frequency: delta, the exact zeta, f_n, k and c."""
    sigma, sigma_unc, fd, fd_unc = rates.sigma, rates.sigma_unc, rates.fd, rates.fd_unc
    delta = sigma / fd
    delta_unc = math.hypot(sigma_unc / fd, sigma * fd_unc / fd**2)
    zeta = zeta_from_delta(delta)
    zeta_unc = 4.0 * math.pi**2 / (4.0 * math.pi**2 + delta**2) ** 1.5 * delta_unc
    root = math.sqrt(1.0 - zeta**2)
    fn = fd / root
    fn_unc = math.hypot(fd_unc / root, fd * zeta / root**3 * zeta_unc)
    result = DampingResult(status=DampingStatus.OK, status_text=text, method=rates.method, zeta=zeta,
                           zeta_uncertainty=zeta_unc, fn_hz=fn, fn_hz_uncertainty=fn_unc, fd_hz=fd, delta=delta,
                           delta_uncertainty=delta_unc, fit_start_s=rates.start_s,
                           fit_log_amplitude=rates.log_amplitude, **base)
    if mass is not None:
        wn = 2.0 * math.pi * fn
        result.k_n_per_m = mass * wn**2
        result.k_uncertainty = result.k_n_per_m * 2.0 * fn_unc / fn
        result.c_ns_per_m = 2.0 * mass * wn * zeta
        result.c_uncertainty = result.c_ns_per_m * math.hypot(zeta_unc / zeta, fn_unc / fn)
    return result


def _fit_damped_sinusoid(seg: np.ndarray, fs: float, start: int, f_dom: float, times: np.ndarray,
                         values: np.ndarray, threshold: float, noise: float, correlated: float) -> _Rates | None:
    """Fit ``A exp(-sigma t) cos(omega_d t + phi) + c`` to a band-limited decay by nonlinear least squares.

    ``seg`` starts at sample ``start`` of the record; ``correlated`` is the number of samples over which the
    filtered noise is correlated, which widens the covariance by that factor. None when the fit does not
    converge to a decay.
    """
    from scipy import optimize
    loud = np.nonzero(np.abs(seg) > threshold)[0]
    if loud.size == 0:
        return None
    n = min(seg.size, int(loud[-1]) + 1 + int(round(fs / f_dom)))  # one more cycle past the last loud sample
    t = np.arange(n) / fs
    y = seg[:n]
    wd0 = 2.0 * math.pi * f_dom
    if times.size >= 2:
        sigma0 = max(math.log(abs(values[0] / values[1])) / (times[1] - times[0]), 1e-3 * wd0)
        t_peak = times[0] - start / fs
        amp0 = abs(values[0]) * math.exp(sigma0 * t_peak)
        phi0 = -wd0 * t_peak + (0.0 if values[0] > 0 else math.pi)
    else:
        sigma0, amp0 = 0.3 * wd0, float(np.max(np.abs(y)))
        phi0 = 0.0 if y[int(np.argmax(np.abs(y)))] > 0 else math.pi

    def residual(p):
        amp, sigma, wd, phi, c = p
        return amp * np.exp(-sigma * t) * np.cos(wd * t + phi) + c - y
    try:
        fit = optimize.least_squares(residual, [amp0, sigma0, wd0, phi0, 0.0], x_scale="jac",
                                     bounds=([0.0, 0.0, 0.3 * wd0, -np.inf, -np.inf],
                                             [np.inf, 10.0 * wd0, 3.0 * wd0, np.inf, np.inf]))
    except (ValueError, np.linalg.LinAlgError):
        return None
    amp, sigma, wd, phi, _ = fit.x
    if not (fit.success and amp > 0.0 and sigma > 0.0):
        return None
    dof = max(n - 5, 1)
    scale = max(float(fit.fun @ fit.fun) / dof, (noise * noise))
    try:
        cov = np.linalg.inv(fit.jac.T @ fit.jac) * scale * max(correlated, 1.0)
    except np.linalg.LinAlgError:
        return None
    sigma_unc, wd_unc = math.sqrt(max(cov[1, 1], 0.0)), math.sqrt(max(cov[2, 2], 0.0))
    if not sigma > 2.0 * sigma_unc:
        return None
    t0 = start / fs
    return _Rates(float(sigma), sigma_unc, float(wd / (2.0 * math.pi)), wd_unc / (2.0 * math.pi), t0,
                  (float(math.log(amp) + sigma * t0), float(-sigma)), method="damped_sinusoid_fit")


def _linear_envelope(times: np.ndarray, values: np.ndarray, noise: float) -> float | None:
    """The slope of |peak| against time relative to the first peak [1/s] when the envelope is a straight line.

    That is when a straight line fits the peaks much better than an exponential does and the exponential misses
    them by more than the noise; else None.
    """
    if times.size < 5:
        return None
    amplitude = np.abs(values)
    b, a = np.polyfit(times, np.log(amplitude), 1)
    exp_rss = float(np.sum((amplitude - np.exp(a + b * times)) ** 2))
    slope, intercept = np.polyfit(times, amplitude, 1)
    lin_rss = float(np.sum((amplitude - (intercept + slope * times)) ** 2))
    significant = exp_rss > 9.0 * times.size * noise * noise
    if slope < 0.0 and significant and lin_rss < 0.2 * exp_rss:
        return float(-slope / amplitude[0])
    return None

