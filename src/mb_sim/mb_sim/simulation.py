"""Stepping interface of the rotor model: ``RotorSimulation`` (blocks of truth samples) and its initial states."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import kernel
from .elements.clearance import Touchdown, touchdown_from_kernel
from .elements.hammer import make_pulse
from .elements.motor import balancing_integral
from .elements.pivot import static_penetration
from .elements.rotor import quaternion_from_tilt, quaternion_matrix, tilt_angles, twist_angle
from .linear import _steady_responses, steady_response
from .params import ParameterError, check_params, pivot_load, validate_value
from .state import (
    ABSORBER_POS,
    ABSORBER_VEL,
    CHANNEL_INDEX,
    NCH,
    NY,
    OMEGA,
    POS,
    QUAT,
    SPEED_INTEGRAL,
    SPIN_INTEGRAL,
    TRUTH_CHANNELS,
    VEL,
    VX,
    VY,
    VZ,
    WZ,
    X,
    Y,
    Z,
)

STARTS = ("rest", "spinning", "steady")


def place_linear(state, params, q, rate, spin_rate):
    """Write linear coordinates ``q = [X, Y, tilt_x, tilt_y]`` and their rates into ``state`` (spin angle 0).

    With a bias-magnet absorber ``q`` may carry the magnet position ``[..., X_a, Y_a]`` too.

    The attitude is ``Rx(tilt_x) Ry(tilt_y)``; its angular velocity ``tilt_x' X + tilt_y' Rx(tilt_x) Y +
    psi' axis`` with ``psi'`` chosen so that the body spin rate is exactly ``Omega``.  The pivot sphere keeps
    its static penetration.
    """
    x, y, tilt_x, tilt_y = (float(v) for v in q[:4])
    vx, vy, rate_x, rate_y = (float(v) for v in rate[:4])
    if len(q) > 4:
        state[ABSORBER_POS] = q[4:6]
        state[ABSORBER_VEL] = rate[4:6]
    state[QUAT] = quaternion_from_tilt(tilt_x, tilt_y)
    rot = quaternion_matrix(state[QUAT])
    axis = rot[:, 2]
    swing = rate_x * np.array([1.0, 0.0, 0.0]) + rate_y * np.array([0.0, math.cos(tilt_x), math.sin(tilt_x)])
    inertial = swing + (spin_rate - float(axis @ swing)) * axis
    state[OMEGA] = rot.T @ inertial
    state[X], state[Y], state[VX], state[VY] = x, y, vx, vy
    arm = params["l3"] - params["r_f"]
    state[Z] = params["r_f"] - static_penetration(params) + arm * axis[2]
    state[VZ] = -arm * (rate_x * math.sin(tilt_x) * math.cos(tilt_y) + rate_y * math.cos(tilt_x) * math.sin(tilt_y))


def initial_state(params, start, response=None):
    """Initial state and commanded spin rate for ``start`` = "rest", "spinning" or "steady".

    "rest": centred, not spinning, on the pivot in static equilibrium, drive commanded to 0.
    "spinning": centred, spinning at ``speed_hz`` with the speed loop already balancing the losses.
    "steady": spinning as above, the rotor placed on the linearised model's steady periodic response at
    ``speed_hz`` (``mb_sim.linear.steady_response``: the unbalance whirl, pivot friction included), so that the
    slow, lightly damped modes (backward conical near 0.45 Hz, zeta ~0.006 at 60.5 Hz) are not excited.
    ``response``, if given, is that steady response, already solved (``initial_states``).
    """
    if start not in STARTS:
        raise ParameterError(f"start {start!r}: allowed values are {', '.join(STARTS)}")
    state = np.zeros(NY)
    state[Z] = params["l3"] - static_penetration(params)
    state[QUAT] = (1.0, 0.0, 0.0, 0.0)
    commanded_rate = 0.0
    if start == "steady":
        response = steady_response(params) if response is None else response
        place_linear(state, params, *response.state(0.0), 2.0 * math.pi * params["speed_hz"])
    if start in ("spinning", "steady"):
        commanded_rate = 2.0 * math.pi * params["speed_hz"]
        state[WZ] = commanded_rate
        normal = pivot_load(params)
        state[SPEED_INTEGRAL] = balancing_integral(params, commanded_rate, normal)
    return state, commanded_rate


def initial_states(params_list, start):
    """``initial_state`` of many validated parameter sets: states ``(NY, NS)`` and commanded rates ``(NS,)``.

    For "steady" the steady responses of all the scenarios are solved together
    (``mb_sim.linear.steady_response_batch``).
    """
    if start not in STARTS:
        raise ParameterError(f"start {start!r}: allowed values are {', '.join(STARTS)}")
    responses = _steady_responses(params_list) if start == "steady" else [None] * len(params_list)
    states = np.zeros((NY, len(params_list)))
    rates = np.zeros(len(params_list))
    for s, (params, response) in enumerate(zip(params_list, responses)):
        states[:, s], rates[s] = initial_state(params, start, response)
    return states, rates


def half_steps_per_sample(params, sample_rate_hz):
    """Sample period in half integration steps: ``h = 2 / (sample_rate_hz dt)``, which must be a whole number >= 1.

    The allowed rates are ``2 / (h dt)``: ``1 / (n dt)`` (``h = 2 n``, samples at whole steps) and the rates
    whose period ends at a step's midpoint (``h`` odd: 2/dt, 2/(3 dt), ...), where the sample is RK4's continuous
    extension (``kernel.integrate``); the steps, and so the trajectory, are the same at every rate. With ``h`` odd
    a block must hold an even number of samples, so that it ends on a whole step (``whole_step_samples``).
    """
    if not (isinstance(sample_rate_hz, (int, float)) and math.isfinite(sample_rate_hz) and sample_rate_hz > 0):
        raise ParameterError(f"sample_rate_hz = {sample_rate_hz!r}: must be a positive number")
    ratio = 2.0 / (sample_rate_hz * params["dt"])
    halves = round(ratio)
    if halves < 1 or abs(ratio - halves) > 1e-9 * ratio:
        dt = params["dt"]
        raise ParameterError(
            f"sample_rate_hz = {sample_rate_hz:g}: its period must be a whole number of half steps dt / 2 = "
            f"{0.5 * dt:g} s; allowed rates are 2/(h dt) for h = 1, 2, 3, ..., e.g. {2.0 / dt:g}, {1.0 / dt:g}, "
            f"{2.0 / (3.0 * dt):g}, {0.5 / dt:g} Hz")
    return halves


def whole_step_samples(params, sample_rate_hz, n_samples):
    """The number of samples nearest ``n_samples`` (not above it, at least one step) that ends on a whole step.

    Unchanged where a sample period is a whole number of steps; where it is an odd number of half steps
    (``half_steps_per_sample``) an odd count becomes the even one below it, and at least 2.
    """
    if half_steps_per_sample(params, sample_rate_hz) % 2 == 0:
        return int(n_samples)
    return max(2, int(n_samples) - int(n_samples) % 2)


@dataclass
class TruthBlock:
    """A block of truth samples.

    Attributes
    ----------
    t0 : float
        Time of the first sample [s].
    sample_rate_hz : float
    data : dict of str to ndarray
        One array per channel of ``TRUTH_CHANNELS``, all of length ``n``.
    touchdown : Touchdown or None
        Set when the block was cut at a touchdown; no sample lies at or after it.
    rub : Touchdown or None
        With ``touchdown = 1``: the first contact of the rub within the block (mode "rub"); the block goes on.
    """

    t0: float
    sample_rate_hz: float
    data: dict
    touchdown: Touchdown | None = None
    rub: Touchdown | None = None

    @property
    def n(self) -> int:
        """Number of samples."""
        return len(next(iter(self.data.values()))) if self.data else 0

    @property
    def times(self) -> np.ndarray:
        """Sample times [s]."""
        return self.t0 + np.arange(self.n) / self.sample_rate_hz

    def __getitem__(self, name):
        return self.data[name]

    def as_array(self) -> np.ndarray:
        """Channels as rows of one (n_channels, n) array, in ``TRUTH_CHANNELS`` order."""
        return np.vstack([self.data[name] for name, _ in TRUTH_CHANNELS])


class RotorSimulation:
    """The rotor model advanced in blocks, for the ROS node and procedures.

    Parameters
    ----------
    params : dict, optional
        Parameter values by name (completed with defaults, validated).
    start : {"rest", "spinning", "steady"}
        Initial condition (see ``initial_state``).  At "rest" the commanded speed is 0 until
        ``command_speed`` or ``set_params(speed_hz=...)`` is called.
    """

    def __init__(self, params=None, start="rest"):
        self._params = check_params(dict(params or {}))
        self.reset(start)

    # --- state and parameters -------------------------------------------------------------------------------
    @property
    def params(self) -> dict:
        """Copy of the current parameter values."""
        return dict(self._params)

    @property
    def t(self) -> float:
        """Simulated time [s]."""
        return self._t

    @property
    def commanded_speed_hz(self) -> float:
        """Commanded spin speed [Hz]."""
        return self._column[kernel.P_CMD] / (2.0 * math.pi)

    def reset(self, start="rest"):
        """Restart from ``start`` at t = 0, clearing any touchdown and hammer pulse."""
        state, rate = initial_state(self._params, start)
        self._y = state.reshape(NY, 1).copy()
        self._t = 0.0
        self._pulse = None
        self._column = kernel.pack_params(self._params, rate)
        self.touchdown = None

    def set_linear_state(self, q, q_rate):
        """Move the rotor to the linear coordinates ``q = [X, Y, tilt_x, tilt_y]`` [m, rad] with rates ``q_rate``.

        The spin rate, spin-loop integral and time are kept; the spin angle restarts at 0 and the pivot keeps
        its static penetration (an initial perturbation for decay and stability tests).
        """
        q = np.asarray(q, dtype=float)
        q_rate = np.asarray(q_rate, dtype=float)
        if q.shape != (4,) or q_rate.shape != (4,) or not (np.all(np.isfinite(q)) and np.all(np.isfinite(q_rate))):
            raise ParameterError(f"set_linear_state: q and q_rate must be 4 finite numbers, got {q!r}, {q_rate!r}")
        state = self._y[:, 0].copy()
        spin_rate = float(state[WZ])
        place_linear(state, self._params, q, q_rate, spin_rate)
        state[WZ], state[SPIN_INTEGRAL] = spin_rate, 0.0
        self._y[:, 0] = state

    def set_params(self, **changes):
        """Change parameters while running (validated; ``speed_hz`` also becomes the commanded speed)."""
        candidate = dict(self._params)
        for name, value in changes.items():
            candidate[name] = validate_value(name, value)
        candidate = check_params(candidate)
        rate = self._column[kernel.P_CMD]
        if "speed_hz" in changes:
            rate = 2.0 * math.pi * candidate["speed_hz"]
        self._params = candidate
        self._column = kernel.pack_params(candidate, rate, self._pulse)

    def command_speed(self, speed_hz):
        """Set the commanded spin speed [Hz] (the ``speed_hz`` parameter)."""
        self.set_params(speed_hz=speed_hz)

    def fire_hammer(self, peak_force_n=None, impulse_ns=None, duration_s=None, z_body_m=0.0, direction=(1.0, 0.0),
                    delay_s=0.0):
        """Schedule a half-sine hammer pulse.

        Parameters
        ----------
        peak_force_n, impulse_ns : float, optional
            Peak force [N] or impulse [N s]; if neither is given, the ``hammer_peak_force`` parameter.
        duration_s : float, optional
            Pulse duration [s]; default the ``hammer_duration`` parameter.
        z_body_m : float
            Axial body position of the impact above the CM [m].
        direction : tuple of float
            Horizontal direction (X, Y) of the force in the stator frame.
        delay_s : float
            Delay from now to the pulse start [s].

        Returns
        -------
        start_s, impulse_ns : float
        """
        if peak_force_n is None and impulse_ns is None:
            peak_force_n = self._params["hammer_peak_force"]
        duration = self._params["hammer_duration"] if duration_s is None else duration_s
        for name, value in (("peak_force_n", peak_force_n), ("impulse_ns", impulse_ns), ("duration_s", duration),
                            ("delay_s", delay_s), ("z_body_m", z_body_m)):
            if value is not None and not (math.isfinite(value) and (value >= 0 or name == "z_body_m")):
                raise ParameterError(f"fire_hammer {name} = {value!r}: must be a finite number >= 0")
        if self._pulse is not None and self._t < self._pulse.start_s + self._pulse.duration_s:
            raise ParameterError(f"fire_hammer: the previous pulse runs until "
                                 f"{self._pulse.start_s + self._pulse.duration_s:.6f} s (now {self._t:.6f} s)")
        try:
            pulse = make_pulse(peak_force_n, impulse_ns, duration, self._t + delay_s, z_body_m, direction)
        except ValueError as error:
            raise ParameterError(f"fire_hammer: {error}") from None
        self._pulse = pulse
        kernel.set_pulse(self._column, pulse)
        return pulse.start_s, pulse.impulse_ns

    # --- stepping ---------------------------------------------------------------------------------------------
    def whole_step_samples(self, n_samples, sample_rate_hz) -> int:
        """``n_samples`` rounded so that a block ends on a whole step (module function ``whole_step_samples``)."""
        return whole_step_samples(self._params, sample_rate_hz, n_samples)

    def advance(self, n_samples, sample_rate_hz) -> TruthBlock:
        """Integrate ``n_samples`` output periods and return the truth samples.

        The first sample is the state at the current time; afterwards ``t`` has moved by ``n_samples /
        sample_rate_hz``; ``n_samples`` must end the block on a whole step (``half_steps_per_sample``).  If a
        bearing point reaches the clearance, the block ends before it, ``touchdown`` is set and the simulation
        refuses to advance further (``reset`` starts again); with ``touchdown = 1`` the rotor rubs on instead and
        the block's ``rub`` holds the first contact in it.
        """
        if self.touchdown is not None:
            raise RuntimeError(f"the rotor touched down ({self.touchdown.message()}); call reset() to start again")
        n_samples = int(n_samples)
        if n_samples < 0:
            raise ParameterError(f"n_samples = {n_samples}: must be >= 0")
        halves = half_steps_per_sample(self._params, sample_rate_hz)
        if (n_samples * halves) % 2:
            raise ParameterError(
                f"n_samples = {n_samples} at sample_rate_hz = {sample_rate_hz:g} (dt = {self._params['dt']:g} s, "
                f"a sample every {halves} half steps): a block must end on a whole step; give an even n_samples "
                f"(whole_step_samples rounds it)")
        t_start = self._t
        out = np.zeros((NCH, 1, n_samples))
        active = np.ones(1, dtype=np.bool_)
        n_valid = np.zeros(1, dtype=np.int64)
        touch = np.zeros((3, 1))
        channels = np.arange(NCH, dtype=np.int64)
        kernel.integrate(self._y, self._column.reshape(-1, 1), t_start, self._params["dt"], halves, n_samples, 0,
                         channels, out, active, n_valid, touch)
        block_touchdown = block_rub = None
        if active[0]:
            self._t = t_start + (n_samples * halves // 2) * self._params["dt"]
            if touch[0, 0] > 0.0:  # the kernel's first contact of a rub (touchdown = 1)
                block_rub = touchdown_from_kernel(touch[:, 0], self._params["clearance"], rub=True)
        else:
            block_touchdown = touchdown_from_kernel(touch[:, 0], self._params["clearance"])
            self.touchdown = block_touchdown
            self._t = block_touchdown.time_s
        n = int(n_valid[0])
        data = {name: out[i, 0, :n].copy() for i, (name, _) in enumerate(TRUTH_CHANNELS)}
        return TruthBlock(t0=t_start, sample_rate_hz=float(sample_rate_hz), data=data, touchdown=block_touchdown,
                          rub=block_rub)

    def state_summary(self) -> dict:
        """Current state for the RotorState message (SI units)."""
        y = self._y[:, 0]
        values = kernel.truth_values(self._t, self._y, self._column.reshape(-1, 1))
        channel = CHANNEL_INDEX
        rot = quaternion_matrix(y[QUAT])
        tilt_x, tilt_y = tilt_angles(y[QUAT])
        return {
            "t": self._t,
            "position": tuple(float(v) for v in y[POS]),
            "velocity": tuple(float(v) for v in y[VEL]),
            "tilt_x": tilt_x,
            "tilt_y": tilt_y,
            "spin_angle": twist_angle(y[QUAT], y[SPIN_INTEGRAL]),
            "quaternion": tuple(float(v) for v in y[QUAT]),
            "angular_velocity": tuple(float(v) for v in y[OMEGA]),
            "axis": tuple(float(v) for v in rot[:, 2]),
            "speed_hz": float(y[WZ] / (2.0 * math.pi)),
            "commanded_speed_hz": self.commanded_speed_hz,
            "drive_torque_nm": float(values[channel["drive_torque"]]),
            "friction_torque_nm": float(values[channel["friction_torque"]]),
            "pivot_normal_force_n": float(values[channel["pivot_normal_force"]]),
            "upper_bearing_radial_m": float(values[channel["upper_gap_radial"]]),
            "lower_bearing_radial_m": float(values[channel["lower_gap_radial"]]),
            "clearance_m": self._params["clearance"],
            "touchdown": self.touchdown is not None,
        }

    @property
    def state_vector(self) -> np.ndarray:
        """Copy of the raw state vector (layout in ``mb_sim.state``)."""
        return self._y[:, 0].copy()
