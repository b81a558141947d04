"""Condition monitoring of the spindle from the base accelerometer: plain numpy, no ROS.

Every window of ``window_s`` of the base accelerometer (two radial axes, X and Y) with the shaft angle from the
tachometer gives one :class:`WindowResult`, made of checks, each with a status instead of an exception or a NaN:

``velocity``
    broadband vibration velocity RMS over ``band_hz`` (10-1000 Hz), per axis, from the acceleration spectrum
    divided by ``2 pi f`` (Hann window, power-normalised, so a tone's RMS is read within the window's ripple and
    white noise by its density), graded in the zones of ISO 20816-1: A below ``zone_limits[0]``, B, C, D above
    ``zone_limits[2]`` [m/s RMS]. The default limits 0.71, 1.8 and 4.5 mm/s are the boundaries the standard's
    annex lists for small machines (class I, up to 15 kW); they are parameters, for the user's machine. Zone C or
    worse is an alarm.
``1X``
    the once-per-revolution vector of each axis (0-pk amplitude and phase, least squares against the shaft angle,
    :func:`mb_rig_common.quantities.order_fit`), compared with a baseline learned over the first
    ``baseline_windows`` windows: the alarm is on the length of the change vector ``|V - V_0|`` (a phase change
    counts as much as a level change) leaving an acceptance region around ``V_0``, a circle whose radius is the
    largest of ``vector_sigma`` times the baseline's scatter ``s`` (the RMS distance of the baseline windows'
    vectors from their mean, ``n - 1`` in the denominator), ``vector_change_limit`` of the baseline amplitude and
    ``vector_change_floor`` [m/s^2] -- the acceptance region of a machinery monitor's 1X vector, learned where the
    scatter is known and floored where a few windows cannot show it (slow drifts of a real machine, the estimate's
    own spread from ``baseline_windows`` windows). An unbalance change is flagged while the level is still in zone
    A, and so is a loss of bearing stiffness: above the critical speed the bearing force's 1X is about
    ``U Omega^2 / (r^2 - 1)`` with ``r = Omega / omega_n``, so at 60.5 Hz over 23.5 Hz (``r^2 = 6.6``) a 30 %
    loss of ``k`` (``r^2 = 9.5``) takes it down by a third and turns it by a few degrees; the pivot's friction
    force, which the base also carries and which does not change, dilutes that to a change vector of about 18 %
    of the base's 1X, over the 10 % floor and over a hundred times the healthy rig's scatter.
``bands``
    the RMS acceleration in bands given in orders of the running speed (sub-synchronous, 2X, higher orders) and an
    absolute band, each against the same band learned in the baseline: an alarm above ``band_ratio_limit`` times
    the baseline and ``band_floor`` [m/s^2 RMS].
``health``
    sensor checks that need no baseline: a stuck channel or flat line (a run of identical samples longer than
    ``stuck_samples``), saturation (runs of samples held at the record's extreme value, the flat top of a clipped
    signal), gaps in the sample index, mains pick-up (a line at 50/60 Hz or a harmonic in the record with the shaft
    orders removed, ``mains_ratio_db`` above both the median of the spectrum around it and its own shoulders 3 to
    6 bins away -- a tone falls 31 dB and more there under a Hann window, the broad hump of a transient of the
    machine does not -- with its peak, interpolated between the bins, within ``mains_tolerance`` of the line: a
    grid holds its frequency within a few tenths of a percent, while a lightly damped mode of the machine ringing
    near a harmonic -- the rotor's forward conical whirl at 101.5 Hz after a step of the unbalance -- peaks off
    it; a mode right on a mains harmonic would still pass), spikes (samples away from the mean of their two
    neighbours by ``spike_sigma`` robust standard deviations of that distance) and bias drift (the mean of a window
    away from the baseline's mean, the accelerometer being AC-coupled). Against the baseline too, the axis
    ``balance``: the ratio of the X and Y 1X amplitudes over the baseline's ratio, off by more than the largest of
    ``balance_sigma`` times its scatter (of the log ratio over the baseline windows) and ``balance_limit`` (as a
    relative change), judged only on a window over which the 1X was steady (the vectors of its two halves within
    ``balance_limit`` of its amplitude: a dying transient's orbit averages differently on the two axes). A
    sensitivity change of one channel moves it by the change; a change of the machine that is the same in X and Y
    (unbalance, a loss of stiffness of both planes, a mount loosening in both axes, pivot wear) leaves it as it
    was. What it cannot tell apart: a change of the machine in one direction only (a stiffness asymmetry of a
    bearing plane, a base loosened along one axis) reads as a sensor fault, and a gain change of both channels
    alike leaves the ratio alone and reads as a change of the machine (the ``1X`` check); telling those apart
    takes a second transducer (a second accelerometer, or the shaft's displacement).
``orbit``
    the shape of the 1X orbit: the phase of the Y 1X relative to the X 1X against the baseline's, off by more than
    the largest of ``orbit_sigma`` times its scatter over the baseline windows and ``orbit_limit_deg``, on steady
    windows as the balance. An isotropic machine whirls on a circle (Y a quarter turn behind X); a bearing plane
    that has lost stiffness along one axis responds along that axis with a phase of its own, so the relative phase
    moves (a 30 % loss along Y in one plane of wang2005 at 60.5 Hz: 4.1 degrees, with the base's X/Y ratio x1.06).
    A change of a channel's sensitivity is real and leaves the relative phase exactly as it was: this is what
    tells a one-plane change of the machine (an ``orbit`` alarm, vibration) from a gain change of one channel
    (``balance`` alone, sensor). A phase shift inside one channel's chain (a failing cable's filter) would read
    as the machine.

:class:`VibrationMonitor` keeps the baseline and the alarm states across windows; :func:`analyse_window` is the
stateless part. The windows come from :func:`windows_of` for a record, or the node's own assembly of blocks.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np

from mb_rig_common.quantities import order_fit

__all__ = ["MonitorSettings", "Check", "CheckStatus", "WindowResult", "VibrationMonitor", "analyse_window",
           "velocity_rms", "zone_of", "ZONES", "MonitorSettingsError", "windows_of", "CATEGORIES", "vector_limit",
           "balance_limit", "orbit_limit", "replay"]

ZONES = ("A", "B", "C", "D")
#: The category of each check: what an alarm of it points at.
CATEGORIES = {"velocity": "vibration", "1X": "vibration", "bands": "vibration", "stuck": "sensor",
              "saturation": "sensor", "gap": "sensor", "mains": "sensor", "spikes": "sensor", "bias": "sensor",
              "balance": "sensor", "orbit": "vibration"}


class MonitorSettingsError(ValueError):
    """A bad monitor setting: the message names the setting, its value and what is allowed."""

    def __init__(self, name: str, value, allowed: str):
        self.name, self.value, self.allowed = name, value, allowed
        super().__init__(f"setting {name!r} = {value!r} is not allowed: {allowed}")


class CheckStatus(enum.IntEnum):
    """Outcome of one check of a window."""

    OK = 0
    ALARM = 1
    LEARNING = 2  # the baseline is still being learned: no verdict
    NO_DATA = 3  # the window cannot give this figure (too short, no shaft angle, no speed)


@dataclass
class MonitorSettings:
    """Limits and windows of the monitor (see the module docstring for what each check does)."""

    window_s: float = 0.5
    band_hz: tuple = (10.0, 1000.0)
    zone_limits: tuple = (0.71e-3, 1.8e-3, 4.5e-3)  # m/s RMS: A/B, B/C, C/D
    alarm_zone: str = "C"
    baseline_windows: int = 4
    vector_sigma: float = 6.0  # baseline scatters of the 1X vector
    vector_change_limit: float = 0.10  # of the baseline 1X amplitude
    vector_change_floor: float = 2e-3  # m/s^2
    balance_sigma: float = 6.0  # baseline scatters of the log X/Y 1X ratio
    balance_limit: float = 0.05  # relative change of the X/Y 1X ratio
    orbit_sigma: float = 6.0  # baseline scatters of the Y-to-X 1X phase
    orbit_limit_deg: float = 1.5  # change of the Y-to-X 1X phase [deg]
    orders_removed: int = 10  # shaft orders taken out before the mains and spike checks
    bands: tuple = (("sub-synchronous 0.2-0.8X", 0.2, 0.8), ("2X", 1.8, 2.2), ("3-10X", 2.8, 10.2))
    band_ratio_limit: float = 3.0
    band_floor: float = 5e-3  # m/s^2 RMS
    stuck_samples: int = 100
    saturation_run: int = 6  # samples held at the extreme value in one run
    saturation_runs: int = 3  # such runs in one window
    mains_hz: tuple = (50.0, 60.0)
    mains_harmonics: int = 3
    mains_ratio_db: float = 20.0  # line above the median of the spectrum around it and above its shoulders
    mains_floor: float = 2e-3  # m/s^2 0-pk
    mains_tolerance: float = 0.005  # of the line's frequency, where the peak may lie
    spike_sigma: float = 8.0
    bias_limit: float = 0.05  # m/s^2 mean

    def validate(self) -> None:
        """Raise :class:`MonitorSettingsError` for any setting outside what the monitor can use."""
        positive = ("window_s", "vector_sigma", "vector_change_limit", "vector_change_floor", "balance_sigma",
                    "balance_limit", "orbit_sigma", "orbit_limit_deg",
                    "band_ratio_limit", "band_floor", "mains_floor", "mains_tolerance",
                    "spike_sigma", "bias_limit")
        for name in positive:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise MonitorSettingsError(name, value, "a finite number > 0")
        lo, hi = self.band_hz
        if not (0 < lo < hi):
            raise MonitorSettingsError("band_hz", self.band_hz, "two frequencies 0 < low < high in Hz")
        z = tuple(self.zone_limits)
        if len(z) != 3 or not all(math.isfinite(v) and v > 0 for v in z) or not (z[0] < z[1] < z[2]):
            raise MonitorSettingsError("zone_limits", z, "three increasing velocities > 0 in m/s RMS (A/B, B/C, C/D)")
        if self.alarm_zone not in ZONES[1:]:
            raise MonitorSettingsError("alarm_zone", self.alarm_zone, f"one of {ZONES[1:]}")
        for name in ("baseline_windows", "stuck_samples", "saturation_run", "saturation_runs", "orders_removed"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value >= 1):
                raise MonitorSettingsError(name, value, "an integer >= 1")


@dataclass
class Check:
    """One figure of a window: its status, value, limit and unit, and a line of text."""

    name: str
    status: CheckStatus
    value: float = 0.0
    limit: float = 0.0
    unit: str = ""
    text: str = ""

    @property
    def alarm(self) -> bool:
        return self.status == CheckStatus.ALARM

    @property
    def category(self) -> str:
        return CATEGORIES.get(self.name.split(":")[0], "vibration")


@dataclass
class WindowResult:
    """Everything one window gave.

    Attributes
    ----------
    t_end_s : float
        Time of the window's end [s] (when its verdict is known).
    velocity_rms : ndarray (2,)
        Broadband velocity RMS of X and Y [m/s]; 0 where not known (see the check's status).
    zone : str
        ISO 20816-1 zone of the larger axis ("" when not known).
    vector_1x : ndarray (2,) complex
        1X acceleration vector of X and Y, ``A e^{i phi}`` of ``A cos(theta + phi)`` [m/s^2 0-pk].
    speed_hz : float
        Mean shaft speed over the window from the angle [Hz] (0 when not known).
    bands : dict
        Band name -> RMS acceleration [m/s^2].
    mean : ndarray (2,)
        Mean of each axis [m/s^2].
    checks : list of Check
    """

    t_end_s: float
    velocity_rms: np.ndarray
    zone: str
    vector_1x: np.ndarray
    speed_hz: float
    bands: dict
    mean: np.ndarray
    checks: list = field(default_factory=list)

    @property
    def alarms(self) -> list:
        return [c for c in self.checks if c.alarm]

    def check(self, name: str) -> Check | None:
        return next((c for c in self.checks if c.name == name), None)


def zone_of(velocity: float, limits) -> str:
    """ISO 20816-1 zone of a velocity RMS [m/s] for the boundaries ``limits`` (A/B, B/C, C/D)."""
    return ZONES[int(np.searchsorted(np.asarray(limits, dtype=float), velocity, side="right"))]


def _spectrum(x: np.ndarray, fs: float):
    """One-sided power spectrum of the Hann-windowed record, scaled so that its bins sum to the mean square."""
    n = x.shape[-1]
    w = np.hanning(n)
    X = np.fft.rfft((x - x.mean(axis=-1, keepdims=True)) * w, axis=-1)
    power = np.abs(X) ** 2 / (n * np.sum(w * w))
    power[..., 1:] *= 2.0
    if n % 2 == 0:
        power[..., -1] *= 0.5
    return np.fft.rfftfreq(n, 1.0 / fs), power


def velocity_rms(accel, fs: float, band_hz=(10.0, 1000.0)) -> np.ndarray:
    """Velocity RMS [m/s] in ``band_hz`` of acceleration records ``accel`` [m/s^2] (last axis: time).

    The power of each acceleration bin divided by ``(2 pi f)^2``, summed over the bins in the band.
    """
    f, p = _spectrum(np.atleast_2d(np.asarray(accel, dtype=float)), fs)
    inside = (f >= band_hz[0]) & (f <= band_hz[1])
    return np.sqrt(np.sum(p[:, inside] / (2.0 * np.pi * f[inside]) ** 2, axis=-1))


def _longest_run(x: np.ndarray) -> int:
    """Length of the longest run of identical successive samples."""
    if x.size == 0:
        return 0
    change = np.flatnonzero(np.diff(x) != 0.0)
    edges = np.concatenate([[-1], change, [x.size - 1]])
    return int(np.max(np.diff(edges)))


def _runs_at(x: np.ndarray, value: float, length: int) -> int:
    """Runs of at least ``length`` successive samples equal to ``value``."""
    at = np.concatenate([[False], x == value, [False]])
    edges = np.flatnonzero(np.diff(at.astype(np.int8)))
    return int(np.sum((edges[1::2] - edges[::2]) >= length))


def _peak_hz(power: np.ndarray, f: np.ndarray, near: np.ndarray) -> float:
    """Frequency of the largest bin of ``power`` among ``near``, interpolated between its neighbours [Hz].

    The parabola through the logarithms of the three bins around the largest (a Hann-windowed tone's main lobe is
    close to a Gaussian there, which that parabola fits: within a few hundredths of a bin).
    """
    k = int(np.flatnonzero(near)[np.argmax(power[near])])
    if k == 0 or k == power.size - 1 or min(power[k - 1], power[k], power[k + 1]) <= 0:
        return float(f[k])
    a, b, c = np.log(power[k - 1]), np.log(power[k]), np.log(power[k + 1])
    curvature = a - 2.0 * b + c
    shift = 0.5 * (a - c) / curvature if curvature < 0 else 0.0
    return float(f[k] + shift * (f[1] - f[0]))


def analyse_window(accel, angle, fs: float, t_end_s: float, settings: MonitorSettings, gaps: int = 0,
                   baseline: dict | None = None) -> WindowResult:
    """The checks of one window of the base accelerometer.

    Parameters
    ----------
    accel : array_like (2, n)
        Acceleration of X and Y [m/s^2].
    angle : array_like (n,) or None
        Unwrapped shaft angle at the same instants [rad]; None when no tachometer is read (no 1X, no orders).
    fs : float
        Sample rate [Hz].
    t_end_s : float
        Time of the window's end [s].
    settings : MonitorSettings
    gaps : int
        Samples missing in the window's stream (a gap in first_index) before or inside it.
    baseline : dict, optional
        ``vector_1x``, ``vector_scatter``, ``balance``, ``balance_scatter``, ``bands``, ``mean`` of the healthy
        machine (see :meth:`VibrationMonitor._learn`); None while learning.
    """
    a = np.atleast_2d(np.asarray(accel, dtype=float))
    n = a.shape[1]
    checks: list[Check] = []
    vel = np.zeros(2)
    zone = ""
    vector = np.zeros(2, dtype=complex)
    speed = 0.0
    bands: dict = {}
    mean = a.mean(axis=1) if n else np.zeros(2)
    unsteady = 0.0  # the 1X vectors of the window's halves apart, over its 1X amplitude (larger axes)
    # -- sensor health that needs nothing else ---------------------------------------------------------------
    checks.append(Check("gap", CheckStatus.ALARM if gaps else CheckStatus.OK, float(gaps), 0.0, "samples",
                        f"{gaps} samples missing in the index" if gaps else "no gap"))
    if n < 16 or not np.all(np.isfinite(a)):
        checks.append(Check("velocity", CheckStatus.NO_DATA, text=f"{n} samples, or a non-finite one"))
        return WindowResult(t_end_s, vel, zone, vector, speed, bands, np.zeros(2), checks)
    run = max(_longest_run(a[0]), _longest_run(a[1]))
    checks.append(Check("stuck", CheckStatus.ALARM if run > settings.stuck_samples else CheckStatus.OK, float(run),
                        float(settings.stuck_samples), "samples", f"longest run of identical samples {run}"))
    clipped = 0
    for axis in a:
        peak = np.max(np.abs(axis))
        if peak > 0:
            clipped += _runs_at(np.abs(axis), peak, settings.saturation_run)
    checks.append(Check("saturation", CheckStatus.ALARM if clipped >= settings.saturation_runs else CheckStatus.OK,
                        float(clipped), float(settings.saturation_runs), "runs",
                        f"{clipped} runs of >= {settings.saturation_run} samples held at the extreme value"))
    # -- velocity and zone ----------------------------------------------------------------------------------
    vel = velocity_rms(a, fs, settings.band_hz)
    zone = zone_of(float(vel.max()), settings.zone_limits)
    in_alarm = ZONES.index(zone) >= ZONES.index(settings.alarm_zone)
    checks.append(Check("velocity", CheckStatus.ALARM if in_alarm else CheckStatus.OK, float(vel.max()),
                        float(settings.zone_limits[ZONES.index(settings.alarm_zone) - 1]), "m/s RMS",
                        f"zone {zone}, velocity {vel[0] * 1e3:.3f} / {vel[1] * 1e3:.3f} mm/s RMS (X / Y)"))
    # -- orders against the shaft angle --------------------------------------------------------------------
    residual = a - mean[:, None]
    theta = None if angle is None else np.asarray(angle, dtype=float)
    if theta is not None and (theta.size != n or not np.all(np.isfinite(theta))
                              or abs(theta[-1] - theta[0]) < 2.0 * math.pi):
        theta = None
    if theta is not None:
        speed = float((theta[-1] - theta[0]) / (2.0 * math.pi) * fs / (n - 1))
        orders = range(1, settings.orders_removed + 1)
        fit = order_fit(theta, a.T, orders)
        vector = fit.amplitudes[0] * np.exp(1j * np.radians(fit.phases_deg[0]))
        halves = (slice(0, n // 2), slice(n // 2, n))
        if all(abs(theta[h][-1] - theta[h][0]) >= 2.0 * math.pi for h in halves):
            # how steady the 1X was over the window: its two halves' vectors apart, over the orbit's size (the
            # larger axis's amplitude: a dead channel's round-off is not a change)
            first, second = (order_fit(theta[h], a[:, h].T, orders) for h in halves)
            apart = np.abs(first.amplitudes[0] * np.exp(1j * np.radians(first.phases_deg[0]))
                           - second.amplitudes[0] * np.exp(1j * np.radians(second.phases_deg[0])))
            unsteady = float(np.max(apart) / max(float(np.max(np.abs(vector))), 1e-30))
        basis = np.array([np.cos(k * theta) for k in orders]), np.array([np.sin(k * theta) for k in orders])
        synchronous = fit.cos.T @ basis[0] + fit.sin.T @ basis[1]
        residual = residual - synchronous
    # -- bands ----------------------------------------------------------------------------------------------
    f, p = _spectrum(a, fs)
    if speed > 0:
        for name, lo, hi in settings.bands:
            inside = (f >= lo * abs(speed)) & (f <= hi * abs(speed))
            bands[name] = float(np.sqrt(np.max(np.sum(p[:, inside], axis=-1)))) if inside.any() else 0.0
    # -- mains pick-up: lines of the residual above their neighbourhood --------------------------------------
    fr, pr = _spectrum(residual, fs)
    df = fr[1] - fr[0]
    worst_db, worst_line, worst_amp = -np.inf, 0.0, 0.0
    lines: list[float] = []
    for base in settings.mains_hz:
        for h in range(1, settings.mains_harmonics + 1):
            line = base * h
            if line >= 0.5 * fs or (speed > 0 and abs(line / abs(speed) - round(line / abs(speed))) * abs(speed)
                                    < 3 * df and round(line / abs(speed)) >= 1):
                continue  # beyond the band, or on a shaft order (the order fit owns it)
            offset = np.abs(fr - line)
            near, shoulders = offset <= 2 * df, (offset > 2 * df) & (offset <= 6 * df)
            around = (offset > 4 * df) & (offset <= 40 * df)
            if not near.any() or not around.any() or not shoulders.any():
                continue
            axis = int(np.argmax(np.sum(pr[:, near], axis=-1)))
            peak = float(np.sum(pr[axis, near]))
            # the spectrum around (its median), and the line's own shoulders: a tone's fall 31 dB and more under
            # its main lobe, a transient of the machine's (a broad hump) does not
            floor = float(max(np.median(pr[axis, around]), np.mean(pr[axis, shoulders])) * near.sum())
            ratio_db = 10.0 * np.log10(peak / floor) if floor > 0 else (np.inf if peak > 0 else 0.0)
            amp = math.sqrt(2.0 * peak)  # 0-pk of a tone of that mean square
            if amp < settings.mains_floor or abs(_peak_hz(pr[axis], fr, near) - line) > settings.mains_tolerance * line:
                continue
            if ratio_db >= settings.mains_ratio_db:
                lines.append(line)
            if ratio_db > worst_db:
                worst_db, worst_line, worst_amp = ratio_db, line, amp
    mains = bool(lines)
    checks.append(Check("mains", CheckStatus.ALARM if mains else CheckStatus.OK, float(worst_amp),
                        settings.mains_floor, "m/s^2 0-pk",
                        f"lines at {', '.join(f'{v:g} Hz' for v in lines)}; the strongest, {worst_line:g} Hz, "
                        f"{worst_amp:.3g} m/s^2 0-pk, {worst_db:.1f} dB above its surroundings" if mains
                        else "no mains line"))
    # -- spikes: single samples off their neighbours by k robust sigmas --------------------------------------
    # the distance of a sample from the mean of its two neighbours: a smooth motion (a transient of the rotor, a
    # low mode) gives next to nothing, a spike its full height, white noise sqrt(1.5) of its sigma
    jump = residual[:, 1:-1] - 0.5 * (residual[:, :-2] + residual[:, 2:])
    centre = np.median(jump, axis=1, keepdims=True)
    sigma = np.maximum(np.median(np.abs(jump - centre), axis=1) * 1.4826, 1e-12)
    flagged = np.abs(jump - centre) > settings.spike_sigma * sigma[:, None]
    # a spike flags itself and, at half its height, its two neighbours: one spike per run of flagged samples
    spikes = int(sum(np.sum(np.diff(np.concatenate([[0], row.astype(np.int8), [0]])) == 1) for row in flagged))
    checks.append(Check("spikes", CheckStatus.ALARM if spikes else CheckStatus.OK, float(spikes), 0.0, "spikes",
                        f"{spikes} spikes beyond {settings.spike_sigma:g} robust sigma of their neighbours"))
    # -- against the baseline -------------------------------------------------------------------------------
    if baseline is None:
        for name in ("1X", "balance", "orbit", "bands", "bias"):
            checks.append(Check(name, CheckStatus.LEARNING, text="learning the baseline"))
    else:
        if theta is None:
            checks.append(Check("1X", CheckStatus.NO_DATA, text="no shaft angle over a revolution"))
            checks.append(Check("balance", CheckStatus.NO_DATA, text="no shaft angle over a revolution"))
            checks.append(Check("orbit", CheckStatus.NO_DATA, text="no shaft angle over a revolution"))
        else:
            checks.append(_vector_check(vector, baseline, settings))
            checks.append(_balance_check(vector, baseline, settings, unsteady))
            checks.append(_orbit_check(vector, baseline, settings, unsteady))
        worst_band, worst_ratio = "", 0.0
        for name, value in bands.items():
            ref = baseline["bands"].get(name)
            if ref is None:
                continue
            limit = max(settings.band_ratio_limit * ref, settings.band_floor)
            if value / limit > worst_ratio:
                worst_band, worst_ratio = name, value / limit
        status = CheckStatus.ALARM if worst_ratio > 1.0 else (CheckStatus.OK if bands else CheckStatus.NO_DATA)
        checks.append(Check("bands", status, worst_ratio, 1.0, "of limit",
                            f"band {worst_band} at {worst_ratio:.2f} of its limit" if worst_band else "no bands"))
        shift = float(np.max(np.abs(mean - baseline["mean"])))
        checks.append(Check("bias", CheckStatus.ALARM if shift > settings.bias_limit else CheckStatus.OK, shift,
                            settings.bias_limit, "m/s^2", f"mean moved by {shift:.3g} m/s^2 from the baseline"))
    return WindowResult(t_end_s, vel, zone, vector, speed, bands, mean, checks)


def vector_limit(baseline: dict, settings: MonitorSettings) -> float:
    """Radius of the 1X acceptance region around the baseline vector [m/s^2 0-pk] (module docstring)."""
    reference = float(np.max(np.abs(baseline["vector_1x"])))
    return max(settings.vector_sigma * float(baseline.get("vector_scatter", 0.0)),
               settings.vector_change_limit * reference, settings.vector_change_floor)


def balance_limit(baseline: dict, settings: MonitorSettings) -> float:
    """Largest factor the X/Y 1X ratio may move by from the baseline's, either way [-] (module docstring)."""
    return math.exp(max(settings.balance_sigma * float(baseline.get("balance_scatter", 0.0)),
                        math.log1p(settings.balance_limit)))


def _vector_check(vector: np.ndarray, baseline: dict, settings: MonitorSettings) -> Check:
    reference = baseline["vector_1x"]
    change = np.abs(vector - reference)
    axis = int(np.argmax(change))
    limit = vector_limit(baseline, settings)
    ratio = abs(vector[axis]) / max(abs(reference[axis]), 1e-30)
    turn = math.degrees(np.angle(vector[axis] * np.conj(reference[axis])))
    return Check("1X", CheckStatus.ALARM if change[axis] > limit else CheckStatus.OK, float(change[axis]), limit,
                 "m/s^2 0-pk", f"1X change {change[axis]:.3g} m/s^2 0-pk on {'XY'[axis]}, limit {limit:.3g} "
                 f"(amplitude x{ratio:.3f}, phase {turn:+.1f} deg from the baseline)")


def _unsteady_window(name: str, unsteady: float, settings: MonitorSettings, what: str) -> Check:
    """No verdict of ``name`` (``what`` it judges) on a window over which the 1X moved by ``unsteady``."""
    return Check(name, CheckStatus.NO_DATA, float(unsteady), settings.balance_limit, "-",
                 f"the 1X moved by {100 * unsteady:.0f} % within the window: no {what}")


def _balance_check(vector: np.ndarray, baseline: dict, settings: MonitorSettings, unsteady: float = 0.0) -> Check:
    """The X/Y 1X amplitude ratio over the baseline's (a dead Y axis reads 1e3 times, a dead X axis 0).

    No verdict when the 1X moved within the window by more than the balance's own floor (``unsteady``, the halves'
    vectors apart over the amplitude): the ratio of a changing orbit's two averages says nothing about the sensor.
    """
    reference = baseline.get("balance")
    amplitude = np.abs(vector)
    if reference is None or not reference > 0:
        return Check("balance", CheckStatus.NO_DATA, text="the baseline's 1X is too small on an axis for a balance")
    if unsteady > settings.balance_limit:
        return _unsteady_window("balance", unsteady, settings, "balance")
    ratio = float(min(amplitude[0] / amplitude[1] / reference, 1e3)) if amplitude[1] > 0 else 1e3
    limit = balance_limit(baseline, settings)
    alarm = ratio > limit or ratio < 1.0 / limit
    return Check("balance", CheckStatus.ALARM if alarm else CheckStatus.OK, ratio, limit, "-",
                 f"X/Y 1X ratio x{ratio:.3f} of the baseline's (limits x{1.0 / limit:.3f} and x{limit:.3f})")


def orbit_limit(baseline: dict, settings: MonitorSettings) -> float:
    """Largest change of the Y-to-X 1X phase from the baseline's [deg] (module docstring)."""
    return max(settings.orbit_sigma * math.degrees(float(baseline.get("orbit_scatter", 0.0))),
               settings.orbit_limit_deg)


def _orbit_check(vector: np.ndarray, baseline: dict, settings: MonitorSettings, unsteady: float = 0.0) -> Check:
    """The phase of the Y 1X relative to the X 1X against the baseline's (module docstring, ``orbit``)."""
    reference = baseline.get("orbit_phase")
    if reference is None or not np.all(np.abs(vector) > 0):
        return Check("orbit", CheckStatus.NO_DATA, text="the 1X is too small on an axis for an orbit phase")
    if unsteady > settings.balance_limit:
        return _unsteady_window("orbit", unsteady, settings, "orbit phase")
    turn = math.degrees(float(np.angle(vector[1] / vector[0] * np.exp(-1j * reference))))
    limit = orbit_limit(baseline, settings)
    return Check("orbit", CheckStatus.ALARM if abs(turn) > limit else CheckStatus.OK, abs(turn), limit, "deg",
                 f"Y-to-X 1X phase {turn:+.2f} deg from the baseline's (limit {limit:.2f} deg)")


class VibrationMonitor:
    """Windows in, results and alarm transitions out; the baseline is learned over the first healthy windows.

    A window with a sensor alarm is not taken into the baseline. :meth:`relearn` forgets it.
    """

    def __init__(self, settings: MonitorSettings | None = None):
        self.settings = settings or MonitorSettings()
        self.settings.validate()
        self.relearn()

    def relearn(self) -> None:
        """Forget the baseline and the alarm states."""
        self._learning: list[WindowResult] = []
        self.baseline: dict | None = None
        self.active: dict[str, Check] = {}
        self.results: list[WindowResult] = []

    def update(self, accel, angle, fs: float, t_end_s: float, gaps: int = 0) -> tuple[WindowResult, list, list]:
        """Analyse one window; the result, the checks that went into alarm and those that came out of it."""
        result = analyse_window(accel, angle, fs, t_end_s, self.settings, gaps, self.baseline)
        self.results.append(result)
        if self.baseline is None and not any(c.alarm and c.category == "sensor" for c in result.checks) \
                and result.speed_hz > 0:
            self._learning.append(result)
            if len(self._learning) >= self.settings.baseline_windows:
                self._learn()
        raised = [c for c in result.checks if c.alarm and c.name not in self.active]
        cleared = [self.active[c.name] for c in result.checks if not c.alarm and c.name in self.active
                   and c.status != CheckStatus.NO_DATA]
        for c in raised:
            self.active[c.name] = c
        for c in cleared:
            del self.active[c.name]
        return result, raised, cleared

    def _learn(self) -> None:
        """The baseline of the learning windows.

        ``vector_1x`` their mean 1X vector per axis; ``vector_scatter`` the RMS distance of their vectors from it
        (``n - 1`` in the denominator, the larger axis; 0 from one window); ``balance`` the X/Y amplitude ratio of
        the mean vectors, None when an axis's is under ``vector_change_floor`` (no ratio to speak of);
        ``balance_scatter`` the standard deviation of the windows' log ratios; ``bands`` and ``mean`` their means.
        """
        vectors = np.array([r.vector_1x for r in self._learning])
        reference = vectors.mean(axis=0)
        names = self._learning[0].bands.keys()
        n = len(vectors)
        scatter = np.sqrt(np.sum(np.abs(vectors - reference) ** 2, axis=0) / (n - 1)) if n > 1 else np.zeros(2)
        amplitude = np.abs(reference)
        balanced = bool(np.min(amplitude) > self.settings.vector_change_floor)
        logs = np.log(np.abs(vectors[:, 0]) / np.abs(vectors[:, 1])) if balanced else np.zeros(n)
        orbit = float(np.angle(reference[1] / reference[0])) if balanced else None
        turns = np.angle(vectors[:, 1] / vectors[:, 0] * np.exp(-1j * orbit)) if balanced else np.zeros(n)
        self.baseline = {
            "vector_1x": reference,
            "vector_scatter": float(np.max(scatter)),
            "balance": float(amplitude[0] / amplitude[1]) if balanced else None,
            "balance_scatter": float(np.std(logs, ddof=1)) if n > 1 else 0.0,
            "orbit_phase": orbit,
            "orbit_scatter": float(np.sqrt(np.sum(turns ** 2) / (n - 1))) if n > 1 else 0.0,
            "bands": {k: float(np.mean([r.bands.get(k, 0.0) for r in self._learning])) for k in names},
            "mean": np.mean([r.mean for r in self._learning], axis=0),
            "windows": len(self._learning),
        }


def windows_of(accel, angle, fs: float, window_s: float, t0_s: float = 0.0):
    """Split a record into whole windows: yields ``(accel (2, m), angle (m,) or None, t_end_s)``."""
    a = np.atleast_2d(np.asarray(accel, dtype=float))
    m = int(round(window_s * fs))
    for start in range(0, a.shape[1] - m + 1, m):
        yield (a[:, start:start + m], None if angle is None else np.asarray(angle)[start:start + m],
               t0_s + (start + m) / fs)


def replay(times_s, accel, tach_times_s, angle, fs: float, settings: MonitorSettings | None = None):
    """The monitor over a recorded stream, its windows cut as the node cuts them; the monitor and its alarms.

    Windows of ``window_s`` from the first accelerometer sample, ``t0 + k window_s <= t < t0 + (k + 1) window_s``;
    the shaft angle interpolated at the accelerometer's sample times from the finite tachometer samples; the gaps
    of a window the NaN samples in it (a recording's gaps are NaN, as the node's input stream fills them). A change
    of speed, which makes the node learn its baseline again, is not followed here.

    Parameters
    ----------
    times_s : array_like (n,)
        Sample times of the accelerometer [s].
    accel : array_like (2, n)
        X and Y [m/s^2].
    tach_times_s, angle : array_like (m,)
        Sample times [s] and unwrapped shaft angle [rad] of the tachometer (None: no tachometer).
    fs : float
        Accelerometer sample rate [Hz].

    Returns
    -------
    monitor : VibrationMonitor
        With its ``results`` (one :class:`WindowResult` per window).
    events : list of (t_end_s, check name, bool)
        Alarms raised (True) and cleared (False), in order.
    """
    monitor = VibrationMonitor(settings)
    times = np.asarray(times_s, dtype=float)
    a = np.atleast_2d(np.asarray(accel, dtype=float))
    events: list[tuple[float, str, bool]] = []
    if times.size == 0:
        return monitor, events
    if angle is not None:
        tach_t, tach_angle = np.asarray(tach_times_s, dtype=float), np.asarray(angle, dtype=float)
        good = np.isfinite(tach_angle)
        tach_t, tach_angle = tach_t[good], tach_angle[good]
    window = monitor.settings.window_s
    t0 = float(times[0])
    k = 0
    while t0 + (k + 1) * window <= times[-1] + 1.0 / fs + 1e-9:
        lo, hi = t0 + k * window, t0 + (k + 1) * window
        k += 1
        inside = slice(*np.searchsorted(times, (lo - 1e-9, hi - 1e-9)))  # the times are in order
        if inside.stop - inside.start < 16:
            continue
        w = a[:, inside]
        theta = None
        if angle is not None and tach_t.size >= 2:
            theta = np.interp(times[inside], tach_t, tach_angle)
        _, raised, cleared = monitor.update(w, theta, fs, hi, int(np.isnan(w[0]).sum()))
        events += [(hi, c.name, True) for c in raised] + [(hi, c.name, False) for c in cleared]
    return monitor, events
