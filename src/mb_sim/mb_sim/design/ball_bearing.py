"""Deep-groove ball bearing: Hertzian radial stiffness and Palmgren running torque (the Chapter 5 MBB motor).

The micro ball-bearing (MBB) motor of Chapter 5 runs on two miniature deep-groove ball bearings.  Their radial
stiffness follows from the Hertzian contacts of the balls with the inner and outer grooves under the axial spring
preload; their running torque from Palmgren's friction model.  The dissertation gives neither the bearing nor its
preload: :data:`MBB_681` is a typical bearing of the ISO 618 dimension series for the 1 mm shaft of the rotor
(bore 1 mm, outside diameter 3 mm, width 1 mm, the size catalogued as "681"); its internal geometry, play,
preload and lubricant are assumed (see the attribute notes), none chosen to match a figure of the dissertation.

Hertz (point contact, Hamrock and Brewe's form with the exact elliptic integrals)::

    delta = F(e) [ 9 / (2 E(e) R) (Q / (pi kappa E'))^2 ]^(1/3),   1/R = 1/R_x + 1/R_y

with ``kappa = a/b`` the contact-ellipse ratio solving ``R_y/R_x = (kappa^2 E(e) - F(e)) / (F(e) - E(e))``,
``e^2 = 1 - 1/kappa^2``, ``F`` and ``E`` the complete elliptic integrals of the first and second kind and
``E' = E / (1 - nu^2)`` for two bodies of the same steel.  So ``Q = K delta^1.5`` per contact, and the ball
between its two grooves ``Q = K_n delta_n^1.5`` with ``K_n = (K_i^(-2/3) + K_o^(-2/3))^(-3/2)``.

Under an axial preload ``F_a`` shared by ``Z`` balls at the loaded contact angle ``alpha``, the radial stiffness of
one bearing (small radial displacement, all balls loaded) is::

    k_r = Z/2 [ k_n cos^2(alpha) + Q sin^2(alpha) / L ],   k_n = 1.5 K_n^(2/3) Q^(1/3),   L = A + delta_n

``A = (f_i + f_o - 1) D_w`` the distance of the groove-curvature centres at first contact; the second term is the
turn of the contact line (its share here is a few per cent).

Palmgren (Harris and Kotzalas, *Rolling Bearing Analysis*; the SKF general catalogue until 2003), per bearing::

    M = M_0 + M_1,   M_0 = 1e-7 f_0 (nu n)^(2/3) d_m^3  [N mm]  (nu n >= 2000; else 160e-7 f_0 d_m^3)
                     M_1 = f_1 P_1 d_m,   f_1 = 0.0007 (P_0 / C_0)^0.5,   P_1 = 3 F_a,   P_0 = 0.5 F_a

with ``nu`` the lubricant's kinematic viscosity [mm^2/s], ``n`` the speed [rpm], ``d_m`` the pitch diameter [mm],
``C_0 = f_0s Z D_w^2`` (ISO 76) the basic static load rating.  ``M_1`` is constant in speed: it is the rig's
``rolling_torque``.  ``M_0`` grows as ``n^(2/3)``; the rig's spin loss is constant plus linear in speed, so
:func:`linearised_loss` takes its tangent at the rated speed (exact there, within 0.6 % of ``n^(2/3)`` over
0.8 to 1.2 times the rated speed): ``M_0(n) ~ M_0(n_r) (1/3 + 2/3 n / n_r)``, a constant share added to
``rolling_torque`` and a linear one, ``b_v``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

__all__ = ["BallBearing", "MBB_681", "hertz_constant", "hertz_deflection", "ball_constant", "contact_angle",
           "radial_stiffness", "radial_force", "static_load_rating", "palmgren_torque", "linearised_loss",
           "damping_coefficient", "KRAMER_DAMPING_S"]

#: Rolling bearing damping over stiffness [s]: Kraemer's estimate c = (0.25 ... 2.5)e-5 s x k (E. Kraemer,
#: *Dynamics of Rotors and Foundations*, 1993); the rig takes the low end: a lightly damped ball bearing.
KRAMER_DAMPING_S = 0.25e-5


@dataclass(frozen=True)
class BallBearing:
    """One deep-groove ball bearing: geometry, material, play, preload and lubricant (SI units).

    Attributes
    ----------
    bore, outside_diameter : float
        Bore ``d`` and outside diameter ``D`` [m].
    ball_diameter : float
        Ball diameter ``D_w`` [m].
    balls : int
        Number of balls ``Z``.
    f_inner, f_outer : float
        Groove conformities ``r_groove / D_w`` [-].
    radial_play : float
        Radial internal clearance before mounting ``P_d`` [m].
    youngs_modulus, poisson : float
        Steel of balls and rings [Pa], [-].
    preload : float
        Axial preload through the bearing [N].
    viscosity_mm2_s : float
        Kinematic viscosity of the lubricant (grease base oil) at running temperature [mm^2/s].
    f0_palmgren : float
        Palmgren's lubrication factor ``f_0`` [-].
    f0_static : float
        ISO 76 factor ``f_0s`` of the static load rating [-].
    """

    bore: float
    outside_diameter: float
    ball_diameter: float
    balls: int
    f_inner: float
    f_outer: float
    radial_play: float
    youngs_modulus: float
    poisson: float
    preload: float
    viscosity_mm2_s: float
    f0_palmgren: float
    f0_static: float

    @property
    def pitch_diameter(self) -> float:
        """Pitch diameter ``d_m = (d + D) / 2`` [m]."""
        return 0.5 * (self.bore + self.outside_diameter)

    @property
    def curvature_distance(self) -> float:
        """Distance of the groove-curvature centres at first contact ``A = (f_i + f_o - 1) D_w`` [m]."""
        return (self.f_inner + self.f_outer - 1.0) * self.ball_diameter

    @property
    def free_contact_angle(self) -> float:
        """Contact angle at first contact with the play taken up axially, ``arccos(1 - P_d / 2A)`` [rad]."""
        return math.acos(1.0 - self.radial_play / (2.0 * self.curvature_distance))

    @property
    def reduced_modulus(self) -> float:
        """``E' = 2 / ((1 - nu^2)/E + (1 - nu^2)/E) = E / (1 - nu^2)`` for balls and rings of one steel [Pa]."""
        return self.youngs_modulus / (1.0 - self.poisson ** 2)


#: The assumed bearing of the MBB motor: one of the two on its 1 mm shaft.  Size 681 (ISO 618 dimension series:
#: 1 x 3 x 1 mm).  Internal design assumed from the proportions of catalogued deep-groove ball bearings
#: (ball ~0.3 (D - d), balls spaced ~1.6 D_w on the pitch circle): 6 balls of 0.6 mm; groove conformity 0.52
#: (usual 0.515-0.53); radial play 7.5 um, the middle of the miniature play class MC3 (5-10 um) usual for
#: preloaded motor bearings; AISI 440C / 52100 steel E = 208 GPa, nu = 0.3; axial spring preload 1 N (a light
#: preload for a miniature bearing); grease with a 26 mm^2/s base oil (a common miniature-motor-bearing grease
#: viscosity at 40 C); Palmgren f_0 = 1.5, the middle of 0.7-2 for grease-lubricated deep-groove ball bearings;
#: ISO 76 f_0s = 14.3 at D_w / d_m ~ 0.3.
MBB_681 = BallBearing(bore=1.0e-3, outside_diameter=3.0e-3, ball_diameter=0.6e-3, balls=6, f_inner=0.52,
                      f_outer=0.52, radial_play=7.5e-6, youngs_modulus=208e9, poisson=0.3, preload=1.0,
                      viscosity_mm2_s=26.0, f0_palmgren=1.5, f0_static=14.3)


def _ellipticity(ratio: float) -> float:
    """Contact-ellipse ratio ``kappa = a/b >= 1`` for the radius ratio ``R_y/R_x = ratio >= 1``."""
    if ratio <= 1.0 + 1e-12:
        return 1.0

    def mismatch(kappa):
        m = 1.0 - 1.0 / kappa ** 2
        first, second = ellipk(m), ellipe(m)
        return (kappa ** 2 * second - first) / (first - second) - ratio
    return brentq(mismatch, 1.0 + 1e-9, 10.0 * ratio + 10.0, xtol=1e-14, rtol=1e-14)


def hertz_deflection(load: float, r_x: float, r_y: float, reduced_modulus: float) -> float:
    """Approach of two bodies in Hertzian point contact [m].

    Parameters
    ----------
    load : float
        Normal load ``Q`` [N].
    r_x, r_y : float
        Effective radii of curvature in the two principal planes [m] (either order).
    reduced_modulus : float
        ``E'`` [Pa].

    Returns
    -------
    float
        ``delta = F [9 / (2 E R) (Q / (pi kappa E'))^2]^(1/3)`` with exact elliptic integrals.
    """
    small, large = min(r_x, r_y), max(r_x, r_y)
    kappa = _ellipticity(large / small)
    m = 1.0 - 1.0 / kappa ** 2
    first, second = ellipk(m), ellipe(m)
    radius = 1.0 / (1.0 / small + 1.0 / large)
    return first * (9.0 / (2.0 * second * radius) * (load / (math.pi * kappa * reduced_modulus)) ** 2) ** (1 / 3)


def hertz_constant(r_x: float, r_y: float, reduced_modulus: float) -> float:
    """Load-deflection constant ``K`` of one point contact, ``Q = K delta^1.5`` [N/m^1.5]."""
    return 1.0 / hertz_deflection(1.0, r_x, r_y, reduced_modulus) ** 1.5


def _contact_radii(bearing: BallBearing, alpha: float):
    """Effective radii (R_x rolling direction, R_y across the groove) of the inner and outer contacts [m]."""
    dw, dm = bearing.ball_diameter, bearing.pitch_diameter
    gamma = dw * math.cos(alpha) / dm
    inner = (0.5 * dw * (1.0 - gamma), bearing.f_inner * dw / (2.0 * bearing.f_inner - 1.0))
    outer = (0.5 * dw * (1.0 + gamma), bearing.f_outer * dw / (2.0 * bearing.f_outer - 1.0))
    return inner, outer


def ball_constant(bearing: BallBearing, alpha: float) -> float:
    """``K_n`` of one ball between both grooves, ``Q = K_n delta_n^1.5`` [N/m^1.5] (the two contacts in series)."""
    inner, outer = _contact_radii(bearing, alpha)
    k_i = hertz_constant(*inner, bearing.reduced_modulus)
    k_o = hertz_constant(*outer, bearing.reduced_modulus)
    return (k_i ** (-2.0 / 3.0) + k_o ** (-2.0 / 3.0)) ** -1.5


def contact_angle(bearing: BallBearing, axial_load: float | None = None) -> tuple[float, float, float]:
    """Loaded contact angle under a pure axial load (Harris: ``F_a / Z = K_n A^1.5 (cos a0/cos a - 1)^1.5 sin a``).

    Returns
    -------
    alpha : float
        Contact angle [rad].
    ball_load : float
        Normal load of each ball ``Q`` [N].
    deflection : float
        Normal approach of each ball ``delta_n`` [m].
    """
    load = bearing.preload if axial_load is None else axial_load
    a0, big_a = bearing.free_contact_angle, bearing.curvature_distance

    def mismatch(alpha):
        stretch = math.cos(a0) / math.cos(alpha) - 1.0
        return bearing.balls * ball_constant(bearing, alpha) * (big_a * stretch) ** 1.5 * math.sin(alpha) - load
    alpha = brentq(mismatch, a0 + 1e-12, 0.5 * math.pi - 1e-6, xtol=1e-15)
    ball_load = load / (bearing.balls * math.sin(alpha))
    deflection = big_a * (math.cos(a0) / math.cos(alpha) - 1.0)
    return alpha, ball_load, deflection


def radial_stiffness(bearing: BallBearing, axial_load: float | None = None) -> float:
    """Radial stiffness of one preloaded bearing at zero radial displacement [N/m] (module docstring)."""
    alpha, ball_load, deflection = contact_angle(bearing, axial_load)
    k_normal = 1.5 * ball_constant(bearing, alpha) ** (2.0 / 3.0) * ball_load ** (1.0 / 3.0)
    length = bearing.curvature_distance + deflection
    return 0.5 * bearing.balls * (k_normal * math.cos(alpha) ** 2 + ball_load * math.sin(alpha) ** 2 / length)


def radial_force(bearing: BallBearing, displacement: float, axial_load: float | None = None) -> float:
    """Radial restoring force [N] of the full ball set for a radial shift of the inner ring, axial shift held.

    The quasi-static sum over the balls (each ``Q = K_n (L - A)^1.5`` along its own line of centres): the
    reference against which :func:`radial_stiffness` is checked.
    """
    alpha, _, deflection = contact_angle(bearing, axial_load)
    big_a = bearing.curvature_distance
    k_n = ball_constant(bearing, alpha)
    radial0 = (big_a + deflection) * math.cos(alpha)
    axial = (big_a + deflection) * math.sin(alpha)
    force = 0.0
    for j in range(bearing.balls):
        psi = 2.0 * math.pi * j / bearing.balls
        radial = radial0 + displacement * math.cos(psi)
        length = math.hypot(radial, axial)
        force += k_n * max(0.0, length - big_a) ** 1.5 * radial / length * math.cos(psi)
    return force


def static_load_rating(bearing: BallBearing) -> float:
    """Basic static radial load rating ``C_0 = f_0s Z D_w^2`` [N] (ISO 76, single row, D_w in mm)."""
    return bearing.f0_static * bearing.balls * (bearing.ball_diameter * 1e3) ** 2


def palmgren_torque(bearing: BallBearing, speed_rpm: float, axial_load: float | None = None) -> tuple[float, float]:
    """Palmgren running torque of one bearing [N m] (module docstring).

    Returns
    -------
    m0 : float
        Viscous (lubricant) part ``M_0`` at ``speed_rpm`` [N m].
    m1 : float
        Load-dependent part ``M_1``, constant in speed [N m].
    """
    load = bearing.preload if axial_load is None else axial_load
    dm_mm = bearing.pitch_diameter * 1e3
    nu_n = bearing.viscosity_mm2_s * abs(speed_rpm)
    if nu_n >= 2000.0:
        m0 = 1e-7 * bearing.f0_palmgren * nu_n ** (2.0 / 3.0) * dm_mm ** 3
    else:
        m0 = 160e-7 * bearing.f0_palmgren * dm_mm ** 3
    f1 = 0.0007 * math.sqrt(0.5 * load / static_load_rating(bearing))
    m1 = f1 * 3.0 * load * dm_mm
    return m0 * 1e-3, m1 * 1e-3


def linearised_loss(bearing: BallBearing, rated_rpm: float, count: int = 2,
                    axial_load: float | None = None) -> tuple[float, float]:
    """The rig's spin loss of ``count`` bearings: ``rolling_torque`` [N m] and ``b_v`` [N m s].

    ``M_1`` and a third of ``M_0(n_r)`` are constant; two thirds of ``M_0(n_r)`` grow linearly with speed (the
    tangent of ``n^(2/3)`` at the rated speed ``n_r``), so that the loss equals Palmgren's at ``n_r``.
    """
    m0, m1 = palmgren_torque(bearing, rated_rpm, axial_load)
    rated_rate = 2.0 * math.pi * rated_rpm / 60.0
    return count * (m1 + m0 / 3.0), count * (2.0 / 3.0) * m0 / rated_rate


def damping_coefficient(stiffness: float) -> float:
    """Radial damping of a ball bearing [N s/m]: Kraemer's low estimate ``KRAMER_DAMPING_S x k``."""
    return KRAMER_DAMPING_S * stiffness
