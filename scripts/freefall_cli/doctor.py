"""``freefall doctor``: versions, DDS profile in force, and a live loopback pub/sub check."""

from __future__ import annotations

import argparse
import importlib.metadata
import os
import platform
import sys


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the subcommand."""
    p = subparsers.add_parser(
        "doctor",
        help="check the rig's environment (versions, DDS profile, loopback pub/sub)",
        description="Print the versions in use and check that a publisher and a subscriber on the loopback "
        "profile exchange a message with no socket bound off loopback. Exit 1 on any problem.",
    )
    p.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for the probe message")
    p.set_defaults(handler=run)


def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def run(args: argparse.Namespace) -> int:
    """Print the report; returns 0 when every check passed."""
    import rclpy

    from freefall_rig.loopback import exchange_probe, non_loopback_sockets, profile_in_force

    problems: list[str] = []
    print(f"python        {platform.python_version()} ({sys.executable})")
    print(f"rclpy         {_version('ros-rclpy')} (ROS 2 Jazzy)")
    print(f"rosbags       {_version('rosbags')}")
    print(f"scipy, numpy  {_version('scipy')}, {_version('numpy')}")
    print(f"rmw           {rclpy.get_rmw_implementation_identifier()}")
    profile = profile_in_force()
    print(
        f"dds profile   {profile.path} (transports {', '.join(profile.transports) or '-'}; UDP on "
        f"{', '.join(profile.whitelist) or '-'}; built-in transports {'on' if profile.builtin_transports else 'off'})"
    )
    problems += profile.problems
    domain = int(os.environ.get("ROS_DOMAIN_ID", "0"))
    print(f"domain id     {domain}")
    try:
        seconds = exchange_probe(domain, timeout=args.timeout)
        print(f"pub/sub       ok: a message crossed loopback DDS in {seconds * 1e3:.1f} ms")
    except TimeoutError as err:
        problems.append(str(err))
    bad = non_loopback_sockets()
    print(f"sockets       {'all on loopback' if not bad else 'OFF LOOPBACK: ' + ', '.join(bad)}")
    if bad:
        problems.append(f"sockets bound off loopback: {', '.join(bad)}")
    for problem in problems:
        print(f"PROBLEM: {problem}", file=sys.stderr)
    print("doctor: " + ("all checks passed" if not problems else f"{len(problems)} problem(s)"))
    return 1 if problems else 0
