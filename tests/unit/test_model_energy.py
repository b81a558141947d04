"""Conservation: with c = 0, mu = 0, b_v = 0, no pivot damping, no drive and no unbalance, the mechanical energy
(kinetic, gravity and preload, bearing springs, pivot penalty spring) is constant.

Tolerance: drift below 1e-6 of the vibration energy (the energy above the static, spinning equilibrium) over
10 s, a far stricter measure than relative to the total.
"""

import pytest

from mb_sim.elements.reference import mechanical_energy
from mb_sim.params import resolve_params
from mb_sim.simulation import RotorSimulation, initial_state

CONSERVATIVE = {"c": 0.0, "mu": 0.0, "b_v": 0.0, "pivot_damping": 0.0, "speed_kp": 0.0, "speed_ki": 0.0, "U": 0.0}


@pytest.mark.parametrize("start", ["rest", "spinning"])
def test_energy_drift_over_10_s(start):
    params = resolve_params(overrides=CONSERVATIVE)
    equilibrium, _ = initial_state(params, start)
    sim = RotorSimulation(params, start=start)
    sim.fire_hammer(impulse_ns=2e-4, duration_s=1e-3, z_body_m=4e-3, direction=(0.6, 0.8))
    sim.advance(20, 10_000.0)  # pulse over at 1 ms
    start_energy = mechanical_energy(params, sim.state_vector)
    vibration = start_energy - mechanical_energy(params, equilibrium)
    assert vibration > 1e-7
    sim.advance(100, 10.0)
    drift = abs(mechanical_energy(params, sim.state_vector) - start_energy)
    assert drift < 1e-6 * vibration
