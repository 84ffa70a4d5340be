"""``freefall console``: the operator console, a local web page bridged to a rig's topics."""

from __future__ import annotations

import argparse
import os
import subprocess

from freefall_cli.common import CliError
from freefall_common.processes import ends_with_this_process


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the subcommand."""
    p = subparsers.add_parser(
        "console",
        help="operator console: gear lights, live signals, handle, flight condition, faults (a local web page)",
        description="Serve the rig's operator console on 127.0.0.1 and print its address. It follows the rig in "
        "--namespace on ROS_DOMAIN_ID (or --domain); --with-rig MODE starts a rig (both nodes, recording) "
        "for it on a private domain. Ctrl-C stops.",
    )
    p.add_argument("--port", type=int, default=8080, help="port on 127.0.0.1 (default 8080; 0: any free port)")
    p.add_argument("--namespace", default="", metavar="NS", help="the rig's namespace, e.g. /rig_a (default: /)")
    p.add_argument("--domain", type=int, metavar="N", help="ROS domain of the rig (default: ROS_DOMAIN_ID)")
    p.add_argument(
        "--with-rig",
        choices=("realtime", "fast", "lockstep"),
        metavar="MODE",
        help="start a rig in MODE (realtime, fast, lockstep) for the console, recording into runs/",
    )
    p.add_argument(
        "--real-time-factor",
        type=float,
        default=1.0,
        metavar="F",
        help="with --with-rig realtime: sim seconds per second",
    )
    p.set_defaults(handler=run)


def run(args: argparse.Namespace) -> int:
    """Serve until Ctrl-C; 0 then, 2 when the console cannot start."""
    from freefall_cli.rig import requested_domain
    from freefall_common.names import CONSOLE_EXECUTABLE
    from freefall_rig.launching import node_executable

    if not 0 <= args.port <= 65535:
        raise CliError(f"--port {args.port}: allowed 0..65535")
    if not 0.01 <= args.real_time_factor <= 100.0:
        raise CliError(f"--real-time-factor {args.real_time_factor:g}: allowed [0.01, 100]")
    domain = requested_domain(args)
    try:
        argv = [node_executable(*CONSOLE_EXECUTABLE), "--port", str(args.port)]
    except FileNotFoundError as err:
        raise CliError(str(err)) from None
    if args.namespace:
        argv += ["--ros-args", "-r", f"__ns:={args.namespace}"]
    if args.with_rig is None:
        env = dict(os.environ, **({"ROS_DOMAIN_ID": str(domain)} if domain is not None else {}))
        os.execve(argv[0], argv, env)
    return _with_rig(args, argv, domain)


def _with_rig(args: argparse.Namespace, argv: list[str], domain: int | None) -> int:
    from datetime import datetime

    from freefall_cli.common import repo_root
    from freefall_rig.rig import Rig, RigError

    out = repo_root() / "runs" / f"console_{datetime.now().strftime('%Y%m%d-%H%M%S')}"
    sim_params = {"real_time_factor": args.real_time_factor} if args.with_rig == "realtime" else {}
    try:
        with Rig(
            args.with_rig, bag_dir=out / "bag", namespace=args.namespace, domain=domain, sim_params=sim_params
        ) as rig:
            print(f"rig: {args.with_rig} mode on ROS domain {rig.domain_id}, recording to {rig.bag}", flush=True)
            console = subprocess.Popen(  # (it ends with this process, as the rig's nodes do)
                argv, env=dict(os.environ, ROS_DOMAIN_ID=str(rig.domain_id)), preexec_fn=ends_with_this_process()
            )
            try:
                return console.wait()
            except KeyboardInterrupt:
                console.terminate()
                console.wait(timeout=10)
                return 0
    except RigError as err:
        raise CliError(str(err)) from None
