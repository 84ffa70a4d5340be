"""``freefall sweep``: flight-envelope and fluid-temperature studies of the model, local or on Dask."""

from __future__ import annotations

import argparse
import csv
import json
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from freefall_cli.common import CliError, output_dir, output_file

if TYPE_CHECKING:
    from freefall_studies.sweep import Axis


MAX_WORKERS = 256  # local worker processes at most


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the subcommand."""
    p = subparsers.add_parser(
        "sweep",
        help="grid or Latin-hypercube study over flight condition and fluid temperature",
        description="Run the model over a grid (--grid) or a Latin hypercube (--lhs N with --range) of "
        "airspeed (m/s), altitude (m), roll/pitch/aoa (deg), load_factor (g) and temperature (degC); "
        "judge each case with the monitor's checks and limits; summarise the worst cases.",
    )
    p.add_argument("--grid", action="append", default=[], metavar="NAME=LOW:HIGH:POINTS")
    p.add_argument(
        "--range",
        action="append",
        default=[],
        dest="ranges",
        metavar="NAME=LOW:HIGH",
        help="an axis of the Latin hypercube (with --lhs)",
    )
    p.add_argument("--lhs", type=int, metavar="N", help="N Latin-hypercube samples over the --range axes")
    p.add_argument("--seed", type=int, default=20261214, help="sampling seed (default fixed: reproducible)")
    p.add_argument("--params", metavar="FILE", help="parameter YAML")
    p.add_argument("--set", action="append", default=[], dest="assignments", metavar="KEY=VALUE")
    p.add_argument(
        "--workers", type=int, default=0, help=f"local processes (0 = every core, 1 = serial; at most {MAX_WORKERS})"
    )
    p.add_argument("--scheduler", metavar="ADDRESS", help="run on the Dask cluster at ADDRESS instead")
    p.add_argument("--json", action="store_true", help="print the whole study as JSON")
    p.add_argument("--csv", metavar="FILE", help="one row per case")
    p.add_argument("--plot", metavar="DIR", help="heat maps over the first two grid axes")
    p.set_defaults(handler=run)


class _Progress:
    """A tqdm bar on stderr, only when stderr is a terminal (a log file gets no carriage-return frames)."""

    def __init__(self) -> None:
        self.bar: Any = None

    def __call__(self, done: int, total: int) -> None:
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=total, unit="case", file=sys.stderr, disable=not sys.stderr.isatty())
        self.bar.update(done - self.bar.n)
        if done >= total:
            self.bar.close()


def run(args: argparse.Namespace) -> int:
    """Run the sweep; 0 when every case passes the monitor's checks, 1 otherwise."""
    from freefall_sim.model import ParameterError, cross_check, load_parameters
    from freefall_sim.model.params import parse_assignment
    from freefall_studies.cases import StudyError
    from freefall_studies.sweep import grid_cases, lhs_cases, parse_axis, run_sweep, worst_cases

    try:
        if not 0 <= args.workers <= MAX_WORKERS:
            raise StudyError(f"--workers {args.workers}: allowed 0 (every core) to {MAX_WORKERS}")
        overrides = dict(parse_assignment(a) for a in args.assignments)
        cross_check(load_parameters(args.params, overrides, "--set"))
        if args.lhs is not None:
            if args.grid:
                raise StudyError("use either --grid or --lhs with --range, not both")
            if args.lhs < 1 or args.lhs > 1_000_000:
                raise StudyError(f"--lhs {args.lhs}: allowed 1..1000000")
            if args.seed < 0:
                raise StudyError(f"--seed {args.seed}: allowed >= 0")
            axes = [parse_axis(r) for r in args.ranges]
            if not axes:
                raise StudyError("--lhs needs at least one --range NAME=LOW:HIGH")
            points, design = lhs_cases(axes, args.lhs, args.seed), "lhs"
        else:
            axes = [parse_axis(g) for g in args.grid]
            if not axes:
                raise StudyError("give --grid NAME=LOW:HIGH:POINTS (repeatable) or --lhs N with --range")
            points, design = grid_cases(axes), "grid"
    except (StudyError, ParameterError) as err:
        raise CliError(str(err)) from None
    # where the results go is checked before the cases run, not after (a long sweep's results would be lost)
    csv_file = output_file(args.csv, "--csv") if args.csv else None
    plot_dir = output_dir(args.plot, "--plot") if args.plot and design == "grid" and len(axes) >= 2 else None
    began = time.perf_counter()
    try:
        result = run_sweep(
            points,
            params_file=args.params,
            overrides=overrides,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=None if args.json else _Progress(),
        )
    except StudyError as err:  # a scheduler that cannot be reached
        raise CliError(str(err)) from None
    wall = time.perf_counter() - began
    worst = worst_cases(result)
    failed = sum(not all(g["passed"] for g in c["gears"].values()) for c in result.cases)
    document = {
        "design": design,
        "seed": args.seed if design == "lhs" else None,
        "axes": [a.__dict__ for a in axes],
        "parameter_fingerprint": result.fingerprint,
        "params_file": args.params,
        "overrides": overrides,
        "cases": result.cases,
        "worst": worst,
        "failed_cases": failed,
        "wall_time": wall,
        "cases_per_second": len(result.cases) / wall,
    }
    if csv_file:
        _write_csv(csv_file, result.cases)
    if plot_dir:
        document["plots"] = [str(p) for p in _heat_maps(result.cases, axes, plot_dir)]
    if args.json:
        json.dump(document, sys.stdout, indent=2)
        print()
    else:
        print(
            f"{len(result.cases)} cases in {wall:.1f} s ({document['cases_per_second']:.1f} cases/s), "
            f"{failed} failing the monitor's checks; parameters {result.fingerprint}"
        )
        for gear_id, entry in worst.items():
            line = f"{gear_id:<16} failed {entry['failed']}/{entry['cases']}"
            if "slowest" in entry:
                line += (
                    f"; slowest {entry['slowest']['extension_time']:.2f} s (margin "
                    f"{entry['slowest']['margin_to_max_extension_time']:.2f} s) at {_fmt(entry['slowest']['values'])}"
                    f"; hardest lock {entry['hardest_lock']['kinetic_energy_at_lock']:.1f} J (margin "
                    f"{entry['hardest_lock']['margin_to_lock_energy_max']:.1f} J); softest "
                    f"{entry['softest_lock']['kinetic_energy_at_lock']:.2f} J (margin "
                    f"{entry['softest_lock']['margin_to_lock_energy_min']:.2f} J)"
                )
            if entry["not_locked"]:
                line += f"; not locked e.g. at {_fmt(entry['not_locked'][0])}"
            print(line)
        for path in document.get("plots", []):
            print(f"plot: {path}")
    return 0 if failed == 0 else 1


def _fmt(values: dict) -> str:
    import math

    from freefall_studies.sweep import ANGLE_AXES

    return ", ".join(f"{k}={math.degrees(v):.1f} deg" if k in ANGLE_AXES else f"{k}={v:g}" for k, v in values.items())


def _write_csv(path: Path, cases: list[dict]) -> None:
    from freefall_studies.cases import QUANTITIES

    names = list(cases[0]["values"])
    gears = list(cases[0]["gears"])
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(names + [f"{g}.{q}" for g in gears for q in QUANTITIES + ("locked", "passed")])
        for case in cases:
            writer.writerow(
                [case["values"][n] for n in names]
                + [case["gears"][g][q] for g in gears for q in QUANTITIES + ("locked", "passed")]
            )


def _heat_maps(cases: list[dict], axes: list[Axis], out_dir: Path) -> list[Path]:
    import math

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    x_axis, y_axis = axes[0], axes[1]
    xs, ys = x_axis.grid(), y_axis.grid()
    from freefall_studies.sweep import ANGLE_AXES

    scale = {a.name: (math.degrees(1) if a.name in ANGLE_AXES else 1.0) for a in (x_axis, y_axis)}
    written = []
    for gear_id in cases[0]["gears"]:
        for quantity, label in (
            ("extension_time", "extension time (s)"),
            ("kinetic_energy_at_lock", "lock energy (J)"),
        ):
            grid = np.full((len(ys), len(xs)), np.nan)
            for case in cases:  # other axes: the worst case over them
                i = int(np.argmin(abs(xs - case["values"][x_axis.name])))
                j = int(np.argmin(abs(ys - case["values"][y_axis.name])))
                value = case["gears"][gear_id][quantity]
                value = np.nan if value is None else value
                grid[j, i] = value if np.isnan(grid[j, i]) else max(grid[j, i], value)
            fig, ax = plt.subplots(figsize=(6, 4.5), dpi=110)
            mesh = ax.pcolormesh(xs * scale[x_axis.name], ys * scale[y_axis.name], grid, shading="nearest")
            fig.colorbar(mesh, ax=ax, label=label)
            ax.set_xlabel(x_axis.name + (" (deg)" if scale[x_axis.name] != 1 else ""))
            ax.set_ylabel(y_axis.name + (" (deg)" if scale[y_axis.name] != 1 else ""))
            ax.set_title(f"{gear_id}: {label} (blank: not locked)")
            fig.tight_layout()
            path = out_dir / f"{gear_id}_{quantity}.png"
            fig.savefig(path)
            plt.close(fig)
            written.append(path)
    return written
