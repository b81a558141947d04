"""The nonlinear rotor model of MODEL.md: one module per physical element, a compiled RK4 kernel on top."""

from .clearance import Touchdown
from .hammer import HammerPulse, make_pulse
from .reference import mechanical_energy, reference_rhs
from .simulation import STARTS, TRUTH_CHANNELS, RotorSimulation, TruthBlock, initial_state
from .steady import SimulationResult, harmonic_amplitudes, simulate, simulate_batch

__all__ = [
    "TRUTH_CHANNELS", "STARTS", "RotorSimulation", "TruthBlock", "Touchdown", "HammerPulse", "make_pulse",
    "initial_state", "reference_rhs", "mechanical_energy", "SimulationResult", "simulate", "simulate_batch", "harmonic_amplitudes",
]
