"""The force of the rotor on the housing: the reactions of bearings, pivot and motor magnet, each counted once."""

import numpy as np

from mb_sim.elements.bearing import bearing_forces
from mb_sim.elements.magnetic_force import magnetic_force
from mb_sim.elements.pivot import pivot_contact
from mb_sim.housing import housing_vibration, stator_force
from mb_sim.params import resolve_params
from mb_sim.simulation import RotorSimulation

UMF = {"umf_2x": 0.03, "umf_3x": 0.02, "umf_2x_phase": 0.4, "umf_3x_phase": -1.1, "l_umf": 2e-3}


def test_housing_force_is_the_sum_of_the_reactions_with_the_magnetic_force_once():
    # mu > 0 and U off the CM plane: the pivot carries a lateral force too
    p = {**resolve_params("wang2005", {**UMF, "mu": 0.05, "l_e": 3e-3}), "h_laser": 0.0}
    sim = RotorSimulation(p, start="steady")
    sim.advance(2000, 1e4)
    expected, umf, got = [], [], []
    for _ in range(60):
        state = sim.state_vector
        block = sim.advance(3, 1e4)  # its first sample is ``state``
        # what the rotor puts on the housing: minus each force the housing's parts put on the rotor
        reactions = bearing_forces(p, state)[0] + pivot_contact(p, state)[0] + magnetic_force(p, state)[0]
        expected.append(-reactions[:2])
        umf.append(magnetic_force(p, state)[0][:2])
        got.append([component[0] for component in stator_force(p, block)])
    expected, umf, got = np.array(expected), np.array(umf), np.array(got)
    scale = np.max(np.abs(expected))
    assert np.max(np.abs(umf)) > 0.1 * scale  # the magnetic force is a visible part of it
    np.testing.assert_allclose(got, expected, atol=1e-6 * scale)


def test_the_magnetic_reaction_shakes_the_housing_at_2x_and_3x():
    # above the modes the rotor follows the magnetic force as a free mass, so the housing feels its reaction
    base = resolve_params("wang2005")
    with_umf = housing_vibration({**base, **UMF}, duration_s=1.0)
    without = housing_vibration(base, duration_s=1.0)
    assert with_umf.force_pkpk_n > without.force_pkpk_n + 0.5 * (UMF["umf_2x"] + UMF["umf_3x"])
