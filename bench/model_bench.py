"""Performance figures of the rotor model, each beside a baseline measured in the same run.

- ``model_rtf``: rotor seconds per wall second on one core (wang2005, the default step ``dt``), against
  scipy ``solve_ivp`` DOP853 on a Python right-hand side of the same equations (the element reference
  functions), measured over a shorter span.
- ``batch_speedup``: 256 scenarios advanced as one batch against 256 single runs, end to end; beside it the same
  for the kernel calls alone (``batch_kernel_speedup``), the ratio of the two (``batch_end_to_end_vs_kernel``,
  target >= 0.9) and both against the machine's limit, float64 SIMD lanes times cores.
- ``dt_study``: RRO error of each step against a tight reference (dt = 1e-5 s), to justify the default step.
"""

from __future__ import annotations

import json
import math
import sys
import time

import numpy as np


def _figure(name, value, unit, baseline_name, baseline_value, **extra):
    ratio = None if not baseline_value else value / baseline_value
    return {"name": name, "value": value, "unit": unit, "baseline_name": baseline_name,
            "baseline_value": baseline_value, "ratio": ratio, **extra}


def _solve_ivp_rtf(params, span_s):
    from scipy.integrate import solve_ivp

    from mb_sim.elements.reference import reference_rhs
    from mb_sim.simulation import initial_state
    from mb_sim.state import QUAT

    state, rate = initial_state(params, "spinning")

    def rhs(t, y):
        y = y.copy()
        y[QUAT] /= np.linalg.norm(y[QUAT])
        return reference_rhs(t, y, params, rate)[0]

    wall = time.perf_counter()
    solution = solve_ivp(rhs, (0.0, span_s), state, method="DOP853", rtol=1e-8, atol=1e-12)
    wall = time.perf_counter() - wall
    if not solution.success:
        raise RuntimeError(f"solve_ivp baseline failed: {solution.message}")
    return span_s / wall


def model_rtf(duration_s=6.0, repeats=3, baseline_span_s=0.05):
    """Rotor-s per wall-s of ``simulate`` on wang2005 (best of ``repeats``) and its solve_ivp baseline."""
    from mb_sim.params import resolve_params
    from mb_sim.steady import simulate

    params = resolve_params("wang2005")
    simulate(params, duration_s=0.01)
    rtf = max(simulate(params, duration_s=duration_s).rtf for _ in range(repeats))
    baseline = _solve_ivp_rtf(params, baseline_span_s)
    return _figure("model_rtf", rtf, "rotor-s/wall-s", "solve_ivp DOP853 (rtol 1e-8), Python RHS", baseline,
                   dt_s=params["dt"], threads=1)


def hardware_simd_lanes(itemsize=8):
    """Lanes of the widest vector registers of this CPU for items of ``itemsize`` bytes (float64: 8)."""
    import llvmlite.binding as llvm

    features = llvm.get_host_cpu_features()
    bits = 512 if features.get("avx512f") else 256 if features.get("avx") else 128 if features.get("sse2") else 64
    return bits // (8 * itemsize)


def compiled_simd_lanes():
    """Float64 lanes of the vectors the compiler gives a float64 loop with the kernel's options on this CPU.

    The widest register of the packed double instructions of a small compiled loop (LLVM may prefer narrower
    vectors than the CPU has, e.g. 256 bits on AVX-512 cores; the kernel's lane loops get the same width).
    """
    import re

    from numba import njit

    @njit(cache=False, error_model="numpy", fastmath=True)
    def loop(a, n):
        out = np.empty(n)
        for i in range(n):
            out[i] = a[i] * a[i] + 2.0 * a[i]
        return out

    loop(np.ones(64), 64)
    asm = loop.inspect_asm(loop.signatures[0])
    for register, width in (("zmm", 8), ("ymm", 4), ("xmm", 2)):
        if re.search(rf"v\w+pd\s[^\n]*%{register}", asm):
            return width
    return 1


def cores():
    """CPU cores this process may run on."""
    import os

    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def batch_speedup(n_scenarios=256, duration_s=0.5, target=0.9, repeats=3):
    """One batch of ``n_scenarios`` against the same scenarios run one by one: end to end and the kernel alone.

    Returns the figures ``batch_speedup`` (end to end: checks, steady starts, integration, summaries),
    ``batch_kernel_speedup`` (the kernel calls alone), ``batch_end_to_end_vs_kernel`` (the first speed-up over
    the second; target >= ``target``) and both speed-ups beside the machine's limit, float64 SIMD lanes times
    cores (``batch_speedup_vs_limit``, ``batch_kernel_speedup_vs_limit``).
    """
    import numba

    from mb_sim import kernel
    from mb_sim.params import resolve_params
    from mb_sim.steady import simulate, simulate_batch

    base = resolve_params("wang2005")
    rng = np.random.default_rng(1)
    scenarios = [{**base, "U": float(u), "speed_hz": float(f)}
                 for u, f in zip(rng.uniform(0.5e-6, 3e-6, n_scenarios), rng.uniform(40.0, 100.0, n_scenarios))]
    simulate_batch(scenarios[:2], duration_s=0.01)
    simulate(scenarios[0], duration_s=0.01)
    # the best of ``repeats`` of each, interleaved, so that a burst of load on a shared machine hits both alike;
    # the kernel alone from each result's wall_s, which times the kernel call only (no set-up, no summaries)
    single_wall = single_kernel = batch_wall = batch_kernel = math.inf
    for _ in range(repeats):
        wall = time.perf_counter()
        singles = [simulate(scenario, duration_s=duration_s) for scenario in scenarios]
        single_wall = min(single_wall, time.perf_counter() - wall)
        single_kernel = min(single_kernel, sum(r.wall_s for r in singles))
        wall = time.perf_counter()
        batch = simulate_batch(scenarios, duration_s=duration_s)
        batch_wall = min(batch_wall, time.perf_counter() - wall)
        batch_kernel = min(batch_kernel, batch[0].wall_s)
    total = n_scenarios * duration_s
    threads, n_cores = numba.get_num_threads(), cores()
    hardware, compiled = hardware_simd_lanes(), compiled_simd_lanes()
    limit = hardware * n_cores
    end_to_end, kernel_only = single_wall / batch_wall, single_kernel / batch_kernel
    common = dict(threads=threads, cores=n_cores, block_lanes=kernel.LANES, hardware_simd_lanes_f64=hardware,
                  compiled_simd_lanes_f64=compiled, duration_s=duration_s, n_scenarios=n_scenarios, repeats=repeats)
    limit_name = f"{hardware} float64 SIMD lanes x {n_cores} cores; the compiled vectors: {compiled} lanes"
    return [
        _figure("batch_speedup", total / batch_wall, "scenario rotor-s/wall-s", f"{n_scenarios} single runs",
                total / single_wall, batch_wall_s=batch_wall, single_runs_wall_s=single_wall,
                kernel_only_ratio=kernel_only, limit=limit, **common),
        _figure("batch_kernel_speedup", total / batch_kernel, "scenario rotor-s/wall-s",
                f"{n_scenarios} single runs, kernel calls only", total / single_kernel, batch_kernel_s=batch_kernel,
                single_kernels_s=single_kernel, limit=limit, **common),
        _figure("batch_end_to_end_vs_kernel", end_to_end, "x", "batch_kernel_speedup", kernel_only,
                target=f"ratio >= {target:g}", met=end_to_end >= target * kernel_only,
                batch_overhead_s=batch_wall - batch_kernel, single_overhead_s=single_wall - single_kernel, **common),
        _figure("batch_speedup_vs_limit", end_to_end, "x", limit_name, float(limit), **common),
        _figure("batch_kernel_speedup_vs_limit", kernel_only, "x", limit_name, float(limit), **common),
    ]


def dt_study(steps=(1e-5, 2.5e-5, 5e-5, 1e-4, 2e-4), speeds_hz=(50.0, 60.5, 100.0), duration_s=3.0, out=sys.stdout):
    """Print the RRO error of each step against the first (tightest) one; return the rows."""
    from mb_sim.params import resolve_params
    from mb_sim.steady import simulate

    rows = []
    for speed in speeds_hz:
        reference = None
        for dt in steps:
            params = resolve_params("wang2005", {"dt": dt, "speed_hz": speed})
            # the same 10 kHz output for every step where it divides, so sampling does not enter the comparison
            rate = 1e4 if abs(1e-4 / dt - round(1e-4 / dt)) < 1e-9 else 1.0 / dt
            result = simulate(params, duration_s=duration_s, sample_rate_hz=rate)
            reference = result.rro_m if reference is None else reference
            rows.append({"speed_hz": speed, "dt_s": dt, "rro_um": result.rro_m * 1e6,
                         "relative_error": (result.rro_m - reference) / reference, "rtf": result.rtf,
                         "sample_rate_hz": rate})
            print(f"speed {speed:6.1f} Hz  dt {dt:8.1e} s  RRO {result.rro_m * 1e6:9.4f} um  "
                  f"error {rows[-1]['relative_error']:+.2e}  rtf {result.rtf:7.1f}", file=out)
    return rows


FIGURES = {"model_rtf": lambda: [model_rtf()], "batch_speedup": batch_speedup}


def figures(only=None):
    """Every figure of this file (or those of the groups named in ``only``)."""
    return [figure for name in (only or FIGURES) for figure in FIGURES[name]()]


if __name__ == "__main__":
    if "--dt-study" in sys.argv:
        dt_study()
    else:
        print(json.dumps({"figures": figures()}, indent=1))
