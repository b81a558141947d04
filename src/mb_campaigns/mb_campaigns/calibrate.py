"""``./rig calibrate``: the model's parameters fitted to measured results.

The measured set is the ``results`` of ``./rig analyze`` on an imported recording (one entry per point under
``results.points``), or a JSON file of the same shape written by hand (the dissertation's figures). Each
measured point is run on the model as the bench ran it, and analysed by the same analysis functions the analysis
nodes call (:func:`mb_analysis.damping.log_decrement`, :func:`mb_analysis.runout.runout_figures`):

``impulse``
    at rest with the point's ``set`` (e.g. ``mu = 0``), a half-sine blow of the measured hammer's peak force and
    duration (``hammer``), ``PRE_S`` before it and ``DECAY_S`` after it through the accelerometer's chain with
    its noise and resolution off; quantities ``fn_hz`` and ``zeta``.
``runout``
    on the steady orbit at the measured speed (``speed_rpm``; the point's ``set``, and ``U_factor`` times the
    fitted U where a point names its unbalance as a multiple), ``RECORD_REVOLUTIONS`` whole revolutions of the
    laser target through the laser's chain, noise and resolution off; quantity ``rro_um`` (pk-pk).

The model runs are the rig's numba integrator in-process, without ROS: an impulse point on
:class:`mb_sim.simulation.RotorSimulation`, a runout point as a steady run (:func:`mb_sim.steady.simulate`). The
Jacobian's forward-difference columns are independent model runs: the runout points of all of them run as one
batch on the batch integrator (:func:`mb_sim.steady.simulate_batch`, SIMD lanes and threads) where that is
quicker than one after the other (:func:`batch_pays`: many runs of similar durations), and the batch gives the
sequential runs' values to round-off.

The named parameters are adjusted by :func:`scipy.optimize.least_squares` (trust-region reflective, bounded by
the parameter table's limits) on the residuals ``(model - measured) / sigma``. Sigma is each quantity's
measurement uncertainty: the analysis's own 1-sigma for ``fn_hz`` and ``zeta``; for ``rro_um`` the point's
``rro_uncertainty_um`` where given, else the laser's 0.5 um resolution and 1 % of the value (the spread from
record to record) in quadrature. The fitted values' 1-sigma and correlation come from the covariance
``(J^T J)^-1`` of the weighted residuals at the solution. The set is ``consistent`` with the model when the
chi-square of the weighted residuals is within its 95 % quantile for the degrees of freedom left (n - p; with
none left, when every residual is within its sigma) and no residual exceeds three sigma.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from mb_analysis.damping import log_decrement
from mb_analysis.runout import runout_figures
from mb_sim.params import PARAMS, ParameterError, check_params, resolve_params
from mb_sim.simulation import RotorSimulation
from mb_sim.steady import simulate, simulate_batch

if TYPE_CHECKING:  # imported where used: mb_sensors.models loads scipy.signal, which a campaign's runner never needs
    from mb_sensors.models import InstrumentChain

FS_HZ = 10_000.0
PRE_S = 0.1
DECAY_S = 2.5
RECORD_REVOLUTIONS = 30
SETTLE_S = 0.2
LASER_RESOLUTION_UM = 0.5
RRO_RELATIVE = 0.01
DIFF_STEP = 1e-3
LANE_BLOCK_COST = 7.0  # wall time of one block of batch lanes / one single run (measured: 0.85 s / 0.12 s)


class CalibrationError(ValueError):
    """A bad measured set or fit request: the message names what and what is allowed."""


@dataclass
class Quantity:
    point: str
    quantity: str
    measured: float
    sigma: float


def _chain(instrument: str) -> InstrumentChain:
    """The instrument chain of ``instrument`` at its default settings."""
    from mb_sensors.models import INSTRUMENTS, InstrumentChain, InstrumentSettings
    settings = InstrumentSettings.defaults(instrument)
    settings.noise_density = np.zeros_like(settings.noise_density)
    settings.resolution = np.zeros_like(settings.resolution)
    # the model runs at FS_HZ, the instruments' rate: a truth with nothing above their Nyquist frequency to reject
    settings.aaf_enabled = settings.aaf_enabled and settings.sample_rate_hz < FS_HZ
    return InstrumentChain(INSTRUMENTS[instrument], settings, FS_HZ)


def _measure(instrument: str, data: dict) -> tuple[np.ndarray, InstrumentChain]:
    """The record of ``data`` (truth channels at FS_HZ) through the instrument at its default rate, and the chain."""
    from mb_sensors.models import measure_record
    chain = _chain(instrument)
    return measure_record(chain, np.vstack([data[name] for name in chain.source_channels])), chain


def run_impulse(params: dict, point: dict) -> dict:
    """The model's hammer test of a point: ``fn_hz`` and ``zeta`` of the log decrement (None if it fails)."""
    hammer = point.get('hammer') or {}
    sim = RotorSimulation({**params, 'speed_hz': 0.0}, start='rest')
    before = sim.advance(int(round(PRE_S * FS_HZ)), FS_HZ)
    sim.fire_hammer(peak_force_n=float(hammer.get('peak_force_n', 0.5)),
                    duration_s=float(hammer.get('duration_s', 1e-3)))
    after = sim.advance(int(round(DECAY_S * FS_HZ)), FS_HZ)
    data = {k: np.concatenate([before[k], after[k]]) for k in before.data}
    accel, chain = _measure('accelerometer', data)
    result = log_decrement(accel[0], chain.settings.sample_rate_hz, params['m'])
    return {'fn_hz': result.fn_hz, 'zeta': result.zeta} if result.ok else {'fn_hz': None, 'zeta': None}


def runout_duration_s(point: dict) -> float:
    """Rotor time of a runout point's model run: SETTLE_S and RECORD_REVOLUTIONS + 1 revolutions [s]."""
    return SETTLE_S + (RECORD_REVOLUTIONS + 1) / (float(point['speed_rpm']) / 60.0)


def _runout_of(result) -> dict:
    """``rro_um`` of a steady run kept from t = 0 through the laser's chain.

    RECORD_REVOLUTIONS whole revolutions after SETTLE_S of the :class:`mb_sim.steady.SimulationResult`; what
    follows them (a longer run of a batch) does not change it.
    """
    if result.laser_x is None or result.spin_angle is None or result.touchdown is not None:
        return {'rro_um': None}
    data = {'laser_x': result.laser_x, 'laser_y': result.laser_y, 'spin_angle': result.spin_angle}
    laser, chain = _measure('laser_displacement', data)
    fs = chain.settings.sample_rate_hz
    shaft = data['spin_angle'][::chain.ratio][:laser.shape[1]]
    skip = int(SETTLE_S * fs)
    angle = shaft[skip:] - shaft[skip]
    end = int(np.searchsorted(angle, 2.0 * math.pi * RECORD_REVOLUTIONS))
    figures = runout_figures(laser[0, skip:skip + end], laser[1, skip:skip + end], fs,
                             shaft_angle=shaft[skip:skip + end])
    return {'rro_um': figures.rro_pkpk * 1e6 if figures.ok else None}


def _steady_run(params: dict, point: dict) -> dict:
    return {**params, 'speed_hz': float(point['speed_rpm']) / 60.0}


def run_runout(params: dict, point: dict) -> dict:
    """The model's runout of a point: ``rro_um`` pk-pk over RECORD_REVOLUTIONS whole revolutions."""
    return _runout_of(simulate(_steady_run(params, point), duration_s=runout_duration_s(point),
                               sample_rate_hz=FS_HZ, start='steady', record_from_s=0.0))


def batch_pays(durations: list[float]) -> bool:
    """Whether one batch of steady runs of these durations [s] takes less wall time than one run after another.

    A batch runs blocks of :data:`mb_sim.kernel.LANES` scenarios in SIMD lanes, the blocks on numba's threads,
    every run as long as the longest: a block costs about LANE_BLOCK_COST single runs of that duration.
    """
    import numba

    from mb_sim.kernel import LANES

    if len(durations) < 2:
        return False
    blocks = math.ceil(len(durations) / LANES)
    rounds = math.ceil(blocks / max(1, numba.get_num_threads()))
    return LANE_BLOCK_COST * rounds * max(durations) < sum(durations)


def run_runouts(runs: list[tuple[dict, dict]], batch: bool | None = None, client=None) -> list[dict]:
    """The model's runout of each (parameters, point) pair.

    On a Dask cluster when ``client`` (a ``distributed.Client``) is given, one :func:`run_runout` per task; else as
    one batch on the batch integrator (each pair in a lane of its own, every run as long as the longest point
    needs) when ``batch`` is True, or when None and :func:`batch_pays`; else one :func:`run_runout` each. All three
    agree to round-off (:func:`mb_sim.steady.simulate_batch`).
    """
    if client is not None and runs:
        return client.gather(client.map(run_runout, [r for r, _ in runs], [p for _, p in runs], pure=False))
    durations = [runout_duration_s(point) for _, point in runs]
    if not runs or batch is False or (batch is None and not batch_pays(durations)):
        return [run_runout(params, point) for params, point in runs]
    results = simulate_batch([_steady_run(params, point) for params, point in runs], duration_s=max(durations),
                             sample_rate_hz=FS_HZ, start='steady', record_from_s=0.0)
    return [_runout_of(r) for r in results]


RUNS = {'impulse': run_impulse, 'runout': run_runout}


def measured_points(source: Path, say=None) -> list[dict]:
    """The measured points of a results JSON (``results.points``) or of a recording (through ``./rig analyze``)."""
    if source.is_dir() or source.suffix == '.mcap':
        from mb_campaigns.replay_analysis import analyze_recording
        doc = analyze_recording(source, say=say or (lambda text: print(text, file=sys.stderr)))
    else:
        try:
            doc = json.loads(source.read_text())
        except (OSError, json.JSONDecodeError) as error:
            raise CalibrationError(f'--measured {source}: not a readable JSON file ({error})') from None
    points = (doc.get('results') or doc).get('points') if isinstance(doc, dict) else None
    if not isinstance(points, list) or not points:
        raise CalibrationError(f'--measured {source}: no results.points (one entry per measured point, as '
                               './rig analyze gives for an imported recording)')
    return points


def quantities(points: list[dict]) -> list[Quantity]:
    """The measured quantities with their 1-sigma (see the module notes)."""
    out = []
    for p in points:
        label = str(p.get('label'))
        if p.get('kind') == 'impulse' and p.get('zeta') is not None:
            for name in ('fn_hz', 'zeta'):
                sigma = p.get(f'{name}_uncertainty')
                if not sigma or sigma <= 0:
                    raise CalibrationError(f'point {label!r}: {name} has no uncertainty ({name}_uncertainty > 0)')
                out.append(Quantity(label, name, float(p[name]), float(sigma)))
        elif p.get('kind') == 'runout' and p.get('rro_um') is not None:
            rro = float(p['rro_um'])
            sigma = p.get('rro_uncertainty_um') or math.hypot(LASER_RESOLUTION_UM, RRO_RELATIVE * rro)
            out.append(Quantity(label, 'rro_um', rro, float(sigma)))
    if not out:
        raise CalibrationError('the measured set holds no impulse or runout result to fit')
    return out


def _point_params(params: dict, point: dict) -> dict:
    """The parameters of one measured point: its ``set``, and ``U_factor`` times the fitted U."""
    point_params = dict(params)
    for name, value in (point.get('set') or {}).items():
        point_params[name] = float(value)
    if point.get('U_factor') is not None:
        point_params['U'] = params['U'] * float(point['U_factor'])
    return check_params(point_params)


def model_values_many(param_sets: list[dict], points: list[dict], batch: bool | None = None,
                      client=None) -> list[dict[tuple[str, str], float | None]]:
    """Every measured point run on the model with each parameter set: per set, (point, quantity) -> value.

    With a Dask ``client`` every run is a task of the cluster; else the runout points of all the sets run as one
    batch on the batch integrator where ``batch`` says so (None: where it is quicker; :func:`run_runouts`) and the
    impulse points one by one (a hammer blow is no steady run).
    """
    out = [{} for _ in param_sets]
    steady = []  # (set index, point, its parameters)
    impulses = []
    for p in points:
        kind = p.get('kind')
        if kind not in RUNS:
            continue
        for i, params in enumerate(param_sets):
            (steady if kind == 'runout' else impulses).append((i, p, _point_params(params, p)))
    if client is not None and impulses:
        hammer = client.gather(client.map(run_impulse, [q for _, _, q in impulses], [p for _, p, _ in impulses],
                                          pure=False))
    else:
        hammer = [run_impulse(q, p) for _, p, q in impulses]
    for (i, p, _), value in zip(impulses, hammer):
        for name, v in value.items():
            out[i][(str(p.get('label')), name)] = v
    values = run_runouts([(params, p) for _, p, params in steady], batch=batch, client=client)
    for (i, p, _), value in zip(steady, values):
        for name, v in value.items():
            out[i][(str(p.get('label')), name)] = v
    return out


def model_values(params: dict, points: list[dict], client=None) -> dict[tuple[str, str], float | None]:
    """Every measured point run on the model with ``params``: (point, quantity) -> value."""
    return model_values_many([params], points, batch=False, client=client)[0]


def dask_client(address: str, timeout: str = '20s'):
    """A ``distributed.Client`` of the Dask scheduler at ``address``; CalibrationError when it cannot be reached."""
    try:
        from distributed import Client
    except ImportError:
        raise CalibrationError(f'--scheduler {address}: the Dask distributed package is not installed') from None
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError, ValueError) as error:
        raise CalibrationError(f'--scheduler {address}: cannot reach a Dask scheduler there ({error})') from None


def calibrate(preset: str, overrides: dict, fit: list[str], points: list[dict], progress=None,
              batch: bool | None = None, client=None) -> dict:
    """Fit the parameters ``fit`` so that the model's analysed results match the measured ``points``.

    The Jacobian is by forward differences (a step of DIFF_STEP of each scaled parameter, backwards at an upper
    bound); its columns are independent model runs, evaluated together: as tasks of a Dask cluster when ``client``
    is given (:func:`dask_client`), else the runout points of all of them as one batch on the batch integrator
    when ``batch`` is True (None: when that is quicker, :func:`batch_pays`; False: never), else one after the
    other. All give the same fit to round-off. ``progress(n)`` is called with the number of model evaluations so
    far.
    """
    from scipy import optimize, stats  # here: the runner imports this module for CalibrationError alone
    unknown = [n for n in fit if n not in PARAMS]
    if unknown or not fit:
        raise CalibrationError(f'--fit {",".join(fit)}: names of the parameter table, e.g. k,c,U '
                               f'(unknown: {", ".join(unknown) or "none given"})')
    if len(set(fit)) != len(fit):
        raise CalibrationError(f'--fit {",".join(fit)}: each parameter once')
    base = resolve_params(preset, overrides)
    measured = quantities(points)
    if len(measured) < len(fit):
        raise CalibrationError(f'--fit names {len(fit)} parameters but the measured set holds {len(measured)} '
                               'quantities: at least as many quantities as parameters are needed')
    start = np.array([base[n] for n in fit])
    scale = np.array([abs(v) if v != 0 else _natural_scale(n) for n, v in zip(fit, start)])
    low = np.array([PARAMS[n].minimum for n in fit], dtype=float)
    high = np.array([PARAMS[n].maximum for n in fit], dtype=float)
    low = np.where(start > 0, np.maximum(low, start * 1e-3), low)
    evaluations = [0]

    def params_at(z):
        return {**base, **{n: float(v) for n, v in zip(fit, z * scale)}}

    def weigh(values):
        return np.array([((values.get((q.point, q.quantity)) if values.get((q.point, q.quantity)) is not None
                           else q.measured * 10.0) - q.measured) / q.sigma for q in measured])

    def evaluate(zs) -> list[np.ndarray]:
        """The weighted residuals at each scaled parameter vector of ``zs`` (one model evaluation each)."""
        sets, rows = [], [None] * len(zs)
        for i, z in enumerate(zs):
            try:
                sets.append((i, check_params(params_at(z))))
            except ParameterError:
                rows[i] = np.full(len(measured), 1e3)
        for (i, _), values in zip(sets, model_values_many([p for _, p in sets], points, batch=batch, client=client)
                                  if sets else []):
            rows[i] = weigh(values)
        evaluations[0] += len(zs)
        if progress is not None:
            progress(evaluations[0])
        return rows

    last = {}

    def residuals(z):
        key = z.tobytes()
        if key not in last:
            last.clear()
            last[key] = evaluate([z])[0]
        return last[key]

    def jacobian(z):
        r0 = residuals(z)
        steps = DIFF_STEP * np.maximum(1.0, np.abs(z))
        steps = np.where(z + steps > high / scale, -steps, steps)
        columns = evaluate([z + h * e for h, e in zip(steps, np.eye(len(z)))])
        return np.column_stack([(r - r0) / h for r, h in zip(columns, steps)])

    initial = model_values(base, points, client)
    solution = optimize.least_squares(residuals, start / scale, jac=jacobian, bounds=(low / scale, high / scale),
                                      x_scale='jac', xtol=1e-8, ftol=1e-10, max_nfev=200)
    fitted = params_at(solution.x)
    final = model_values(fitted, points, client)
    jac = solution.jac * (1.0 / scale)  # d r / d p
    try:
        cov = np.linalg.inv(jac.T @ jac)
    except np.linalg.LinAlgError:
        cov = np.linalg.pinv(jac.T @ jac)
    std = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    corr = cov / np.outer(std, std) if np.all(std > 0) else np.full_like(cov, np.nan)
    weighted = residuals(solution.x)
    chi2 = float(np.sum(weighted**2))
    dof = len(measured) - len(fit)
    p_value = float(stats.chi2.sf(chi2, dof)) if dof > 0 else None
    within = bool(np.all(np.abs(weighted) <= 3.0)) and (
        chi2 <= float(stats.chi2.ppf(0.95, dof)) if dof > 0 else bool(np.all(np.abs(weighted) <= 1.0)))
    rows = []
    for q, r in zip(measured, weighted):
        model = final.get((q.point, q.quantity))
        rows.append({'point': q.point, 'quantity': q.quantity, 'measured': q.measured, 'sigma': q.sigma,
                     'model': model, 'model_before': initial.get((q.point, q.quantity)),
                     'relative': (model / q.measured - 1.0) if model is not None and q.measured else None,
                     'normalised': float(r)})
    return {'preset': preset, 'overrides': overrides, 'fit': fit,
            'params': {n: {'value': fitted[n], 'std': float(s), 'start': float(v0), 'unit': PARAMS[n].unit}
                       for n, s, v0 in zip(fit, std, start)},
            'correlation': [[float(v) for v in row] for row in corr],
            'covariance': [[float(v) for v in row] for row in cov], 'model_params': fitted,
            'points': points, 'residuals': rows, 'cost': float(solution.cost),
            'chi_square': chi2, 'dof': dof, 'p_value': p_value, 'consistent': within,
            'evaluations': evaluations[0], 'status': solution.message,
            'set': [f'{n}={fitted[n]!r}' for n in fit],  # exact: a campaign runs these values
            'notes': 'model runs: the numba integrator and the analysis functions in-process (no ROS); '
                     'rro_um pk-pk; consistent: chi-square within its 95 % quantile and every residual within '
                     '3 sigma (with no degree of freedom left, within 1 sigma)'}


def calibrated_overrides(path: Path) -> dict[str, float]:
    """The parameter values of a calibration's JSON for a campaign (``./rig campaign --params-from``).

    The calibration's own ``overrides`` (its ``--set``), then its fitted values (its ``set`` list,
    ``NAME=VALUE``), each checked against the parameter table. A file that is not a calibration's JSON, or a value
    the table does not allow, gives a CalibrationError naming the file, the parameter and the value.
    """
    from mb_sim.params import parse_set_args, validate_value

    try:
        doc = json.loads(Path(path).read_text())
    except (OSError, ValueError) as error:
        raise CalibrationError(f'--params-from {path}: not a readable JSON file ({error})') from None
    fitted = doc.get('set') if isinstance(doc, dict) else None
    if not isinstance(fitted, list) or not fitted or not all(isinstance(item, str) for item in fitted):
        raise CalibrationError(f'--params-from {path}: not a calibration\'s JSON (./rig calibrate --json, or '
                               'calibration.json of its folder): it needs a "set" list of NAME=VALUE strings')
    given = doc.get('overrides') or {}
    if not isinstance(given, dict):
        raise CalibrationError(f'--params-from {path}: "overrides" = {given!r}: an object of parameter values')
    try:
        return {**{name: validate_value(name, str(value)) for name, value in given.items()},
                **parse_set_args(fitted)}
    except ParameterError as error:
        raise CalibrationError(f'--params-from {path}: {error}') from None


def _natural_scale(name: str) -> float:
    return {'l_e': 1e-3, 'h_laser': 1e-3, 'k_c': 10.0}.get(name, 1.0)
