"""``freefall replay BAG`` and ``freefall bag info|recover BAG``: analyse and repair recordings."""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from freefall_cli.common import CliError, output_dir
from freefall_common import names

if TYPE_CHECKING:
    import threading

    from freefall_monitor.replay import Replay


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the subcommands."""
    p = subparsers.add_parser(
        "replay",
        help="recompute the monitor's verdict from a recorded bag",
        description="Feed a recording (a rosbag2 bag directory) through the monitor's checks, with the limits "
        "the recording monitor used, and print the verdict. A damaged or cut recording is said so, and its "
        "verdict is never a bare PASS (exit 1).",
    )
    p.add_argument("bag", metavar="BAG")
    p.add_argument("--json", action="store_true", help="print JSON (per-gear shape as freefall simulate)")
    p.add_argument(
        "--plot", metavar="DIR", help="write PNG plots (angles, velocities, energies with limits, pressures)"
    )
    p.set_defaults(handler=run_replay)
    b = subparsers.add_parser(
        "bag",
        help="bag info / recover / play / export",
        description="Inspect, repair, play back or export a recording.",
    )
    sub = b.add_subparsers(dest="bag_command", metavar="ACTION", required=True)
    info = sub.add_parser("info", help="topics, counts, duration, storage, damage (exit 1 if any)")
    info.add_argument("bag", metavar="BAG")
    info.add_argument("--json", action="store_true")
    info.set_defaults(handler=run_info)
    recover = sub.add_parser(
        "recover", help="make a bag whose writer was killed, or whose files are damaged, open again"
    )
    recover.add_argument("bag", metavar="BAG")
    recover.set_defaults(handler=run_recover)
    play = sub.add_parser(
        "play",
        help="publish a recording back onto its topics with its original timing (as ros2 bag play)",
        description="Publish every recorded message as recorded (CDR bytes, recorded QoS) at its recorded time "
        "scaled by --rate, on ROS_DOMAIN_ID (freefall exec and your own nodes share it). Ctrl-C stops.",
    )
    play.add_argument("bag", metavar="BAG")
    play.add_argument("--rate", type=float, default=1.0, help="speed factor (2 = twice as fast), [0.01, 1000]")
    play.add_argument("--loop", action="store_true", help="start over at the end, until stopped")
    play.add_argument("--start", type=float, default=0.0, metavar="S", help="skip the first S seconds")
    play.add_argument("--topics", nargs="+", default=[], metavar="T", help="only these topics")
    play.add_argument("--clock", action="store_true", help="publish /clock from the recording's time (100 Hz)")
    play.add_argument(
        "--wait",
        type=float,
        metavar="S",
        help="wait up to S s for every subscriber to match before the first message (default 5)",
    )
    play.set_defaults(handler=run_play)
    export = sub.add_parser("export", help="one CSV per topic, flattened fields, units in the header")
    export.add_argument("bag", metavar="BAG")
    export.add_argument("--csv", metavar="DIR", required=True, help="directory for the CSV files")
    export.set_defaults(handler=run_export)


def _existing(path: str) -> Path:
    bag = Path(path)
    if not bag.exists():
        raise CliError(f"{path}: no such bag or recording")
    return bag


def _readable(error: Exception, bag: Path) -> CliError:
    """A reading error as the one line the CLI prints."""
    from freefall_monitor.reading import RecordingError

    if isinstance(error, RecordingError):
        return CliError(str(error))
    return CliError(f"{bag}: cannot read ({type(error).__name__}: {error}); try: freefall bag recover {bag}")


def replay_document(bag: Path) -> tuple[dict, Replay]:
    """The replay's JSON document and the Replay itself. ``report`` and ``gears`` are the last extension's,
    ``extension_reports`` every extension's in order, ``recorded_reports`` what the live monitor reported, and
    ``passed`` says whether every extension passed and the recording's reports are these
    (``agrees_with_recording``). A verdict over a damaged or cut recording says so (``passed`` and each
    ``passed`` are then false, and ``damage`` lists what could not be read)."""
    from rosbags.rosbag2 import ReaderError

    from freefall_monitor.reading import RecordingError
    from freefall_monitor.replay import replay

    try:
        result = replay(bag)
    except (RecordingError, ReaderError, OSError) as err:
        raise _readable(err, bag) from None
    damaged = bool(result.damage or result.incomplete)
    recorded = [
        {"passed": r.passed, "failed_gear_ids": list(r.failed_gear_ids), "summary": r.summary}
        for r in result.recorded_reports
    ]
    lost = "; ".join(d.describe() for d in result.damage) or "files not closed: " + ", ".join(result.incomplete)
    if not result.reports:
        if not damaged:
            raise CliError(f"{bag}: no completed extension in the recording ({result.states} states)")
        # what was lost may hold the extension's end: say so, and judge nothing (never a bare error or PASS)
        summary = f"DAMAGED RECORDING ({lost}): no completed extension in the {result.states} states that could be read"
        return {
            "passed": False,
            "gears": {},
            "report": {"passed": False, "failed_gear_ids": [], "summary": summary, "outcome": "NOT_JUDGED"},
            "extension_reports": [],
            "damaged": True,
            "damage": [d.as_dict() for d in result.damage],
            "incomplete_files": result.incomplete,
            "indication_messages": result.indication_messages,
            "extensions": 0,
            "recorded_report": recorded[-1] if recorded else None,
            "recorded_reports": recorded,
            "agrees_with_recording": not recorded,
            "states": result.states,
        }, result
    head = f"DAMAGED RECORDING ({lost}): the verdict covers only what could be read - " if damaged else ""
    extensions = [
        {
            "passed": report.passed and not damaged,
            "failed_gear_ids": report.failed_gear_ids,
            "summary": head + report.summary,
            "outcome": report.outcome.name,
            "gears": {v.gear_id: v.summary() for v in report.verdicts},
        }
        for report in result.reports
    ]
    last = extensions[-1]
    # the live monitor's reports in the recording, against the ones recomputed from its states: a difference (a
    # report lost, or a monitor that judged otherwise) leaves the rig's verdict unreproduced, and so not a PASS
    agrees = [(r["passed"], r["summary"]) for r in recorded] == [(r.passed, r.summary) for r in result.reports]
    document = {
        "passed": agrees and all(extension["passed"] for extension in extensions),
        "gears": last["gears"],
        "report": {key: value for key, value in last.items() if key != "gears"},
        "extension_reports": extensions,
        "damaged": damaged,
        "damage": [d.as_dict() for d in result.damage],
        "incomplete_files": result.incomplete,
        "indication_messages": result.indication_messages,
        "extensions": len(result.reports),
        "recorded_report": recorded[-1] if recorded else None,
        "recorded_reports": recorded,
        "agrees_with_recording": agrees,
        "states": result.states,
    }
    return document, result


def plot_recording(result: Replay, out_dir: Path, title_suffix: str = "") -> list[Path]:
    """The replay plots of every extension of a recording (see :func:`plot_extension`): into ``out_dir`` for a
    single extension, into ``out_dir/extension_K`` for each of several."""
    count = len(result.reports)
    if count == 1:
        return plot_extension(result, 0, out_dir, title_suffix)
    plots = []
    for index in range(count):
        suffix = f"{title_suffix} - extension {index + 1} of {count}"
        plots += plot_extension(result, index, out_dir / f"extension_{index + 1}", suffix)
    return plots


def plot_extension(result: Replay, index: int, out_dir: Path, title_suffix: str = "") -> list[Path]:
    """The replay plots of extension ``index`` of a recording, time from its first release (the states from the
    report before it to just after its own), with the recorded limits, and its summary figure (``summary.png``:
    angle, energy, pressure and the verdict table); none for an extension whose release the recording misses."""
    from freefall_cli.plots import MARGIN, VerdictRow, limits_text, plot_series, plot_summary
    from freefall_common.outcomes import Outcome

    report = result.reports[index]
    if report.release_time is None:
        return []  # not judged (the monitor joined late): no release time to count from
    origin = report.release_time
    begin = result.reports[index - 1].time if index > 0 else -math.inf
    kept = [i for i, t in enumerate(result.series["time"]) if begin < t <= report.time + MARGIN]
    series = {key: [values[i] for i in kept] for key, values in result.series.items()}
    series["time"] = [t - origin for t in series["time"]]
    limits = result.limits
    # s since the release; None for a gear that timed out or was not judged (the plots then run to the report)
    locks: dict[str, float | None] = {g: None for g in report.unjudged}
    locks |= {v.gear_id: None if v.lock_time is None else v.lock_time - origin for v in report.verdicts}
    bands = {g: (lim.lock_energy_min, lim.lock_energy_max) for g, lim in limits.items()}
    plots = plot_series(series, out_dir, title_suffix=title_suffix, lock_times=locks, energy_limits=bands)
    rows = [
        VerdictRow(
            v.gear_id,
            v.locked,
            v.extension_time if v.locked else None,
            v.kinetic_energy_at_lock if v.locked else None,
            limits_text(limits[v.gear_id]),
            v.time_ok and v.energy_ok,
        )
        for v in report.verdicts
    ]
    rows += [VerdictRow(g, False, None, None, limits_text(limits[g]), None) for g in report.unjudged]  # "-"
    damaged = bool(result.damage or result.incomplete)
    if report.outcome is Outcome.JUDGED:
        verdict = "PASS" if report.passed else "FAIL"
    else:
        verdict = report.outcome.name.replace("_", " ")  # INTERRUPTED, NOT JUDGED
    if damaged:
        verdict += " (damaged recording)"
    title = "Emergency extension" + title_suffix
    plots.append(
        plot_summary(series, out_dir, rows, verdict=verdict, energy_limits=bands, lock_times=locks, title=title)
    )
    return plots


def run_replay(args: argparse.Namespace) -> int:
    """Print the recomputed verdicts; 0 if every extension passed over an undamaged recording whose own reports
    they reproduce, 1 if not."""
    bag = _existing(args.bag)
    plot_dir = output_dir(args.plot, "--plot") if args.plot else None  # checked before the bag is read
    document, result = replay_document(bag)
    if plot_dir and result.reports:
        document["plots"] = [str(p) for p in plot_recording(result, plot_dir)]
    if args.json:
        json.dump(document, sys.stdout, indent=2)
        print()
    else:
        extensions = document["extension_reports"]
        if not extensions:
            print(document["report"]["summary"])
        for number, extension in enumerate(extensions, 1):
            which = f"extension {number} of {len(extensions)}: " if len(extensions) > 1 else ""
            print(which + extension["summary"])
            for gear_id, gear in extension["gears"].items():
                print(f"  {gear_id:<16} {gear['detail']}")
        if not document["agrees_with_recording"]:
            said = ", ".join("PASS" if r["passed"] else "FAIL" for r in document["recorded_reports"]) or "nothing"
            print(
                f"NOT REPRODUCED: the recording's own monitor reported {len(document['recorded_reports'])} "
                f"extension(s) ({said}), not these (--json: recorded_reports)"
            )
        if document["indication_messages"]:
            print(f"indication messages seen: {', '.join(document['indication_messages'])}")
        for path in document.get("plots", []):
            print(f"plot: {path}")
    return 0 if document["passed"] else 1


def run_info(args: argparse.Namespace) -> int:
    """Print topics, counts, duration, storage, and what is damaged; 1 when something is."""
    from rosbags.rosbag2 import ReaderError

    from freefall_monitor.reading import Damage, RecordingError, bag_info

    bag = _existing(args.bag)
    try:
        info = bag_info(bag)
    except (RecordingError, ReaderError, OSError) as err:
        raise _readable(err, bag) from None
    damaged = bool(info["damage"] or info["incomplete_files"])
    if args.json:
        json.dump(info, sys.stdout, indent=2)
        print()
        return 1 if damaged else 0
    print(
        f"{info['path']}: {len(info['files'])} file(s), storage {info['storage']}, {info['duration']:.2f} s, "
        f"{info['messages']} messages"
    )
    for topic, entry in sorted(info["topics"].items()):
        print(f"  {topic:<34} {entry['type']:<40} {entry['count']:>8}")
    for damage in info["damage"]:
        start, end = damage["start"], damage["end"]
        print(
            "DAMAGED: "
            + Damage(
                damage["file"],
                damage["what"],
                damage["topic"],
                None if start is None else int(start * 1e9),
                None if end is None else int(end * 1e9),
                damage["count"],
            ).describe()
        )
    for name in info["incomplete_files"]:
        print(f"NOT CLOSED: {name} (its recorder was killed?); run: freefall bag recover {bag}")
    return 1 if damaged else 0


def run_recover(args: argparse.Namespace) -> int:
    """Rewrite every file of a recording that needs it, and its metadata.yaml."""
    from freefall_monitor.reading import RecordingError
    from freefall_monitor.recovery import recover

    bag = _existing(args.bag)
    try:
        done = recover(bag)
    except (RecordingError, OSError) as err:
        raise CliError(str(err)) from None
    if done["rewritten"]:
        print(f"{done['path']}: recovered, rewrote {', '.join(done['rewritten'])}; {done['messages']} messages kept")
    elif done["metadata_rewritten"]:
        print(f"{done['path']}: recovered, rewrote metadata.yaml from its files; {done['messages']} messages kept")
    else:
        print(f"{done['path']}: opens already, {done['messages']} messages")
    for damage in done["damage"]:
        lost = damage.get("count")
        print(f"  {'repaired' if lost == 0 else 'lost'}: {damage['file']}: {damage['what']}")
    return 0


def run_export(args: argparse.Namespace) -> int:
    """Write the CSVs; 1 when the recording is damaged (every readable message is still written)."""
    from rosbags.rosbag2 import ReaderError

    from freefall_monitor.export import export_csv
    from freefall_monitor.reading import RecordingError

    bag = _existing(args.bag)
    out = output_dir(args.csv, "--csv")
    try:
        written, scan = export_csv(bag, out)
    except (RecordingError, ReaderError, OSError) as err:
        raise _readable(err, bag) from None
    for topic, path in sorted(written.items()):
        print(f"{topic:<34} {path}")
    for damage in scan.damage:
        print(f"DAMAGED: {damage.describe()} (not in the CSV)")
    return 1 if scan.damage or scan.incomplete else 0


def stop_handler(stop: threading.Event) -> Callable[[int, object], None]:
    """A signal handler that sets ``stop``. Not by ``stop.set()`` in the handler: it runs in the main thread, which
    may hold the event's lock inside ``stop.wait()`` (the player waits between every two messages), and set()
    then waited for that lock for ever (3 of 150 SIGINTs to a loop of short waits hung). A thread of its own
    takes the lock once the main thread lets go of it."""
    import threading

    def handler(signum: int, frame: object) -> None:
        threading.Thread(target=stop.set, name="freefall-stop", daemon=True).start()

    return handler


def run_play(args: argparse.Namespace) -> int:
    """Play the recording; 0 when it played to its end (or was stopped), 1 when it is damaged."""
    import signal
    import threading
    import time

    import rclpy
    from rosbags.rosbag2 import ReaderError

    from freefall_monitor.player import DISCOVERY_WAIT, DRAIN_WAIT, BagPlayer, PlayError, load_messages
    from freefall_monitor.reading import RecordingError

    wait = DISCOVERY_WAIT if args.wait is None else args.wait

    bag = _existing(args.bag)
    if not 0.0 <= args.start <= 1e6:
        raise CliError(f"--start {args.start:g}: allowed [0, 1e6] s")
    if not 0.01 <= args.rate <= 1000.0:
        raise CliError(f"--rate {args.rate:g}: allowed [0.01, 1000]")
    if not 0.0 <= wait <= 3600.0:
        raise CliError(f"--wait {wait:g}: allowed [0, 3600] s")
    reason = names.domain_error(os.environ.get("ROS_DOMAIN_ID"))
    if reason:
        raise CliError(reason)
    try:
        found, scan = load_messages(bag, args.topics, args.start)
    except PlayError as err:
        raise CliError(str(err)) from None
    except (RecordingError, ReaderError, OSError) as err:
        raise _readable(err, bag) from None
    for damage in scan.damage:
        print(f"DAMAGED: {damage.describe()} (not played)", flush=True)
    stop = threading.Event()
    previous = {sig: signal.signal(sig, stop_handler(stop)) for sig in (signal.SIGINT, signal.SIGTERM)}
    rclpy.init(signal_handler_options=rclpy.SignalHandlerOptions.NO)
    node = rclpy.create_node("freefall_bag_play")
    try:
        try:
            player = BagPlayer(node, bag, found, args.rate, args.clock)
        except PlayError as err:
            raise CliError(str(err)) from None
        span = (found[-1].log_time_ns - found[0].log_time_ns) * 1e-9
        print(f"playing {bag}: {len(found)} messages, {span:.2f} s recorded, rate {args.rate:g}", flush=True)
        unmatched = player.wait_for_subscribers(stop, wait)
        if unmatched:
            print(f"no subscriber matched within {wait:g} s on {', '.join(unmatched)}: playing anyway", flush=True)
        began, loops, sent = time.monotonic(), 0, 0
        while not stop.is_set():
            sent += player.play_once(stop)
            loops += 1
            if not args.loop:
                break
        print(f"played {sent} messages in {loops} pass(es), {time.monotonic() - began:.2f} s", flush=True)
        stop.wait(DRAIN_WAIT)  # the last messages reach late or slow subscribers before the publishers go
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 1 if scan.damage or scan.incomplete else 0
