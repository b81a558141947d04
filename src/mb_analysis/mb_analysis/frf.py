"""Hammer-test frequency response (H1 estimator) and the half-power-bandwidth damping estimate.

``H1 = Gxy / Gxx`` with ``Gxx`` the force auto-spectrum and ``Gxy`` the force-response cross-spectrum, averaged
over hits; H1 is unbiased by noise on the response. Each hit is one record transformed whole with a rectangular
window (a hammer test's response has decayed by the record's end, so there is no truncation leakage; the record is
zero-padded to interpolate the spectrum). The coherence ``|Gxy|^2 / (Gxx Gyy)`` is 1 by construction for a single
hit: it means something only with several.

The half-power estimate is taken on the mobility (velocity / force), whatever the response measured: for a
single-degree-of-freedom system ``|Y|^2 = 1 / (c^2 + (m w - k / w)^2)`` peaks exactly at ``w_n`` and its
half-power points satisfy ``w2 - w1 = 2 zeta w_n`` and ``w1 w2 = w_n^2`` exactly, at any damping. On the
receptance or the accelerance the peak moves by a factor ``sqrt(1 - 2 zeta^2)`` and the bandwidth formula is only
first order in zeta. Accelerance (accelerometer, the dissertation's test) is divided by ``j w``, receptance
(displacement, the laser) multiplied by it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from mb_analysis.damping import axes_or_new

__all__ = ["FRFResult", "HalfPower", "h1_estimate", "half_power_damping"]

RESPONSE_KINDS = ("acceleration", "velocity", "displacement")
FRF_NAMES = {"acceleration": "accelerance", "velocity": "mobility", "displacement": "receptance"}


@dataclass
class FRFResult:
    """H1 frequency response of one response channel to the hammer force.

    ``h1`` is complex, in the response unit per newton (accelerance m/s^2/N, mobility m/s/N or receptance m/N as
    ``response_kind`` says), at ``frequencies_hz``; ``coherence`` in [0, 1].
    """

    frequencies_hz: np.ndarray = field(repr=False)
    h1: np.ndarray = field(repr=False)
    coherence: np.ndarray = field(repr=False)
    force_autospectrum: np.ndarray = field(repr=False)
    response_kind: str
    n_averages: int

    def usable(self, drop: float = 0.01) -> np.ndarray:
        """Mask of the frequencies above 0 Hz where the hammer put in at least ``drop`` of its peak power."""
        gxx = self.force_autospectrum
        return (gxx >= drop * float(np.max(gxx))) & (self.frequencies_hz > 0.0)

    @property
    def kind(self) -> str:
        """Name of the FRF: accelerance, mobility or receptance."""
        return FRF_NAMES[self.response_kind]

    def mobility(self) -> np.ndarray:
        """The FRF converted to mobility (velocity / force) [m/s/N]; 0 at 0 Hz."""
        jw = 2j * math.pi * self.frequencies_hz
        if self.response_kind == "velocity":
            return self.h1.copy()
        if self.response_kind == "displacement":
            return self.h1 * jw
        out = np.zeros_like(self.h1)
        nz = self.frequencies_hz > 0
        out[nz] = self.h1[nz] / jw[nz]
        return out

    def coherence_at(self, frequency_hz: float) -> float:
        """Coherence interpolated at a frequency [Hz]."""
        return float(np.interp(frequency_hz, self.frequencies_hz, self.coherence))

    def to_dict(self) -> dict:
        """JSON-safe summary (no arrays)."""
        return {"response_kind": self.response_kind, "kind": self.kind, "n_averages": int(self.n_averages),
                "frequency_step_hz": float(self.frequencies_hz[1] - self.frequencies_hz[0])}

    def plot_frf(self, ax=None, f_max_hz: float | None = None):
        """Magnitude of the FRF (log scale) and the coherence against frequency."""
        ax = axes_or_new(ax)
        keep = self.frequencies_hz <= (f_max_hz if f_max_hz else self.frequencies_hz[-1])
        ax.semilogy(self.frequencies_hz[keep], np.abs(self.h1[keep]), label=f"|H1| ({self.kind})")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel(f"|H1| ({self.kind})")
        twin = ax.twinx()
        twin.plot(self.frequencies_hz[keep], self.coherence[keep], color="0.6", lw=0.8)
        twin.set_ylim(0, 1.05)
        twin.set_ylabel("coherence")
        return ax


class HalfPower(NamedTuple):
    """Half-power estimate: damping ratio and natural frequency [Hz]; both None when no peak is bracketed."""

    zeta: float | None
    fn_hz: float | None


def h1_estimate(force, response, sample_rate: float, response_kind: str = "acceleration",
                n_fft: int | None = None) -> FRFResult:
    """H1 frequency response from hammer hits.

    Parameters
    ----------
    force : array_like
        Hammer force [N], one hit (1-D) or several (2-D, hits x samples).
    response : array_like
        Response of the same shape, in the unit ``response_kind`` names (SI).
    sample_rate : float
        Samples per second [Hz].
    response_kind : {"acceleration", "velocity", "displacement"}
        What the response measures: it sets whether H1 is an accelerance, mobility or receptance.
    n_fft : int, optional
        FFT length (zero padding); default four times the next power of two of the record.

    Returns
    -------
    FRFResult
    """
    fs = float(sample_rate)
    if not math.isfinite(fs) or fs <= 0.0:
        raise ValueError(f"sample_rate must be a finite positive number of Hz, got {sample_rate!r}")
    if response_kind not in RESPONSE_KINDS:
        raise ValueError(f"response_kind must be one of {RESPONSE_KINDS}, got {response_kind!r}")
    f = np.atleast_2d(np.asarray(force, dtype=float))
    y = np.atleast_2d(np.asarray(response, dtype=float))
    if f.shape != y.shape:
        raise ValueError(f"force and response must have the same shape, got {f.shape} and {y.shape}")
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(y))):
        raise ValueError("force and response must be finite (a gap cannot enter an FRF)")
    n = f.shape[1]
    if n < 16:
        raise ValueError(f"records must have at least 16 samples, got {n}")
    if n_fft is None:
        n_fft = 4 << int(math.ceil(math.log2(n)))
    elif n_fft < n:
        raise ValueError(f"n_fft must be at least the record length {n}, got {n_fft}")
    # The response's offset (sensor bias) would put a step into the spectrum; the force has none before a hit.
    y = y - np.median(y[:, : max(n // 20, 1)], axis=1, keepdims=True)
    fx = np.fft.rfft(f, n_fft, axis=1)
    fy = np.fft.rfft(y, n_fft, axis=1)
    gxx = np.mean(np.abs(fx) ** 2, axis=0)
    gyy = np.mean(np.abs(fy) ** 2, axis=0)
    gxy = np.mean(np.conj(fx) * fy, axis=0)
    tiny = np.finfo(float).tiny
    h1 = gxy / np.maximum(gxx, tiny)
    coherence = np.clip(np.abs(gxy) ** 2 / np.maximum(gxx * gyy, tiny), 0.0, 1.0)
    return FRFResult(frequencies_hz=np.fft.rfftfreq(n_fft, 1.0 / fs), h1=h1, coherence=coherence,
                     force_autospectrum=gxx, response_kind=response_kind, n_averages=f.shape[0])


def half_power_damping(frf: FRFResult, f_range: tuple[float, float] | None = None) -> HalfPower:
    """Damping ratio and natural frequency by the half-power bandwidth of the mobility peak.

    Parameters
    ----------
    frf : FRFResult
    f_range : (float, float), optional
        Band [Hz] holding the mode. Default: an octave either side of the highest peak of the FRF as measured,
        within the hammer's usable band (force power at least 1 % of its peak: outside it H1 is noise divided by
        nearly nothing) and above 0 Hz (where an accelerance turned into mobility divides noise by w).

    Returns
    -------
    HalfPower
        ``(zeta, fn_hz)``; ``(None, None)`` when the peak's half-power points are not both inside the band.
    """
    freqs = frf.frequencies_hz
    power = np.abs(frf.mobility()) ** 2
    usable = frf.usable()
    if f_range is None:
        if np.count_nonzero(usable) < 3:
            return HalfPower(None, None)
        f_pk = float(freqs[usable][np.argmax(np.abs(frf.h1[usable]))])
        lo, hi = 0.5 * f_pk, 2.0 * f_pk
    else:
        lo, hi = float(f_range[0]), float(f_range[1])
        if not 0.0 <= lo < hi:
            raise ValueError(f"f_range must be (low, high) with 0 <= low < high Hz, got {f_range!r}")
    band = np.nonzero((freqs > lo) & (freqs <= hi) & usable)[0]
    if band.size < 3:
        return HalfPower(None, None)
    i_pk = int(band[np.argmax(power[band])])
    half = 0.5 * power[i_pk]
    below = np.nonzero(power[band[0]:i_pk] < half)[0]
    above = np.nonzero(power[i_pk:band[-1] + 1] < half)[0]
    if below.size == 0 or above.size == 0:
        return HalfPower(None, None)
    # Linear interpolation of |Y|^2 between the bins straddling each half-power crossing.
    i1 = band[0] + int(below[-1])
    i2 = i_pk + int(above[0])
    f1 = freqs[i1] + (half - power[i1]) / (power[i1 + 1] - power[i1]) * (freqs[i1 + 1] - freqs[i1])
    f2 = freqs[i2 - 1] + (half - power[i2 - 1]) / (power[i2] - power[i2 - 1]) * (freqs[i2] - freqs[i2 - 1])
    fn = math.sqrt(f1 * f2)
    return HalfPower(float((f2 - f1) / (2.0 * fn)), float(fn))
