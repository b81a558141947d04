"""Linearised rotor model: modes, Campbell diagram and critical speeds.

Derived by hand from the physics of MODEL.md, independently of the nonlinear kernel (a unit test compares it
with a numerical Jacobian of the kernel's right-hand side).  Coordinates ``q = [X, Y, tilt_x, tilt_y]``: CM
position and the small tilts about inertial X and Y; the rotor axis then points along
``(tilt_y, -tilt_x, 1)``.  Equations::

    M q'' + (C + Omega G) q' + K q = 0

- ``M = diag(m, m, It, It)``;
- bearings at body ``z = l_up, -l_low``: the plane point is ``p = B q`` with
  ``B = [[1, 0, 0, z], [0, 1, -z, 0]]``, so ``K += B^T K_b B``, ``C += c B^T B``, with each plane's
  ``K_b = [[k, k_c], [-k_c, k (1 - a)]]`` (``a`` its stiffness asymmetry ``k_asym_up`` or ``k_asym_low``,
  ``mb_sim.elements.bearing``: the steady response of an asymmetric bearing is an ellipse, which the complex
  amplitudes of X and Y hold);
- pivot normal force ``N = m g + Fa`` at the contact below the sphere centre ``l3 - r_f`` under the CM: a
  negative tilt stiffness ``-N (l3 - r_f)`` on both tilts;
- gyroscopics from the polar angular momentum ``Ip Omega`` along the tilted axis:
  ``It tilt_x'' + Ip Omega tilt_y' = T_X``, ``It tilt_y'' - Ip Omega tilt_x' = T_Y``;
- bias magnet (``mb_sim.elements.absorber``): its pull ``bias_force`` lowers the pivot load to ``N = m g + Fa -
  bias_force`` and, acting upward at the shaft top ``z_a = absorber_height``, adds ``+bias_force z_a`` to both
  tilt stiffnesses; with ``absorber_mass > 0`` the magnet position ``X_a, Y_a`` joins the coordinates
  (``[X, Y, tilt_x, tilt_y, X_a, Y_a]``), with the mount spring and damper to the base and the coupling spring
  ``absorber_coupling`` on ``(X_a, Y_a) - B_a q``, ``B_a`` the shaft-top point.

Pivot conditions: "sliding" (no lateral force at the pivot, i.e. mu = 0: the conditions of the dissertation's
identification) and "stuck" (the material point of contact, body point ``-l3``, pinned: ``X = l3 tilt_y``,
``Y = -l3 tilt_x``, rolling on the sphere).  Friction while sliding with mu > 0 is not linearisable and is left
out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .elements.bearing import bearing_asymmetries, bearing_plane_offsets, plane_stiffness
from .elements.pivot import lateral_friction_scale
from .params import ParameterError, absorber_active, check_params, pivot_load

PIVOTS = ("sliding", "stuck")
COORDINATES = ("X", "Y", "tilt_x", "tilt_y")
ABSORBER_COORDINATES = ("X_a", "Y_a")


def coordinate_names(params):
    """Names of the linear coordinates: the rotor's four, then the bias magnet's two when it has mass."""
    return COORDINATES + ABSORBER_COORDINATES if absorber_active(params) else COORDINATES


def _checked(params, speed_hz):
    """Validated parameters and the speed to use: ``speed_hz``, else the ``speed_hz`` parameter [Hz]."""
    params = check_params(dict(params))
    speed_hz = params["speed_hz"] if speed_hz is None else float(speed_hz)
    if not (math.isfinite(speed_hz) and speed_hz >= 0.0):
        raise ParameterError(f"speed_hz = {speed_hz!r}: must be a finite number >= 0")
    return params, speed_hz


def _padded(matrix_or_vector, n):
    """Zero-pad the rotor-coordinate columns (last axis, length 4) of ``matrix_or_vector`` to ``n``."""
    array = np.asarray(matrix_or_vector)
    if array.shape[-1] == n:
        return array
    out = np.zeros(array.shape[:-1] + (n,), dtype=array.dtype)
    out[..., :array.shape[-1]] = array
    return out


def _full_shape(shape, params, pivot):
    """Displacement shape in ``coordinate_names(params)`` order (stuck: X, Y from the pin)."""
    if pivot != "stuck":
        return shape
    l3 = params["l3"]
    return np.concatenate([[l3 * shape[1], -l3 * shape[0], shape[0], shape[1]], shape[2:]])


def linear_matrices(params, speed_hz, pivot="sliding"):
    """Mass, damping, gyroscopic and stiffness matrices of the linearised rotor.

    Parameters
    ----------
    params : dict
    speed_hz : float
        Spin speed [Hz].
    pivot : {"sliding", "stuck"}

    Returns
    -------
    M, D, K : ndarray
        ``D = C + Omega G`` includes the gyroscopic matrix at the spin rate.  Coordinates ``[X, Y, tilt_x,
        tilt_y]`` (sliding) or ``[tilt_x, tilt_y]`` (stuck), followed by ``[X_a, Y_a]`` with an absorber.
    """
    if pivot not in PIVOTS:
        raise ParameterError(f"pivot {pivot!r}: allowed values are {', '.join(PIVOTS)}")
    m, it, ip = params["m"], params["It"], params["Ip"]
    c = params["c"]
    mass = np.diag([m, m, it, it])
    damping = np.zeros((4, 4))
    stiffness = np.zeros((4, 4))
    for z, asymmetry in zip(bearing_plane_offsets(params), bearing_asymmetries(params)):
        b = np.array([[1.0, 0.0, 0.0, z], [0.0, 1.0, -z, 0.0]])
        stiffness += b.T @ plane_stiffness(params, asymmetry) @ b
        damping += c * b.T @ b
    tilt_stiffness = params["bias_force"] * params["absorber_height"] \
        - pivot_load(params) * (params["l3"] - params["r_f"])
    stiffness[2, 2] += tilt_stiffness
    stiffness[3, 3] += tilt_stiffness
    omega = 2.0 * math.pi * speed_hz
    gyroscopic = np.zeros((4, 4))
    gyroscopic[2, 3] = ip
    gyroscopic[3, 2] = -ip
    damping = damping + omega * gyroscopic
    l3 = params["l3"]
    to_rotor = np.array([[0.0, l3], [-l3, 0.0], [1.0, 0.0], [0.0, 1.0]]) if pivot == "stuck" else np.eye(4)
    if absorber_active(params):
        mass, damping, stiffness = _with_absorber(params, mass, damping, stiffness)
        to_rotor = np.block([[to_rotor, np.zeros((4, 2))], [np.zeros((2, to_rotor.shape[1])), np.eye(2)]])
    if pivot == "stuck":
        t = to_rotor
        return t.T @ mass @ t, t.T @ damping @ t, t.T @ stiffness @ t
    return mass, damping, stiffness


def _with_absorber(params, mass, damping, stiffness):
    """Append the bias magnet's coordinates ``X_a, Y_a`` to the rotor matrices (``mb_sim.elements.absorber``)."""
    z = params["absorber_height"]
    shaft_top = np.array([[1.0, 0.0, 0.0, z], [0.0, 1.0, -z, 0.0]])
    relative = np.hstack([-shaft_top, np.eye(2)])  # (X_a, Y_a) - shaft-top point
    magnet = np.hstack([np.zeros((2, 4)), np.eye(2)])

    def extended(matrix):
        out = np.zeros((6, 6))
        out[:4, :4] = matrix
        return out

    mass = extended(mass) + params["absorber_mass"] * magnet.T @ magnet
    damping = extended(damping) + params["absorber_damping"] * magnet.T @ magnet
    stiffness = extended(stiffness) + params["absorber_stiffness"] * magnet.T @ magnet \
        + params["absorber_coupling"] * relative.T @ relative
    return mass, damping, stiffness


def state_matrix(params, speed_hz, pivot="sliding"):
    """First-order state matrix ``A`` of ``z' = A z`` with ``z = [q, q']``."""
    mass, damping, stiffness = linear_matrices(params, speed_hz, pivot)
    n = mass.shape[0]
    inverse = np.linalg.inv(mass)
    return np.block([[np.zeros((n, n)), np.eye(n)], [-inverse @ stiffness, -inverse @ damping]])


@dataclass
class Mode:
    """One mode of the linearised rotor.

    Attributes
    ----------
    frequency_hz : float
        Damped natural frequency |Im lambda| / 2 pi.
    zeta : float
        Damping ratio -Re lambda / |lambda|.
    whirl : str
        "forward", "backward" or "none" (no spin and no cross-coupling: planar, degenerate pairs).
    eigenvalue : complex
    shape : ndarray (complex)
        Displacement part of the eigenvector, in ``[X, Y, tilt_x, tilt_y]`` (stuck: X, Y from the pin), then
        ``[X_a, Y_a]`` with an absorber.
    """

    frequency_hz: float
    zeta: float
    whirl: str
    eigenvalue: complex
    shape: np.ndarray = field(repr=False)

    @property
    def undamped_hz(self) -> float:
        """|lambda| / 2 pi."""
        return abs(self.eigenvalue) / (2.0 * math.pi)

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {"frequency_hz": self.frequency_hz, "zeta": self.zeta, "whirl": self.whirl,
                "eigenvalue": [self.eigenvalue.real, self.eigenvalue.imag],
                "shape": {name: [v.real, v.imag]
                          for name, v in zip(COORDINATES + ABSORBER_COORDINATES, self.shape)}}


@dataclass
class ModalResult:
    """Modes of the linearised rotor at one speed and pivot condition."""

    speed_hz: float
    pivot: str
    modes: list
    critical_speeds_hz: list = field(default_factory=list)
    backward_critical_speeds_hz: list = field(default_factory=list)
    status: str = "ok"

    @property
    def stable(self) -> bool:
        """True when every eigenvalue has a negative real part."""
        return all(mode.eigenvalue.real < 0 for mode in self.modes)

    def to_dict(self) -> dict:
        """JSON-ready form with the keys of the ``./rig modal`` contract."""
        return {
            "speed_rpm": self.speed_hz * 60.0,
            "speed_hz": self.speed_hz,
            "pivot": self.pivot,
            "modes": [mode.to_dict() for mode in self.modes],
            "critical_speeds_rpm": [s * 60.0 for s in self.critical_speeds_hz],
            "backward_critical_speeds_rpm": [s * 60.0 for s in self.backward_critical_speeds_hz],
            "stable": self.stable,
            "status": self.status,
        }


def _whirl(shape, speed_hz, params, radius):
    if speed_hz == 0.0 and params["k_c"] == 0.0:
        return "none"
    x, y, tilt_x, tilt_y = shape[:4]
    # translation and axis direction (tilt_y, -tilt_x) as complex whirl amplitudes, weighted by inertia
    forward = abs(x + 1j * y) ** 2 + radius**2 * abs(tilt_y - 1j * tilt_x) ** 2
    backward = abs(x - 1j * y) ** 2 + radius**2 * abs(tilt_y + 1j * tilt_x) ** 2
    if abs(forward - backward) <= 1e-9 * (forward + backward):
        return "none"
    return "forward" if forward > backward else "backward"


def modal(params, speed_hz=None, pivot="sliding") -> ModalResult:
    """Modes of the linearised rotor.

    Parameters
    ----------
    params : dict
        Parameter values (completed with defaults, validated).
    speed_hz : float, optional
        Spin speed [Hz]; default the ``speed_hz`` parameter.
    pivot : {"sliding", "stuck"}
        Pivot condition (see module docstring).

    Returns
    -------
    ModalResult
        Modes with Im lambda > 0, by increasing frequency, and the forward critical speeds (sliding pivot).
    """
    params, speed_hz = _checked(params, speed_hz)
    eigenvalues, vectors = np.linalg.eig(state_matrix(params, speed_hz, pivot))
    n = len(eigenvalues) // 2
    radius = math.sqrt(params["It"] / params["m"])
    modes = []
    for value, vector in zip(eigenvalues, vectors.T):
        if value.imag <= 0.0:
            continue
        shape = _full_shape(vector[:n], params, pivot)
        weights = np.ones(len(shape))
        weights[2:4] = radius
        shape = shape / shape[np.argmax(np.abs(shape) * weights)]
        modes.append(Mode(float(value.imag / (2.0 * math.pi)), float(-value.real / abs(value)),
                          _whirl(shape, speed_hz, params, radius), complex(value), shape))
    modes.sort(key=lambda mode: mode.frequency_hz)
    forward, backward = critical_speeds(params, pivot=pivot, split=True)
    return ModalResult(speed_hz, pivot, modes, forward, backward)


@dataclass
class CampbellResult:
    """Whirl frequencies over spin speed."""

    speeds_hz: np.ndarray
    frequencies_hz: np.ndarray  # (n_speeds, n_modes), sorted per speed
    whirl: list  # per speed, list of whirl labels
    critical_speeds_hz: list
    pivot: str

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {"speeds_rpm": (self.speeds_hz * 60.0).tolist(), "frequencies_hz": self.frequencies_hz.tolist(),
                "whirl": self.whirl, "critical_speeds_rpm": [s * 60.0 for s in self.critical_speeds_hz],
                "pivot": self.pivot}

    def plot_campbell(self, ax=None):
        """Campbell diagram: whirl frequencies (forward solid, backward dashed) and the 1X line."""
        if ax is None:
            import matplotlib.pyplot as plt

            _, ax = plt.subplots()
        rpm = self.speeds_hz * 60.0
        for j in range(self.frequencies_hz.shape[1]):
            labels = [w[j] for w in self.whirl]
            style = "--" if labels.count("backward") > labels.count("forward") else "-"
            sense = "backward" if style == "--" else "forward"
            ax.plot(rpm, self.frequencies_hz[:, j], style, label=f"mode {j + 1} ({sense})")
        ax.plot(rpm, self.speeds_hz, "k:", label="1X")
        for speed in self.critical_speeds_hz:
            ax.plot(speed * 60.0, speed, "ro")
        ax.set_xlabel("spin speed [rpm]")
        ax.set_ylabel("whirl frequency [Hz]")
        ax.legend(fontsize="small")
        return ax


def modal_frequencies(params, speed_hz, pivot="sliding"):
    """Sorted damped frequencies [Hz] and whirl labels at one speed (no validation; for sweeps)."""
    eigenvalues, vectors = np.linalg.eig(state_matrix(params, speed_hz, pivot))
    n = len(eigenvalues) // 2
    radius = math.sqrt(params["It"] / params["m"])
    items = []
    for value, vector in zip(eigenvalues, vectors.T):
        if value.imag > 0.0:
            shape = _full_shape(vector[:n], params, pivot)
            items.append((value.imag / (2.0 * math.pi), _whirl(shape, speed_hz, params, radius)))
    items.sort()
    return np.array([f for f, _ in items]), [w for _, w in items]


def campbell(params, speeds_hz, pivot="sliding") -> CampbellResult:
    """Whirl frequencies over the spin speeds ``speeds_hz`` [Hz]."""
    params = check_params(dict(params))
    speeds = np.asarray(speeds_hz, dtype=float)
    rows, labels = [], []
    for speed in speeds:
        frequencies, whirl = modal_frequencies(params, speed, pivot)
        rows.append(frequencies)
        labels.append(whirl)
    width = min(len(r) for r in rows)
    table = np.array([r[:width] for r in rows])
    return CampbellResult(speeds, table, [w[:width] for w in labels], critical_speeds(params, pivot=pivot), pivot)


def critical_speeds(params, max_speed_hz=500.0, n_grid=400, pivot="sliding", split=False):
    """Spin speeds [Hz] where a whirl frequency equals the running speed (the 1X line).

    A sorted whirl frequency ``f_j(s)`` is followed over a grid of speeds; each sign change of ``f_j(s) - s``
    is refined with Brent's method.

    Returns
    -------
    list of float, or (forward, backward) lists when ``split``
    """
    from scipy.optimize import brentq  # here: a process that only simulates does not load scipy.optimize

    params = check_params(dict(params))
    grid = np.linspace(1e-6, max_speed_hz, n_grid)
    tables = [modal_frequencies(params, s, pivot) for s in grid]
    width = min(len(t[0]) for t in tables)
    forward, backward = [], []
    for j in range(width):
        diff = np.array([t[0][j] for t in tables]) - grid
        for i in np.nonzero(np.sign(diff[:-1]) != np.sign(diff[1:]))[0]:
            root = brentq(lambda s: modal_frequencies(params, s, pivot)[0][j] - s, grid[i], grid[i + 1],
                          xtol=1e-10)
            whirl = modal_frequencies(params, root, pivot)[1][j]
            (backward if whirl == "backward" else forward).append(float(root))
    forward.sort()
    backward.sort()
    return (forward, backward) if split else forward


def rotating_force_amplitude(magnitude, phase, z_body):
    """Complex generalised-force amplitude of a forward-rotating horizontal force.

    The force ``magnitude (cos(n Omega t + phase), sin(n Omega t + phase))`` on the body point on the axis
    ``z_body`` above the CM is the real part of ``Q e^(i n Omega t)`` in the coordinates ``[X, Y, tilt_x,
    tilt_y]``, its torque about the CM being ``(-z_body F_Y, z_body F_X)``.
    """
    return magnitude * np.exp(1j * phase) * np.array([1.0, -1.0j, 1.0j * z_body, z_body])


def periodic_forces(params, speed_hz):
    """Generalised-force amplitudes of the forces locked to the spin angle, by order of the spin frequency.

    Returns
    -------
    dict of int to ndarray (complex, 4)
        Order 1: the mass unbalance ``U Omega^2`` at ``l_e`` (MODEL.md 5); orders 2 and 3: the radial unbalanced
        magnetic force ``umf_2x``, ``umf_3x`` at ``l_umf`` (``mb_sim.elements.magnetic_force``).  Orders with zero
        force are left out (all of them at zero speed).  The axial ripple does not enter the lateral model.
        With an absorber the vectors are padded with zeros for ``X_a, Y_a`` (no force acts on the magnet).
    """
    omega = 2.0 * math.pi * speed_hz
    forces = {}
    if omega == 0.0:
        return forces
    n = len(coordinate_names(params))
    if params["U"] != 0.0:
        forces[1] = _padded(rotating_force_amplitude(params["U"] * omega**2, params["unbalance_phase"],
                                                     params["l_e"]), n)
    for order in (2, 3):
        if params[f"umf_{order}x"] != 0.0:
            forces[order] = _padded(rotating_force_amplitude(params[f"umf_{order}x"],
                                                             params[f"umf_{order}x_phase"], params["l_umf"]), n)
    return forces


def _contact_matrices(params):
    """Contact point of the pivot in the linear coordinates: ``v_contact = B_c q' + Omega r_f S q``.

    ``B_c`` maps ``q`` to the horizontal position of the material point at the contact (body point ``-l3``);
    spin adds ``Omega r_f`` times the tilt (the contact lies ``r_f tilt`` off the spin axis).  Zero columns for
    the absorber coordinates.
    """
    l3 = params["l3"]
    n = len(coordinate_names(params))
    contact = np.array([[1.0, 0.0, 0.0, -l3], [0.0, 1.0, l3, 0.0]])
    tilt = np.array([[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
    return _padded(contact, n), _padded(tilt, n)


@dataclass
class SteadyResponse:
    """Steady periodic response of the linearised rotor (sliding pivot) to the forces locked to the spin angle.

    The displacement is ``q(t) = Re(sum_n q_n e^(i n Omega t))`` in ``[X, Y, tilt_x, tilt_y]`` (and ``X_a, Y_a`` of
    the bias magnet with an absorber), spin angle ``Omega t``. Pivot friction (``mu > 0``) enters as the viscous
    damper at the contact point that dissipates what the regularised friction force (``mu N v / sqrt(v^2 +
    v_reg^2)``, or Contensou's with ``pivot_friction = 1``, ``elements.pivot``) dissipates: for the circular
    whirl of one order (an isotropic rotor under a rotating force) the contact speed is constant and that damper
    gives exactly the friction force, so the response is the nonlinear model's periodic solution; with several
    orders the rms contact speed is used (an approximation).

    Attributes
    ----------
    speed_hz : float
    amplitudes : dict of int to ndarray (complex, 4)
        ``q_n`` by order n.
    friction_damping_ns_per_m : float
        Equivalent damping of the pivot friction at the contact [N s/m] (0 when mu = 0).
    contact_speed_m_per_s : float
        Rms sliding speed of the contact point [m/s].
    """

    speed_hz: float
    amplitudes: dict
    friction_damping_ns_per_m: float
    contact_speed_m_per_s: float
    status: str = "ok"

    def state(self, t=0.0):
        """Real displacement and velocity ``q, q'`` at time ``t`` [s] (spin angle ``2 pi speed_hz t``)."""
        omega = 2.0 * math.pi * self.speed_hz
        n = max((len(a) for a in self.amplitudes.values()), default=4)
        q = np.zeros(n)
        rate = np.zeros(n)
        for order, amplitude in self.amplitudes.items():
            phasor = amplitude * np.exp(1j * order * omega * t)
            q += phasor.real
            rate += (1j * order * omega * phasor).real
        return q, rate

    def body_point_amplitude(self, z_body, order=1):
        """Complex X and Y amplitudes [m] (0-pk magnitude) at the body point on the axis ``z_body`` above the CM."""
        x, y, tilt_x, tilt_y = self.amplitudes.get(order, np.zeros(4, dtype=complex))[:4]
        return complex(x + z_body * tilt_y), complex(y - z_body * tilt_x)

    def runout(self, z_body):
        """Pk-pk runout ``(rro_x, rro_y, rro)`` [m] at the body point ``z_body`` (single order: ``2 |amplitude|``).

        With several orders the pk-pk values are taken from one revolution sampled finely.
        """
        omega = 2.0 * math.pi * self.speed_hz
        if omega == 0.0 or not self.amplitudes:
            return 0.0, 0.0, 0.0
        psi = np.linspace(0.0, 2.0 * math.pi, 4096, endpoint=False)
        x = np.zeros_like(psi)
        y = np.zeros_like(psi)
        for order in self.amplitudes:
            ax, ay = self.body_point_amplitude(z_body, order)
            x += (ax * np.exp(1j * order * psi)).real
            y += (ay * np.exp(1j * order * psi)).real
        rro_x, rro_y = float(np.ptp(x)), float(np.ptp(y))
        return rro_x, rro_y, math.hypot(rro_x, rro_y)

    def to_dict(self) -> dict:
        """JSON-ready form (amplitudes as [re, im] per coordinate)."""
        return {"speed_hz": self.speed_hz,
                "amplitudes": {f"{n}X": {name: [v.real, v.imag]
                                         for name, v in zip(COORDINATES + ABSORBER_COORDINATES, q)}
                               for n, q in self.amplitudes.items()},
                "friction_damping_ns_per_m": self.friction_damping_ns_per_m,
                "contact_speed_m_per_s": self.contact_speed_m_per_s, "status": self.status}


def harmonic_response(params, speed_hz, order, force, friction_damping=0.0):
    """Complex amplitude ``q_n`` of the response to ``Re(force e^(i n Omega t))`` (sliding pivot).

    Solves ``(K + c_f Omega r_f B_c^T S - (n Omega)^2 M + i n Omega (D + c_f B_c^T B_c)) q_n = force``, ``D``
    holding the gyroscopics at the spin speed and ``c_f`` the friction damping at the contact.  A rotor force
    of four entries is padded with zeros for the absorber coordinates.
    """
    mass, damping, stiffness = linear_matrices(params, speed_hz)
    contact, tilt = _contact_matrices(params)
    force = _padded(force, mass.shape[0])
    matrix = _dynamic_matrix(mass, damping, stiffness, contact, tilt, 2.0 * math.pi * speed_hz, params["r_f"], order,
                             friction_damping)
    return np.linalg.solve(matrix, force)


def _dynamic_matrix(mass, damping, stiffness, contact, tilt, omega, r_f, order, friction_damping):
    """The matrix of ``harmonic_response``, of one scenario or of many.

    Many: the matrices stacked on leading axes, ``omega``, ``r_f`` and ``friction_damping`` arrays over those axes.
    """
    omega, r_f, friction_damping = (np.asarray(v, dtype=float)[..., None, None] for v in (omega, r_f,
                                                                                        friction_damping))
    frequency = order * omega
    contact_t = np.swapaxes(contact, -1, -2)
    damping = damping + friction_damping * contact_t @ contact
    stiffness = stiffness + friction_damping * omega * r_f * contact_t @ tilt
    return stiffness - frequency**2 * mass + 1j * frequency * damping


def _contact_speed(params, speed_hz, amplitudes):
    contact, tilt = _contact_matrices(params)
    return float(_contact_speed_of(contact, tilt, 2.0 * math.pi * speed_hz, params["r_f"], amplitudes))


def _contact_speed_of(contact, tilt, omega, r_f, amplitudes):
    """Rms sliding speed of the contact for the amplitudes ``{order: q}``, of one scenario or of many.

    Many: the matrices and ``q`` (shape (..., n)) stacked on leading axes, ``omega`` and ``r_f`` arrays over them.
    """
    omega, r_f = (np.asarray(v, dtype=float)[..., None, None] for v in (omega, r_f))
    total = 0.0
    for order, q in amplitudes.items():
        velocity = (1j * order * omega * contact + omega * r_f * tilt) @ q[..., None]
        total = total + 0.5 * np.sum(np.abs(velocity) ** 2, axis=(-2, -1))
    return np.sqrt(total)


def steady_response(params, speed_hz=None) -> SteadyResponse:
    """Steady periodic response to the unbalance (and the other forces locked to the spin angle).

    Parameters
    ----------
    params : dict
        Parameter values (completed with defaults, validated).
    speed_hz : float, optional
        Spin speed [Hz]; default the ``speed_hz`` parameter.

    Returns
    -------
    SteadyResponse
        With pivot friction the contact speed ``v`` solves ``v = speed(c_f(v))``, ``c_f = mu N / sqrt(v^2 +
        v_reg^2)`` for Coulomb's law (``elements.pivot.lateral_friction_scale``), see ``SteadyResponse``; the
        root is bracketed and found by the search of ``steady_response_batch`` (to 1e-15 m/s).
    """
    params, speed_hz = _checked(params, speed_hz)
    return _steady_responses([{**params, "speed_hz": speed_hz}])[0]


def steady_response_batch(params_list) -> list[SteadyResponse]:
    """``steady_response`` of many scenarios (each at its ``speed_hz``), solved for all of them at once.

    The linear systems of every scenario and order are solved as stacked arrays, and the pivot-friction fixed point
    ``v = speed(c_f(v))`` by one bracketed root search over all scenarios (:func:`_bracketed_roots`, to 1e-15 m/s
    or 1e-12 relative, as scipy's ``brentq`` would be asked), so the responses equal those of ``steady_response``
    to round-off.  Each scenario is solved on its own: its response does not depend on the others.

    Parameters
    ----------
    params_list : sequence of dict
        Parameter values of each scenario (completed with defaults and validated, ``check_params_batch``).

    Returns
    -------
    list of SteadyResponse
    """
    from .params import check_params_batch

    return _steady_responses(check_params_batch(params_list))


def _steady_responses(checked) -> list[SteadyResponse]:
    """``steady_response_batch`` of validated parameter sets."""
    responses = [None] * len(checked)
    groups = {}
    for s, params in enumerate(checked):
        groups.setdefault(len(coordinate_names(params)), []).append(s)
    for indices in groups.values():
        for s, response in zip(indices, _steady_group([checked[s] for s in indices])):
            responses[s] = response
    return responses


# the orders of the forces locked to the spin angle (``periodic_forces``)
_ORDERS = (1, 2, 3)


def _steady_group(group) -> list[SteadyResponse]:
    """Steady responses of scenarios with the same linear coordinates (all with or all without the absorber)."""
    speeds = np.array([p["speed_hz"] for p in group])
    matrices = [linear_matrices(p, p["speed_hz"]) for p in group]
    mass, damping, stiffness = (np.array([m[i] for m in matrices]) for i in range(3))
    contact, tilt = (np.array(c) for c in zip(*(_contact_matrices(p) for p in group)))
    n = mass.shape[-1]
    forces = np.zeros((len(group), len(_ORDERS), n), dtype=complex)
    present = np.zeros((len(group), len(_ORDERS)), dtype=bool)
    for s, p in enumerate(group):
        for order, force in periodic_forces(p, speeds[s]).items():
            forces[s, order - 1] = force
            present[s, order - 1] = True
    omega = 2.0 * math.pi * speeds
    r_f = np.array([p["r_f"] for p in group])
    friction_force = np.array([p["mu"] * pivot_load(p) for p in group])
    friction = {name: np.array([p[name] for p in group]) for name in ("friction_v_reg", "a_c", "pivot_friction")}
    # speed 0: no force (periodic_forces), nothing to solve; an identity keeps the stacked solve regular
    still = omega == 0.0
    eye = np.broadcast_to(np.eye(n), mass.shape)

    def solve(index, friction_damping):
        """Amplitudes ``{order: q (len(index), n)}`` of the scenarios ``index`` at the friction dampings given."""
        amplitudes = {}
        for order in _ORDERS:
            matrix = _dynamic_matrix(mass[index], damping[index], stiffness[index], contact[index], tilt[index],
                                     omega[index], r_f[index], order, friction_damping)
            matrix = np.where(still[index, None, None], eye[index], matrix)
            amplitudes[order] = np.linalg.solve(matrix, forces[index, order - 1][..., None])[..., 0]
        return amplitudes

    def speed_of(index, amplitudes):
        return _contact_speed_of(contact[index], tilt[index], omega[index], r_f[index], amplitudes)

    every = np.arange(len(group))
    free = solve(every, np.zeros(len(group)))
    free_speed = speed_of(every, free)
    friction_damping = np.zeros(len(group))
    contact_speed = free_speed.copy()
    # as steady_response: a fixed point to solve where there is friction and a force
    rooted = np.flatnonzero((friction_force != 0.0) & present.any(axis=1) & ~still)
    if rooted.size:
        def damping_at(index, speed):
            columns = {name: values[index] for name, values in friction.items()}
            return friction_force[index] * lateral_friction_scale(columns, speed, omega[index])

        def mismatch(index, speed):
            return speed_of(index, solve(index, damping_at(index, speed))) - speed

        upper = free_speed[rooted].copy()
        high = mismatch(rooted, upper)
        widen = high > 0.0  # more friction moving the contact faster: widen the bracket
        failed = np.zeros(rooted.size, dtype=bool)
        while widen.any():
            upper[widen] *= 2.0
            failed |= widen & (upper > 1e3)
            widen &= ~failed
            high[widen] = mismatch(rooted[widen], upper[widen])
            widen &= high > 0.0
        if failed.any():
            p = group[rooted[np.flatnonzero(failed)[0]]]
            raise ParameterError("steady_response: no periodic solution with pivot friction found "
                                 f"(mu = {p['mu']:g}, speed_hz = {p['speed_hz']:g})")
        speed = _bracketed_roots(lambda i, v: mismatch(rooted[i], v), np.zeros(rooted.size), upper,
                                 mismatch(rooted, np.zeros(rooted.size)), high, xtol=1e-15, rtol=1e-12)
        friction_damping[rooted] = damping_at(rooted, speed)
        contact_speed[rooted] = speed
    amplitudes = solve(every, friction_damping) if rooted.size else free
    return [SteadyResponse(float(speeds[s]), {order: amplitudes[order][s] for order in _ORDERS if present[s, order - 1]
                                              and not still[s]},
                           float(friction_damping[s]), float(contact_speed[s])) for s in range(len(group))]


def _bracketed_roots(f, a, b, fa, fb, xtol, rtol, maxiter=100):
    """Roots of many scalar functions at once, each bracketed by ``a``, ``b`` (``fa``, ``fb`` of opposite signs).

    ``f(index, x)`` gives the values of the functions ``index`` at ``x``.  Illinois' regula falsi (a bisection when
    the secant leaves the bracket), each function on its own and stopped by the criterion of scipy's ``brentq``:
    its value 0, or the bracket within ``xtol + rtol |x|``; the end with the smaller ``|f|`` is returned.

    Raises
    ------
    RuntimeError
        A root not found in ``maxiter`` steps.
    """
    a, b, fa, fb = (np.array(v, dtype=float) for v in (a, b, fa, fb))
    if np.any(np.sign(fa) * np.sign(fb) > 0.0):
        raise ValueError("_bracketed_roots: f(a) and f(b) must have opposite signs")
    for _ in range(maxiter):
        best = np.where(np.abs(fb) <= np.abs(fa), b, a)
        open_ = np.flatnonzero((fb != 0.0) & (fa != 0.0) & (np.abs(b - a) >= xtol + rtol * np.abs(best)))
        if open_.size == 0:
            return best
        ai, bi, fai, fbi = a[open_], b[open_], fa[open_], fb[open_]
        with np.errstate(all="ignore"):
            x = bi - fbi * (bi - ai) / (fbi - fai)
        inside = (x > np.minimum(ai, bi)) & (x < np.maximum(ai, bi))
        x = np.where(inside, x, 0.5 * (ai + bi))
        fx = f(open_, x)
        crossed = np.sign(fx) != np.sign(fbi)  # the root lies between b and x: b becomes the other end
        a[open_] = np.where(crossed, bi, ai)
        fa[open_] = np.where(crossed, fbi, 0.5 * fai)  # Illinois: halve the value kept at the end that stays
        b[open_], fb[open_] = x, fx
    raise RuntimeError(f"_bracketed_roots: no convergence in {maxiter} steps")


@dataclass
class StabilityThreshold:
    """Where the least-damped mode of the linearised rotor crosses the imaginary axis.

    Attributes
    ----------
    name : str
        The varied quantity: "speed_hz" (``instability_onset``) or "k_c" (``critical_cross_coupling``).
    value : float or None
        First value, going up from the start of the search, where a mode becomes unstable (None: none found).
    unit : str
    crossings : list of (float, str)
        Every zero crossing of the largest real part in the searched range, with "destabilising" (stable
        below, unstable above) or "stabilising".
    frequency_hz, whirl : float or None, str or None
        Damped frequency and whirl direction of the mode that goes unstable at ``value``.
    fixed : dict
        The other operating condition (the speed for a k_c threshold, k_c for a speed threshold).
    status : str
        "ok", "stable in range" or "unstable at the start of the range" (then ``value`` is the first
        destabilising crossing after it restabilises, if any).
    """

    name: str
    value: float | None
    unit: str
    crossings: list
    frequency_hz: float | None
    whirl: str | None
    fixed: dict
    status: str

    def to_dict(self) -> dict:
        """JSON-ready form."""
        return {"name": self.name, "value": self.value, "unit": self.unit,
                "crossings": [{"value": v, "kind": kind} for v, kind in self.crossings],
                "frequency_hz": self.frequency_hz, "whirl": self.whirl, "fixed": dict(self.fixed),
                "status": self.status}


def max_real_part(params, speed_hz, pivot="sliding"):
    """Largest real part of the eigenvalues of the linearised rotor [1/s] (no validation; for searches)."""
    return float(np.max(np.linalg.eigvals(state_matrix(params, speed_hz, pivot)).real))


def _threshold(growth, grid, name, unit, fixed, mode_at):
    """First destabilising zero crossing of ``growth`` over ``grid``, refined by Brent's method."""
    from scipy.optimize import brentq

    values = np.array([growth(v) for v in grid])
    crossings = []
    for i in np.nonzero(np.sign(values[:-1]) != np.sign(values[1:]))[0]:
        root = float(brentq(growth, grid[i], grid[i + 1], xtol=1e-12 * max(1.0, abs(grid[i + 1])), rtol=1e-12))
        crossings.append((root, "destabilising" if values[i + 1] > values[i] else "stabilising"))
    onset = next((v for v, kind in crossings if kind == "destabilising"), None)
    status = "ok" if onset is not None else "stable in range"
    if values[0] > 0.0:
        status = "unstable at the start of the range"
    frequency, whirl = (None, None)
    if onset is not None:
        mode = max(mode_at(onset).modes, key=lambda m: m.eigenvalue.real)
        frequency, whirl = mode.frequency_hz, mode.whirl
    return StabilityThreshold(name, onset, unit, crossings, frequency, whirl, fixed, status)


def instability_onset(params, max_speed_hz=500.0, n_grid=200, pivot="sliding") -> StabilityThreshold:
    """Spin speed [Hz] where the least-damped mode's real part crosses zero (eigenvalues, bisection).

    The largest real part is followed over ``n_grid`` speeds from 0 to ``max_speed_hz``; each sign change is
    refined with Brent's method.  With a constant cross-coupled stiffness ``k_c > 0`` the forward modes are
    driven; speed lifts the forward conical frequency and so stabilises it, while ``k_c < 0`` drives the
    backward conical mode whose frequency (and damping) falls with speed: an onset as the speed rises.
    """
    params = check_params(dict(params))
    if not (math.isfinite(max_speed_hz) and max_speed_hz > 0.0):
        raise ParameterError(f"max_speed_hz = {max_speed_hz!r}: must be a positive number")
    grid = np.linspace(0.0, max_speed_hz, int(n_grid))
    return _threshold(lambda s: max_real_part(params, s, pivot), grid, "speed_hz", "Hz", {"k_c": params["k_c"]},
                      lambda s: modal(params, s, pivot))


def critical_cross_coupling(params, speed_hz=None, k_c_max=None, n_grid=200, sign=1.0, pivot="sliding"):
    """Cross-coupled stiffness [N/m, each plane] at which the rotor goes unstable at ``speed_hz``.

    Parameters
    ----------
    params : dict
    speed_hz : float, optional
        Spin speed; default the ``speed_hz`` parameter.
    k_c_max : float, optional
        End of the search (magnitude); default ``2 k``.
    n_grid : int
        Grid points of ``|k_c|`` from 0 to ``k_c_max`` before the bisection; crossings are ordered and labelled
        going away from ``k_c = 0``.
    sign : {1.0, -1.0}
        Search positive ``k_c`` (drives forward whirl) or negative (drives backward whirl).

    Returns
    -------
    StabilityThreshold
        ``value`` signed like ``sign``.
    """
    params, speed_hz = _checked(params, speed_hz)
    if sign not in (1.0, -1.0):
        raise ParameterError(f"sign = {sign!r}: allowed values are 1.0 and -1.0")
    k_c_max = 2.0 * params["k"] if k_c_max is None else float(k_c_max)
    if not (math.isfinite(k_c_max) and k_c_max > 0.0):
        raise ParameterError(f"k_c_max = {k_c_max!r}: must be a positive number of N/m")
    magnitudes = np.linspace(0.0, k_c_max, int(n_grid))

    def growth(magnitude):
        return max_real_part({**params, "k_c": sign * magnitude}, speed_hz, pivot)

    result = _threshold(growth, magnitudes, "k_c", "N/m", {"speed_hz": speed_hz},
                        lambda magnitude: modal({**params, "k_c": sign * magnitude}, speed_hz, pivot))
    result.value = None if result.value is None else sign * result.value
    result.crossings = [(sign * v, kind) for v, kind in result.crossings]
    return result
