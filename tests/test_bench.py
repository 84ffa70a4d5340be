"""The benchmark scripts run and print their figures (what the speed targets are measured with; no timing is
asserted here)."""

import json
import subprocess
import sys


def bench(*argv: str) -> dict:
    result = subprocess.run(
        [sys.executable, "-m", "freefall_cli", "bench", *argv, "--repeat", "1", "--cases", "40", "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_bench_model_measures_every_solver_on_the_same_extension():
    figures = bench("model")
    for case in ("nominal (20 C)", "cold fluid (-40 C)"):
        solvers = figures["cases"][case]
        assert set(solvers) == {"Radau", "scipy-Radau", "RK45"}
        times = {s["nose_extension_time"] for s in solvers.values()}
        assert max(times) - min(times) < 0.01  # the same physics whichever solver
        assert all(s["solver_steps"] > 0 and s["real_time_ratio"] > 0 for s in solvers.values())


def test_bench_sweep_compares_serial_local_and_a_dask_cluster_on_the_same_cases():
    figures = bench("sweep")
    assert {figures[way]["cases"] for way in ("serial", "parallel", "dask")} == {40}
    assert all(figures[way]["cases_per_second"] > 0 for way in ("serial", "parallel", "dask"))
    share = figures["targets"]["dask_share_of_local"]
    assert share["value"] == figures["dask"]["cases_per_second"] / figures["parallel"]["cases_per_second"]
    assert share["met"] == (share["value"] >= 0.8)
