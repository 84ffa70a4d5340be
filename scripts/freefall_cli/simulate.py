"""``freefall simulate``: one emergency extension of the model alone (no ROS), as report, JSON, CSV and plots."""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from freefall_cli.common import CliError, output_dir, output_file
from freefall_common.flight import FLIGHT_FIELDS, FlightCondition

if TYPE_CHECKING:
    from freefall_sim.model import ExtensionResult, ParameterSet


def add_model_arguments(p: argparse.ArgumentParser) -> None:
    """The parameter and flight-condition flags shared by the commands that run the model."""
    g = p.add_argument_group("model parameters")
    g.add_argument(
        "--params", metavar="FILE", help="parameter YAML (the layout of config/nominal.yaml; may give only some keys)"
    )
    g.add_argument(
        "--set",
        metavar="KEY=VALUE",
        action="append",
        default=[],
        dest="assignments",
        help="set one parameter, e.g. nose_gear.restrictor_retract_diameter=2.8e-3 (repeatable)",
    )
    f = p.add_argument_group("flight condition (defaults: the parameter set's nominal_flight_condition)")
    for spec in FLIGHT_FIELDS:
        unit = "deg" if spec.angle else spec.unit
        f.add_argument(
            spec.flag,
            type=float,
            dest=spec.name,
            metavar=unit.upper().replace("/", "_"),
            help=f"{spec.description} ({unit})",
        )


def load_model_inputs(args: argparse.Namespace) -> tuple[ParameterSet, FlightCondition]:
    """The parameter set and flight condition the flags describe; bad input -> CliError naming it."""
    from freefall_sim.model import FlightConditionError, ParameterError, load_parameters
    from freefall_sim.model.params import parse_assignment

    try:
        overrides = dict(parse_assignment(a) for a in args.assignments)
        if args.params is not None and not Path(args.params).is_file():
            what = "is a directory, not a file" if Path(args.params).is_dir() else "no such file"
            raise CliError(f"--params {args.params}: {what}")
        params = load_parameters(args.params, overrides, "--set")
        from freefall_sim.model import cross_check  # builds the model: imports numba (a bad value is told first)

        cross_check(params)
        given = {
            spec.name: math.radians(value) if spec.angle else value
            for spec in FLIGHT_FIELDS
            if (value := getattr(args, spec.name)) is not None
        }
        return params, params.nominal_flight().replaced(given)
    except ParameterError as err:
        raise CliError(str(err)) from None
    except FlightConditionError as err:
        raise CliError(f"flight condition: {err}") from None


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the subcommand."""
    p = subparsers.add_parser(
        "simulate",
        help="run one emergency extension of the model alone (no ROS)",
        description="Release the uplocks at t = 0 and integrate the free-fall model until every released gear "
        "is down-locked. Prints a per-gear report, or JSON with --json.",
    )
    add_model_arguments(p)
    o = p.add_argument_group("run and output")
    o.add_argument("--gears", metavar="IDS", help="comma-separated gear ids to release (default: all three)")
    o.add_argument(
        "--max-time",
        type=float,
        default=60.0,
        metavar="S",
        help="give up on a gear this long after the release (default 60 s)",
    )
    o.add_argument("--rtol", type=float, help="solver relative tolerance (default: the model's)")
    o.add_argument(
        "--method",
        choices=("Radau", "scipy-Radau", "BDF", "LSODA", "RK45"),
        help="solver: Radau, the model's compiled Radau IIA (default), or one of scipy's",
    )
    o.add_argument("--json", action="store_true", help="print one JSON object (the contract's shape)")
    o.add_argument(
        "--budget",
        action="store_true",
        help="add each gear's energy budget: where the fall's energy went, element by element (J); JSON key "
        "energy_budget",
    )
    o.add_argument("--csv", metavar="FILE", help="write the time series (SI units) to FILE")
    o.add_argument("--plot", metavar="DIR", help="write PNG plots (angles, velocities, energies, pressures, flows)")
    o.add_argument(
        "--sample-interval",
        type=float,
        default=0.01,
        metavar="S",
        help="spacing of the CSV/plot time series (default 0.01 s)",
    )
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Run the extension and print/write what was asked; 0 when every released gear locked, else 1."""
    from freefall_common.gears import GEAR_IDS
    from freefall_sim.model.params import parse_assignment

    params, flight = load_model_inputs(args)
    from freefall_sim.model.extension import run_extension  # the model's modules: once the inputs are good
    from freefall_sim.model.simulation import DEFAULT_METHOD, DEFAULT_RTOL

    gear_ids = GEAR_IDS if not args.gears else tuple(g.strip() for g in args.gears.split(","))
    unknown = [g for g in gear_ids if g not in GEAR_IDS]
    if unknown:
        raise CliError(f"--gears: unknown gear id {', '.join(unknown)}; choose from {', '.join(GEAR_IDS)}")
    if not (0.0 < args.max_time <= 3600.0):
        raise CliError(f"--max-time {args.max_time:g}: allowed (0, 3600] s")
    if not (1e-4 <= args.sample_interval <= 1.0):
        raise CliError(f"--sample-interval {args.sample_interval:g}: allowed [1e-4, 1] s")
    rtol = args.rtol if args.rtol is not None else DEFAULT_RTOL
    if not (1e-10 <= rtol <= 1e-1):
        raise CliError(f"--rtol {rtol:g}: allowed [1e-10, 0.1]")
    method = args.method or DEFAULT_METHOD
    csv_file = output_file(args.csv, "--csv") if args.csv else None  # refused before the run, not after it
    plot_dir = output_dir(args.plot, "--plot") if args.plot else None
    want_series = csv_file is not None or plot_dir is not None
    result = run_extension(
        params,
        flight,
        gear_ids=gear_ids,
        max_time=args.max_time,
        method=method,
        rtol=rtol,
        sample_interval=args.sample_interval if want_series else None,
    )
    released = set(gear_ids)
    document = {
        "gears": {g: r.summary() for g, r in result.gears.items() if g in released},
        "energy_audit": {g: r.audit for g, r in result.gears.items() if g in released},
        "inputs": {
            "flight_condition": flight.as_dict(),
            "params_file": args.params,
            "overrides": dict(parse_assignment(a) for a in args.assignments),
            "parameter_fingerprint": params.fingerprint(),
            "released_gears": list(gear_ids),
            "solver": {"method": method, "rtol": rtol},
        },
        "run": {
            "simulated_time": result.simulated_time,
            "wall_time": result.wall_time,
            "solver_steps": result.solver_steps,
        },
    }
    if args.budget:
        from freefall_sim.model.budget import energy_budget

        document["energy_budget"] = energy_budget(params, flight, gear_ids=gear_ids, max_time=args.max_time)
    if args.csv:
        _write_csv(csv_file, result.series)
    plots = []
    if args.plot:
        plots = _plot(result, plot_dir, gear_ids)
    if args.json:
        json.dump(document, sys.stdout, indent=2)
        print()
    else:
        _print_report(document)
        if args.csv:
            print(f"time series: {args.csv}")
        for path in plots:
            print(f"plot: {path}")
    return 0 if all(document["gears"][g]["locked"] for g in released) else 1


def _write_csv(path: Path, series: dict[str, list[float]]) -> None:
    from freefall_sim.model.extension import SERIES_UNITS

    path.parent.mkdir(parents=True, exist_ok=True)
    columns = list(series)
    header = ["time (s)"] + [f"{c} ({SERIES_UNITS[c.split('.', 1)[1]]})" for c in columns[1:]]
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        writer.writerows(zip(*(series[c] for c in columns)))


def _print_report(document: dict) -> None:
    flight = document["inputs"]["flight_condition"]
    print(
        "emergency extension: "
        + ", ".join(
            f"{spec.short} {math.degrees(flight[spec.name]):.1f} deg"
            if spec.angle
            else f"{spec.short} {flight[spec.name]:g} {spec.unit}"
            for spec in FLIGHT_FIELDS
        )
    )
    print(
        f"{'gear':<16} {'locked':>6} {'time (s)':>9} {'KE lock (J)':>12} {'peak w (rad/s)':>15} "
        f"{'peak p (bar)':>13} {'audit':>8}"
    )
    for gear_id, gear in document["gears"].items():
        audit = document["energy_audit"][gear_id]
        time = f"{gear['extension_time']:.3f}" if gear["locked"] else "-"
        energy = f"{gear['kinetic_energy_at_lock']:.3f}" if gear["locked"] else "-"
        print(
            f"{gear_id:<16} {'yes' if gear['locked'] else 'NO':>6} {time:>9} {energy:>12} "
            f"{gear['peak_angular_velocity']:>15.3f} {gear['peak_pressure'] / 1e5:>13.2f} "
            f"{audit['residual_fraction'] * 100:>7.3f}%"
        )
    if "energy_budget" in document:
        _print_budget(document["energy_budget"])
    run = document["run"]
    print(f"{run['simulated_time']:.2f} s simulated in {run['wall_time']:.2f} s wall ({run['solver_steps']} steps)")


def _print_budget(budgets: dict[str, dict[str, float]]) -> None:
    """Energy budget table: one row per term (J), one column per gear."""
    from freefall_sim.model.budget import HYDRAULIC_TERMS, MECHANICAL_TERMS

    gear_ids = list(budgets)
    print("energy budget (J), release to lock")
    print(f"{'':<22}" + "".join(f"{g:>16}" for g in gear_ids))
    rows = [*MECHANICAL_TERMS, "kinetic_energy", "braking work went to:", *HYDRAULIC_TERMS, "residual"]
    for row in rows:
        if row not in budgets[gear_ids[0]]:
            print(f"  {row}")
            continue
        print(f"{row:<22}" + "".join(f"{budgets[g][row]:>16.2f}" for g in gear_ids))


def _plot(result: ExtensionResult, plot_dir: Path, gear_ids: tuple[str, ...]) -> list[Path]:
    """The plots and the summary figure, judged with the monitor's default limits."""
    from freefall_cli.plots import VerdictRow, limits_text, plot_series, plot_summary
    from freefall_common.gears import DEFAULT_LIMITS
    from freefall_monitor.checks import judge_gear

    locks = {g: r.extension_time if r.locked else None for g, r in result.gears.items() if g in gear_ids}
    bands = {g: (DEFAULT_LIMITS[g].lock_energy_min, DEFAULT_LIMITS[g].lock_energy_max) for g in gear_ids}
    plots = plot_series(result.series, plot_dir, lock_times=locks, energy_limits=bands)
    rows = []
    for gear_id in gear_ids:
        gear, limits = result.gears[gear_id], DEFAULT_LIMITS[gear_id]
        elapsed = gear.extension_time if gear.extension_time is not None else result.simulated_time
        verdict = judge_gear(
            gear_id,
            limits,
            0.0,
            gear.extension_time,
            elapsed,
            gear.kinetic_energy_at_lock or 0.0,
            gear.peak_angular_velocity,
            gear.peak_pressure,
        )
        rows.append(
            VerdictRow(
                gear_id,
                gear.locked,
                gear.extension_time,
                gear.kinetic_energy_at_lock,
                limits_text(limits),
                verdict.passed,
            )
        )
    word = "PASS" if all(r.passed for r in rows) else "FAIL"
    title = "Emergency extension (model alone, the monitor's default limits)"
    plots.append(
        plot_summary(result.series, plot_dir, rows, verdict=word, energy_limits=bands, lock_times=locks, title=title)
    )
    return plots
