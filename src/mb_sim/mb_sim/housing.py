"""Radial vibration of a motor housing on a free table: what the Chapter 5 accelerometer measured.

The dissertation fixed each motor (MMB and MBB) to a free table and put an accelerometer on the motor in the
radial direction.  The housing carries the stator with everything that holds the rotor radially: both bearing
planes, the thrust plate (the pivot's lateral friction force, for the MMB motor) and the motor stator, which the
rotor magnet pulls with the reaction of the unbalanced magnetic force ``F_umf``.  The force of the rotor on the
housing is the sum of these reactions, and by Newton's law for the rotor (whose horizontal forces are the bearings,
the pivot, the mass unbalance ``U wz^2`` and ``F_umf``; no hammer, no bias magnet)::

    F_stator = -(F_bearings + F_pivot + F_umf) = F_unbalance - m a_cm

``F_umf`` acts between two parts of the same housing and adds nothing of its own: it shows only through the rotor's
motion ``a_cm`` that it drives.  The housing (with the table, mass ``M`` much larger than the rotor's) accelerates
as ``a = F_stator / M``.  This is the same computation for both motors and holds whatever carries the force; the
accelerometer model's "base" location (``mb_sensors``) divides the bearing and pivot forces (truth channels
``bearing_force_*`` and ``pivot_force_*``) by the base mass, which leaves out the magnetic reaction and equals
this with no unbalanced magnetic force.

The base of Chapters 4 and 6 (:func:`base_run`): the accelerometer on the motor base, radial and axial.  Radially
the base carries the bearing planes and the thrust plate, ``-(F_bearings + F_pivot)`` (the bias magnet of
Chapter 4 stands on its own xy table and micrometer, so its mount is not counted); axially the thrust plate
takes the pivot's normal force ``N`` (the load cell's signal), whose ripple about the static load is what the
base feels through the plate.  On one rigid housing the stator's reaction to the axial magnetic pull (preload
``Fa`` with its 6X / 12X ripple, :func:`axial_magnetic_force`) would also act on it, giving
``Fa(t) - N = -(m g + m z_cm'')``: the ripple then cancels except for the rotor's own axial acceleration.

``a_cm`` is the truth channel ``accel_*`` with the laser target moved to the CM (``h_laser = 0``, an output-only
parameter); ``F_unbalance`` points at ``spin_angle + unbalance_phase`` (exact to the square of the rotor tilt, a
few micro-radians here).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mb_rig_common.quantities import order_fit, whole_revolutions

from .params import ParameterError, check_params
from .simulation import RotorSimulation

__all__ = ["HOUSING_MASS_KG", "HousingVibration", "stator_force", "housing_vibration", "axial_magnetic_force",
           "base_run"]

#: Mass of the motor housing with the free table it is fixed to [kg]: assumed (the dissertation weighs neither);
#: the value of the accelerometer model's base mass (mb_sensors.models.BASE_MASS_KG).  Ratios of two motors on the
#: same table do not depend on it.
HOUSING_MASS_KG = 0.5

G = 9.8


@dataclass
class HousingVibration:
    """Radial housing acceleration along X over whole revolutions of a steady run.

    Attributes
    ----------
    pkpk, zero_pk_1x, rms : float
        Peak-to-peak, 0-pk of the 1X order and RMS (mean removed) of the housing acceleration [m/s^2].
    force_pkpk_n, force_1x_n : float
        The same pk-pk and 1X 0-pk of the force on the stator [N].
    housing_mass_kg : float
    revolutions : int
    speed_hz : float
    """

    pkpk: float
    zero_pk_1x: float
    rms: float
    force_pkpk_n: float
    force_1x_n: float
    housing_mass_kg: float
    revolutions: int
    speed_hz: float

    def to_dict(self) -> dict:
        """JSON-ready, accelerations also in mG (1 mG = 9.8e-3 m/s^2)."""
        mg = 1e3 / G
        return {"pkpk_m_s2": self.pkpk, "zero_pk_1x_m_s2": self.zero_pk_1x, "rms_m_s2": self.rms,
                "pkpk_mg": self.pkpk * mg, "zero_pk_1x_mg": self.zero_pk_1x * mg, "rms_mg": self.rms * mg,
                "force_pkpk_n": self.force_pkpk_n, "force_1x_0pk_n": self.force_1x_n,
                "housing_mass_kg": self.housing_mass_kg, "revolutions": self.revolutions,
                "speed_rpm": self.speed_hz * 60.0,
                "kind": "housing acceleration along X on a free table: F_stator / M, F_stator = F_unbalance - "
                        "m a_cm (bearings, pivot and the magnetic reaction on the stator together); pk-pk, 1X "
                        "0-pk and RMS over whole revolutions"}


def stator_force(params, block):
    """Horizontal force of the rotor on the housing [N], X and Y, from a truth block run with ``h_laser = 0``.

    The reactions of bearings, pivot and motor magnet together: ``F_unbalance - m a_cm`` (module docstring).
    """
    rate = 2.0 * math.pi * block["speed_hz"]
    unbalance = params["U"] * rate * rate
    angle = block["spin_angle"] + params["unbalance_phase"]
    fx = unbalance * np.cos(angle) - params["m"] * block["accel_x"]
    fy = unbalance * np.sin(angle) - params["m"] * block["accel_y"]
    return fx, fy


def housing_vibration(params, duration_s=1.0, start="steady", housing_mass_kg=HOUSING_MASS_KG,
                      sample_rate_hz=None, with_signal=False):
    """Steady radial housing vibration of a motor on a free table (module docstring).

    Parameters
    ----------
    params : dict
        Rotor parameters (completed with defaults, validated); no hammer or bias magnet may act.
    duration_s : float
        Rotor time simulated; the last half is evaluated over whole revolutions [s].
    start : {"steady", "spinning"}
    housing_mass_kg : float
        Mass of housing and table [kg].
    sample_rate_hz : float, optional
        Truth rate; default the largest 1/(n dt) not above 10 kHz.
    with_signal : bool
        Also return the times [s] and the housing acceleration along X [m/s^2] of the window.

    Returns
    -------
    HousingVibration, or (HousingVibration, times, acceleration) with ``with_signal``.
    """
    p = check_params(dict(params))
    if p["absorber_mass"] > 0.0 or p["bias_force"] > 0.0:
        raise ParameterError("housing_vibration: the bias magnet's mount also carries force to the base; "
                             "absorber_mass and bias_force must be 0")
    if not housing_mass_kg > 0.0:
        raise ParameterError(f"housing_mass_kg = {housing_mass_kg!r}: must be positive")
    p["h_laser"] = 0.0
    rate = sample_rate_hz or 1.0 / (p["dt"] * max(1, math.ceil(1.0 / (10_000.0 * p["dt"]) - 1e-9)))
    sim = RotorSimulation(p, start=start)
    n = int(round(duration_s * rate))
    sim.advance(n // 2, rate)
    block = sim.advance(n - n // 2, rate)
    if block.touchdown is not None:
        raise ParameterError(f"housing_vibration: touchdown at {block.touchdown.time_s:g} s")
    n_rev, n_whole = whole_revolutions(block["spin_angle"])
    if n_rev < 1:
        raise ParameterError(f"housing_vibration: duration_s = {duration_s:g} s holds no whole revolution")
    fx, _ = stator_force(p, block)
    fx, psi = fx[:n_whole], block["spin_angle"][:n_whole]
    force_1x = float(order_fit(psi, fx, (1,)).amplitudes[0])
    ax = fx / housing_mass_kg
    result = HousingVibration(float(np.ptp(ax)), force_1x / housing_mass_kg, float(np.std(ax)), float(np.ptp(fx)),
                              force_1x, housing_mass_kg, n_rev, p["speed_hz"])
    if with_signal:
        return result, block.times[:n_whole], ax
    return result


def axial_magnetic_force(params, spin_angle):
    """Downward axial magnetic pull on the rotor [N]: ``Fa`` with its 6X and 12X ripple, at each spin angle.

    The motor's preload (magnetic sheet and stator) of the model's right-hand side (``mb_sim.elements.rotor`` and
    ``magnetic_force``); the bias magnet's upward pull is not part of it.
    """
    psi = np.asarray(spin_angle, dtype=float)
    return (params["Fa"] + params["axial_6x"] * np.cos(6.0 * psi + params["axial_6x_phase"])
            + params["axial_12x"] * np.cos(12.0 * psi + params["axial_12x_phase"]))


def base_run(params, duration_s=1.0, start="steady", sample_rate_hz=None):
    """A steady run for the accelerometer on the motor base: the truth block and where its evaluation starts.

    Parameters
    ----------
    params : dict
        Rotor parameters (completed with defaults, validated); the bias magnet may act (its mount stands apart).
    duration_s : float
        Rotor time simulated [s]; the second half is the evaluation window (the first lets the instruments'
        filters settle).
    start : {"steady", "spinning"}
    sample_rate_hz : float, optional
        Truth rate; default the largest 1/(n dt) not above 10 kHz.

    Returns
    -------
    params : dict
        The validated parameters used.
    block : TruthBlock
        Every truth channel over the whole run (``bearing_force_*``, ``pivot_force_*``, ``pivot_normal_force``,
        ``spin_angle``, ``drive_torque``, ...).
    first : int
        Index of the first sample of the evaluation window.

    Raises
    ------
    ParameterError
        A touchdown, or a window without a whole revolution.
    """
    p = check_params(dict(params))
    rate = sample_rate_hz or 1.0 / (p["dt"] * max(1, math.ceil(1.0 / (10_000.0 * p["dt"]) - 1e-9)))
    n = int(round(duration_s * rate))
    block = RotorSimulation(p, start=start).advance(n, rate)
    if block.touchdown is not None:
        raise ParameterError(f"base_run: touchdown at {block.touchdown.time_s:g} s")
    first = n // 2
    if whole_revolutions(block["spin_angle"][first:])[0] < 1:
        raise ParameterError(f"base_run: duration_s = {duration_s:g} s holds no whole revolution in its second half")
    return p, block, first
