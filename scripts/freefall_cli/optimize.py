"""``freefall optimize``: restrictor (or any parameter) optimisation of the lock energy (paper, Section 5)."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from freefall_cli.common import CliError, output_dir

if TYPE_CHECKING:
    from freefall_studies.optimization import OptimizationResult, Study


MAX_ITERATIONS = 10_000


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the subcommand."""
    p = subparsers.add_parser(
        "optimize",
        help="optimise restrictors (default: the paper's nose-gear study)",
        description="Gradient-based optimisation on the model. Without arguments: the paper's Section 5 study "
        "the paper's way, a Signal-Constraint feasibility search from 3.2 mm on the nose gear's restrictors "
        "1 and 2 (one diameter for both, in [0.5, 4] mm) that stops at the first design whose lock energy "
        "is between the monitor's 2 J and 88.3 % of the initial design's (the paper's -11.7 %) and whose "
        "extension takes at most 7.5 s; --method minimize finds the lowest lock energy instead (SLSQP). "
        "Measures: GEAR.QUANTITY or max(QUANTITY)/min(QUANTITY) over the released gears; QUANTITY one of "
        "extension_time, kinetic_energy_at_lock, peak_pressure, peak_angular_velocity.",
    )
    p.add_argument("--study", metavar="FILE", help="study YAML (variables, minimize, constraints, gears, ...)")
    p.add_argument(
        "--var",
        action="append",
        default=[],
        metavar="KEY=LOW:HIGH[:INITIAL]",
        help="a design variable (SI units), repeatable; replaces the default variables; KEY1,KEY2=... ties "
        "several parameters to one value",
    )
    p.add_argument(
        "--method",
        choices=("feasibility", "minimize"),
        help="feasibility: stop at the first design meeting every constraint (the paper's Signal Constraint); "
        "minimize: the lowest objective (SLSQP). Default: the study's (the paper's: feasibility; --var/"
        "--minimize/--study without a method: minimize)",
    )
    p.add_argument(
        "--untie",
        action="store_true",
        help="the paper's study with restrictors 1 and 2 as two separate variables",
    )
    p.add_argument("--minimize", metavar="MEASURE", help="objective, e.g. 'max(kinetic_energy_at_lock)'")
    p.add_argument(
        "--constraint",
        action="append",
        default=[],
        metavar="MEASURE<=V",
        help="constraint, repeatable, e.g. 'max(extension_time)<=10'",
    )
    p.add_argument(
        "--gears",
        metavar="IDS",
        help="gears released in each run (default: as the study; the paper's study releases the nose gear)",
    )
    p.add_argument("--max-iterations", type=int, default=40, help=f"1..{MAX_ITERATIONS} (default 40)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--plot", metavar="DIR", help="kinetic energy vs time at each iteration (paper, Fig. 8)")
    p.set_defaults(handler=run)


def build_study(args: argparse.Namespace) -> Study:
    """The study the flags describe (StudyError -> CliError)."""
    from freefall_common.gears import GEAR_IDS
    from freefall_studies.cases import StudyError
    from freefall_studies.optimization import (
        load_study,
        paper_study,
        parse_constraint,
        parse_variable,
        validate_study,
    )

    try:
        if not 1 <= args.max_iterations <= MAX_ITERATIONS:
            raise StudyError(f"--max-iterations {args.max_iterations}: allowed 1..{MAX_ITERATIONS}")
        study = load_study(args.study) if args.study else paper_study(tied=not args.untie)
        if args.var:
            study.variables = [parse_variable(v) for v in args.var]
        if args.minimize:
            study.objective = args.minimize
        if (args.var or args.minimize) and not args.study:
            study.method = "minimize"  # a study of your own: the true optimum unless told otherwise
        if args.method:
            study.method = args.method
        if args.constraint:
            study.constraints = [parse_constraint(c) for c in args.constraint]
        if args.gears:
            study.gear_ids = tuple(g.strip() for g in args.gears.split(","))
            unknown = [g for g in study.gear_ids if g not in GEAR_IDS]
            if unknown:
                raise StudyError(f"--gears: unknown gear id {', '.join(unknown)}")
        elif (args.var or args.minimize) and not args.study:
            study.gear_ids = GEAR_IDS
        validate_study(study)
        return study
    except StudyError as err:
        raise CliError(str(err)) from None


def run(args: argparse.Namespace) -> int:
    """Optimise, print the iteration table and the optimum; 0 when every constraint holds at the optimum."""
    from freefall_studies.optimization import optimize

    study = build_study(args)
    plot_dir = output_dir(args.plot, "--plot") if args.plot else None  # checked before the model runs
    if not args.json:
        names = [key for v in study.variables for key in v.keys]
        limits = [f"{c.measure} {'<=' if c.sense == 'max' else '>='} {c.bound:g}" for c in study.constraints]
        goal = f"minimise {study.objective}" if study.method == "minimize" else "first design meeting the bounds"
        print(f"{goal} ({study.method}) over {', '.join(names)}; subject to {', '.join(limits) or 'nothing'}")
        print(f"{'it':>3} " + " ".join(f"{n.split('.')[-1][:24]:>24}" for n in names) + f" {'objective':>12}")

    def show(row: dict) -> None:
        if not args.json:
            print(
                f"{row['iteration']:>3} "
                + " ".join(f"{v:>24.6g}" for v in row["variables"].values())
                + f" {row['objective']:>12.4f}  "
                + ", ".join(f"{k.split()[0]}={v:.4g}" for k, v in row["constraints"].items()),
                flush=True,
            )

    result = optimize(study, max_iterations=args.max_iterations, callback=show)
    before, after = result.initial["objective"], result.final["objective"]
    document = {
        "study": {
            "method": study.method,
            "variables": [v.__dict__ for v in study.variables],
            "objective": study.objective,
            "constraints": [c.__dict__ for c in study.constraints],
            "gears": list(study.gear_ids),
        },
        "iterations": result.iterations,
        "evaluations": result.evaluations,
        "optimum": result.optimum,
        "objective_before": before,
        "objective_after": after,
        "reduction_percent": 100.0 * (before - after) / before if before else 0.0,
        "margins": result.final["margins"],
        "success": result.success,
        "message": result.message,
        "final_gears": result.final["gears"],
    }
    if plot_dir:
        document["plots"] = [str(_plot(study, result, plot_dir))]
    if args.json:
        json.dump(document, sys.stdout, indent=2)
        print()
    else:
        print(
            f"optimum after {len(result.iterations) - 1} iterations ({result.evaluations} model runs): "
            + ", ".join(
                f"{k} = {v * 1e3:.4f} mm" if k.endswith("diameter") else f"{k} = {v:.6g}"
                for k, v in result.optimum.items()
            )
        )
        print(f"objective {before:.4f} -> {after:.4f} ({document['reduction_percent']:.1f}% lower)")
        for text, margin in result.final["margins"].items():
            print(f"  {text}: margin {margin:.4g} ({'ok' if margin >= -1e-6 else 'VIOLATED'})")
        print(f"solver: {result.message}")
        for path in document.get("plots", []):
            print(f"plot: {path}")
    return 0 if result.success else 1


def _plot(study: Study, result: OptimizationResult, out_dir: Path) -> Path:
    import matplotlib

    from freefall_studies.optimization import iteration_series

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    gear_id = study.objective.split(".")[0] if "." in study.objective and "(" not in study.objective else "nose_gear"
    rows = [r["variables"] for r in result.iterations]
    fig, ax = plt.subplots(figsize=(8, 4.5), dpi=110)
    for index, series in enumerate(iteration_series(study, rows, gear_id)):
        ax.plot(
            series["time"],
            series["kinetic_energy"],
            lw=1.2 if 0 < index < len(rows) - 1 else 2.0,
            label="initial" if index == 0 else ("optimum" if index == len(rows) - 1 else f"iteration {index}"),
        )
    ax.set_title(f"{gear_id} kinetic energy per iteration (paper, Fig. 8)")
    ax.set_xlabel("time since release (s)")
    ax.set_ylabel("kinetic energy (J)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    path = out_dir / "optimization_kinetic_energy.png"
    fig.savefig(path)
    plt.close(fig)
    return path
