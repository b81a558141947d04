"""./rig sweep: grid expansion, Monte Carlo draws, local pool vs Dask vs single runs, bad input."""
import json
import math

import numpy as np
import pytest

from mb_sim.params import ParameterError, resolve_params
from mb_sim.steady import simulate
from mb_sim.sweep import (
    MonteCarloSpec,
    Tolerance,
    build_scenarios,
    draw_monte_carlo,
    expand_grid,
    parse_grid,
    parse_tolerance,
    run_sweep,
    sweep_command,
)

DURATION_S = 0.5


def test_grid_range_and_list_syntax():
    assert parse_grid("k=700:900:5") == ("k", pytest.approx([700.0, 750.0, 800.0, 850.0, 900.0], rel=1e-15))
    assert parse_grid("U=1e-6,2e-6") == ("U", [1e-6, 2e-6])


def test_grid_is_full_factorial_last_axis_fastest():
    grid = {"k": [700.0, 800.0], "U": [1e-6, 2e-6, 3e-6], "mu": [0.0, 0.01]}
    points = expand_grid(grid)
    assert len(points) == 2 * 3 * 2
    assert len({tuple(p.values()) for p in points}) == 12
    assert points[0] == {"k": 700.0, "U": 1e-6, "mu": 0.0}
    assert points[1] == {"k": 700.0, "U": 1e-6, "mu": 0.01}
    assert points[-1] == {"k": 800.0, "U": 3e-6, "mu": 0.01}
    assert expand_grid({}) == [{}]


def test_monte_carlo_counts_seed_and_tolerance_statistics():
    base = resolve_params("wang2005")
    n = 4000
    spec = MonteCarloSpec(n, (Tolerance("k", 0.05, "normal"), Tolerance("U", 0.2, "uniform")), seed=7)
    draws = draw_monte_carlo(base, spec)
    assert len(draws) == n and all(set(d) == {"k", "U"} for d in draws)
    assert draws == draw_monte_carlo(base, spec)  # same seed, same draws
    assert draws != draw_monte_carlo(base, MonteCarloSpec(n, spec.tolerances, seed=8))
    k = np.array([d["k"] for d in draws]) / base["k"] - 1.0
    u = np.array([d["U"] for d in draws]) / base["U"] - 1.0
    # mean within 4 standard errors, standard deviation within 4 of its standard errors (sigma / sqrt(2 n))
    for z, sigma in ((k, 0.05), (u, 0.2)):
        assert abs(z.mean()) < 4 * sigma / math.sqrt(n)
        assert abs(z.std(ddof=1) - sigma) < 4 * sigma / math.sqrt(2 * n)
    half_width = 0.2 * math.sqrt(3.0)
    assert u.min() >= -half_width and u.max() <= half_width and u.max() > 0.95 * half_width
    # a normal law has excess kurtosis 0, a uniform one -1.2
    def kurtosis(z):
        return np.mean((z - z.mean()) ** 4) / z.var() ** 2 - 3.0
    assert abs(kurtosis(k)) < 0.3 and abs(kurtosis(u) + 1.2) < 0.3


def test_invalid_draws_are_kept_and_named_not_dropped():
    base = resolve_params("wang2005")
    scenarios = build_scenarios(base, {}, MonteCarloSpec(200, (Tolerance("mu", 1.0),), seed=1))
    assert len(scenarios) == 200
    invalid = [s for s in scenarios if s.error is not None]
    negative = [s for s in scenarios if s.changed["mu"] < 0]
    assert invalid and [s.index for s in invalid] == [s.index for s in negative]
    assert all("'mu'" in s.error and s.params is None for s in invalid)
    with pytest.raises(ParameterError, match="scenarios invalid: scenario .*'mu'"):
        run_sweep("wang2005", monte_carlo=MonteCarloSpec(200, (Tolerance("mu", 1.0),), seed=1),
                  duration_s=DURATION_S, workers=1, progress=False)


@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    try:
        yield cluster.scheduler_address
    finally:
        cluster.close()


def _numbers(result):
    """Every number of each scenario that must not depend on where it ran (wall time and rtf excluded)."""
    rows = []
    for s in result.scenarios:
        d = s.to_dict()
        rows.append([d["rro_um"], d["rro_x_um"], d["rro_y_um"], *d["harmonics_um"].values(),
                     *d["harmonics_y_um"].values(), d["drive_torque_nm"]])
    return np.array(rows, dtype=float)


def test_local_pool_dask_and_single_runs_agree(dask_cluster):
    grid = {"U": [1e-6, 2e-6], "k": [700.0, 850.0]}
    mc = MonteCarloSpec(2, (Tolerance("mu", 0.2),), seed=3)
    local = run_sweep("wang2005", {"speed_hz": 50.0}, grid, mc, duration_s=DURATION_S, workers=2, chunk=3,
                      progress=False)
    dask = run_sweep("wang2005", {"speed_hz": 50.0}, grid, mc, duration_s=DURATION_S, scheduler=dask_cluster,
                     chunk=3, progress=False)
    assert len(local.scenarios) == 2 * 2 * 2 and all(s.status == "ok" for s in local.scenarios)
    assert [s.changed for s in local.scenarios] == [s.changed for s in dask.scenarios]
    np.testing.assert_allclose(_numbers(dask), _numbers(local), rtol=1e-12, atol=0)
    singles = []
    for s in local.scenarios:
        d = simulate(s.params, duration_s=DURATION_S).to_dict()
        singles.append([d["rro_um"], d["rro_x_um"], d["rro_y_um"], *d["harmonics_um"].values(),
                        *d["harmonics_y_um"].values(), d["drive_torque_nm"]])
    np.testing.assert_allclose(_numbers(local), np.array(singles), rtol=1e-9, atol=0)
    # the drawn mu is the one each scenario ran with, and the grid points repeat the same two draws
    assert [s.params["mu"] for s in local.scenarios] == [s.changed["mu"] for s in local.scenarios]
    assert {s.changed["mu"] for s in local.scenarios} == {d["mu"] for d in draw_monte_carlo(local.base_params, mc)}


def test_command_json_and_files(tmp_path, capsys):
    code = sweep_command(["--preset", "wang2005", "--grid", "U=1e-6,3e-6", "--set", "speed_hz=50",
                          "--duration", str(DURATION_S), "--workers", "1", "--out", str(tmp_path), "--json"])
    captured = capsys.readouterr()
    assert code == 0, captured.err
    document = json.loads(captured.out)
    assert [s["params"] for s in document["scenarios"]] == [{"U": 1e-6}, {"U": 3e-6}]
    rro = [s["rro_um"] for s in document["scenarios"]]
    assert document["summary"]["rro_um"]["max"] == max(rro) and document["summary"]["touchdown_count"] == 0
    np.testing.assert_allclose(document["summary"]["rro_um"]["mean"], np.mean(rro), rtol=1e-12)
    # RRO is about proportional to the unbalance far from touchdown (MODEL.md, Fig. 2-15)
    np.testing.assert_allclose(rro[1] / rro[0], 3.0, rtol=0.1)
    assert document["grid"] == {"U": [1e-6, 3e-6]} and document["monte_carlo"] is None
    assert document["start"] == "steady"  # the default, free of start-up transients (CLI.md)
    assert json.loads((tmp_path / "results.json").read_text())["scenarios"] == document["scenarios"]
    lines = (tmp_path / "results.csv").read_text().splitlines()
    assert lines[0].startswith("index,U,status,rro_pkpk_um") and len(lines) == 3
    assert (tmp_path / "rro_vs_U.png").stat().st_size > 1000


@pytest.mark.parametrize("argv, named", [
    (["--grid", "kk=1,2"], "unknown parameter 'kk'"),
    (["--grid", "k=700:800"], "--grid 'k=700:800'"),
    (["--grid", "k=700:800:x"], "N = 'x'"),
    (["--grid", "k=700,abc"], "'abc' is not a number"),
    (["--grid", "k=-5,700"], "parameter 'k': value -5"),
    (["--grid", "r_f=0.02,0.001"], "scenario 0 {'r_f': 0.02}: parameter 'r_f'"),
    (["--monte-carlo", "3", "--tol", "mu=0.1,cauchy"], "distribution 'cauchy'"),
    (["--monte-carlo", "3", "--tol", "Dz=0.1"], "--tol Dz: its nominal value is 0"),
    (["--monte-carlo", "3"], "--tol"),
    (["--tol", "mu=0.1"], "--monte-carlo"),
    ([], "--grid"),
])
def test_bad_input_exits_2_naming_it(argv, named, capsys):
    assert sweep_command(argv + ["--duration", "0.1", "--workers", "1"]) == 2
    assert named in capsys.readouterr().err


def test_parse_tolerance_default_law():
    assert parse_tolerance("Dz=0.1") == Tolerance("Dz", 0.1, "normal")
    assert parse_tolerance("l3=0.02,uniform") == Tolerance("l3", 0.02, "uniform")


@pytest.mark.parametrize("argv,named", [
    (["--grid", "k=1:2:1000000000"], "N = 1000000000 points; a sweep has at most 100000"),
    (["--grid", "k=800:1600:1000", "--grid", "mu=0:0.01:1000"], "the grid is 1000000 scenarios"),
    (["--grid", "k=800:1600:1000", "--monte-carlo", "1000", "--tol", "mu=0.1"],
     "the grid times the draws is 1000000 scenarios"),
])
def test_a_sweep_too_large_for_memory_is_refused_before_it_is_built(argv, named, capsys):
    import tracemalloc
    tracemalloc.start()
    assert sweep_command(argv + ["--duration", "0.1", "--workers", "1"]) == 2
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert named in capsys.readouterr().err
    assert peak < 50e6  # refused from the counts, not after building a billion points [bytes]


def test_a_sweep_beyond_the_step_limit_is_refused_naming_the_cost(capsys):
    from mb_sim.params import MAX_STEPS
    # two scenarios at dt 1e-8 and 2e-8 over 100 s: 1e10 + 5e9 steps
    assert sweep_command(["--grid", "dt=1e-8,2e-8", "--duration", "100", "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert "1.5e+10 RK4 steps" in err and f"{MAX_STEPS:.0e}" in err
