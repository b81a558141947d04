"""``./rig sweep``: parameter grids and Monte Carlo tolerances on the batch integrator (no ROS).

Scenarios are built around a preset (plus ``--set`` overrides): a full factorial grid over ``--grid`` parameters,
``--monte-carlo N`` seeded draws of the ``--tol`` parameters, or both (the same N draws at every grid point).
Every scenario is validated with :func:`mb_sim.params.check_params` before anything runs.  The scenarios are cut
into fixed chunks (``--chunk``, independent of the number of workers) and each chunk runs through
:func:`mb_sim.steady.simulate_batch`, locally in a process pool or on a Dask cluster (``--scheduler``); each
scenario is integrated on its own, so the results do not depend on where a chunk ran.

Exit codes: 0 success, 2 bad input (message on stderr naming what was wrong), 1 failure.
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .cli import _Parser, _run
from .params import MAX_STEPS, PARAMS, ParameterError, check_params, parse_set_args, resolve_params, validate_value

__all__ = ["Tolerance", "MonteCarloSpec", "SweepScenario", "SweepResult", "parse_grid", "parse_tolerance",
           "expand_grid", "draw_monte_carlo", "build_scenarios", "make_chunks", "run_chunk", "run_sweep",
           "sweep_command"]

DISTRIBUTIONS = ("normal", "uniform")
# one SIMD block of the batch integrator (kernel.LANES): a smaller chunk leaves lanes idle
DEFAULT_CHUNK = 16


@dataclass(frozen=True)
class Tolerance:
    """A relative tolerance on one parameter.

    Attributes
    ----------
    name : str
        Parameter name.
    rel_sigma : float
        Relative standard deviation: the drawn value is ``nominal * (1 + rel_sigma * z)`` with ``z`` of zero mean
        and unit standard deviation.
    distribution : {"normal", "uniform"}
        Law of ``z``; "uniform" is uniform on [-sqrt(3), sqrt(3)] (unit standard deviation).
    """

    name: str
    rel_sigma: float
    distribution: str = "normal"


@dataclass(frozen=True)
class MonteCarloSpec:
    """``n`` seeded draws of the tolerances ``tolerances``."""

    n: int
    tolerances: tuple
    seed: int


@dataclass
class SweepScenario:
    """One scenario of a sweep.

    Attributes
    ----------
    index : int
        Position in the sweep.
    changed : dict of str to float
        The swept and drawn parameter values of this scenario (only those).
    params : dict or None
        The full validated parameter set (None when the scenario is invalid).
    error : str or None
        Why the scenario is invalid (it is then not run).
    result : SimulationResult or None
        The steady-state summary, once run (waveforms dropped).
    """

    index: int
    changed: dict
    params: dict | None = None
    error: str | None = None
    result: object = None

    @property
    def status(self) -> str:
        """"invalid", "not run", or the status of the result ("ok", "rub", "touchdown", "too short")."""
        if self.error is not None:
            return "invalid"
        return "not run" if self.result is None else self.result.status

    def to_dict(self) -> dict:
        """The keys of ``./rig simulate --json`` with ``params`` holding the changed names only."""
        if self.result is None:
            entry = {"rro_um": None, "rro_x_um": None, "rro_y_um": None, "harmonics_um": None,
                     "touchdown": None, "drive_torque_nm": None}
        else:
            entry = self.result.to_dict()
        entry.update(index=self.index, params=dict(self.changed), status=self.status)
        if self.error is not None:
            entry["error"] = self.error
        return entry


def _stats(values) -> dict:
    values = np.asarray([v for v in values if v is not None], dtype=float)
    if values.size == 0:
        return {"n": 0, "mean": None, "std": None, "min": None, "max": None}
    return {"n": int(values.size), "mean": float(values.mean()), "std": float(values.std(ddof=1)) if values.size > 1
            else 0.0, "min": float(values.min()), "max": float(values.max())}


@dataclass
class SweepResult:
    """Scenarios of a sweep with their steady-state results.

    Attributes
    ----------
    preset : str
    overrides : dict
        The ``--set`` values, common to every scenario.
    base_params : dict
        The full parameter set around which the sweep is built.
    grid : dict of str to list of float
        Grid axes (empty for a Monte Carlo run alone).
    monte_carlo : MonteCarloSpec or None
    scenarios : list of SweepScenario
    duration_s : float
    start : str
    chunk : int
        Scenarios per ``simulate_batch`` call.
    runner : str
        Where the chunks ran ("local process pool, W workers" or "dask ADDRESS").
    wall_s : float
        Wall time of the whole run.
    """

    preset: str
    overrides: dict
    base_params: dict
    grid: dict
    monte_carlo: MonteCarloSpec | None
    scenarios: list
    duration_s: float
    start: str
    chunk: int
    runner: str = ""
    wall_s: float = 0.0
    files: dict = field(default_factory=dict)

    @property
    def swept_names(self) -> list:
        """The grid names, then the toleranced names."""
        tolerances = self.monte_carlo.tolerances if self.monte_carlo else ()
        return list(self.grid) + [t.name for t in tolerances]

    def rro_um(self) -> list:
        """RRO (pk-pk, um) of each scenario; None where there is no steady state (touchdown, invalid)."""
        return [None if s.result is None or s.result.rro_m is None else s.result.rro_m * 1e6 for s in self.scenarios]

    def summary(self) -> dict:
        """Statistics of ``rro_um`` (pk-pk) over the scenarios with a steady state, and the status counts."""
        statuses = [s.status for s in self.scenarios]
        return {"rro_um": _stats(self.rro_um()),
                "rro_kind": "pk-pk of the synchronous average at the laser target, rss of X and Y",
                "n_scenarios": len(self.scenarios), "ok_count": statuses.count("ok"),
                "touchdown_count": statuses.count("touchdown"), "rub_count": statuses.count("rub"),
                "invalid_count": statuses.count("invalid"),
                "too_short_count": statuses.count("too short")}

    def to_dict(self) -> dict:
        """JSON-ready form: scenarios, summary, grid and Monte Carlo descriptions."""
        monte_carlo = None
        if self.monte_carlo is not None:
            monte_carlo = {"n": self.monte_carlo.n, "seed": self.monte_carlo.seed, "tolerances": {
                t.name: {"rel_sigma": t.rel_sigma, "distribution": t.distribution,
                         "nominal": self.base_params[t.name]} for t in self.monte_carlo.tolerances}}
        return {"preset": self.preset, "set": dict(self.overrides), "base_params": dict(self.base_params),
                "grid": {name: list(values) for name, values in self.grid.items()} or None,
                "monte_carlo": monte_carlo, "duration_s": self.duration_s, "start": self.start, "chunk": self.chunk,
                "runner": self.runner, "wall_s": self.wall_s, "scenarios": [s.to_dict() for s in self.scenarios],
                "summary": self.summary(), "files": dict(self.files)}

    def table(self) -> str:
        """The results as a text table (one row per scenario)."""
        names = self.swept_names
        head = ["#"] + names + ["RRO pk-pk [um]", "1X 0-pk X [um]", "touchdown [s]", "drive torque [N m]", "status"]
        rows = []
        for s in self.scenarios:
            r = s.result
            ok = r is not None and r.rro_m is not None
            touchdown = "-" if r is None else ("no" if r.touchdown is None else f"{r.touchdown.time_s:.4f}")
            if r is not None and r.rub is not None:
                touchdown = f"rub {r.rub.time_s:.4f}"
            rows.append([str(s.index)] + [f"{s.changed[n]:.6g}" for n in names] + [
                f"{r.rro_m * 1e6:.3f}" if ok else "-", f"{r.harmonics_x_m[1] * 1e6:.3f}" if ok else "-", touchdown,
                f"{r.drive_torque_nm:.4e}" if ok else "-", s.status])
        widths = [max(len(h), *(len(row[i]) for row in rows)) if rows else len(h) for i, h in enumerate(head)]
        lines = ["  ".join(h.rjust(w) for h, w in zip(head, widths))]
        lines += ["  ".join(c.rjust(w) for c, w in zip(row, widths)) for row in rows]
        lines += [f"scenario {s.index} invalid: {s.error}" for s in self.scenarios if s.error is not None]
        return "\n".join(lines)

    def plot_rro(self, ax, name):
        """RRO (pk-pk) against the swept parameter ``name``; touchdowns as red crosses on the axis."""
        x = np.array([s.changed[name] for s in self.scenarios])
        rro = self.rro_um()
        ok = np.array([v is not None for v in rro])
        touched = np.array([s.status == "touchdown" for s in self.scenarios])
        ax.plot(x[ok], [v for v in rro if v is not None], "o", label="steady state")
        if touched.any():
            ax.plot(x[touched], np.zeros(touched.sum()), "rx", label="touchdown (no steady state)")
        ax.set_xlabel(f"{name} [{PARAMS[name].unit}]")
        ax.set_ylabel("RRO pk-pk at the laser target [um]")
        ax.legend()
        return ax

    def plot_histogram(self, ax, bins=20):
        """Histogram of the RRO (pk-pk) over the scenarios with a steady state."""
        values = [v for v in self.rro_um() if v is not None]
        ax.hist(values, bins=bins)
        summary = self.summary()
        ax.set_xlabel("RRO pk-pk at the laser target [um]")
        ax.set_ylabel("scenarios")
        ax.set_title(f"{summary['rro_um']['n']} steady, {summary['touchdown_count']} touchdowns, "
                     f"{summary['invalid_count']} invalid")
        return ax

    def write(self, out_dir) -> dict:
        """Write results.json, results.csv and the plots into ``out_dir``; return {kind: path}."""
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        files = {"csv": str(out / "results.csv"), "json": str(out / "results.json")}
        names = self.swept_names
        with open(files["csv"], "w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle)
            writer.writerow(["index"] + names + ["status", "rro_pkpk_um", "rro_x_pkpk_um", "rro_y_pkpk_um",
                                                 "1X_0pk_um", "2X_0pk_um", "3X_0pk_um", "touchdown_s",
                                                 "drive_torque_nm", "error"])
            for s in self.scenarios:
                d = s.to_dict()
                harmonics = d["harmonics_um"] or {}
                writer.writerow([s.index] + [s.changed[n] for n in names] + [
                    s.status, d["rro_um"], d["rro_x_um"], d["rro_y_um"], harmonics.get("1X"), harmonics.get("2X"),
                    harmonics.get("3X"), "" if d["touchdown"] in (None, False) else d["touchdown"],
                    d["drive_torque_nm"], s.error or ""])
        for name in names:
            fig, ax = plt.subplots(figsize=(6, 4))
            self.plot_rro(ax, name)
            files[f"rro_vs_{name}"] = str(out / f"rro_vs_{name}.png")
            fig.savefig(files[f"rro_vs_{name}"], dpi=100, bbox_inches="tight")
            plt.close(fig)
        if self.monte_carlo is not None:
            fig, ax = plt.subplots(figsize=(6, 4))
            self.plot_histogram(ax)
            files["rro_histogram"] = str(out / "rro_histogram.png")
            fig.savefig(files["rro_histogram"], dpi=100, bbox_inches="tight")
            plt.close(fig)
        self.files = files
        with open(files["json"], "w", encoding="utf-8") as handle:
            json.dump(self.to_dict(), handle, indent=1)
        return files


def _number(text, what):
    try:
        value = float(text)
    except ValueError:
        raise ParameterError(f"{what}: {text!r} is not a number") from None
    if not math.isfinite(value):
        raise ParameterError(f"{what}: {text!r} is not finite")
    return value


def _parameter_spec(item: str, what: str, expected: str) -> tuple[str, str]:
    """Split ``NAME=SPEC``; the name must be a parameter of the table (refused with close names otherwise)."""
    name, sep, spec = item.partition("=")
    name = name.strip()
    if not sep or not name or not spec.strip():
        raise ParameterError(f"{what}: expected {expected}")
    if name not in PARAMS:
        validate_value(name, 0.0)  # raises the unknown-name message with close names
    return name, spec


# The most scenarios one sweep may hold (grid points times draws): their parameter sets and results stay in memory.
MAX_SCENARIOS = 100_000


def parse_grid(item: str) -> tuple[str, list]:
    """Parse ``NAME=START:STOP:N`` (N points, ends included) or ``NAME=v1,v2,...`` into (name, values).

    Raises
    ------
    ParameterError
        Bad syntax, unknown name, or a value outside the parameter's range.
    """
    what = f"--grid {item!r}"
    name, spec = _parameter_spec(item, what, "NAME=START:STOP:N or NAME=v1,v2,...")
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise ParameterError(f"{what}: a range is START:STOP:N (three fields), got {len(parts)}")
        start, stop = _number(parts[0], what), _number(parts[1], what)
        try:
            count = int(parts[2])
        except ValueError:
            raise ParameterError(f"{what}: N = {parts[2]!r} must be a whole number of points >= 1") from None
        if count > MAX_SCENARIOS:
            raise ParameterError(f"{what}: N = {count} points; a sweep has at most {MAX_SCENARIOS} scenarios")
        if count < 1 or (count == 1 and start != stop):
            raise ParameterError(f"{what}: N = {count} points cannot span {start:g} to {stop:g}; use N >= 2")
        values = [float(v) for v in np.linspace(start, stop, count)]
    else:
        values = [_number(v, what) for v in spec.split(",")]
    if len(set(values)) != len(values):
        raise ParameterError(f"{what}: repeated values")
    return name, [validate_value(name, v) for v in values]


def parse_tolerance(item: str) -> Tolerance:
    """Parse ``NAME=REL_SIGMA[,normal|uniform]``.

    Raises
    ------
    ParameterError
        Bad syntax, unknown name, negative or non-numeric sigma, unknown distribution.
    """
    what = f"--tol {item!r}"
    name, spec = _parameter_spec(item, what, "NAME=REL_SIGMA[,normal|uniform]")
    sigma_text, _, distribution = spec.partition(",")
    sigma = _number(sigma_text, what)
    if not sigma > 0:
        raise ParameterError(f"{what}: REL_SIGMA = {sigma:g} must be positive (a relative standard deviation)")
    distribution = distribution.strip() or "normal"
    if distribution not in DISTRIBUTIONS:
        raise ParameterError(f"{what}: distribution {distribution!r}; allowed: {', '.join(DISTRIBUTIONS)}")
    return Tolerance(name, sigma, distribution)


def expand_grid(grid: dict) -> list[dict]:
    """Full factorial of the grid axes, the last axis varying fastest; [{}] for an empty grid."""
    names = list(grid)
    return [dict(zip(names, point)) for point in itertools.product(*(grid[n] for n in names))]


def draw_monte_carlo(base: dict, spec: MonteCarloSpec) -> list[dict]:
    """``spec.n`` draws of the toleranced parameters around ``base`` (seeded: the same seed, the same draws).

    Returns
    -------
    list of dict
        Name to drawn value, one dict per draw (values not validated here).
    """
    rng = np.random.default_rng(spec.seed)
    draws = []
    z = np.empty((spec.n, len(spec.tolerances)))
    # one column per tolerance, in command-line order, so that adding a tolerance leaves earlier columns alone
    for j, tol in enumerate(spec.tolerances):
        if tol.distribution == "normal":
            z[:, j] = rng.standard_normal(spec.n)
        else:
            z[:, j] = rng.uniform(-math.sqrt(3.0), math.sqrt(3.0), spec.n)
    for i in range(spec.n):
        draws.append({t.name: float(base[t.name] * (1.0 + t.rel_sigma * z[i, j]))
                      for j, t in enumerate(spec.tolerances)})
    return draws


def build_scenarios(base: dict, grid: dict, monte_carlo: MonteCarloSpec | None) -> list[SweepScenario]:
    """Every grid point (times every draw), each validated; an invalid one carries its error and is not run.

    Raises
    ------
    ParameterError
        A tolerance on a parameter that is also on the grid, or whose nominal value is 0 (a relative spread of 0
        draws nothing).
    """
    total = math.prod(len(values) for values in grid.values()) * (monte_carlo.n if monte_carlo is not None else 1)
    if total > MAX_SCENARIOS:
        raise ParameterError(f"the grid{' times the draws' if monte_carlo else ''} is {total} scenarios; a sweep has "
                             f"at most {MAX_SCENARIOS} (coarsen the grid or draw fewer)")
    draws = [{}]
    if monte_carlo is not None:
        for tol in monte_carlo.tolerances:
            if tol.name in grid:
                raise ParameterError(f"--tol {tol.name}: the parameter is also on the grid; give it one or the other")
            if base[tol.name] == 0.0:
                raise ParameterError(f"--tol {tol.name}: its nominal value is 0, so a relative tolerance draws "
                                     f"nothing; give it a nominal with --set {tol.name}=VALUE or use --grid")
        draws = draw_monte_carlo(base, monte_carlo)
    scenarios = []
    for point in expand_grid(grid):
        for draw in draws:
            changed = {**point, **draw}
            scenario = SweepScenario(len(scenarios), changed)
            try:
                scenario.params = check_params({**base, **changed})
            except ParameterError as error:
                scenario.error = str(error)
            scenarios.append(scenario)
    return scenarios


def make_chunks(scenarios, chunk: int) -> list[list]:
    """Consecutive runnable scenarios in groups of at most ``chunk`` sharing one ``dt`` (one batch needs one)."""
    chunks, current = [], []
    for s in scenarios:
        if s.params is None:
            continue
        if current and (len(current) == chunk or current[-1].params["dt"] != s.params["dt"]):
            chunks.append(current)
            current = []
        current.append(s)
    return chunks + ([current] if current else [])


def run_chunk(params_list, duration_s, start, numba_threads=1):
    """Run one chunk through ``simulate_batch`` and return its results without waveforms.

    This is the task sent to a process-pool or Dask worker.  ``numba_threads`` bounds the kernel's threads, so
    that W workers use W cores rather than W times all of them.
    """
    import numba

    from .steady import simulate_batch

    numba.set_num_threads(max(1, min(int(numba_threads), numba.config.NUMBA_NUM_THREADS)))
    results = simulate_batch(params_list, duration_s=duration_s, start=start)
    return [dataclasses.replace(r, laser_x=None, laser_y=None, spin_angle=None) for r in results]


class _Progress:
    """A rich progress bar on stderr over the scenarios run."""

    def __init__(self, total, description, show=True):
        from rich.console import Console
        from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

        self._progress = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                                  TimeElapsedColumn(), console=Console(stderr=True),
                                  disable=not show)
        self._task = self._progress.add_task(description, total=total)

    def __enter__(self):
        self._progress.start()
        return self

    def advance(self, n):
        self._progress.advance(self._task, n)

    def __exit__(self, *exc):
        self._progress.stop()


def _run_local(jobs, duration_s, start, workers, progress):
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    results = [None] * len(jobs)
    # spawn: the parent may already hold numba's thread pool, which a fork would copy half-initialised
    with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = {pool.submit(run_chunk, job, duration_s, start): i for i, job in enumerate(jobs)}
        for future in as_completed(futures):
            results[futures[future]] = future.result()
            progress.advance(len(results[futures[future]]))
    return results


def _run_dask(jobs, duration_s, start, address, progress):
    from distributed import Client, as_completed

    try:
        client = Client(address, timeout="20s")
    except (OSError, TimeoutError) as error:
        raise RuntimeError(f"cannot reach the Dask scheduler at {address!r}: {error}") from None
    with client:
        futures = [client.submit(run_chunk, job, duration_s, start, pure=False) for job in jobs]
        index = {f.key: i for i, f in enumerate(futures)}
        results = [None] * len(jobs)
        for future in as_completed(futures):
            results[index[future.key]] = future.result()
            progress.advance(len(results[index[future.key]]))
    return results


def run_sweep(preset="wang2005", overrides=None, grid=None, monte_carlo=None, duration_s=6.0, start="steady",
              workers=None, scheduler=None, chunk=DEFAULT_CHUNK, skip_invalid=False, progress=True) -> SweepResult:
    """Build, validate and run a sweep.

    Parameters
    ----------
    preset : str
        Preset name or path.
    overrides : dict, optional
        ``--set`` values common to every scenario.
    grid : dict of str to list of float, optional
        Grid axes (full factorial).
    monte_carlo : MonteCarloSpec, optional
        Draws around the preset (at every grid point when both are given).
    duration_s : float
        Rotor time of each scenario [s].
    start : {"steady", "spinning", "rest"}
        Initial condition of every scenario (``simulation.initial_state``); "steady" is free of start-up
        transients.
    workers : int, optional
        Local process-pool size (default ``os.cpu_count()``); 1 runs in this process.  The pool spawns fresh
        interpreters, so a script calling this with ``workers > 1`` needs ``if __name__ == "__main__":``.
    scheduler : str, optional
        Dask scheduler address; when given, the chunks run there instead.
    chunk : int
        Scenarios per ``simulate_batch`` call (the same wherever the chunks run).
    skip_invalid : bool
        Run the valid scenarios and keep the invalid ones, with their error, in the result; otherwise refuse.
    progress : bool
        Show a progress bar on stderr.

    Returns
    -------
    SweepResult

    Raises
    ------
    ParameterError
        Bad options, or invalid scenarios (naming each) unless ``skip_invalid``.
    """
    from .simulation import STARTS

    if not (math.isfinite(duration_s) and 0 < duration_s < 1e5):
        raise ParameterError(f"--duration {duration_s!r}: must be a positive number of seconds below 1e5")
    if start not in STARTS:
        raise ParameterError(f"--start {start!r}: allowed values are {', '.join(STARTS)}")
    if int(chunk) < 1:
        raise ParameterError(f"--chunk {chunk!r}: must be a whole number of scenarios >= 1")
    workers = (os.cpu_count() or 1) if workers is None else int(workers)
    if workers < 1:
        raise ParameterError(f"--workers {workers!r}: must be >= 1")
    overrides = dict(overrides or {})
    grid = dict(grid or {})
    base = resolve_params(preset, overrides)
    scenarios = build_scenarios(base, grid, monte_carlo)
    valid = [s for s in scenarios if s.error is None]
    steps = sum(math.ceil(duration_s / s.params["dt"]) for s in valid)
    if steps > MAX_STEPS:  # the grid may hold dt: the cost of every scenario at its own step
        raise ParameterError(f"--duration {duration_s:g} s for {len(valid)} scenarios (dt from "
                             f"{min(s.params['dt'] for s in valid):g} s) is {steps:.3g} RK4 steps; the limit is "
                             f"{MAX_STEPS:.0e} (raise dt, shorten the run or sweep fewer scenarios)")
    invalid = [s for s in scenarios if s.error is not None]
    if invalid and not skip_invalid:
        listed = "; ".join(f"scenario {s.index} {s.changed}: {s.error}" for s in invalid[:5])
        more = f" (and {len(invalid) - 5} more)" if len(invalid) > 5 else ""
        raise ParameterError(f"{len(invalid)} of {len(scenarios)} scenarios invalid: {listed}{more}; narrow the "
                             f"grid or the tolerances, or pass --skip-invalid to run the others and list these")
    jobs_scenarios = make_chunks(scenarios, int(chunk))
    jobs = [[s.params for s in job] for job in jobs_scenarios]
    runner = (f"dask {scheduler}" if scheduler else "this process" if workers == 1
              else f"local process pool, {workers} workers")
    wall = time.perf_counter()
    total = sum(len(j) for j in jobs)
    with _Progress(total, f"{total} scenarios", show=progress) as bar:
        if scheduler:
            results = _run_dask(jobs, duration_s, start, scheduler, bar)
        elif workers == 1:
            results = []
            for job in jobs:
                results.append(run_chunk(job, duration_s, start))
                bar.advance(len(job))
        else:
            results = _run_local(jobs, duration_s, start, workers, bar)
    wall = time.perf_counter() - wall
    for job, job_results in zip(jobs_scenarios, results):
        for scenario, result in zip(job, job_results):
            scenario.result = result
    return SweepResult(str(preset), overrides, base, grid, monte_carlo, scenarios, duration_s, start, int(chunk),
                       runner, wall)


def _sweep(argv):
    parser = _Parser(prog="rig sweep", description="Parameter grids and Monte Carlo tolerances around a preset, "
                     "run on the batch integrator (no ROS): steady-state RRO of every scenario.")
    parser.add_argument("--preset", default="wang2005", help="preset name in mb_sim/config or a YAML path")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="NAME=VALUE",
                        help="override one parameter for every scenario (repeatable)")
    parser.add_argument("--grid", action="append", default=[], metavar="NAME=START:STOP:N|NAME=v1,v2,...",
                        help="a grid axis (repeatable; full factorial over the axes)")
    parser.add_argument("--monte-carlo", type=int, default=None, metavar="N", help="number of random draws")
    parser.add_argument("--tol", action="append", default=[], metavar="NAME=REL_SIGMA[,normal|uniform]",
                        help="relative standard deviation of a parameter for --monte-carlo (repeatable; uniform "
                        "draws have the same standard deviation)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the Monte Carlo draws (default 0)")
    parser.add_argument("--duration", type=float, default=6.0, help="rotor time of each scenario in s (default 6)")
    parser.add_argument("--start", default="steady",
                        help="initial condition: steady (the default: on the linear steady response, free of "
                             "start-up transients), spinning (centred at speed) or rest")
    parser.add_argument("--workers", type=int, default=None, help="local processes (default: all cores)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="run the chunks on this Dask scheduler (e.g. tcp://host:8786) instead of locally")
    parser.add_argument("--chunk", type=int, default=DEFAULT_CHUNK,
                        help=f"scenarios per batch call (default {DEFAULT_CHUNK})")
    parser.add_argument("--skip-invalid", action="store_true",
                        help="run the valid scenarios and list the invalid ones instead of refusing the sweep")
    parser.add_argument("--out", default=None, metavar="DIR", help="write results.json, results.csv and plots")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    args = parser.parse_args(argv)

    overrides = parse_set_args(args.overrides)
    grid = {}
    for item in args.grid:
        name, values = parse_grid(item)
        if name in grid:
            raise ParameterError(f"--grid {name}: given twice")
        if name in overrides:
            raise ParameterError(f"--grid {name}: also given with --set; give it one or the other")
        grid[name] = values
    monte_carlo = None
    if args.monte_carlo is not None or args.tol:
        if args.monte_carlo is None or args.monte_carlo < 1:
            raise ParameterError(f"--monte-carlo {args.monte_carlo!r}: --tol needs --monte-carlo N with N >= 1")
        if not args.tol:
            raise ParameterError("--monte-carlo: needs at least one --tol NAME=REL_SIGMA")
        tolerances = tuple(parse_tolerance(item) for item in args.tol)
        if len({t.name for t in tolerances}) != len(tolerances):
            raise ParameterError("--tol: a parameter is given twice")
        monte_carlo = MonteCarloSpec(args.monte_carlo, tolerances, args.seed)
    if not grid and monte_carlo is None:
        raise ParameterError("rig sweep: give at least one --grid or --monte-carlo N with --tol")

    result = run_sweep(args.preset, overrides, grid, monte_carlo, args.duration, args.start, args.workers,
                       args.scheduler, args.chunk, args.skip_invalid)
    if args.out:
        result.write(args.out)
    if args.json:
        print(json.dumps(result.to_dict()))
        return 0
    print(result.table())
    summary = result.summary()
    rro = summary["rro_um"]
    if rro["n"]:
        print(f"RRO pk-pk over {rro['n']} steady scenarios: mean {rro['mean']:.3f} um, std {rro['std']:.3f} um, "
              f"min {rro['min']:.3f} um, max {rro['max']:.3f} um")
    rubs = f"{summary['rub_count']} rubbing, " if summary["rub_count"] else ""
    print(f"{summary['n_scenarios']} scenarios: {summary['ok_count']} ok, {rubs}{summary['touchdown_count']} "
          f"touchdown, {summary['invalid_count']} invalid; {result.wall_s:.1f} s wall on {result.runner}")
    for kind, path in result.files.items():
        print(f"{kind}: {path}")
    return 0


def sweep_command(argv) -> int:
    """``./rig sweep`` entry point; returns the exit code."""
    return _run(_sweep, list(argv))
