"""Vibration of the motor base as Chapters 4 and 6 measured it: an accelerometer on the base, radial and axial.

The model runs alone (:func:`mb_sim.housing.base_run`) with a point's parameters, and the rig's accelerometer chain
(:mod:`mb_sensors.models`, location ``base``: resolution, noise, high-pass and DAQ filter of the datasheet) reads
the base:

- radial (X): the reaction of both bearing planes and of the pivot's lateral force on the thrust plate over the
  base mass, ``-(F_bearings + F_pivot) / base_mass`` (the location's own truth channels);
- axial (Z): the same accelerometer turned to the axis reads the thrust plate's force, the pivot normal force
  ``N`` (the load cell's signal) over the base mass; its ripple about the static load (the first sample's: the
  sensor's high-pass starts settled) is what it sees. The rotor's tilt enters through ``N``: the unbalance force
  turns with the tilted body and has an axial part. Beside it, ``axial_rigid``: the same with the stator's
  reaction to the axial magnetic pull also on the base (``N - Fa(t)``, one rigid housing), which cancels the 6X /
  12X ripple but for the rotor's axial acceleration.

Amplitudes over the whole revolutions of the second half of the run: pk-pk, and the 1X, 6X, 12X orders (0-pk,
fitted against the shaft angle), in mG (1 mG = 9.8e-3 m/s^2, the dissertation's 1 G = 9.8 m/s^2).
"""

from __future__ import annotations

import math

import numpy as np

from mb_rig_common.quantities import order_fit, whole_revolutions
from mb_sensors.models import INSTRUMENTS, InstrumentChain, InstrumentSettings, measure_record
from mb_sim.housing import axial_magnetic_force, base_run

MG = 9.8e-3
ORDERS = (1, 6, 12)
AXIAL_SEED = 11  # noise seed of the axial accelerometer (the radial one keeps the instrument's default)


def _accelerometer(base_mass: float, rate_hz: float, seed: int | None = None, ideal: bool = False) -> InstrumentChain:
    settings = InstrumentSettings.defaults("accelerometer")
    # at the truth's own rate: nothing above the accelerometer's Nyquist frequency, its DAQ filter the identity
    settings.location, settings.sample_rate_hz, settings.aaf_enabled = "base", rate_hz, False
    settings.options["base_mass"] = base_mass
    if ideal:
        settings.noise_density, settings.resolution = np.zeros(2), np.zeros(2)
    if seed is not None:
        settings.seed = seed
    return InstrumentChain(INSTRUMENTS["accelerometer"], settings, rate_hz)


def _amplitudes(signal: np.ndarray, psi: np.ndarray) -> dict:
    fit = order_fit(psi, signal, ORDERS)
    found = {"pkpk_mg": float(np.ptp(signal)) / MG, "rms_mg": float(np.std(signal)) / MG}
    found.update({f"{k}x_0pk_mg": float(a) / MG for k, a in zip(ORDERS, fit.amplitudes)})
    return found


def measure(params: dict, duration_s: float = 1.0, start: str = "steady", ideal: bool = False) -> dict:
    """The base vibration of one point (module docstring), JSON-ready.

    ``ideal``: the accelerometer without noise and quantisation (its filters kept), to see below its floor.

    Keys ``radial``, ``axial``, ``axial_rigid`` (each ``pkpk_mg``, ``rms_mg``, ``1x_0pk_mg``, ``6x_0pk_mg``,
    ``12x_0pk_mg``), ``axial_to_radial_1x_pct``, ``drive_power_w`` (mean drive torque x spin rate),
    ``pivot_load_n`` (mean N), ``base_mass_kg``, ``speed_rpm``, ``revolutions``, ``kind``.
    """
    p, block, first = base_run(params, duration_s=duration_s, start=start)
    rate = block.sample_rate_hz
    radial_chain = _accelerometer(p["base_mass"], rate, ideal=ideal)
    radial = measure_record(radial_chain, np.vstack([block[name] for name in radial_chain.source_channels]))[0]
    normal = block["pivot_normal_force"]
    zeros = np.zeros_like(normal)
    # the axial accelerometer: the force on the rotor along its axis in the first row of the base reading
    axial = measure_record(_accelerometer(p["base_mass"], rate, AXIAL_SEED, ideal),
                           np.vstack([normal, zeros, zeros, zeros]))[0]
    rigid_force = normal - axial_magnetic_force(p, block["spin_angle"])
    axial_rigid = measure_record(_accelerometer(p["base_mass"], rate, AXIAL_SEED, ideal),
                                 np.vstack([rigid_force, zeros, zeros, zeros]))[0]
    # the accelerometer's sample j is at truth index j * ratio: its window over the truth's from ``first`` on, up
    # to the last sample its filter computed from the truth alone (the later ones hold the last truth sample)
    ratio = radial_chain.ratio
    start = -(-first // ratio)
    known = (block["spin_angle"].size - 1 - radial_chain.latency) // ratio + 1
    psi = block["spin_angle"][::ratio][start:known]
    revolutions, n_whole = whole_revolutions(psi)
    window = slice(start, start + n_whole)
    truth_window = slice(start * ratio, (start + n_whole) * ratio)
    psi = psi[:n_whole]
    found = {"radial": _amplitudes(radial[window], psi), "axial": _amplitudes(axial[window], psi),
             "axial_rigid": _amplitudes(axial_rigid[window], psi)}
    found["axial_to_radial_1x_pct"] = (100.0 * found["axial"]["1x_0pk_mg"] / found["radial"]["1x_0pk_mg"]
                                       if found["radial"]["1x_0pk_mg"] > 0 else None)
    speed_hz = float(np.mean(block["speed_hz"][truth_window]))
    found.update({
        "drive_power_w": float(np.mean(block["drive_torque"][truth_window])) * 2.0 * math.pi * speed_hz,
        "pivot_load_n": float(np.mean(normal[truth_window])), "base_mass_kg": p["base_mass"],
        "speed_rpm": 60.0 * speed_hz, "revolutions": revolutions,
        "kind": "accelerometer on the motor base (mb_sensors, location base): radial X = -(F_bearings + F_pivot) / "
                "base_mass; axial = the pivot normal force (thrust plate) over base_mass, its ripple; axial_rigid "
                "= with the stator's reaction to the axial magnetic pull on the same rigid base; pk-pk, RMS and "
                "orders 0-pk over whole revolutions, mG"})
    return found
