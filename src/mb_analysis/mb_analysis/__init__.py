"""Analyses of the rig's records: pure numpy/scipy, no ROS.

damping   log_decrement -> DampingResult (impulse test, section 2.3)
frf       h1_estimate -> FRFResult, half_power_damping -> (zeta, fn_hz)
runout    order_spectrum -> OrderSpectrum, runout_figures -> RunoutResult (RRO, section 2.4)
friction  fit_friction_curve -> FrictionCurve, BALL_BEARING_FIG_2_16 (Fig. 2-16)
blocks    BlockAssembler: sample blocks -> contiguous arrays, gaps and dropped samples counted
"""

from mb_analysis.blocks import BlockAssembler
from mb_analysis.damping import DampingResult, DampingStatus, log_decrement
from mb_analysis.frf import FRFResult, HalfPower, h1_estimate, half_power_damping
from mb_analysis.friction import BALL_BEARING_FIG_2_16, FrictionCurve, FrictionStatus, fit_friction_curve
from mb_analysis.runout import OrderSpectrum, RunoutResult, RunoutStatus, order_spectrum, runout_figures

__all__ = [
    "BlockAssembler",
    "DampingResult", "DampingStatus", "log_decrement",
    "BALL_BEARING_FIG_2_16", "FrictionCurve", "FrictionStatus", "fit_friction_curve",
    "FRFResult", "HalfPower", "h1_estimate", "half_power_damping",
    "OrderSpectrum", "RunoutResult", "RunoutStatus", "order_spectrum", "runout_figures",
]
