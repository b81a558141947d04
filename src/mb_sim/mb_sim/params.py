"""The one parameter table of the rotor simulation.

Every physical and numerical parameter is declared here once, with its unit, its allowed range, its default
(the ``wang2005`` motor of Table 2-1 as fixed by ``MODEL.md``) and where the default comes from.  ROS parameter
descriptors, ``--set NAME=VALUE`` validation, presets, reports and error messages are all built from it.
"""

from __future__ import annotations

import cmath
import difflib
import functools
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .design.magnets import GEOMETRY_NAMES, GeometryError, stiffness_from_geometry

__all__ = [
    "ParamSpec",
    "PARAMS",
    "ParameterError",
    "validate_value",
    "resolve_params",
    "load_preset",
    "list_presets",
    "preset_path",
    "parse_set_args",
    "default_params",
    "check_params",
    "check_params_batch",
    "pivot_load",
    "absorber_active",
]


class ParameterError(ValueError):
    """A parameter name or value that the rig refuses; the message names the parameter, value and what is allowed."""


@dataclass(frozen=True)
class ParamSpec:
    """Declaration of one parameter.

    Attributes
    ----------
    name : str
        Parameter name as used in MODEL.md, presets, ROS parameters and ``--set``.
    unit : str
        SI unit ("-" for dimensionless).
    default : float
        Default value (the ``wang2005`` motor).
    minimum, maximum : float
        Allowed range (finite, so that ROS FloatingPointRange descriptors can be built from them).
    min_inclusive, max_inclusive : bool
        Whether the bounds themselves are allowed.
    description : str
        What the parameter is.
    source : str
        Where the default comes from ("Table 2-1", "Chapter 3", "assumed: not given", ...).
    assumed : bool
        True when the default is an assumption rather than a dissertation value.
    """

    name: str
    unit: str
    default: float
    minimum: float
    maximum: float
    min_inclusive: bool
    max_inclusive: bool
    description: str
    source: str
    assumed: bool

    def allowed(self) -> str:
        """Return the allowed range as text, e.g. ``0 < m <= 100 kg``."""
        lo = "<=" if self.min_inclusive else "<"
        hi = "<=" if self.max_inclusive else "<"
        return f"{self.minimum:g} {lo} {self.name} {hi} {self.maximum:g} {self.unit}"


# Couette drag of the motor air gap (Chapter 3): the 0.7 mm radial gap lies between the stator and the inner surface
# of the Ba-ferrite ring (ID 3.14e-2 m, "inner radius of 1.57e-2 m"; the iron yoke of OD 4.1e-2 m sits outside the
# ring and faces no gap), over the ring's axial length 1.34e-2 m; air viscosity 1.81e-5 Pa s (20 C).  Thin-gap
# Couette torque T = 2 pi mu_air R^3 L omega / gap with R = 1.57e-2 m, so b_v = 2 pi mu_air R^3 L / gap.  (The
# exact two-cylinder Couette torque with the stator at R - gap is 7 % lower; end-face drag is not counted.)
AIR_VISCOSITY = 1.81e-5
FERRITE_INNER_RADIUS = 3.14e-2 / 2.0
FERRITE_LENGTH = 1.34e-2
MOTOR_AIR_GAP = 7e-4


def couette_drag(radius, length, gap, viscosity=AIR_VISCOSITY):
    """Linear spin loss [N m s] of a thin cylindrical air gap: ``2 pi mu_air R^3 L / gap``.

    Parameters
    ----------
    radius : float
        Radius of the rotating surface at the gap [m].
    length : float
        Axial length of the gap [m].
    gap : float
        Radial width of the gap [m].
    viscosity : float
        Dynamic viscosity of the air [Pa s].

    Returns
    -------
    float
        Torque per spin rate [N m s].
    """
    return 2.0 * math.pi * viscosity * radius**3 * length / gap


COUETTE_B_V = couette_drag(FERRITE_INNER_RADIUS, FERRITE_LENGTH, MOTOR_AIR_GAP)

_TABLE = [
    # name, unit, default, min, max, min_incl, max_incl, description, source, assumed
    ("m", "kg", 0.071, 0.0, 100.0, False, True, "rotor mass", "Table 2-1", False),
    ("Ip", "kg m^2", 2.092e-5, 0.0, 1.0, False, True, "polar moment of inertia about the spin axis",
     "Table 2-1", False),
    ("It", "kg m^2", 1.254e-5, 0.0, 1.0, False, True, "transverse moment of inertia about x and y through the CM",
     "Table 2-1", False),
    ("speed_hz", "Hz", 60.5, 0.0, 2000.0, True, True, "commanded spin speed of the rotor",
     "Table 2-1 (rated 3840 rpm elsewhere)", False),
    ("mu", "-", 0.01, 0.0, 2.0, True, True, "Coulomb friction coefficient of the pivot on the thrust plate",
     "Table 2-1", False),
    ("Fa", "N", 1.887, 0.0, 1000.0, True, True,
     "axial preload (magnetic offset of the bearing rings and the motor magnet), acting downward at the CM",
     "Table 2-1", False),
    ("clearance", "m", 5e-4, 0.0, 0.1, False, True, "radial air gap of each magnetic bearing; touchdown when reached",
     "Table 2-1", False),
    ("touchdown", "-", 0.0, 0.0, 1.0, True, True,
     "what a bearing point that reaches the clearance does: 0 = stop, the run ends there with a touchdown event "
     "(the default); 1 = rub, the ring pushes back with rub_stiffness and rub_damping on the penetration and "
     "Coulomb friction mu_rub acts at rub_radius, and the run goes on; only 0 or 1",
     "MODEL.md 7: a touchdown either stops the run or is modelled as a rub", False),
    ("rub_stiffness", "N/m", 1e6, 1e3, 1e10, True, True,
     "contact (penalty) stiffness of the rub at a bearing plane, on the radial penetration past the clearance "
     "(touchdown = 1)",
     "assumed: numerical, like pivot_stiffness; a NdFeB ring on its stator ring is stiffer (Hertzian line contact "
     "1e7 to 1e8 N/m); 1e6 N/m keeps a contact resolved by RK4 at dt = 1e-4 s (omega dt about 0.5) and moves the "
     "rubbing orbit by F_n / rub_stiffness, 1 um per N", True),
    ("rub_damping", "N s/m", 50.0, 0.0, 1e6, True, True,
     "contact damping of the rub on the radial penetration rate (touchdown = 1)",
     "assumed: numerical; contact mode damping ratio about 0.1 with the lower plane's effective mass (coefficient "
     "of restitution about 0.7)", True),
    ("mu_rub", "-", 0.2, 0.0, 2.0, True, True,
     "Coulomb friction coefficient of the rub between the rotating ring and the stationary ring (touchdown = 1)",
     "assumed: not given; dry sliding of nickel-coated NdFeB rings, typically 0.1 to 0.3", True),
    ("rub_radius", "m", 3e-3, 0.0, 0.1, False, True,
     "radius at which the rotor rubs: the rotating ring's outer surface, which meets the stationary ring's bore "
     "across the clearance (touchdown = 1)",
     "Chapter 2: ring_inner_od / 2 = 3 mm (the stationary ring's bore ring_outer_id / 2 lies 0.5 mm outside it)",
     False),
    ("k_c", "N/m", 0.0, -1e7, 1e7, True, True, "cross-coupled stiffness of each bearing plane",
     "MODEL.md: dissertation's future work", False),
    ("k_from_geometry", "-", 0.0, 0.0, 1.0, True, True,
     "1: the radial stiffness k of each plane is that of one bearing unit computed from the ring geometry "
     "(ring_*, Br, Dz; mb_sim.design.magnets), replacing the k given; 0: k as given",
     "MODEL.md: the dissertation's first item of future work", False),
    ("k", "N/m", 774.0, 0.0, 1e7, True, True,
     "radial stiffness of each bearing plane (Table 2-1 gives 1548 N/m for the rotor, shared by two planes)",
     "Table 2-1", False),
    ("c", "N s/m", 0.687, 0.0, 1e5, True, True,
     "radial damping of each bearing plane (c_total = 2 zeta sqrt(k_total m), zeta = 0.0655)", "Table 2-1", False),
    ("k_asym_up", "-", 0.0, 0.0, 1.0, True, False,
     "stiffness asymmetry of the upper bearing plane (a demagnetised or cracked ring): its stiffness along the "
     "stator Y axis is k (1 - k_asym_up), along X it stays k (0: isotropic, as the dissertation's bearings)",
     "fault model: 0 for a healthy bearing", False),
    ("k_asym_low", "-", 0.0, 0.0, 1.0, True, False,
     "stiffness asymmetry of the lower bearing plane: its stiffness along the stator Y axis is k (1 - k_asym_low), "
     "along X it stays k (0: isotropic)", "fault model: 0 for a healthy bearing", False),
    ("U", "kg m", 1.0e-6, 0.0, 1e-2, True, True, "mass unbalance m-bar e-bar", "Table 2-1", False),
    ("l_up", "m", 3.65e-3, 0.0, 1.0, True, True, "axial distance from the CM up to the upper bearing plane",
     "Chapter 3", False),
    ("l_low", "m", 7.85e-3, 0.0, 1.0, True, True, "axial distance from the CM down to the lower bearing plane",
     "Chapter 3", False),
    ("l3", "m", 12e-3, 0.0, 1.0, False, True, "axial distance from the CM down to the shaft bottom",
     "assumed: not given", True),
    ("r_f", "m", 1e-3, 0.0, 0.1, True, True, "radius of the spherical shaft end (fillet)", "assumed: not given", True),
    ("l_e", "m", 0.0, -1.0, 1.0, True, True, "axial position of the mass unbalance above the CM",
     "assumed: not given", True),
    ("h_laser", "m", 5e-3, -1.0, 1.0, True, True,
     "axial position above the CM of the laser target (a body point on the axis, on the yoke bush)",
     "assumed: not given", True),
    ("pivot_friction", "-", 0.0, 0.0, 1.0, True, True,
     "pivot friction law: 0 = Coulomb, the dissertation's point contact (full mu N laterally and (2/3) mu N a_c "
     "about the spin axis at once); 1 = Contensou, a spinning patch of radius a_c whose one friction integral "
     "gives both (fast spin leaves little lateral friction); only 0 or 1",
     "MODEL.md 4: 0 (coulomb) is the dissertation's eq. 19", False),
    ("a_c", "m", 0.5e-3, 0.0, 0.1, True, True,
     "pivot contact radius for the spin friction torque (2/3) mu N a_c (and the Contensou patch)",
     'Chapter 2: "one third in diameter of the shaft" (3 mm shaft)', False),
    ("b_v", "N m s", COUETTE_B_V, 0.0, 1.0, True, True,
     "spin torque loss per rad/s: Couette air drag of the 0.7 mm motor air gap at the inner surface of the "
     "ferrite ring (R = 15.7 mm, L = 13.4 mm), b_v = 2 pi mu_air R^3 L / gap with mu_air = 1.81e-5 Pa s",
     "assumed: air drag alone, computed from the Chapter 3 motor geometry (ferrite ring ID 31.4 mm, length "
     "13.4 mm, air gap 0.7 mm)", True),
    ("rolling_torque", "N m", 0.0, 0.0, 1.0, True, True,
     "load-independent running torque of rolling-element bearings (a ball-bearing motor; 0 for magnetic "
     "bearings), added to the spin loss with the sign of the spin rate",
     "Chapter 5: micro ball-bearing motor; 0 by default", False),
    ("umf_2x", "N", 0.0, 0.0, 100.0, True, True,
     "amplitude (0-pk) of the 2X rotating radial unbalanced magnetic force of the motor (0: off)",
     "MODEL.md: Chapter 2 reports 2X RRO of the 4:4 slot/pole motor, no value given", True),
    ("umf_3x", "N", 0.0, 0.0, 100.0, True, True,
     "amplitude (0-pk) of the 3X rotating radial unbalanced magnetic force of the motor (0: off)",
     "MODEL.md: Chapter 2 reports 3X RRO of the 4:4 slot/pole motor, no value given", True),
    ("umf_2x_phase", "rad", 0.0, -2.0 * math.pi, 2.0 * math.pi, True, True,
     "phase of the 2X radial magnetic force: it points at 2 psi + umf_2x_phase in the stator", "assumed: not given",
     True),
    ("umf_3x_phase", "rad", 0.0, -2.0 * math.pi, 2.0 * math.pi, True, True,
     "phase of the 3X radial magnetic force: it points at 3 psi + umf_3x_phase in the stator", "assumed: not given",
     True),
    ("l_umf", "m", 0.0, -1.0, 1.0, True, True,
     "axial position above the CM where the radial magnetic force acts (the motor plane)", "assumed: not given",
     True),
    ("axial_6x", "N", 0.0, 0.0, 100.0, True, True,
     "amplitude (0-pk) of the 6X axial magnetic force ripple added to Fa (0: off)",
     "Chapter 6: 6X axial harmonic of the fan motor, no force value given", True),
    ("axial_12x", "N", 0.0, 0.0, 100.0, True, True,
     "amplitude (0-pk) of the 12X axial magnetic force ripple added to Fa (0: off)",
     "Chapter 6: 12X axial harmonic of the fan motor, no force value given", True),
    ("axial_6x_phase", "rad", 0.0, -2.0 * math.pi, 2.0 * math.pi, True, True,
     "phase of the 6X axial ripple: axial_6x cos(6 psi + axial_6x_phase)", "assumed: not given", True),
    ("axial_12x_phase", "rad", 0.0, -2.0 * math.pi, 2.0 * math.pi, True, True,
     "phase of the 12X axial ripple: axial_12x cos(12 psi + axial_12x_phase)", "assumed: not given", True),
    ("absorber_mass", "kg", 0.0, 0.0, 10.0, True, True,
     "mass of the bias magnet above the shaft top on its xy-table mount, a tuned vibration absorber "
     "(0: no absorber, its coupling is not applied)", "Chapter 4: bias magnet; off by default", True),
    ("absorber_stiffness", "N/m", 0.0, 0.0, 1e8, True, True,
     "radial stiffness of the bias magnet's mount (xy table and micrometer) to the base, each direction",
     "Chapter 4: not given; off by default", True),
    ("absorber_damping", "N s/m", 0.0, 0.0, 1e5, True, True,
     "radial damping of the bias magnet's mount, each direction", "Chapter 4: not given; off by default", True),
    ("absorber_coupling", "N/m", 0.0, 0.0, 1e8, True, True,
     "radial magnetic coupling stiffness between the bias magnet and the shaft-top point, each direction",
     "Chapter 4: not given; off by default", True),
    ("absorber_height", "m", 0.0, -1.0, 1.0, True, True,
     "axial position above the CM of the shaft-top point where the bias magnet couples and pulls",
     "Chapter 4: not given; off by default", True),
    ("bias_force", "N", 0.0, 0.0, 1000.0, True, True,
     "upward axial pull of the bias magnet on the shaft top (net pivot load m g + Fa - bias_force)",
     "Chapter 4: 0.539 N at the vibration minimum; off by default", True),
    ("g", "m/s^2", 9.8, 0.0, 100.0, True, True, "gravitational acceleration", "MODEL.md", False),
    ("base_mass", "kg", 0.5, 0.0, 1000.0, False, True,
     "mass of the motor base (with what moves with it) that the accelerometer on the base sits on: its "
     "acceleration is the force the rotor puts on it over this mass (mb_sim.housing.base_run); output only, the "
     "rotor's motion does not depend on it",
     "assumed: the dissertation weighs no base (Chapters 4-6); the value of the accelerometer model's base mass "
     "(mb_sensors BASE_MASS_KG) and of the Chapter 5 housing on its free table", True),
    ("ring_inner_id", "m", 3e-3, 0.0, 1.0, True, True, "inner diameter of the rotating bearing ring",
     "Chapter 2", False),
    ("ring_inner_od", "m", 6e-3, 0.0, 1.0, False, True, "outer diameter of the rotating bearing ring",
     "Chapter 2", False),
    ("ring_outer_id", "m", 7e-3, 0.0, 1.0, False, True, "inner diameter of the stationary bearing ring",
     "Chapter 2", False),
    ("ring_outer_od", "m", 10e-3, 0.0, 1.0, False, True, "outer diameter of the stationary bearing ring",
     "Chapter 2", False),
    ("ring_height", "m", 4e-3, 0.0, 1.0, False, True, "axial height of both bearing rings", "Chapter 2", False),
    ("Br", "T", 1.32, 0.0, 3.0, False, True, "remanence of the NdFeB rings (N45: 1.32-1.38 T)", "Chapter 2", False),
    ("Dz", "m", 0.0, -0.01, 0.01, True, True,
     "axial offset of the inner versus the outer ring (stable zone 0 to 3e-4 m)", "Table 2-2", False),
    # numerical and model parameters
    ("dt", "s", 1e-4, 1e-8, 1e-3, True, True,
     "fixed RK4 integration step (chosen from the dt study in bench/model_bench.py; from 1e-8 s, below which a "
     "second of rotor time costs more than ten minutes, to 1e-3 s, with dt sqrt(pivot_stiffness / m) within RK4's "
     "stability limit)", "numerical", True),
    ("pivot_stiffness", "N/m", 1e6, 1e5, 1e10, True, True,
     "penalty stiffness of the unilateral pivot contact with the thrust plate", "assumed: numerical", True),
    ("pivot_damping", "N s/m", 20.0, 0.0, 1e6, True, True,
     "penalty damping of the pivot contact (light: axial contact mode damping ratio about 0.04)",
     "assumed: numerical", True),
    ("friction_v_reg", "m/s", 1e-4, 0.0, 1.0, False, True,
     "velocity scale of the friction regularisation v/sqrt(v^2 + v_reg^2) (sliding and spin friction)",
     "assumed: numerical", True),
    ("speed_kp", "N m s/rad", 1e-3, 0.0, 10.0, True, True, "speed loop proportional gain", "assumed: not given", True),
    ("speed_ki", "N m/rad", 1e-2, 0.0, 100.0, True, True, "speed loop integral gain", "assumed: not given", True),
    ("torque_max", "N m", 5e-3, 0.0, 10.0, False, True, "motor torque limit (magnitude)", "assumed: not given", True),
    ("hammer_peak_force", "N", 0.5, 0.0, 1e4, True, True, "default peak force of the half-sine hammer pulse",
     "assumed: not given", True),
    ("hammer_duration", "s", 1e-3, 0.0, 1.0, False, True, "default duration of the half-sine hammer pulse",
     "assumed: not given", True),
    ("unbalance_phase", "rad", 0.0, -2.0 * math.pi, 2.0 * math.pi, True, True,
     "body-frame angle of the mass unbalance from the body x axis", "assumed: not given", True),
]

PARAMS: dict[str, ParamSpec] = {row[0]: ParamSpec(*row) for row in _TABLE}


def default_params() -> dict[str, float]:
    """Return a fresh dict of every parameter at its default value."""
    return {name: spec.default for name, spec in PARAMS.items()}


def pivot_load(params) -> float:
    """Static axial load of the rotor on the pivot [N]: weight and preload less the bias magnet's pull."""
    return params["m"] * params["g"] + params["Fa"] - params["bias_force"]


def absorber_active(params) -> bool:
    """True when the bias magnet has mass: its two radial degrees of freedom and its coupling act."""
    return params["absorber_mass"] > 0.0


def _unknown(name: str) -> ParameterError:
    close = difflib.get_close_matches(name, list(PARAMS), n=4, cutoff=0.5)
    hint = f"; close names: {', '.join(close)}" if close else f"; known names: {', '.join(PARAMS)}"
    return ParameterError(f"unknown parameter {name!r}{hint}")


def validate_value(name: str, value) -> float:
    """Check one parameter value and return it as float.

    Parameters
    ----------
    name : str
        Parameter name (must be in ``PARAMS``).
    value : float or str
        Value; strings are parsed as floats.

    Returns
    -------
    float
        The validated value.

    Raises
    ------
    ParameterError
        Unknown name, non-numeric, NaN/inf or out-of-range value.
    """
    if name not in PARAMS:
        raise _unknown(name)
    spec = PARAMS[name]
    if isinstance(value, bool):
        raise ParameterError(f"parameter {name!r}: value {value!r} is not a number; allowed: {spec.allowed()}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ParameterError(
            f"parameter {name!r}: value {value!r} is not a number; allowed: {spec.allowed()}"
        ) from None
    if not math.isfinite(number):
        raise ParameterError(f"parameter {name!r}: value {value!r} is not finite; allowed: {spec.allowed()}")
    below = number < spec.minimum or (number == spec.minimum and not spec.min_inclusive)
    above = number > spec.maximum or (number == spec.maximum and not spec.max_inclusive)
    if below or above:
        raise ParameterError(f"parameter {name!r}: value {number:g} is out of range; allowed: {spec.allowed()}")
    return number


# |lambda dt| of a purely oscillatory mode at the edge of the classical RK4 stability region (2 sqrt(2))
RK4_STABILITY_LIMIT = 2.0 * math.sqrt(2.0)


def rk4_gain(z: complex) -> float:
    """Amplification ``|1 + z + z^2/2 + z^3/6 + z^4/24|`` of one classical RK4 step on ``x' = lambda x``.

    ``z = lambda dt``; a step is stable where the amplification is at most 1.
    """
    return abs(1.0 + z + z * z / 2.0 + z**3 / 6.0 + z**4 / 24.0)


def rub_contact_eigenvalues(p: dict[str, float]) -> tuple[complex, complex]:
    """Eigenvalues [1/s] of the stiffest rub contact mode (``touchdown = 1``), for the RK4 stability check.

    A rub acts on the horizontal motion of the bearing points; the mobility of the two points (acceleration per
    force) is ``G = B M^-1 B^T`` with ``M = diag(m, It)`` for one horizontal direction and ``B`` the lever rows
    ``[1, z]`` of the planes at ``z = l_up, -l_low``. Both contacts (one plane or both at once) have their modes
    among ``lambda^2 + rub_damping g lambda + rub_stiffness g = 0`` for ``g`` up to the largest eigenvalue of ``G``
    (the bearings' own stiffness, about a thousandth of the contact's, is left out).
    """
    zu, zl = p["l_up"], -p["l_low"]
    inv_m, inv_it = 1.0 / p["m"], 1.0 / p["It"]
    a, d, b = inv_m + zu * zu * inv_it, inv_m + zl * zl * inv_it, inv_m + zu * zl * inv_it
    g = 0.5 * (a + d) + math.sqrt(0.25 * (a - d) ** 2 + b * b)
    damping, stiffness = p["rub_damping"] * g, p["rub_stiffness"] * g
    root = cmath.sqrt(damping * damping - 4.0 * stiffness)
    return (-damping + root) / 2.0, (-damping - root) / 2.0


def _rub_stable(p) -> bool:
    """The RK4 check of the rub contact mode, for one scenario's values or arrays of many (then an array)."""
    if np.ndim(p["touchdown"]) == 0:
        return p["touchdown"] == 0.0 or all(rk4_gain(lam * p["dt"]) <= 1.0 for lam in rub_contact_eigenvalues(p))
    stable = np.asarray(p["touchdown"]) != 1.0  # another value is refused by the touchdown rule
    for s in np.flatnonzero(~stable):  # the scenarios with the rub on, one by one
        try:
            stable[s] = _rub_stable({name: float(values[s]) for name, values in p.items()})
        except (ArithmeticError, ValueError):  # a scenario already refused by a range (m = 0, ...)
            stable[s] = False
    return stable


def _rub_message(p: dict[str, float]) -> str:
    lam = rub_contact_eigenvalues(p)
    omega = max(abs(v) for v in lam)
    return (f"dt = {p['dt']:g} s is beyond RK4's stability for the rub contact mode (touchdown = 1): with "
            f"rub_stiffness = {p['rub_stiffness']:g} N/m and rub_damping = {p['rub_damping']:g} N s/m its "
            f"eigenvalue {lam[0].real:.4g}{lam[0].imag:+.4g}j 1/s gives an RK4 gain of "
            f"{max(rk4_gain(v * p['dt']) for v in lam):.4g} > 1 per step; use dt below about "
            f"{RK4_STABILITY_LIMIT / omega:.3g} s or a smaller rub_stiffness")


# Combinations that are geometrically impossible or numerically unstable: (name, holds(p), message(p)). ``holds``
# takes one scenario's values or arrays of many (``check_params_batch``); ``message`` one scenario's values.
_CROSS_CHECKS = (
    ("r_f", lambda p: p["r_f"] <= p["l3"], lambda p: f"r_f = {p['r_f']:g} m must not exceed l3 = {p['l3']:g} m"),
    ("ring_inner_od", lambda p: p["ring_inner_id"] < p["ring_inner_od"],
     lambda p: f"ring_inner_id = {p['ring_inner_id']:g} m must be below ring_inner_od = {p['ring_inner_od']:g} m"),
    ("ring_outer_id", lambda p: p["ring_inner_od"] < p["ring_outer_id"],
     lambda p: f"ring_inner_od = {p['ring_inner_od']:g} m must be below ring_outer_id = {p['ring_outer_id']:g} m"),
    ("ring_outer_od", lambda p: p["ring_outer_id"] < p["ring_outer_od"],
     lambda p: f"ring_outer_id = {p['ring_outer_id']:g} m must be below ring_outer_od = {p['ring_outer_od']:g} m"),
    ("pivot_friction", lambda p: (p["pivot_friction"] == 0.0) | (p["pivot_friction"] == 1.0),
     lambda p: f"pivot_friction = {p['pivot_friction']:g} must be 0 (coulomb) or 1 (contensou)"),
    ("bias_force", lambda p: (p["bias_force"] == 0.0) | (p["bias_force"] < p["m"] * p["g"] + p["Fa"]),
     lambda p: f"bias_force = {p['bias_force']:g} N must stay below m g + Fa = {p['m'] * p['g'] + p['Fa']:g} N "
               "(the rotor would lift off the pivot)"),
    # the stiffest mode every run has, the axial pivot contact: RK4 is stable for |lambda dt| < 2.78 on the
    # imaginary axis; beyond it the contact oscillation grows without bound
    ("dt", lambda p: p["dt"] * np.sqrt(p["pivot_stiffness"] / p["m"]) < RK4_STABILITY_LIMIT,
     lambda p: f"dt = {p['dt']:g} s is beyond RK4's stability for the pivot contact mode: dt sqrt(pivot_stiffness "
               f"/ m) = {p['dt'] * math.sqrt(p['pivot_stiffness'] / p['m']):.3g} must stay below "
               f"{RK4_STABILITY_LIMIT:.3g}; use dt < "
               f"{RK4_STABILITY_LIMIT / math.sqrt(p['pivot_stiffness'] / p['m']):.3g} s"),
    ("touchdown", lambda p: (p["touchdown"] == 0.0) | (p["touchdown"] == 1.0),
     lambda p: f"touchdown = {p['touchdown']:g} must be 0 (stop) or 1 (rub)"),
    # with the rub on, its contact mode is the stiffest of the run: the RK4 gain of each step must stay <= 1
    ("dt", _rub_stable, _rub_message),
)


def _cross_check(p: dict[str, float]) -> None:
    """Refuse combinations that are geometrically impossible or numerically unstable."""
    for name, holds, message in _CROSS_CHECKS:
        if not holds(p):
            raise ParameterError(f"parameter {name!r}: {message(p)}")


def _package_config_dir() -> Path:
    return Path(__file__).resolve().parent.parent / "config"


def _config_dirs() -> list[Path]:
    dirs = [_package_config_dir()]
    try:
        from ament_index_python.packages import get_package_share_directory

        dirs.append(Path(get_package_share_directory("mb_sim")) / "config")
    except Exception:  # ament index absent or mb_sim not installed there: the source tree is enough
        pass
    return dirs


def list_presets() -> list[str]:
    """Return the names of the shipped presets (YAML files in ``mb_sim/config``)."""
    names: set[str] = set()
    for directory in _config_dirs():
        if directory.is_dir():
            names.update(f.stem for f in directory.glob("*.yaml"))
    return sorted(names)


def preset_path(name_or_path: str) -> Path:
    """Return the file of a preset given by name (``wang2005``) or path.

    Raises
    ------
    ParameterError
        No such preset.
    """
    candidate = Path(os.path.expanduser(str(name_or_path)))
    if candidate.suffix in (".yaml", ".yml") and candidate.is_file():
        return candidate
    for directory in _config_dirs():
        path = directory / f"{name_or_path}.yaml"
        if path.is_file():
            return path
    raise ParameterError(f"preset {name_or_path!r} not found; available presets: {', '.join(list_presets())}")


def load_preset(name_or_path: str) -> dict[str, float]:
    """Read a preset (ROS parameters file ``rotor_sim: ros__parameters: {...}``), validating each value.

    Parameters
    ----------
    name_or_path : str
        Preset name in ``mb_sim/config`` or a path to a YAML file.

    Returns
    -------
    dict of str to float
        The parameters the preset sets (not completed with defaults).
    """
    import yaml

    path = preset_path(name_or_path)
    with open(path, encoding="utf-8") as handle:
        document = yaml.safe_load(handle) or {}
    try:
        values = document["rotor_sim"]["ros__parameters"]
    except (KeyError, TypeError):
        raise ParameterError(f"preset {str(path)!r}: expected 'rotor_sim: ros__parameters:' mapping") from None
    if not isinstance(values, dict):
        raise ParameterError(f"preset {str(path)!r}: 'ros__parameters' must be a mapping")
    return {name: validate_value(name, value) for name, value in values.items()}


def resolve_params(preset: str | None = None, overrides: dict | None = None) -> dict[str, float]:
    """Return the full parameter set: defaults, then the preset, then overrides, all validated.

    Parameters
    ----------
    preset : str, optional
        Preset name or path.
    overrides : dict, optional
        Name to value (float or string).

    Returns
    -------
    dict of str to float
        Every parameter of ``PARAMS``, in table order.

    Raises
    ------
    ParameterError
        Unknown name, bad value, or an inconsistent combination.
    """
    values = default_params()
    if preset is not None:
        values.update(load_preset(preset))
    for name, value in (overrides or {}).items():
        values[name] = validate_value(name, value)
    _cross_check(values)
    if values["k_from_geometry"] >= 0.5:
        values["k"] = geometry_stiffness(*(values[n] for n in GEOMETRY_NAMES))
    return values


@functools.lru_cache(maxsize=64)
def geometry_stiffness(*geometry: float) -> float:
    """Radial stiffness of one bearing unit [N/m] from the ring geometry.

    The values come in the order of ``mb_sim.design.magnets.GEOMETRY_NAMES``.

    Raises
    ------
    ParameterError
        The magnet model refuses the geometry.
    """
    try:
        return stiffness_from_geometry(dict(zip(GEOMETRY_NAMES, geometry)), compare=False).k_radial_n_per_m
    except GeometryError as error:
        raise ParameterError(str(error)) from None


def check_params(params: dict) -> dict[str, float]:
    """Validate a complete or partial parameter dict, completing it with defaults."""
    return resolve_params(None, params)


def check_params_batch(params_list) -> list[dict[str, float]]:
    """``[check_params(p) for p in params_list]`` with the range and cross checks done on arrays over the scenarios.

    The same dicts, and for bad input the same error: the first scenario in order that fails a check on the
    arrays is handed to ``check_params``, which raises its message.  Scenarios with a value that is not a plain
    number (a string, a bool) or with ``k_from_geometry`` on go through ``check_params`` one by one.
    """
    params_list = [dict(p or {}) for p in params_list]
    if not params_list:
        return []
    defaults = default_params()
    names = list(defaults)
    merged = [{**defaults, **p} for p in params_list]
    plain = np.array([len(m) == len(names) and all(type(v) is float or type(v) is int for v in m.values())
                      for m in merged], dtype=bool)
    values = np.array([list(m.values()) if ok else [math.nan] * len(names) for m, ok in zip(merged, plain)])
    columns = dict(zip(names, values.T))
    bad = ~plain | ~np.isfinite(values).all(axis=1)
    for name, column in columns.items():
        spec = PARAMS[name]
        bad |= (column < spec.minimum) | ((column == spec.minimum) & (not spec.min_inclusive))
        bad |= (column > spec.maximum) | ((column == spec.maximum) & (not spec.max_inclusive))
    with np.errstate(all="ignore"):  # the rows already refused may hold anything
        for _, holds, _ in _CROSS_CHECKS:
            bad |= ~np.asarray(holds(columns), dtype=bool)
    geometry = columns["k_from_geometry"] >= 0.5
    checked = [dict(zip(names, row)) for row in values.tolist()]
    for s in np.flatnonzero(bad | geometry):
        checked[s] = check_params(params_list[s])  # raises the message of the first bad scenario
    return checked


# The most RK4 steps one command may ask for (scenarios x duration / dt): about six minutes of one core at the
# scalar kernel's 181 ns per step (bench/model_bench.py); more is refused before anything is allocated.
MAX_STEPS = 2e9


def check_run_cost(params: dict, duration_s: float, scenarios: int = 1, what: str = "--duration") -> int:
    """The number of RK4 steps of ``scenarios`` runs of ``duration_s``; ParameterError beyond :data:`MAX_STEPS`.

    >>> check_run_cost({"dt": 1e-4}, 6.0)
    60000
    """
    steps = int(math.ceil(duration_s / params["dt"])) * int(scenarios)
    if steps > MAX_STEPS:
        raise ParameterError(
            f"{what} {duration_s:g} s at dt = {params['dt']:g} s" + (f" for {scenarios} scenarios" if scenarios > 1
                                                                      else "")
            + f" is {steps:.3g} RK4 steps; the limit is {MAX_STEPS:.0e} (raise dt, shorten the run or split it)")
    return steps


#: names ``--set`` takes for the values of the parameters that choose a law (a preset and ROS take the numbers)
NAMED_VALUES = {"touchdown": {"stop": 0.0, "rub": 1.0}, "pivot_friction": {"coulomb": 0.0, "contensou": 1.0}}


def parse_set_args(items) -> dict[str, float]:
    """Parse ``["k=800", "mu=0", "touchdown=rub"]`` into a validated dict (``NAMED_VALUES``: names of choices).

    Raises
    ------
    ParameterError
        Malformed item, unknown name or bad value.
    """
    result: dict[str, float] = {}
    for item in items or []:
        if "=" not in item:
            raise ParameterError(f"--set {item!r}: expected NAME=VALUE")
        name, _, value = item.partition("=")
        name, value = name.strip(), value.strip()
        names = NAMED_VALUES.get(name, {})
        try:
            result[name] = validate_value(name, names.get(value.lower(), value))
        except ParameterError as error:
            choices = ", ".join(f"{k} ({v:g})" for k, v in names.items())
            raise ParameterError(f"{error}" + (f"; or by name: {choices}" if names else "")) from None
    return result
