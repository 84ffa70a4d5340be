"""``freefall bench``: the benchmark scripts (medians of repeated runs, ratios against a same-process baseline).

Benchmarks are measurements, not tests: they print figures and the target each issue sets, and never fail a
build on timing.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the subcommand."""
    p = subparsers.add_parser("bench", help="run a benchmark (model)",
                              description="Run a benchmark and print its figures (medians of repeated runs).")
    p.add_argument("target", choices=sorted(BENCHMARKS), help="what to measure")
    p.add_argument("--repeat", type=int, default=5, help="runs per case (default 5)")
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run one benchmark; always 0 unless the benchmark itself could not run."""
    if args.repeat < 1:
        from freefall_cli.common import CliError
        raise CliError(f"--repeat {args.repeat}: allowed >= 1")
    figures = BENCHMARKS[args.target](args.repeat)
    if args.json:
        json.dump(figures, sys.stdout, indent=2)
        print()
    return 0


def bench_model(repeat: int) -> dict:
    """Wall time of one whole extension (all gears to down-lock) with the stiff default solver and with a
    plain explicit RK45 of the same equations, nominal and cold fluid."""
    from freefall_sim.model import FlightCondition, load_nominal
    from freefall_sim.model.extension import run_extension
    from freefall_sim.model.simulation import DEFAULT_METHOD

    cases = {"nominal (20 C)": {}, "cold fluid (-40 C)": {"fluid.temperature": -40.0}}
    figures: dict = {"target": "nominal run >= 100x faster than real time", "cases": {}}
    print(f"freefall bench model: median of {repeat} runs per line (wall s; simulated s per wall s)")
    print(f"{'case':<20} {'solver':<7} {'wall (s)':>9} {'sim (s)':>8} {'x real time':>12} {'steps':>6} "
          f"{'vs RK45':>8}  nose time / KE")
    for case, overrides in cases.items():
        params = load_nominal().with_values(overrides, "bench")
        flight = FlightCondition.nominal(params)
        rows = {}
        for method in (DEFAULT_METHOD, "RK45"):
            runs = [run_extension(params, flight, method=method) for _ in range(repeat)]
            wall = statistics.median(r.wall_time for r in runs)
            last = runs[-1]
            nose = last.gears["nose_gear"]
            rows[method] = {"wall_time": wall, "simulated_time": last.simulated_time,
                            "real_time_ratio": last.simulated_time / wall, "solver_steps": last.solver_steps,
                            "nose_extension_time": nose.extension_time,
                            "nose_kinetic_energy_at_lock": nose.kinetic_energy_at_lock}
        baseline = rows["RK45"]["wall_time"]
        for method, row in rows.items():
            row["speedup_vs_rk45"] = baseline / row["wall_time"]
            print(f"{case:<20} {method:<7} {row['wall_time']:>9.3f} {row['simulated_time']:>8.2f} "
                  f"{row['real_time_ratio']:>11.1f}x {row['solver_steps']:>6d} {row['speedup_vs_rk45']:>7.2f}x  "
                  f"{row['nose_extension_time']:.4f} s / {row['nose_kinetic_energy_at_lock']:.3f} J")
        figures["cases"][case] = rows
    ratio = figures["cases"]["nominal (20 C)"][DEFAULT_METHOD]["real_time_ratio"]
    verdict = "met" if ratio >= 100 else "NOT met"
    print(f"target: {figures['target']}: {verdict} ({ratio:.0f}x)")
    figures["target_met"] = ratio >= 100
    return figures


BENCHMARKS = {"model": bench_model}
