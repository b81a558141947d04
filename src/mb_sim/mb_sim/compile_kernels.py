"""Compile (or load from numba's cache) every kernel the rig's processes call, once, at set-up.

``./rig`` runs this after installing the packages and whenever the kernel's sources change, so that no campaign,
node or test pays the compilation (about 10-20 s) on its first run, and two processes that start together do not
both compile. Run by hand: ``python -m mb_sim.compile_kernels``.
"""
from __future__ import annotations

import time


def compile_kernels() -> float:
    """Call each kernel entry point once on a short run; returns the wall time taken [s]."""
    from .simulation import RotorSimulation
    from .steady import simulate, simulate_batch
    start = time.monotonic()
    simulate(duration_s=0.01)  # integrate
    simulate_batch([{}, {}], duration_s=0.01)  # integrate_batch
    sim = RotorSimulation(start="spinning")
    sim.advance(10, 20_000.0)  # the node's path: every truth channel, samples at step midpoints
    sim.state_summary()  # truth_values
    return time.monotonic() - start


if __name__ == "__main__":
    print(f"kernels ready in {compile_kernels():.1f} s")
