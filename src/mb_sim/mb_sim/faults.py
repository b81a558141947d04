"""Mechanical faults of the rotor as schedules of the model's parameters: plain Python, no ROS.

A fault's timing (onset, step or ramp, duration) is that of :mod:`mb_rig_common.faults`; when it ends, the parameters it
moved return to what they were before it. Each kind moves parameters the kernel already has:

``unbalance`` [kg m]
    a mass unbalance added as a vector at the body angle ``phase`` (rad, default 0): ``U e^{i phi}`` becomes
    ``U_0 e^{i phi_0} + level * dU e^{i phase}`` (a part lost, a deposit; a ramp is a growth).
``pivot_wear`` [1/m]
    the pivot's friction coefficient rises with the sliding distance ``s`` of its contact patch since the onset,
    ``mu = mu_0 + magnitude * s`` (capped at ``mu_max``, default 0.5), and the fillet radius with it,
    ``r_f = r_f0 + r_f_per_m * s`` (option, m per m of sliding, default 0; capped below ``l3``). The sliding
    distance grows at the rim speed of the contact patch, ``2 pi |speed_hz| a_c`` (the spin sliding, which
    dominates the lateral slip by orders of magnitude at speed).
``stiffness_loss`` [-]
    the radial stiffness ``k`` falls by the fraction ``magnitude``, in both bearing planes and every direction
    (both rings weakened alike).
``stiffness_asymmetry`` [-]
    one bearing plane, option ``plane`` = ``upper`` or ``lower`` (default ``lower``, 0 and 1 also taken), loses
    the fraction ``magnitude`` of its stiffness along the stator Y axis (a demagnetised or cracked ring: weaker, and
    anisotropic): its asymmetry ``a`` (``k_asym_up`` or ``k_asym_low``, ``k_y = k (1 - a)``) becomes
    ``1 - (1 - a_0)(1 - level * magnitude)``; the linear model (``mb_sim.linear``) holds the same bearing.
``rub`` [m]
    the radial clearance closes by ``magnitude`` all round (debris in the gap, a swollen coating, thermal growth
    of the rotating ring), ``clearance = clearance_0 - level * magnitude``, and the touchdown becomes a rub
    (``touchdown = 1`` while the fault acts): once the orbit reaches the closed gap the ring pushes back and
    rubs (``mb_sim.elements.rub``) and the run goes on. A closure past the free orbit's radius at the bearing
    planes makes contact; ``magnitude`` must stay below the healthy clearance.

The schedule is stepped by the owner of the simulation: :meth:`FaultSchedule.changes` gives the parameter values
at a time, :meth:`FaultSchedule.next_transition` the next onset or end so that a block can stop there, and
:meth:`FaultSchedule.accumulate` advances the wear.
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass, field

from mb_rig_common.faults import EPS_S, FaultTiming, check_timing, checked_options, transitions

from .params import ParameterError, check_params

__all__ = ["MECHANICAL_FAULTS", "Fault", "FaultSchedule", "make_fault"]

#: kind -> (unit of the magnitude, parameters it moves, what it is)
MECHANICAL_FAULTS = {
    "unbalance": ("kg m", ("U", "unbalance_phase"), "unbalance step or growth: dU at the body angle 'phase'"),
    "pivot_wear": ("1/m", ("mu", "r_f"), "pivot wear: mu (and r_f with r_f_per_m) rising with sliding distance"),
    "stiffness_loss": ("-", ("k",), "loss of radial bearing stiffness: k falls by the fraction given (both planes)"),
    "stiffness_asymmetry": ("-", ("k_asym_up", "k_asym_low"),
                            "loss of one bearing plane's stiffness along the stator Y axis by the fraction given "
                            "(option plane: upper or lower)"),
    "rub": ("m", ("clearance", "touchdown"),
            "rub: the clearance closes by the length given and a touchdown rubs on (touchdown = rub)"),
}
_OPTIONS = {"unbalance": {"phase": 0.0}, "pivot_wear": {"r_f_per_m": 0.0, "mu_max": 0.5},
            "stiffness_loss": {}, "stiffness_asymmetry": {"plane": 1.0}, "rub": {}}
#: the bearing planes of the option ``plane`` (stiffness_asymmetry), by name and by number
PLANES = {"upper": 0.0, "lower": 1.0, "0": 0.0, "1": 1.0}
_PLANE_PARAMS = ("k_asym_up", "k_asym_low")


@dataclass
class Fault(FaultTiming):
    """One scheduled fault (times in the simulation's own time) [s]."""

    options: dict = field(default_factory=dict)
    sliding_m: float = 0.0  # pivot_wear: sliding distance of the contact since the onset

    @property
    def unit(self) -> str:
        return MECHANICAL_FAULTS[self.kind][0]

    def option_texts(self) -> dict:
        """The options as text (the plane of stiffness_asymmetry by name)."""
        return {k: ("upper", "lower")[int(v)] if k == "plane" else f"{v:g}" for k, v in self.options.items()}

    def describe(self) -> str:
        shape = f"ramp over {self.ramp_s:g} s" if self.ramp_s > 0 else "step"
        lasting = f" for {self.duration_s:g} s" if self.duration_s > 0 else ""
        extra = "".join(f", {k} {v}" for k, v in self.option_texts().items())
        return f"{self.kind} {self.magnitude:g} {self.unit} ({shape}{lasting}{extra}) at {self.start_s:.3f} s"


def make_fault(kind: str, magnitude: float, start_s: float, ramp_s: float = 0.0, duration_s: float = 0.0,
               options: dict | None = None) -> Fault:
    """A checked :class:`Fault`; a ParameterError naming the setting, its value and what is allowed."""
    if kind not in MECHANICAL_FAULTS:
        raise ParameterError(f"fault kind {kind!r}: one of {', '.join(MECHANICAL_FAULTS)}")
    check_timing(kind, magnitude, start_s, ramp_s, duration_s, ParameterError)
    if kind in ("stiffness_loss", "stiffness_asymmetry") and not magnitude < 1.0:
        raise ParameterError(f"fault {kind}: magnitude = {magnitude!r}: a fraction of k in [0, 1)")
    options = dict(options or {})
    if kind == "stiffness_asymmetry" and "plane" in options:
        plane = str(options["plane"]).strip().lower()
        plane = {"0.0": "0", "1.0": "1"}.get(plane, plane)
        if plane not in PLANES:
            raise ParameterError(f"fault stiffness_asymmetry: option plane = {options['plane']!r}: upper or lower")
        options["plane"] = PLANES[plane]
    merged = checked_options(kind, options, _OPTIONS[kind], ParameterError)
    return Fault(kind, float(magnitude), float(start_s), float(ramp_s), float(duration_s), options=merged)


class FaultSchedule:
    """The faults of one simulation and the parameters they move.

    Parameters
    ----------
    params : dict
        The healthy parameter values (updated with :meth:`set_healthy` when the user changes one).
    """

    def __init__(self, params: dict):
        self.healthy = dict(params)
        self.faults: list[Fault] = []

    def add(self, fault: Fault) -> None:
        """Schedule ``fault``; a ParameterError when the healthy rotor cannot take it (a rub past the clearance)."""
        if fault.kind == "rub":
            clearance = self.healthy["clearance"]
            if not fault.magnitude < clearance:
                raise ParameterError(f"fault rub: magnitude = {fault.magnitude:g} m: the clearance closes by less "
                                     f"than its healthy {clearance:g} m")
            # the rub must be stable at the run's step (params.py refuses an RK4 step the contact mode outruns)
            check_params({**self.healthy, "touchdown": 1.0, "clearance": clearance - fault.magnitude})
        self.faults.append(fault)

    def set_healthy(self, **values) -> None:
        """Parameters the user set: the healthy values the faults start from."""
        self.healthy.update(values)

    def clear(self, t: float) -> list[Fault]:
        """End every fault at ``t`` (the next :meth:`apply` restores the healthy values); those that had begun."""
        began = [f for f in self.faults if f.started and not f.ended]
        for f in began:
            f.duration_s = max(t - f.start_s, 1e-12)
            f.ended = True
        self.faults = began
        return began

    @property
    def moved(self) -> set:
        """Names of the parameters some fault of the schedule moves."""
        return {p for f in self.faults for p in MECHANICAL_FAULTS[f.kind][1]}

    def next_transition(self, t: float) -> float:
        """The next onset, end of a ramp or end of a fault after ``t`` (inf when none)."""
        times = []
        for f in self.faults:
            times += [f.start_s, f.start_s + f.ramp_s, f.end_s]
        later = [x for x in times if x > t + EPS_S]
        return min(later, default=math.inf)

    def accumulate(self, t0: float, t1: float, speed_hz: float) -> None:
        """Advance the wear over ``[t0, t1]`` at the spin speed ``speed_hz``."""
        for f in self.faults:
            if f.kind == "pivot_wear":
                overlap = max(0.0, min(t1, f.end_s) - max(t0, f.start_s))
                f.sliding_m += overlap * 2.0 * math.pi * abs(speed_hz) * self.healthy["a_c"]

    def changes(self, t: float) -> dict:
        """The values of every parameter the faults move, at time ``t`` (the healthy ones where none acts)."""
        p = {name: self.healthy[name] for name in self.moved}
        unbalance = self.healthy["U"] * cmath.exp(1j * self.healthy["unbalance_phase"])
        for f in self.faults:
            level = f.level(t)
            if f.kind == "unbalance":
                unbalance += level * f.magnitude * cmath.exp(1j * f.options["phase"])
            elif f.kind == "pivot_wear" and level > 0:
                p["mu"] = min(p["mu"] + f.magnitude * f.sliding_m, max(f.options["mu_max"], self.healthy["mu"]))
                p["r_f"] = min(p["r_f"] + f.options["r_f_per_m"] * f.sliding_m, 0.99 * self.healthy["l3"])
            elif f.kind == "stiffness_loss":
                p["k"] = p["k"] * (1.0 - level * f.magnitude)
            elif f.kind == "stiffness_asymmetry" and level > 0:
                name = _PLANE_PARAMS[int(f.options["plane"])]
                p[name] = 1.0 - (1.0 - p[name]) * (1.0 - level * f.magnitude)
            elif f.kind == "rub" and level > 0:
                p["clearance"] = p["clearance"] - level * f.magnitude
                p["touchdown"] = 1.0
        if "U" in p:
            p["U"] = abs(unbalance)
            p["unbalance_phase"] = cmath.phase(unbalance) if abs(unbalance) > 0 else self.healthy["unbalance_phase"]
        return p

    def transitions(self, t: float) -> tuple[list[Fault], list[Fault]]:
        """Faults that began and that ended by ``t`` since the last call (each reported once)."""
        began, ended = transitions(self.faults, t)
        return began, ended

    def apply(self, sim, t: float) -> tuple[list[Fault], list[Fault]]:
        """Bring ``sim`` (a :class:`~mb_sim.simulation.RotorSimulation`) to the faults' parameters at ``t``.

        Returns the faults that began and ended (each once); the ended ones are then forgotten.
        """
        began, ended = self.transitions(t)
        if self.faults:
            changes = self.changes(t)
            current = sim.params
            moved = {k: v for k, v in changes.items() if current[k] != v}
            if moved:
                sim.set_params(**moved)
        self.prune()
        return began, ended

    def prune(self) -> None:
        """Forget the faults that ended (their parameters are back to healthy)."""
        self.faults = [f for f in self.faults if not f.ended]
