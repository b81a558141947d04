"""What a rotordynamics engineer reads of the linearised rotor: unbalance response, API 684 margins, mode shapes.

- :func:`unbalance_response`: the 1X response (Bode) to the mass unbalance over speed at one body point on the
  axis (by default the laser target), from :func:`mb_sim.linear.steady_response` at each speed, so pivot
  friction enters as the equivalent viscous damper at the contact that the nonlinear model's periodic solution
  has (``friction=False``: mu = 0, the pivot sliding freely).
- :func:`half_power` and :func:`critical_speed_margins`: the amplification factor of each peak by the
  half-power method (API 684: ``AF = N_c1 / (N_2 - N_1)``, ``N_1``, ``N_2`` the speeds where the amplitude is
  the peak's ``1 / sqrt(2)``) and the separation margin from the rated speed beside the margin API 684 (quoting
  API 617) asks for (:func:`required_separation_margin`).
- :func:`mode_shapes`: each mode as the whirl orbit of the rotor axis at the stations along it (bearing planes,
  pivot, laser target, CM), forward or backward, with its frequency and damping ratio.

Every result carries a ``status`` ("ok" or what went wrong) instead of raising or giving NaN.  Units SI;
amplitudes say 0-pk or pk-pk.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from .linear import modal, steady_response, steady_response_batch
from .params import ParameterError, check_params

__all__ = ["API_AF_CRITICALLY_DAMPED", "CriticalSpeedMargin", "HalfPower", "ModeShape", "UnbalanceResponse",
           "critical_speed_margins", "half_power", "mode_shapes", "required_separation_margin", "rotordynamic_summary",
           "stations",
           "unbalance_response"]

#: Below this amplification factor API 684 calls a resonance critically damped: no separation margin required.
API_AF_CRITICALLY_DAMPED = 2.5
_HALF_POWER = 1.0 / math.sqrt(2.0)


def stations(params) -> dict:
    """Body points on the rotor axis where shapes and responses are given: name -> height above the CM [m].

    ``upper bearing`` (+l_up), ``laser target`` (+h_laser), ``CM`` (0), ``lower bearing`` (-l_low) and
    ``pivot`` (-l3: the shaft end, the material point of the contact at rest), from top to bottom.

    Examples
    --------
    >>> from mb_sim.params import default_params
    >>> stations(default_params())["lower bearing"]
    -0.00785
    """
    points = {"upper bearing": params["l_up"], "laser target": params["h_laser"], "CM": 0.0,
              "lower bearing": -params["l_low"], "pivot": -params["l3"]}
    return dict(sorted(points.items(), key=lambda item: -item[1]))


def _at(q, z_body):
    """Complex X, Y of the body point ``z_body`` above the CM for the linear coordinates ``q``."""
    return q[0] + z_body * q[3], q[1] - z_body * q[2]


# --- unbalance response -----------------------------------------------------------------------------------------

@dataclass
class UnbalanceResponse:
    """Steady 1X response to the mass unbalance at one body point, over speed.

    The displacement is ``X(t) = Re(x e^(i psi))``, ``Y(t) = Re(y e^(i psi))`` with ``psi`` the spin angle.

    Attributes
    ----------
    speeds_hz : ndarray
    x, y : ndarray (complex)
        1X amplitudes [m]: ``|x|`` is the 0-pk amplitude along X.
    z_body_m : float
        Height of the body point above the CM [m].
    status : list of str
        Per speed: "ok", "beyond clearance" (a bearing plane's 1X radius reaches the clearance: the nonlinear
        model touches down there) or "no periodic solution: ..." (then x, y are 0 there).
    friction : bool
        Pivot friction included (as the equivalent damper of ``steady_response``).
    unbalance_phase : float
        Body angle of the unbalance [rad] (the phase reference of ``phase_lag_deg``).
    """

    speeds_hz: np.ndarray
    x: np.ndarray
    y: np.ndarray
    z_body_m: float
    status: list
    friction: bool
    unbalance_phase: float = 0.0

    @property
    def amplitude_x_0pk_m(self) -> np.ndarray:
        """0-pk 1X amplitude along X [m]."""
        return np.abs(self.x)

    @property
    def amplitude_y_0pk_m(self) -> np.ndarray:
        """0-pk 1X amplitude along Y [m]."""
        return np.abs(self.y)

    @property
    def rro_pkpk_m(self) -> np.ndarray:
        """1X RRO as the dissertation defines RRO: root-sum-square of the pk-pk along X and along Y [m]."""
        return np.hypot(2.0 * np.abs(self.x), 2.0 * np.abs(self.y))

    @property
    def phase_lag_deg(self) -> np.ndarray:
        """Phase lag of the X response behind the unbalance (heavy spot) [deg], in [0, 360)."""
        return np.mod(np.degrees(self.unbalance_phase - np.angle(self.x)), 360.0)

    @property
    def ok(self) -> np.ndarray:
        """True where the response was found (status "ok" or "beyond clearance")."""
        return np.array([not s.startswith("no periodic") for s in self.status])

    def rows(self) -> list[list]:
        """Table rows: speed [rpm], 1X 0-pk X and Y [um], 1X RRO pk-pk [um], phase lag [deg], status."""
        return [[60.0 * s, ax * 1e6, ay * 1e6, r * 1e6, ph, st] for s, ax, ay, r, ph, st in zip(
            self.speeds_hz, self.amplitude_x_0pk_m, self.amplitude_y_0pk_m, self.rro_pkpk_m, self.phase_lag_deg,
            self.status)]

    def to_dict(self) -> dict:
        """JSON-ready form (rpm, um, degrees)."""
        return {"speeds_rpm": (60.0 * self.speeds_hz).tolist(), "z_body_m": self.z_body_m,
                "amplitude_1x_x_0pk_um": (self.amplitude_x_0pk_m * 1e6).tolist(),
                "amplitude_1x_y_0pk_um": (self.amplitude_y_0pk_m * 1e6).tolist(),
                "rro_1x_pkpk_um": (self.rro_pkpk_m * 1e6).tolist(), "phase_lag_deg": self.phase_lag_deg.tolist(),
                "friction": self.friction, "status": list(self.status)}


def unbalance_response(params, speeds_hz, z_body=None, friction=True) -> UnbalanceResponse:
    """Unbalance response (Bode) of the linearised rotor, sliding pivot, at the speeds ``speeds_hz``.

    Parameters
    ----------
    params : dict
        Parameter values (completed with defaults, validated); ``U``, ``l_e``, ``unbalance_phase`` place the
        unbalance.
    speeds_hz : array_like
        Spin speeds [Hz], >= 0.
    z_body : float, optional
        Height of the body point above the CM [m]; default the laser target ``h_laser``.
    friction : bool
        Pivot friction (``mu``) as the equivalent damper of :func:`mb_sim.linear.steady_response` (the run's
        conditions, amplitude-dependent); False: ``mu = 0``.

    Returns
    -------
    UnbalanceResponse

    Examples
    --------
    >>> from mb_sim.params import default_params
    >>> r = unbalance_response(default_params(), [60.5])
    >>> round(float(r.rro_pkpk_m[0]) * 1e6, 1)   # um pk-pk at the laser target
    48.6
    """
    params = check_params(dict(params))
    if not friction:
        params["mu"] = 0.0
    z_body = params["h_laser"] if z_body is None else float(z_body)
    speeds = np.asarray(speeds_hz, dtype=float).ravel()
    x = np.zeros(speeds.size, dtype=complex)
    y = np.zeros(speeds.size, dtype=complex)
    status = []
    try:  # every speed at once (the same responses to round-off); one by one when a speed has none
        responses = steady_response_batch([{**params, "speed_hz": float(speed)} for speed in speeds])
    except ParameterError:
        responses = [None] * speeds.size
    for i, speed in enumerate(speeds):
        response = responses[i]
        if response is None:
            try:
                response = steady_response({**params, "speed_hz": float(speed)})
            except ParameterError as error:
                status.append(f"no periodic solution: {error}")
                continue
        q = response.amplitudes.get(1)
        if q is None:
            status.append("ok")
            continue
        x[i], y[i] = _at(q, z_body)
        radii = [(abs(a + 1j * b) + abs(a - 1j * b)) / 2.0  # semi-major axis of the plane's orbit
                 for a, b in (_at(q, params["l_up"]), _at(q, -params["l_low"]))]
        status.append("beyond clearance" if max(radii) >= params["clearance"] else "ok")
    return UnbalanceResponse(speeds, x, y, z_body, status, bool(friction), float(params["unbalance_phase"]))


# --- amplification factor (half-power) and separation margin ---------------------------------------------------

@dataclass
class HalfPower:
    """A response peak and its half-power points (API 684).

    Attributes
    ----------
    peak_hz, peak_amplitude : float or None
        Speed and amplitude of the peak (the amplitude's unit).
    lower_hz, upper_hz : float or None
        ``N_1 < N_c1 < N_2`` where the amplitude is ``peak / sqrt(2)``.
    amplification_factor : float or None
        ``N_c1 / (N_2 - N_1)``.
    status : str
        "ok", "no peak inside the range" or "half-power point outside the range" (the peak too flat or too near
        an end of the curve for the method).
    """

    peak_hz: float | None
    peak_amplitude: float | None
    lower_hz: float | None
    upper_hz: float | None
    amplification_factor: float | None
    status: str

    def to_dict(self) -> dict:
        """JSON-ready form (rpm)."""
        def rpm(v):
            return None if v is None else 60.0 * v

        return {"peak_speed_rpm": rpm(self.peak_hz), "peak_amplitude": self.peak_amplitude,
                "half_power_speeds_rpm": [rpm(self.lower_hz), rpm(self.upper_hz)],
                "amplification_factor": self.amplification_factor, "status": self.status}


def _crossing(speeds, amplitudes, level, start, step, response):
    """First speed from index ``start`` going ``step`` where the amplitude falls to ``level`` (interpolated)."""
    i = start
    while 0 <= i + step < len(speeds):
        j = i + step
        if amplitudes[j] <= level < amplitudes[i]:
            a, b = (speeds[j], speeds[i]) if step < 0 else (speeds[i], speeds[j])
            if response is not None:
                return float(brentq(lambda s: response(s) - level, a, b, xtol=1e-12 * max(b, 1.0)))
            fa, fb = (amplitudes[j], amplitudes[i]) if step < 0 else (amplitudes[i], amplitudes[j])
            return float(a + (level - fa) * (b - a) / (fb - fa))
        i = j
    return None


def half_power(speeds_hz, amplitudes, near_hz=None, response=None) -> HalfPower:
    """Amplification factor of a response peak by the half-power method (API 684).

    Parameters
    ----------
    speeds_hz, amplitudes : array_like
        A sampled response curve (amplitudes of one kind, e.g. 0-pk), speeds increasing; None or NaN samples
        are left out.
    near_hz : float, optional
        Take the local maximum nearest this speed (e.g. a critical speed); default the largest sample.
    response : callable, optional
        ``response(speed_hz) -> amplitude``: when given, the peak and the half-power points are refined on it
        (bounded minimisation, Brent's method) instead of interpolated between samples.

    Returns
    -------
    HalfPower

    Examples
    --------
    >>> s = np.linspace(0.5, 1.5, 2001)
    >>> a = 1.0 / np.abs(1.0 - s**2 + 2j * 0.05 * s)      # one degree of freedom, zeta 0.05
    >>> round(half_power(s, a).amplification_factor, 2)   # 1 / (2 zeta) = 10 to O(zeta^2)
    9.95
    """
    speeds = np.array([np.nan if v is None else v for v in np.ravel(np.asarray(speeds_hz, dtype=object))], float)
    values = np.array([np.nan if v is None else v for v in np.ravel(np.asarray(amplitudes, dtype=object))], float)
    keep = np.isfinite(speeds) & np.isfinite(values)
    speeds, values = speeds[keep], values[keep]
    if speeds.size < 3:
        return HalfPower(None, None, None, None, None, "no peak inside the range")
    inner = np.nonzero((values[1:-1] >= values[:-2]) & (values[1:-1] >= values[2:]) & (values[1:-1] > 0))[0] + 1
    if inner.size == 0:
        return HalfPower(None, None, None, None, None, "no peak inside the range")
    if near_hz is None:
        k = int(inner[np.argmax(values[inner])])
    else:
        k = int(inner[np.argmin(np.abs(speeds[inner] - near_hz))])
    if response is not None:
        found = minimize_scalar(lambda s: -response(s), bounds=(speeds[k - 1], speeds[k + 1]), method="bounded",
                                options={"xatol": 1e-10 * speeds[k]})
        peak_hz, peak = float(found.x), float(-found.fun)
    else:  # parabola through the three samples around the largest
        s0, s1, s2 = speeds[k - 1:k + 2]
        a0, a1, a2 = values[k - 1:k + 2]
        denominator = (s0 - s1) * (s0 - s2) * (s1 - s2)
        curvature = (s2 * (a1 - a0) + s1 * (a0 - a2) + s0 * (a2 - a1)) / denominator
        slope = (s2**2 * (a0 - a1) + s1**2 * (a2 - a0) + s0**2 * (a1 - a2)) / denominator
        peak_hz, peak = float(s1), float(a1)
        if curvature < 0.0:
            vertex = -slope / (2.0 * curvature)
            if s0 <= vertex <= s2:
                peak_hz = float(vertex)
                peak = float(curvature * vertex**2 + slope * vertex
                             + (a0 - curvature * s0**2 - slope * s0))
    level = peak * _HALF_POWER
    lower = _crossing(speeds, values, level, k, -1, response)
    upper = _crossing(speeds, values, level, k, 1, response)
    if lower is None or upper is None or upper <= lower:
        return HalfPower(peak_hz, peak, lower, upper, None, "half-power point outside the range")
    return HalfPower(peak_hz, peak, lower, upper, peak_hz / (upper - lower), "ok")


def required_separation_margin(amplification_factor, below_operating: bool):
    """Separation margin [%] API 684 asks for a critical speed (API 617's rule), or None when AF is unknown.

    ``AF < 2.5``: critically damped, 0 (none required).  Otherwise, a critical below the operating speed:
    ``min(16, 17 (1 - 1 / (AF - 1.5)))`` % of the minimum operating speed; above it: ``min(26, 10 + 17 (1 - 1 /
    (AF - 1.5)))`` % of the maximum continuous speed.

    Examples
    --------
    >>> round(required_separation_margin(7.7, below_operating=True), 2)
    14.26
    """
    if amplification_factor is None or not math.isfinite(amplification_factor):
        return None
    if amplification_factor < API_AF_CRITICALLY_DAMPED:
        return 0.0
    term = 17.0 * (1.0 - 1.0 / (amplification_factor - 1.5))
    return min(16.0, term) if below_operating else min(26.0, 10.0 + term)


@dataclass
class CriticalSpeedMargin:
    """One forward critical speed: its response peak, amplification factor and separation margin.

    Attributes
    ----------
    critical_speed_hz : float
        Where a forward whirl frequency of the linear model meets the 1X line.
    conditions : str
        What the response was computed with (pivot friction or not).
    half_power : HalfPower
        On the unbalance response at ``z_body_m`` (the laser target by default).
    rated_speed_hz : float
    separation_margin_percent : float
        ``100 |N_c - N_rated| / N_rated``, with ``N_c`` the response peak (the critical speed when there is none).
    required_percent : float or None
        :func:`required_separation_margin` of the amplification factor.
    meets : bool or None
        ``separation_margin_percent >= required_percent`` (None when the requirement is unknown).
    status : str
    """

    critical_speed_hz: float
    conditions: str
    half_power: HalfPower
    rated_speed_hz: float
    separation_margin_percent: float
    required_percent: float | None
    meets: bool | None
    z_body_m: float
    status: str = "ok"

    @property
    def below_rated(self) -> bool:
        return self.critical_speed_hz < self.rated_speed_hz

    def to_dict(self) -> dict:
        """JSON-ready form (rpm, %)."""
        return {"critical_speed_rpm": 60.0 * self.critical_speed_hz, "conditions": self.conditions,
                **self.half_power.to_dict(), "rated_speed_rpm": 60.0 * self.rated_speed_hz,
                "below_rated": self.below_rated, "separation_margin_percent": self.separation_margin_percent,
                "required_separation_margin_percent": self.required_percent, "meets_api_684": self.meets,
                "z_body_m": self.z_body_m, "status": self.status}


def critical_speed_margins(params, rated_speed_hz=None, friction=True, z_body=None, max_speed_hz=500.0,
                           n_grid=241) -> list[CriticalSpeedMargin]:
    """Amplification factor and separation margin of every forward critical speed below ``max_speed_hz``.

    Parameters
    ----------
    params : dict
    rated_speed_hz : float, optional
        The rated (operating) speed [Hz]; default the ``speed_hz`` parameter.
    friction : bool
        As in :func:`unbalance_response`.
    z_body : float, optional
        Where the response is taken (default the laser target, the rig's probe).
    max_speed_hz : float
        End of the critical-speed search.
    n_grid : int
        Samples of the response between 0.3 and 3 times each critical speed before refining.

    Returns
    -------
    list of CriticalSpeedMargin
        By increasing critical speed (empty when there is none).

    Examples
    --------
    >>> from mb_sim.params import default_params
    >>> [round(m.critical_speed_hz * 60.0) for m in critical_speed_margins(default_params(), friction=False)]
    [1384]
    """
    from .linear import critical_speeds

    params = check_params(dict(params))
    rated = params["speed_hz"] if rated_speed_hz is None else float(rated_speed_hz)
    mu = params["mu"] if friction else 0.0
    conditions = (f"pivot friction mu = {mu:g} as the equivalent damper at the contact, U = {params['U']:g} kg m"
                  if mu > 0.0 else "pivot sliding freely (mu = 0): bearing damping only")
    out = []
    found_speeds = []
    for critical in critical_speeds(params, max_speed_hz=max_speed_hz):
        if any(math.isclose(critical, s, rel_tol=1e-6) for s in found_speeds):
            continue  # two whirl branches meeting 1X at one speed (e.g. symmetric bearings): one resonance
        found_speeds.append(critical)
        grid = np.linspace(0.3 * critical, 3.0 * critical, int(n_grid))
        curve = unbalance_response(params, grid, z_body, friction)

        def amplitude(speed, curve=curve):
            return float(unbalance_response(params, [speed], curve.z_body_m, friction).amplitude_x_0pk_m[0])

        found = half_power(grid, curve.amplitude_x_0pk_m, near_hz=critical, response=amplitude)
        speed = found.peak_hz if found.peak_hz is not None else critical
        margin = 100.0 * abs(speed - rated) / rated if rated > 0 else float("inf")
        required = required_separation_margin(found.amplification_factor, speed < rated)
        meets = None if required is None else bool(margin >= required)
        status = found.status if found.status != "ok" else (
            "beyond clearance near the peak" if "beyond clearance" in curve.status else "ok")
        out.append(CriticalSpeedMargin(float(critical), conditions, found, rated, margin, required, meets,
                                       curve.z_body_m, status))
    return out


# --- mode shapes --------------------------------------------------------------------------------------------------

@dataclass
class ModeShape:
    """One mode as the whirl orbit of the rotor axis along its length.

    At the station ``z`` the axis point moves as ``X(t) = Re(x e^(lambda t))``, ``Y(t) = Re(y e^(lambda t))``;
    shapes are scaled so that the largest orbit's semi-major axis is 1 and that station's ``x`` is real positive.

    Attributes
    ----------
    frequency_hz, zeta : float
        Damped natural frequency and damping ratio.
    whirl : str
        "forward", "backward", or "planar" (no spin: forward and backward coincide; the shape is given in the X-Z
        plane).
    kind : str
        "cylindrical" (translation's kinetic energy ``m |X|^2`` larger than the tilt's ``It |tilt|^2``) or
        "conical".
    eigenvalue : complex
    coordinates : ndarray (complex)
        The shape in ``[X, Y, tilt_x, tilt_y]`` (same scale).
    stations : dict of str to (float, complex, complex)
        Station name -> (height above the CM [m], x, y).
    """

    frequency_hz: float
    zeta: float
    whirl: str
    kind: str
    eigenvalue: complex
    coordinates: np.ndarray = field(repr=False)
    stations: dict = field(repr=False)

    def orbit(self, name, n=65):
        """One whirl period of the station ``name`` (damping left out): X, Y arrays of ``n`` points."""
        _, x, y = self.stations[name]
        phase = np.exp(1j * np.linspace(0.0, 2.0 * math.pi, n))
        return (x * phase).real, (y * phase).real

    def station_whirl(self, name) -> str:
        """"forward", "backward" or "planar" for one station's orbit."""
        _, x, y = self.stations[name]
        forward, backward = abs(x + 1j * y), abs(x - 1j * y)
        if abs(forward - backward) <= 1e-6 * (forward + backward):
            return "planar"
        return "forward" if forward > backward else "backward"

    def semi_axes(self, name) -> tuple[float, float]:
        """Semi-major and semi-minor axis of the station's orbit (the shape's scale)."""
        _, x, y = self.stations[name]
        forward, backward = abs(x + 1j * y) / 2.0, abs(x - 1j * y) / 2.0
        return forward + backward, abs(forward - backward)

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {"frequency_hz": self.frequency_hz, "zeta": self.zeta, "whirl": self.whirl, "kind": self.kind,
                "stations": {name: {"z_m": z, "x": [x.real, x.imag], "y": [y.real, y.imag],
                                    "semi_axes": list(self.semi_axes(name)), "whirl": self.station_whirl(name)}
                             for name, (z, x, y) in self.stations.items()}}


def _planar(shapes):
    """The combination of two degenerate shapes that moves in the X-Z plane only (Y, tilt_x, Y_a removed)."""
    v = np.column_stack(shapes)
    off_plane = [i for i in (1, 2, 5) if i < v.shape[0]]
    _, _, vh = np.linalg.svd(v[off_plane])
    return v @ vh[-1].conj()


def mode_shapes(params, speed_hz=None, pivot="sliding"):
    """Mode shapes of the linearised rotor at one speed, as whirl orbits at :func:`stations`.

    Parameters
    ----------
    params : dict
    speed_hz : float, optional
        Spin speed [Hz]; default the ``speed_hz`` parameter.  At 0 (and no cross-coupling) each frequency is a
        degenerate pair; it is given once, as the planar shape in the X-Z plane.
    pivot : {"sliding", "stuck"}

    Returns
    -------
    list of ModeShape
        By increasing frequency.

    Examples
    --------
    >>> from mb_sim.params import default_params
    >>> [(m.kind, m.whirl) for m in mode_shapes({**default_params(), "mu": 0.0}, 0.0)]
    [('conical', 'planar'), ('cylindrical', 'planar')]
    """
    result = modal(params, speed_hz, pivot)
    params = check_params(dict(params))
    modes = list(result.modes)
    groups = []
    for mode in modes:
        if groups and groups[-1][0].whirl == "none" and mode.whirl == "none" and math.isclose(
                mode.frequency_hz, groups[-1][0].frequency_hz, rel_tol=1e-7):
            groups[-1].append(mode)
        else:
            groups.append([mode])
    out = []
    for group in groups:
        mode = group[0]
        q = np.asarray(mode.shape, dtype=complex)
        if mode.whirl == "none":
            q = _planar([m.shape for m in group]) if len(group) > 1 else q
        points = {name: (z, *_at(q, z)) for name, z in stations(params).items()}
        sizes = {name: abs(x + 1j * y) / 2.0 + abs(x - 1j * y) / 2.0 for name, (_, x, y) in points.items()}
        biggest = max(sizes, key=sizes.get)
        _, x0, _ = points[biggest]
        scale = (abs(x0) / x0 if abs(x0) > 1e-12 * sizes[biggest] else 1.0) / sizes[biggest]
        q = q * scale
        points = {name: (z, x * scale, y * scale) for name, (z, x, y) in points.items()}
        translation = params["m"] * (abs(q[0]) ** 2 + abs(q[1]) ** 2)
        rotation = params["It"] * (abs(q[2]) ** 2 + abs(q[3]) ** 2)
        out.append(ModeShape(mode.frequency_hz, mode.zeta, "planar" if mode.whirl == "none" else mode.whirl,
                             "cylindrical" if translation >= rotation else "conical", mode.eigenvalue, q, points))
    return out


def rotordynamic_summary(params, rated_speed_hz=None) -> dict:
    """JSON-ready critical-speed margins (with and without pivot friction) and the modes at rest and rated speed.

    Parameters
    ----------
    params : dict
    rated_speed_hz : float, optional
        Default the ``speed_hz`` parameter.

    Returns
    -------
    dict
        ``rated_speed_rpm``, ``critical_speeds`` (one entry per forward critical speed and condition, see
        :meth:`CriticalSpeedMargin.to_dict`), ``modes_at_rest`` and ``modes_at_rated`` (frequency, damping ratio,
        whirl, kind), ``status``.

    Examples
    --------
    >>> from mb_sim.params import default_params
    >>> summary = rotordynamic_summary(default_params())
    >>> [round(c["amplification_factor"], 1) for c in summary["critical_speeds"]]   # with friction, mu = 0
    [2.5, 7.6]
    """
    params = check_params(dict(params))
    rated = params["speed_hz"] if rated_speed_hz is None else float(rated_speed_hz)
    margins = []
    for friction in ((True, False) if params["mu"] > 0.0 else (False,)):
        margins += [m.to_dict() for m in critical_speed_margins(params, rated, friction=friction)]
    margins.sort(key=lambda m: m["critical_speed_rpm"])

    def modes(speed):
        return [{"frequency_hz": m.frequency_hz, "zeta": m.zeta, "whirl": m.whirl, "kind": m.kind}
                for m in mode_shapes(params, speed)]

    return {"rated_speed_rpm": 60.0 * rated, "critical_speeds": margins, "modes_at_rest": modes(0.0),
            "modes_at_rated": modes(rated), "amplitude_kind": "1X 0-pk along X at the laser target",
            "status": "ok"}
