"""Entry point of ``scripts/freefall``: builds the subcommand parser and dispatches."""

from __future__ import annotations

import argparse
import sys

from freefall_cli import bench, console, doctor, node, optimize, process, replay, rig, simulate, sweep
from freefall_cli.common import CliError

# Each module adds its subcommands with register(subparsers); a subcommand's handler returns the exit status.
COMMANDS = (doctor, process, node, rig, console, simulate, replay, optimize, sweep, bench)


def build_parser() -> argparse.ArgumentParser:
    """The full ``freefall`` argument parser."""
    parser = argparse.ArgumentParser(
        prog="freefall",
        description="Virtual landing-gear free-fall (emergency gravity extension) test rig on ROS 2 Jazzy.",
    )
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for module in COMMANDS:
        module.register(subparsers)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` and run the subcommand; returns the exit status."""
    parser = build_parser()
    # Commands that hand their arguments on (exec, test) take unknown options too, in order.
    args, extra = parser.parse_known_args(argv)
    if extra:
        if not hasattr(args, "passthrough"):
            parser.error(f"unrecognized arguments: {' '.join(extra)}")
        args.passthrough = extra + args.passthrough
    try:
        return args.handler(args)
    except CliError as err:
        print(f"freefall {args.command}: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
