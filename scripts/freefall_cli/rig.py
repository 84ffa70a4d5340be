"""``freefall rig``: run a scenario through both nodes (no launch system) and report."""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import tempfile
from datetime import datetime
from pathlib import Path

from freefall_cli.common import CliError, output_dir, repo_root


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the subcommand."""
    p = subparsers.add_parser(
        "rig",
        help="fly a scenario through freefall_sim and freefall_monitor (default: nominal extension)",
        description="Start both nodes on a private ROS domain, play the scenario's timeline, wait for the "
        "monitor's report, print it with the scenario's expectations, leave the bag and plots. "
        "Exit 0 when every expectation holds, 1 when one fails, 2 on a bad scenario.",
    )
    p.add_argument("--scenario", metavar="FILE", help="scenario YAML (default: scenarios/nominal.yaml)")
    p.add_argument("--mode", choices=("realtime", "fast", "lockstep"), help="override the scenario's mode")
    p.add_argument("--bag", metavar="DIR", help="recording directory to create (default: runs/<name>_<time>/bag)")
    p.add_argument(
        "--domain",
        type=int,
        metavar="N",
        help="ROS domain to run on, so your own nodes can join (default: ROS_DOMAIN_ID when you set it, else a "
        "private one)",
    )
    p.add_argument("--namespace", default="", metavar="NS", help="run both nodes in NS, e.g. /rig_a (default: /)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Validate, run, report."""
    from freefall_rig.rig import RigError
    from freefall_rig.runner import run_scenario
    from freefall_rig.scenario import ScenarioError, load_scenario

    path = Path(args.scenario) if args.scenario else repo_root() / "scenarios" / "nominal.yaml"
    try:
        scenario = load_scenario(path)
    except ScenarioError as err:
        raise CliError(str(err)) from None
    staging = None  # --bag DIR: the nodes' logs wait here while the recorder owns DIR, then move into DIR/logs
    if args.bag:
        bag = Path(args.bag)
        if bag.exists():
            raise CliError(f"--bag {bag}: exists already; give a new directory")
        output_dir(bag.parent, "--bag")
        out_dir = bag  # plots and logs beside the bag's own files: DIR/plots, DIR/logs
        staging = Path(tempfile.mkdtemp(prefix="freefall-logs-"))
    else:
        out_dir = repo_root() / "runs" / f"{scenario.name}_{datetime.now().strftime('%Y%m%d-%H%M%S')}"
        bag = out_dir / "bag"
    mode = args.mode or scenario.mode
    if not args.json:
        print(f"scenario {scenario.name} ({mode} mode): {scenario.description}", flush=True)
    try:
        result = run_scenario(
            scenario, mode=mode, bag=bag, namespace=args.namespace, domain=requested_domain(args), log_dir=staging
        )
    except RigError as err:
        raise CliError(str(err) + (f" (the nodes' logs: {staging})" if staging else "")) from None
    finally:
        if staging is not None and bag.is_dir():
            shutil.move(str(staging), str(bag / "logs"))
    document = result.document()
    if not args.no_plots and result.reports:
        from freefall_cli.replay import plot_recording, replay_document

        _, replayed = replay_document(bag)
        if replayed.reports:  # (a recording damaged where its extension ended has nothing to draw)
            plots = plot_recording(replayed, out_dir / "plots", title_suffix=f" - {scenario.name}")
            document["plots"] = [str(p) for p in plots]
    if args.json:
        json.dump(document, sys.stdout, indent=2)
        print()
    else:
        _print(document)
    return 0 if result.ok else 1


def requested_domain(args: argparse.Namespace) -> int | None:
    """The domain the user asked for (--domain, or ROS_DOMAIN_ID set before the rig's environment), or None."""
    import os

    from freefall_common.names import MAX_DOMAIN_ID, domain_error

    domain = args.domain
    if domain is None and os.environ.get("FREEFALL_DOMAIN_GIVEN"):
        reason = domain_error(os.environ["ROS_DOMAIN_ID"])
        if reason:
            raise CliError(reason)
        domain = int(os.environ["ROS_DOMAIN_ID"])
    if domain is not None and not 0 <= domain <= MAX_DOMAIN_ID:
        raise CliError(f"--domain {domain}: allowed 0..{MAX_DOMAIN_ID}")
    from freefall_rig.rig import namespace_error

    reason = namespace_error(args.namespace)
    if reason:
        raise CliError(f"--namespace {args.namespace!r}: {reason}")
    return domain


def _print(document: dict) -> None:
    extensions = document["extension_reports"]
    if not extensions:
        print("no extension report from the monitor")
    for number, extension in enumerate(extensions, 1):
        which = f"extension {number} of {len(extensions)}: " if len(extensions) > 1 else ""
        print(f"{which}monitor verdict: {'PASS' if extension['report']['passed'] else 'FAIL'}")
        if extension["report"]["outcome"] != "JUDGED":
            print(f"  {extension['report']['summary']}")  # interrupted, or not judged: why
        if extension["gears"]:
            print(f"{'gear':<16} {'locked':>6} {'time (s)':>9} {'KE lock (J)':>12}  verdict")
        for gear_id, gear in extension["gears"].items():
            time = f"{gear['extension_time']:.3f}" if gear["locked"] else "-"
            energy = f"{gear['kinetic_energy_at_lock']:.2f}" if gear["locked"] else "-"
            verdict = "ok" if gear["time_ok"] and gear["energy_ok"] else "FAIL"
            print(
                f"{gear_id:<16} {'yes' if gear['locked'] else 'NO':>6} {time:>9} {energy:>12}  "
                f"{verdict}: {gear['detail']}"
            )
    print(f"indication messages seen: {', '.join(document['indication_messages']) or 'none'}")
    if document["failures"]:
        print("EXPECTATIONS NOT MET:")
        for failure in document["failures"]:
            print(f"  - {failure}")
    else:
        print("expectations: all met")
    print(f"bag: {document['bag']}")
    if document.get("plots"):
        print(f"plots: {os.path.commonpath(document['plots'])}")
