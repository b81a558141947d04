"""The accelerometer on the motor base (Chapters 4 and 6): what it reads against the forces the base carries.

The forces are taken here from the element functions of the model (``mb_sim.elements``) on the states of a run,
not from the truth channels the instrument reads, and the orders are fitted against the shaft angle.
"""

import numpy as np
import pytest

from mb_campaigns.base_vibration import MG, measure
from mb_campaigns.runner import load_campaign
from mb_rig_common.quantities import order_fit, whole_revolutions
from mb_sim.elements.bearing import bearing_forces
from mb_sim.elements.pivot import pivot_contact
from mb_sim.params import resolve_params
from mb_sim.simulation import RotorSimulation

RATE = 10_000.0
DURATION = 1.0
# a 2X radial magnetic force above the CM tilts the rotor at 2X; the unbalance force turning with the tilted body
# then has an axial part at 2X - 1X = 1X: a real axial 1X on the pivot (about 7e-9 N here)
TILT_2X = {"umf_2x": 2e-4, "l_umf": 1e-3}


def _element_forces(params, duration_s):
    """Per sample over the whole revolutions of the second half of a run from the steady orbit (the samples the
    accelerometer's figures are taken over): the radial force of bearings and pivot on the rotor (X), the bearing
    force alone, the pivot normal force, and the shaft angle."""
    sim = RotorSimulation(params, start="steady")
    total = int(round(duration_s * RATE))
    sim.advance(total // 2, RATE)
    n = total - total // 2
    rows = []
    for _ in range(n):
        state = sim.state_vector
        psi = sim.advance(1, RATE)["spin_angle"][0]  # the sample at ``state``
        bearing, pivot = bearing_forces(params, state)[0], pivot_contact(params, state)[0]
        rows.append((bearing[0] + pivot[0], bearing[0], pivot[2], psi))
    radial, bearing_x, normal, psi = np.array(rows).T
    _, n_whole = whole_revolutions(psi)
    return radial[:n_whole], bearing_x[:n_whole], normal[:n_whole], psi[:n_whole]


def _one_x(psi, signal):
    # with the 6X and 12X of the axial ripple in the fit: left out, a few samples short of whole cycles of them
    # would leak into the 1X more than its size
    return float(order_fit(psi, signal, (1, 6, 12)).amplitudes[0])


def test_base_radial_1x_is_the_bearing_and_pivot_force_over_the_base_mass():
    # the Chapter 4 motor without the magnet: mu N = 0.055 N of pivot friction, a visible share of the base force
    p = resolve_params("bias_magnet_ch4", {"absorber_mass": 0.0, "bias_force": 0.0})
    radial, bearing_x, _, psi = _element_forces(p, 0.4)
    expected = _one_x(psi, radial) / p["base_mass"] / MG
    assert abs(_one_x(psi, bearing_x) / p["base_mass"] / MG - expected) > 0.2 * expected  # the pivot's part
    got = measure(p, duration_s=0.4)  # the accelerometer with its noise and resolution
    assert got["radial"]["1x_0pk_mg"] == pytest.approx(expected, rel=0.01)


def test_base_axial_1x_is_the_pivot_force_1x_over_the_base_mass():
    p = resolve_params("fan_ch6", TILT_2X)
    _, _, normal, psi = _element_forces(p, 0.5)
    expected = _one_x(psi, normal) / p["base_mass"] / MG
    # far below the accelerometer's floor (noise 2 ug/sqrt(Hz), resolution 0.16 mG): read without them
    got = measure(p, duration_s=0.5, ideal=True)
    assert got["axial"]["1x_0pk_mg"] == pytest.approx(expected, rel=0.01)
    assert got["axial"]["1x_0pk_mg"] > 100.0 * measure(resolve_params("fan_ch6"), 0.5, ideal=True)[
        "axial"]["1x_0pk_mg"]  # the 1X comes from the tilt, not from numerical noise


def test_preload_off_leaves_the_axial_1x_as_it_is_in_the_model():
    """The dissertation finds the 1X axial of M4 without its sheet (M4P) 2.4 times M4's (41 %): "a weak axial
    load may result in an increase ... if the shaft is loose". The model's pivot is a penalty spring whose
    stiffness does not depend on the load, and the rotor never leaves the plate at either preload, so nothing in
    it loosens: the axial 1X (from the tilt of the rotor) stays within 10 % while the pivot load halves."""
    motors = load_campaign("fan")["motors"]
    base = resolve_params("fan_ch6", TILT_2X)
    m4p = measure({**base, **motors["M4P"]["set"]}, DURATION, ideal=True)
    m4 = measure({**base, **motors["M4"]["set"]}, DURATION, ideal=True)
    assert m4["pivot_load_n"] > 1.8 * m4p["pivot_load_n"]
    assert m4["axial"]["1x_0pk_mg"] / m4p["axial"]["1x_0pk_mg"] == pytest.approx(1.0, abs=0.1)
    # the UMF ripple the sheet brings shows at 6X on the thrust plate: M4's 1.66 mN against M4P's 1.10 mN
    assert m4["axial"]["6x_0pk_mg"] / m4p["axial"]["6x_0pk_mg"] == pytest.approx(1.66 / 1.10, rel=0.1)
