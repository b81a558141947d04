"""Steady-state runs: ``simulate`` (one scenario, what ``./rig simulate`` reports) and ``simulate_batch``."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from mb_rig_common.quantities import (
    order_amplitudes_rows,
    order_fit,
    runout,
    runout_rows,
    whole_revolutions,
    whole_revolutions_rows,
)

from . import kernel
from .elements.clearance import Touchdown, touchdown_from_kernel
from .params import ParameterError, check_params, check_params_batch
from .simulation import half_steps_per_sample, initial_state, initial_states, whole_step_samples
from .state import CHANNEL_INDEX, NY

STEADY_CHANNELS = ("laser_x", "laser_y", "spin_angle", "drive_torque")
HARMONIC_ORDERS = (1, 2, 3)


@dataclass
class SimulationResult:
    """Steady-state summary of one run.

    Attributes
    ----------
    rro_x_m, rro_y_m, rro_m : float or None
        RRO of the laser target over the whole revolutions of the last third (``mb_rig_common.quantities.runout``):
        pk-pk of the synchronous average per axis and their root-sum-square (None after a touchdown that stopped
        the run).
    harmonics_x_m, harmonics_y_m : dict of int to float
        0-pk amplitude of the orders 1, 2, 3 of the laser-target displacement along X and along Y.
    touchdown : Touchdown or None
        The touchdown that stopped the run (``touchdown = 0``).
    rub : Touchdown or None
        With ``touchdown = 1``: the first contact of the rub; the run went on and the figures include the rub
        (status "rub").
    drive_torque_nm : float or None
        Mean drive torque over the same window.
    revolutions : int
        Whole revolutions in the window.
    params : dict
    duration_s, wall_s : float
        Rotor time simulated and wall time taken.
    tir_x_m, tir_y_m, tir_m : float or None
        TIR: pk-pk of the raw laser-target record over the same revolutions, per axis and root-sum-square.
    """

    rro_x_m: float | None
    rro_y_m: float | None
    rro_m: float | None
    harmonics_x_m: dict
    harmonics_y_m: dict
    touchdown: Touchdown | None
    drive_torque_nm: float | None
    revolutions: int
    params: dict
    duration_s: float
    wall_s: float
    tir_x_m: float | None = None
    tir_y_m: float | None = None
    tir_m: float | None = None
    status: str = "ok"
    rub: Touchdown | None = None
    laser_x: np.ndarray = field(default=None, repr=False)
    laser_y: np.ndarray = field(default=None, repr=False)
    spin_angle: np.ndarray = field(default=None, repr=False)

    @property
    def rtf(self) -> float:
        """Rotor seconds per wall second."""
        return self.duration_s / self.wall_s if self.wall_s > 0 else float("inf")

    def to_dict(self) -> dict:
        """JSON-ready form with the keys of the ``./rig simulate`` contract (amplitudes in um)."""
        def um(value):
            return None if value is None else value * 1e6

        first = self.touchdown or self.rub  # the first touchdown: the stop, or the first contact of a rub

        return {
            "rro_um": um(self.rro_m),
            "rro_x_um": um(self.rro_x_m),
            "rro_y_um": um(self.rro_y_m),
            "rro_kind": "pk-pk of the synchronous average at the laser target over whole revolutions of the last "
                        "third; rro = rss of x, y",
            "tir_um": um(self.tir_m),
            "tir_x_um": um(self.tir_x_m),
            "tir_y_um": um(self.tir_y_m),
            "tir_kind": "pk-pk of the raw laser-target record over the same revolutions; tir = rss of x, y",
            "harmonics_um": {f"{k}X": um(v) for k, v in self.harmonics_x_m.items()},
            "harmonics_kind": "0-pk of the laser-target displacement along X (harmonics_y_um: along Y)",
            "harmonics_y_um": {f"{k}X": um(v) for k, v in self.harmonics_y_m.items()},
            "touchdown": False if first is None else first.time_s,
            "touchdown_detail": None if first is None else first.to_dict(),
            "drive_torque_nm": self.drive_torque_nm,
            "revolutions": self.revolutions,
            "duration_s": self.duration_s,
            "status": self.status,
            "params": dict(self.params),
            "rtf": self.rtf,
        }

    def plot_runout(self, ax):
        """Plot the laser-target orbit of the steady-state window on a matplotlib axis (um)."""
        ax.plot(self.laser_x * 1e6, self.laser_y * 1e6)
        ax.set_xlabel("laser target X [um]")
        ax.set_ylabel("laser target Y [um]")
        ax.set_aspect("equal")
        return ax


def _default_rate(dt):
    """Output rate for the steady-state window: the largest 1/(n dt) not above 10 kHz."""
    return 1.0 / (dt * max(1, math.ceil(1.0 / (10_000.0 * dt) - 1e-9)))


def _warm_up(y, P, dt, channels, batch):
    """Load (or compile) the kernel before the timed call, so ``rtf`` measures integration only."""
    ns = 1
    args = (y[:, :ns].copy(), P[:, :ns].copy(), 0.0, dt, 2, 0, 0, channels, np.zeros((len(channels), ns, 0)),
            np.ones(ns, dtype=np.bool_), np.zeros(ns, dtype=np.int64), np.zeros((3, ns)))
    if batch:
        kernel.integrate_batch(*args)
    else:
        kernel.integrate(*args)


def _prepare(params_list, duration_s, sample_rate_hz, start, record_from_s=None, batch=False):
    """Checked parameters, step, rates and the kernel's arrays of a run.

    ``batch``: checks, steady starts (``initial_states``) on arrays over the scenarios; else one by one.
    """
    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ParameterError(f"duration_s = {duration_s!r}: must be a positive number of seconds")
    if batch:
        checked = check_params_batch(params_list)
    else:
        checked = [check_params(dict(p or {})) for p in params_list]
    dts = {p["dt"] for p in checked}
    if len(dts) != 1:
        raise ParameterError(f"dt: a batch needs one integration step for all scenarios, got {sorted(dts)}")
    dt = dts.pop()
    rate = _default_rate(dt) if sample_rate_hz is None else sample_rate_hz
    halves = half_steps_per_sample(checked[0], rate)
    n_samples = whole_step_samples(checked[0], rate, int(round(duration_s * rate)))
    if record_from_s is None:
        record_from = int(math.ceil(n_samples * 2.0 / 3.0))
    elif not (math.isfinite(record_from_s) and 0.0 <= record_from_s < duration_s):
        raise ParameterError(f"record_from_s = {record_from_s!r}: from 0 to below duration_s = {duration_s!r} s")
    else:
        record_from = int(round(record_from_s * rate))
    ns = len(checked)
    if batch:
        y, rates = initial_states(checked, start)
    else:
        y, rates = np.zeros((NY, ns)), np.zeros(ns)
        for s, p in enumerate(checked):
            y[:, s], rates[s] = initial_state(p, start)
    P = np.zeros((kernel.NPK, ns))
    for s, p in enumerate(checked):
        P[:, s] = kernel.pack_params(p, rates[s])
    channels = np.array([CHANNEL_INDEX[c] for c in STEADY_CHANNELS], dtype=np.int64)
    out = np.zeros((len(channels), ns, n_samples - record_from))
    return checked, dt, rate, halves, n_samples, record_from, y, P, channels, out


def _summarise(params, out_s, n_valid, touch_s, active, duration_s, wall_s):
    laser_x, laser_y, spin, drive = (out_s[i, :n_valid] for i in range(4))
    touchdown = rub = None
    if not active:
        touchdown = touchdown_from_kernel(touch_s, params["clearance"])
    elif touch_s[0] > 0.0:  # the first contact of a rub (touchdown = 1): the run went on
        rub = touchdown_from_kernel(touch_s, params["clearance"], rub=True)
    empty = {k: None for k in HARMONIC_ORDERS}
    n_rev, n = whole_revolutions(spin)
    if touchdown is not None or n_rev < 1:
        return SimulationResult(None, None, None, empty, dict(empty), touchdown, None, n_rev, params, duration_s,
                                wall_s, status="touchdown" if touchdown is not None else "too short", rub=rub,
                                laser_x=laser_x, laser_y=laser_y, spin_angle=spin)
    x, yy, psi = laser_x[:n], laser_y[:n], spin[:n]
    figures = runout(x, yy, psi)
    amplitudes = order_fit(psi, np.column_stack((x, yy)), HARMONIC_ORDERS).amplitudes
    harmonics_x, harmonics_y = ({k: float(a) for k, a in zip(HARMONIC_ORDERS, amplitudes[:, j])} for j in (0, 1))
    return SimulationResult(figures.rro_x, figures.rro_y, figures.rro, harmonics_x, harmonics_y, None,
                            float(np.mean(drive[:n])), n_rev, params, duration_s, wall_s, tir_x_m=figures.tir_x,
                            tir_y_m=figures.tir_y, tir_m=figures.tir, status="ok" if rub is None else "rub", rub=rub,
                            laser_x=x, laser_y=yy, spin_angle=psi)


# samples of one record times the records summarised together by _summarise_batch (its arrays: ~30 MB)
_SUMMARY_SAMPLES = 2**19


def _summarise_batch(checked, out, n_valid, touch, active, duration_s, wall_s):
    """``_summarise`` of every scenario of a batch: the runout and the order fits on arrays over the scenarios.

    The figures equal those of ``_summarise`` scenario by scenario (RRO, TIR and harmonics bit for bit, the drive
    torque to round-off); scenarios without a steady window (touchdown, too short) go through it.
    """
    ns = len(checked)
    revs, _ = whole_revolutions_rows(out[2], n_valid)
    results = [None] * ns
    steady = []
    for s in range(ns):
        if active[s] and revs[s] >= 1:
            steady.append(s)
        else:
            results[s] = _summarise(checked[s], out[:, s], int(n_valid[s]), touch[:, s], bool(active[s]),
                                    duration_s, wall_s)
    per_chunk = max(1, _SUMMARY_SAMPLES // max(1, out.shape[2]))
    for first in range(0, len(steady), per_chunk):
        index = np.array(steady[first:first + per_chunk])
        # a run of consecutive scenarios (the usual case) as views, without copies
        rows = slice(index[0], index[-1] + 1) if index[-1] - index[0] == index.size - 1 else index
        x, y, psi, drive = (out[c, rows] for c in range(4))
        figures = runout_rows(x, y, psi, n_valid[rows])
        n = figures.samples
        amplitudes = order_amplitudes_rows(psi, (x, y), n, HARMONIC_ORDERS)
        inside = np.arange(out.shape[2]) < n[:, None]
        torque = np.where(inside, drive, 0.0).sum(axis=1) / n
        for j, s in enumerate(index.tolist()):
            harmonics_x, harmonics_y = ({k: float(a) for k, a in zip(HARMONIC_ORDERS, amplitudes[j, :, c])}
                                        for c in (0, 1))
            k = int(n[j])
            # the first contact of a rub (touchdown = 1): the run went on, its figures include the rub
            rub = touchdown_from_kernel(touch[:, s], checked[s]["clearance"], rub=True) if touch[0, s] > 0.0 else None
            results[s] = SimulationResult(
                float(figures.rro_x[j]), float(figures.rro_y[j]), float(figures.rro[j]), harmonics_x, harmonics_y,
                None, float(torque[j]), int(revs[s]), checked[s], duration_s, wall_s,
                tir_x_m=float(figures.tir_x[j]), tir_y_m=float(figures.tir_y[j]), tir_m=float(figures.tir[j]),
                status="ok" if rub is None else "rub", rub=rub, laser_x=out[0, s, :k], laser_y=out[1, s, :k],
                spin_angle=out[2, s, :k])
    return results


def simulate(params=None, duration_s=6.0, sample_rate_hz=None, start="steady",
             record_from_s=None) -> SimulationResult:
    """Run one scenario and summarise its steady state (last third, whole revolutions).

    Parameters
    ----------
    params : dict, optional
        Parameter values (completed with defaults, validated).
    duration_s : float
        Rotor time [s].
    sample_rate_hz : float, optional
        Output rate of the window; default the largest 1/(n dt) not above 10 kHz.
    start : {"steady", "spinning", "rest"}
        Initial condition (``initial_state``): by default (as ``./rig simulate``) "steady", on the linear steady
        response, free of the slow transient that "spinning" (centred at ``speed_hz``) starts: its lightly
        damped backward conical mode (0.45 Hz at 60.5 Hz) still biases the RRO after 4-6 s.
    record_from_s : float, optional
        Start of the window summarised and kept (``laser_x``, ...) [s]; default the last third.
    """
    checked, dt, rate, halves, n_samples, record_from, y, P, channels, out = _prepare(
        [params], duration_s, sample_rate_hz, start, record_from_s)
    active = np.ones(1, dtype=np.bool_)
    n_valid = np.zeros(1, dtype=np.int64)
    touch = np.zeros((3, 1))
    _warm_up(y, P, dt, channels, batch=False)
    wall = time.perf_counter()
    kernel.integrate(y, P, 0.0, dt, halves, n_samples, record_from, channels, out, active, n_valid, touch)
    wall = time.perf_counter() - wall
    return _summarise(checked[0], out[:, 0], int(n_valid[0]), touch[:, 0], bool(active[0]), duration_s, wall)


def simulate_batch(params_list, duration_s=6.0, sample_rate_hz=None, start="steady", record_from_s=None):
    """Run many scenarios together: blocks of ``kernel.LANES`` scenarios in SIMD lanes, the blocks in threads.

    The parameter checks (``check_params_batch``), the steady starts (``simulation.initial_states``) and the
    summaries (``_summarise_batch``) work on arrays over the scenarios too.  Results equal those of ``simulate``
    for each scenario to round-off (the lane code and the one-scenario code may round differently) and do not
    depend on the other scenarios of the batch; all scenarios need the same ``dt``. The arguments are those of
    ``simulate``.  ``wall_s`` of each result is the wall time of the kernel call of the whole batch.

    Returns
    -------
    list of SimulationResult
    """
    params_list = list(params_list)
    if not params_list:
        return []
    checked, dt, rate, halves, n_samples, record_from, y, P, channels, out = _prepare(
        params_list, duration_s, sample_rate_hz, start, record_from_s, batch=True)
    ns = len(checked)
    active = np.ones(ns, dtype=np.bool_)
    n_valid = np.zeros(ns, dtype=np.int64)
    touch = np.zeros((3, ns))
    _warm_up(y, P, dt, channels, batch=True)
    wall = time.perf_counter()
    kernel.integrate_batch(y, P, 0.0, dt, halves, n_samples, record_from, channels, out, active, n_valid, touch)
    wall = time.perf_counter() - wall
    return _summarise_batch(checked, out, n_valid, touch, active, duration_s, wall)
