"""The set-up compiles the simulation kernels into numba's cache: a fresh process loads them, it compiles none."""
import subprocess
import sys

PROBE = """
from mb_sim import kernel
from mb_sim.simulation import RotorSimulation
from mb_sim.steady import simulate, simulate_batch
simulate(duration_s=0.01)
simulate_batch([{}, {}], duration_s=0.01)
sim = RotorSimulation(start="spinning")
sim.advance(10, 20_000.0)
sim.state_summary()
for f in (kernel.integrate, kernel.integrate_batch, kernel.truth_values):
    print(f.__name__, sum(f.stats.cache_hits.values()), sum(f.stats.cache_misses.values()))
"""


def test_a_fresh_process_loads_every_kernel_from_the_cache():
    # ./rig ran mb_sim.compile_kernels at set-up (its 'kernels' step); a miss here is a compilation
    out = subprocess.run([sys.executable, '-c', PROBE], capture_output=True, text=True, timeout=300, check=True)
    rows = [line.split() for line in out.stdout.splitlines()]
    assert [name for name, *_ in rows] == ['integrate', 'integrate_batch', 'truth_values']
    for name, hits, misses in rows:
        assert (int(hits), int(misses)) == (1, 0), (name, hits, misses)
