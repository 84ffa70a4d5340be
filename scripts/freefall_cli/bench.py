"""``freefall bench``: the benchmark scripts (medians of repeated runs, ratios against a same-process baseline).

Benchmarks are measurements, not tests: they print figures and the target each issue sets, and never fail a
build on timing.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

from freefall_common.processes import ends_with_this_process

if TYPE_CHECKING:
    from freefall_rig.client import RigClient
    from freefall_rig.launching import DomainLease, NodeProcess
    from freefall_rig.rig import Rig

# By default each line of ``bench model`` runs its extension for at least this long (s of wall time), however
# many runs that takes: a compiled extension lasts 2-6 ms, and the median of 5 of them is whatever the machine
# did in those 30 ms (the same tree gave 982x and 1585x nominal in runs seconds apart). This machine slows down
# for 0.3-0.5 s at a time (a median of 20 runs fell from ~1600x to 1054-1285x in such spells); the median over
# a second outlasts them.
MODEL_MIN_SECONDS = 1.0


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the subcommand."""
    p = subparsers.add_parser(
        "bench",
        help="run a benchmark (model, node, monitor, sweep, soak)",
        description="Run a benchmark and print its figures (medians of repeated runs).",
    )
    p.add_argument("target", choices=sorted(BENCHMARKS), help="what to measure")
    p.add_argument("--repeat", type=int, default=5, help="runs per case (default 5)")
    p.add_argument("--minutes", type=float, default=10.0, help="soak: how long to cycle (default 10)")
    p.add_argument("--cases", type=int, default=1000, help="sweep: Latin-hypercube cases per way (default 1000)")
    p.add_argument(
        "--min-seconds",
        type=float,
        default=MODEL_MIN_SECONDS,
        help=f"model: run each line at least this long, however many runs (default {MODEL_MIN_SECONDS:g} s)",
    )
    p.add_argument("--json", action="store_true", help="print the figures as JSON")
    p.add_argument(
        "--load",
        type=int,
        default=0,
        metavar="N",
        help="run N busy processes beside the benchmark (a loaded CI machine: 2 on 2 cores); default 0",
    )
    p.set_defaults(handler=run)


@contextlib.contextmanager
def cpu_load(processes: int) -> Iterator[None]:
    """``processes`` busy loops (each a whole core) for the duration of the block; stopped after it."""
    hogs = [
        # each ends with this process, however it ends: a killed benchmark left them spinning for good
        subprocess.Popen(
            [sys.executable, "-c", "while True: pass"], stdout=subprocess.DEVNULL, preexec_fn=ends_with_this_process()
        )
        for _ in range(processes)
    ]
    try:
        yield
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()


@contextlib.contextmanager
def node_logs() -> Iterator[Path]:
    """A directory for a benchmark's node logs (and bag): removed when the block ends, kept and named on stderr
    when it fails (``bench node`` left one in /tmp at every run)."""
    import shutil
    import tempfile

    log_dir = Path(tempfile.mkdtemp(prefix="freefall-bench-"))
    try:
        yield log_dir
    except BaseException:
        print(f"freefall bench: the nodes' logs are kept in {log_dir}", file=sys.stderr)
        raise
    shutil.rmtree(log_dir, ignore_errors=True)


def judged(name: str, value: float, target: float, at_least: bool = True, unit: str = "") -> dict:
    """A figure against its target (``at_least``: the figure must reach it, else stay below it), printed."""
    met = value >= target if at_least else value < target
    sign = ">=" if at_least else "<"
    print(f"target {name}: {value:.4g}{unit} (target {sign} {target:g}{unit}): {'met' if met else 'NOT met'}")
    return {"value": value, "target": target, "at_least": at_least, "met": met}


def run(args: argparse.Namespace) -> int:
    """Run one benchmark; always 0 unless the benchmark itself could not run."""
    if args.repeat < 1:
        from freefall_cli.common import CliError

        raise CliError(f"--repeat {args.repeat}: allowed >= 1")
    if not 0.05 <= args.minutes <= 24 * 60:
        from freefall_cli.common import CliError

        raise CliError(f"--minutes {args.minutes:g}: allowed [0.05, 1440]")
    if not 10 <= args.cases <= 1_000_000:
        from freefall_cli.common import CliError

        raise CliError(f"--cases {args.cases}: allowed 10..1000000")
    if not 0 <= args.min_seconds <= 600:
        from freefall_cli.common import CliError

        raise CliError(f"--min-seconds {args.min_seconds:g}: allowed [0, 600]")
    if not 0 <= args.load <= 64:
        from freefall_cli.common import CliError

        raise CliError(f"--load {args.load}: allowed 0..64")
    # With --json the figures alone go to stdout (parseable); the lines for people go to stderr.
    with contextlib.redirect_stdout(sys.stderr) if args.json else contextlib.nullcontext(), cpu_load(args.load):
        if args.load:
            print(f"with {args.load} busy process(es) beside it")
        figures = BENCHMARKS[args.target](args)
        figures["load_processes"] = args.load
    if args.json:
        json.dump(figures, sys.stdout, indent=2)
        print()
    return 0


def bench_model(repeat: int, min_seconds: float = MODEL_MIN_SECONDS) -> dict:
    """Wall time of one whole extension (all gears to down-lock) with the compiled stiff default solver, with
    scipy's Radau and with a plain explicit RK45 (both on the same compiled equations), nominal and cold fluid:
    the median of at least ``repeat`` runs and of ``min_seconds`` of them."""
    import time

    from freefall_sim.model import load_nominal
    from freefall_sim.model.extension import run_extension
    from freefall_sim.model.simulation import DEFAULT_METHOD

    cases = {"nominal (20 C)": {}, "cold fluid (-40 C)": {"fluid.temperature": -40.0}}
    figures: dict = {"cases": {}}
    print(
        f"freefall bench model: median of at least {repeat} runs and {min_seconds:g} s of them per line "
        "(wall s; simulated s per wall s)"
    )
    print(
        f"{'case':<20} {'solver':<11} {'wall (s)':>9} {'sim (s)':>8} {'x real time':>12} {'steps':>6} "
        f"{'runs':>5} {'vs RK45':>8}  nose time / KE"
    )
    for case, overrides in cases.items():
        params = load_nominal().with_values(overrides, "bench")
        flight = params.nominal_flight()
        rows = {}
        for method in (DEFAULT_METHOD, "scipy-Radau", "RK45"):
            run_extension(params, flight, method=method)  # warm-up: compiled code loaded, caches filled
            runs, began = [], time.perf_counter()
            while len(runs) < repeat or time.perf_counter() - began < min_seconds:
                runs.append(run_extension(params, flight, method=method))
            wall = statistics.median(r.wall_time for r in runs)
            last = runs[-1]
            nose = last.gears["nose_gear"]
            rows[method] = {
                "wall_time": wall,
                "runs": len(runs),
                "simulated_time": last.simulated_time,
                "real_time_ratio": last.simulated_time / wall,
                "solver_steps": last.solver_steps,
                "nose_extension_time": nose.extension_time,
                "nose_kinetic_energy_at_lock": nose.kinetic_energy_at_lock,
            }
        baseline = rows["RK45"]["wall_time"]
        for method, row in rows.items():
            row["speedup_vs_rk45"] = baseline / row["wall_time"]
            print(
                f"{case:<20} {method:<11} {row['wall_time']:>9.4f} {row['simulated_time']:>8.2f} "
                f"{row['real_time_ratio']:>11.1f}x {row['solver_steps']:>6d} "
                f"{row['runs']:>5d} {row['speedup_vs_rk45']:>7.2f}x  "
                f"{row['nose_extension_time']:.4f} s / {row['nose_kinetic_energy_at_lock']:.3f} J"
            )
        figures["cases"][case] = rows
    nominal, cold = (
        figures["cases"]["nominal (20 C)"][DEFAULT_METHOD],
        figures["cases"]["cold fluid (-40 C)"][DEFAULT_METHOD],
    )
    figures["targets"] = {
        "nominal_real_time_ratio": judged("nominal x real time", nominal["real_time_ratio"], 1000.0, unit="x"),
        "nominal_speedup_vs_rk45": judged("nominal vs RK45", nominal["speedup_vs_rk45"], 12.0, unit="x"),
        "cold_real_time_ratio": judged("cold fluid x real time", cold["real_time_ratio"], 4000.0, unit="x"),
    }
    return figures


def _start_sim(mode: str, lease: DomainLease, log_dir: Path) -> tuple[NodeProcess, RigClient]:
    from freefall_cli.node import executable
    from freefall_rig.client import RigClient
    from freefall_rig.launching import NodeProcess

    proc = NodeProcess(
        [executable("sim"), "--ros-args", "-p", f"mode:={mode}"],
        domain_id=lease.domain_id,
        log_path=log_dir / f"sim_{mode}.log",
    ).start()
    client = RigClient(lease.domain_id, name="bench_client", clock=True)  # the lone fast extension is timed by /clock
    if mode != "lockstep":  # a lockstep sim publishes a state only when stepped
        client.wait_for_sim(timeout=30)
    return proc, client


def _release_latencies(client: RigClient, count: int) -> list[float]:
    """Sorted ms from each release's publish to the client's receipt of the first state showing the nose gear
    IN_TRANSIT, over ``count`` releases, each after a reset."""
    import random
    import time

    rng = random.Random(1)
    latencies = []
    for _ in range(count):
        client.reset()
        time.sleep(rng.uniform(0.02, 0.03))  # a release arrives at any phase of the tick, not right after one
        mark = client.state_count()
        sent = time.monotonic()
        client.release(["nose_gear"])
        moving = client.wait_for_state(lambda s: s.gears[0].phase == 1, 5, "IN_TRANSIT", after=mark)
        arrived = client.arrival(moving, after=mark)
        latencies.append((arrived - sent) * 1e3)
    return sorted(latencies)


def _baseline_latencies(lease: DomainLease, log_dir: Path, count: int) -> list[float]:
    """The same measurement against freefall_cli.baseline_node, which answers at once: rclpy's own round trip."""
    from freefall_cli.baseline_node import BASELINE_NODE
    from freefall_rig.client import RigClient
    from freefall_rig.launching import NodeProcess

    baseline = NodeProcess(
        [sys.executable, "-m", "freefall_cli.baseline_node"],
        domain_id=lease.domain_id,
        log_path=log_dir / "baseline.log",
    ).start()
    client = RigClient(lease.domain_id, name="bench_client", listener=BASELINE_NODE)
    try:
        client.wait_for_sim(timeout=30)
        return _release_latencies(client, count)
    finally:
        client.close()
        baseline.stop()


BARE_THREAD = """
import json, threading, time
wake, late, due = threading.Event(), [], time.monotonic()
for _ in range({ticks}):
    due += 0.01
    delay = due - time.monotonic()
    if delay > 0:
        wake.wait(delay)
    late.append(max(time.monotonic() - due, 0.0))
print(json.dumps(sorted(late)))
"""


def _bare_thread(ticks: int) -> subprocess.Popen:
    """A process that only wakes on a 100 Hz schedule as the sim's realtime loop does (an Event wait until each
    due time) and prints its sorted lateness (s): what this machine gives any such thread."""
    code = BARE_THREAD.format(ticks=ticks)
    return subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, preexec_fn=ends_with_this_process()
    )


def _lone_fast_extension(client: RigClient) -> dict:
    """A lone fast sim (no monitor: it runs free), one extension: held, released at the held time, resumed; sim
    seconds per wall second from the resume to the first sign of the last solver-located down-lock. Simulated
    time is that lock's time (release time plus extension time, as the gear states give them), not a state's
    stamp: a client that falls behind a free-running sim may lose the states of the lock tick. The wall ends at
    whichever came first: the client's state showing the lock, or a /clock at or past it (polled every
    millisecond on a thread of its own): the states can queue behind the client's reader where the newest
    /clock is the sim's time of nearly now (the client of a free-running sim, timed by its states alone, saw
    17-27 sim s per wall s of a sim running faster)."""
    import threading
    import time

    from freefall_common.gears import Phase
    from freefall_rig.client import stamp_seconds

    held = stamp_seconds(client.hold(True).sim_time)
    client.release(at=held)
    client.wait_delivered()
    mark = client.state_count()
    clock: list[tuple[float, float]] = []  # (time.monotonic(), sim time) of each new /clock sample
    polling = threading.Event()
    polling.set()

    def poll() -> None:
        while polling.is_set():
            sample = client.sim_clock()
            if sample is not None and (not clock or sample != clock[-1]):
                clock.append(sample)
            time.sleep(0.001)

    poller = threading.Thread(target=poll, name="bench-clock")
    began = time.monotonic()
    poller.start()
    try:
        client.hold(False)
        locked = client.wait_for_state(
            lambda s: all(g.phase == Phase.DOWNLOCKED for g in s.gears), 60, "all gears down-locked", after=mark
        )
    finally:
        polling.clear()
        poller.join()
    locked_at = max(stamp_seconds(g.release_time) + g.extension_time for g in locked.gears)
    client_had_it = client.arrival(locked, after=mark)
    clock_had_it = next((arrival for arrival, sim_time in clock if sim_time >= locked_at - 1e-9), client_had_it)
    wall = min(clock_had_it, client_had_it) - began
    return {
        "simulated_s": locked_at - held,
        "wall_s": wall,
        "sim_seconds_per_wall_second": (locked_at - held) / wall,
        "client_wall_s": client_had_it - began,  # until the client had the locked state
    }


def _lockstep_calls(client: RigClient, count: int) -> dict:
    """A lockstep sim stepped one tick a call, ``count`` calls: the median wall time of a step call (ms), and of a
    call of the same node's get_parameters service (rclpy's service round trip, no tick) as its baseline."""
    import time

    from rcl_interfaces.srv import GetParameters

    from freefall_common import names

    def timed(call: Callable[[], object]) -> float:
        began = time.perf_counter()
        call()
        return (time.perf_counter() - began) * 1e3

    service = f"/{names.SIM_NODE}/get_parameters"
    request = GetParameters.Request(names=["publish_rate"])
    client.step(1)  # the first waits for the service to be matched
    client.call(GetParameters, service, request)
    steps = [timed(lambda: client.step(1)) for _ in range(count)]
    calls = [timed(lambda: client.call(GetParameters, service, request)) for _ in range(count)]
    return {"step_ms": statistics.median(steps), "get_parameters_ms": statistics.median(calls), "calls": count}


def bench_node(repeat: int) -> dict:
    """freefall_sim at 100 Hz: realtime tick lateness, CPU share, command-to-effect latency (and the same
    measured against a node that answers at once: rclpy's floor); fast-mode speed."""
    import time

    import psutil

    from freefall_common.gears import Phase
    from freefall_rig.launching import lease_domain

    figures: dict = {}
    samples = max(repeat, 3) * 8
    print("freefall bench node: freefall_sim at 100 Hz")
    with node_logs() as log_dir, lease_domain() as lease:
        floor = _baseline_latencies(lease, log_dir, samples)
        proc, client = _start_sim("realtime", lease, log_dir)
        try:
            latencies = _release_latencies(client, samples)
            client.reset()
            node = psutil.Process(proc.pid)
            bare_thread = _bare_thread(600)  # beside the extension: the same machine at the same time
            cpu_before, wall_before = node.cpu_times(), time.monotonic()
            client.release()
            client.wait_for_state(
                lambda s: all(g.phase == Phase.DOWNLOCKED for g in s.gears), 30, "all gears down-locked"
            )
            cpu_after, wall = node.cpu_times(), time.monotonic() - wall_before
            cpu = (cpu_after.user + cpu_after.system - cpu_before.user - cpu_before.system) / wall * 100
            client.wait_for(lambda: client.diagnostic_value("lateness_p99_ms") is not None, 5, "timing diagnostics")
            time.sleep(1.2)  # the next diagnostics cover the whole extension's ticks
            median_late = client.diagnostic_value("lateness_median_ms")
            p99_late = client.diagnostic_value("lateness_p99_ms")
            overruns = client.diagnostic_value("overruns")
            priority = client.diagnostic_value("realtime_priority_in_force")
        finally:
            client.close()
            proc.stop()
        bare = json.loads(bare_thread.communicate(timeout=30)[0])
        realtime = {
            "bare_thread_lateness_median_ms": statistics.median(bare) * 1e3,
            "bare_thread_lateness_p99_ms": bare[int(0.99 * (len(bare) - 1))] * 1e3,
            "lateness_median_ms": median_late,
            "lateness_p99_ms": p99_late,
            "overruns": overruns,
            "realtime_priority_in_force": priority,
            "cpu_share_percent": cpu,
            "command_latency_median_ms": statistics.median(latencies),
            "command_latency_max_ms": latencies[-1],
            "command_latency_samples": len(latencies),
            "baseline_round_trip_median_ms": statistics.median(floor),
            "baseline_round_trip_max_ms": floor[-1],
        }
        proc, client = _start_sim("fast", lease, log_dir)
        try:
            fast = _lone_fast_extension(client)
        finally:
            client.close()
            proc.stop()
        proc, client = _start_sim("lockstep", lease, log_dir)
        try:
            lockstep = _lockstep_calls(client, 100 * max(repeat, 3))
        finally:
            client.close()
            proc.stop()
    simulated, wall = fast["simulated_s"], fast["wall_s"]
    transport = _transport_floor(1, repeat)
    figures.update(realtime=realtime, fast=fast, lockstep=lockstep, transport_floor=transport)
    scheduling = f"SCHED_FIFO {priority:.0f}" if priority else "normal scheduling"
    print(
        f"realtime: tick lateness median {median_late:.3f} ms, p99 {p99_late:.3f} ms, {overruns:.0f} overruns "
        f"(stepping thread: {scheduling})"
    )
    print(
        f"baseline: a process whose thread only wakes on the same 100 Hz schedule, run beside it, is late by median "
        f"{realtime['bare_thread_lateness_median_ms']:.3f} ms, p99 {realtime['bare_thread_lateness_p99_ms']:.3f} ms "
        f"(the machine's floor; sim p99 / bare p99 = {p99_late / realtime['bare_thread_lateness_p99_ms']:.2f})"
    )
    print(f"realtime: CPU {cpu:.1f}% of one core during an extension")
    print(
        f"realtime: release -> first IN_TRANSIT state: median {realtime['command_latency_median_ms']:.1f} ms, "
        f"max {latencies[-1]:.1f} ms over {len(latencies)}"
    )
    print(
        f"baseline: the same through a node that answers at once (rclpy and DDS only): median "
        f"{statistics.median(floor):.2f} ms, max {floor[-1]:.2f} ms; the sim adds the wait for its next tick "
        f"(0-10 ms) and the release tick's computation"
    )
    print(
        f"fast: {simulated:.2f} s simulated in {wall:.2f} s wall = {fast['sim_seconds_per_wall_second']:.1f} "
        f"sim s per wall s (to the lock on /clock or in the states; "
        f"the client had its state after {fast['client_wall_s']:.2f} s)"
    )
    print(
        f"baseline: the same messages a tick, encoded beforehand, from a bare publisher to 1 bare reader process "
        f"(rclpy and Fast DDS only, as to the client): {transport['sim_seconds_per_wall_second']:.1f} sim s per wall "
        f"s (sim / floor = {fast['sim_seconds_per_wall_second'] / transport['sim_seconds_per_wall_second']:.2f})"
    )
    step, call = lockstep["step_ms"], lockstep["get_parameters_ms"]
    print(
        f"lockstep: a one-tick step call takes {step:.2f} ms (median of {lockstep['calls']}; {1e3 / step:.0f} "
        f"steps/s); baseline: the node's get_parameters service {call:.2f} ms (step / baseline = {step / call:.2f})"
    )
    figures["targets"] = {
        "lateness_p99_ms": judged("tick lateness p99", p99_late, 1.0, at_least=False, unit=" ms"),
        "cpu_share_percent": judged("CPU share", cpu, 8.0, at_least=False, unit=" %"),  # 7-8 % when it was set
        "command_latency_max_ms": judged("release -> IN_TRANSIT max", latencies[-1], 12.0, at_least=False, unit=" ms"),
    }
    return figures


def bench_monitor(repeat: int) -> dict:
    """The recorder alone (RigState messages/s, vs a plain rosbags writer), and the monitor's CPU at 100 Hz."""
    import shutil
    import tempfile
    import time
    from pathlib import Path

    import psutil
    from rclpy.serialization import serialize_message
    from rosbags.rosbag2 import StoragePlugin, Writer

    from freefall_cli.node import executable
    from freefall_cli.transport_floor import TICK_PERIOD
    from freefall_common.gears import GEAR_IDS
    from freefall_common.names import RIG_STATE, TOPIC_TYPES
    from freefall_common.typestore import rig_typestore
    from freefall_interfaces.msg import ActuatorHydraulics, GearState, RigState
    from freefall_monitor.recorder import BagRecorder
    from freefall_rig.client import RigClient
    from freefall_rig.launching import NodeProcess, lease_domain

    state = RigState(gears=[GearState(gear_id=g) for g in GEAR_IDS])
    state.hydraulics.actuators = [ActuatorHydraulics(gear_id=g) for g in GEAR_IDS]
    data = serialize_message(state)
    work = Path(tempfile.mkdtemp(prefix="freefall-bench-"))
    count = 20_000
    ours, plain = [], []
    for k in range(repeat):
        recorder = BagRecorder(work / f"ours{k}")
        recorder.add_topic(RIG_STATE, TOPIC_TYPES[RIG_STATE])
        began = time.perf_counter()
        for i in range(count):
            recorder.write(RIG_STATE, i, data)
        recorder.close()
        ours.append(count / (time.perf_counter() - began))
        with Writer(work / f"plain{k}", version=9, storage_plugin=StoragePlugin.MCAP) as writer:
            connection = writer.add_connection(RIG_STATE, TOPIC_TYPES[RIG_STATE], typestore=rig_typestore())
            began = time.perf_counter()
            for i in range(count):
                writer.write(connection, i, data)
        plain.append(count / (time.perf_counter() - began))
    shutil.rmtree(work, ignore_errors=True)
    writer_figures = {
        "rig_recorder_msgs_per_s": statistics.median(ours),
        "plain_rosbags_writer_msgs_per_s": statistics.median(plain),
    }
    writer_figures["ratio"] = (
        writer_figures["rig_recorder_msgs_per_s"] / writer_figures["plain_rosbags_writer_msgs_per_s"]
    )
    print(f"freefall bench monitor: recorder alone, {count} RigState messages, median of {repeat}")
    print(
        f"  rig recorder (0.5 s chunk flush) {writer_figures['rig_recorder_msgs_per_s']:,.0f} msg/s; plain rosbags "
        f"writer {writer_figures['plain_rosbags_writer_msgs_per_s']:,.0f} msg/s (ratio {writer_figures['ratio']:.2f})"
    )
    decode = _decode_figures(repeat)
    print(
        f"  RigState decode (a real state): the monitor's decoder {decode['rig_decoder_us']:.1f} us, rosbags' "
        f"{decode['rosbags_us']:.1f} us (rosbags / rig = {decode['ratio']:.2f})"
    )
    with node_logs() as log_dir, lease_domain() as lease:
        monitor = NodeProcess(
            [executable("monitor"), "--ros-args", "-p", f"bag_dir:={log_dir}"],
            domain_id=lease.domain_id,
            log_path=log_dir / "monitor.log",
        ).start()
        sim = NodeProcess(
            [executable("sim"), "--ros-args", "-p", "mode:=realtime"],
            domain_id=lease.domain_id,
            log_path=log_dir / "sim.log",
        ).start()
        client = RigClient(lease.domain_id, name="bench_client")
        try:
            client.wait_for_sim(30)
            client.wait_for(lambda: client.indications, 30, "the monitor following the sim")
            node = psutil.Process(monitor.pid)
            shares = []
            for _ in range(repeat):  # an extension each, after a reset (the monitor judges each one)
                client.reset()
                time.sleep(0.3)  # the monitor takes in the up-locked state before the release
                reports = len(client.reports)
                before, wall_before = node.cpu_times(), time.monotonic()
                client.release()
                client.wait_for(lambda n=reports: len(client.reports) > n, 40, "the monitor's report")
                after, wall = node.cpu_times(), time.monotonic() - wall_before
                shares.append((after.user + after.system - before.user - before.system) / wall * 100)
        finally:
            client.close()
            sim.stop()
            monitor.stop()
    cpu = statistics.median(shares)
    print(f"  monitor at 100 Hz with recording: {cpu:.1f}% of one core (median over {repeat} {wall:.1f} s extensions)")
    runs, keeping_runs = [], []
    for _ in range(repeat):  # alternating, so that the machine's drift falls on both alike
        runs.append(_fast_recording())
        keeping_runs.append(_fast_recording(keep_states=True)["sim_seconds_per_wall_second"])
    runs.sort(key=lambda run: run["sim_seconds_per_wall_second"])
    fast = runs[len(runs) // 2]
    keeping = statistics.median(keeping_runs)
    recorded = min(run["recorded_states"] / run["ticks"] for run in runs)
    print(
        f"  fast mode with the monitor recording: {fast['simulated_s']:.2f} s simulated in {fast['wall_s']:.2f} s "
        f"wall = {fast['sim_seconds_per_wall_second']:.1f} sim s per wall s (median of {repeat}; the resume, until "
        f"the sim had the release: {fast['resume_s'] * 1000:.0f} ms); "
        f"{fast['recorded_states']} states recorded of {fast['ticks']} ticks; the rig's client keeps no state, as "
        f"freefall rig's runner. With a client keeping every state (Rig's default, the pytest fixture's; runs "
        f"alternating): {keeping:.1f} sim s per wall s (ratio {fast['sim_seconds_per_wall_second'] / keeping:.2f})"
    )
    spent = fast["extension_us_per_tick"]
    ceiling = 1e6 * TICK_PERIOD / spent["stepper_on_cpu"] if spent["stepper_on_cpu"] > 0 else float("inf")
    cores = sum(spent["cpu"].values()) / spent["wall"]
    print(
        f"  where the extension's wall time went, per tick: {spent['wall']:.0f} us; the sim's stepping thread "
        f"(model, encoding, each sample's send) on a CPU {spent['stepper_on_cpu']:.0f} us (alone it ticks at "
        f"most at {ceiling:.1f} sim s per wall s), waiting for a CPU {spent['stepper_waiting_for_cpu']:.0f} us; "
        f"CPU: sim {spent['cpu']['sim']:.0f} us, monitor {spent['cpu']['monitor']:.0f} us, client "
        f"{spent['cpu']['client']:.0f} us = {cores:.2f} of the machine's {os.cpu_count()} cores busy"
    )
    start = statistics.median(run["rig_start_s"] for run in runs)
    stop = statistics.median(run["rig_stop_s"] for run in runs)
    print(
        f"  the rig's start (both nodes up, the monitor following the sim): {start:.2f} s; its stop (the sim, then "
        f"the monitor closing the bag, then the client): {stop:.2f} s (medians of {repeat})"
    )
    cost = fast["cpu_us_per_tick"]
    print(
        f"  running on after the report: {fast['steady_sim_seconds_per_wall_second']:.1f} sim s per wall s; CPU per "
        f"tick: sim {cost['sim']:.0f} us, monitor {cost['monitor']:.0f} us, client {cost['client']:.0f} us; the "
        f"sim's DDS event thread woke {fast['sim_event_thread_wakes_per_tick']:.2f} times a tick; UDP datagrams "
        f"dropped for a full receive buffer meanwhile (the whole machine's): {fast['udp_receive_buffer_drops']}"
    )
    for name, threads in fast["thread_cpu_us_per_tick"].items():
        by_thread = ", ".join(f"{thread} {us:.0f}" for thread, us in threads.items() if us >= 0.5)
        print(f"    {name}'s threads, CPU per tick (us): {by_thread}")
    stalled = _fast_beside_stopped_reader()
    print(
        f"  beside a reader of the tick topics that stops taking (SIGSTOP, as a tool held in a debugger): "
        f"{stalled['taking_sim_seconds_per_wall_second']:.1f} sim s per wall s while it takes, "
        f"{stalled['stopped_sim_seconds_per_wall_second']:.1f} once stopped (ratio {stalled['ratio']:.2f})"
    )
    floor = _transport_floor(2, repeat)
    share = fast["sim_seconds_per_wall_second"] / floor["sim_seconds_per_wall_second"]
    print(
        f"  baseline: the same messages a tick, encoded beforehand, from a bare publisher to 2 bare reader processes "
        f"(rclpy and Fast DDS only, as to the monitor and the client): {floor['ticks_per_s']:,.0f} ticks/s = "
        f"{floor['sim_seconds_per_wall_second']:.1f} sim s per wall s (rig / floor = {share:.2f})"
    )
    targets = {
        "monitor_cpu_percent": judged("monitor CPU at 100 Hz recording", cpu, 10.0, at_least=False, unit=" %"),
        "fast_sim_seconds_per_wall_second": judged(
            "fast mode with recording", fast["sim_seconds_per_wall_second"], 50.0, unit=" sim s/s"
        ),
        "fast_every_tick_recorded": judged("fast mode ticks recorded (worst run)", recorded, 1.0),
        "fast_beside_stopped_reader": judged("fast mode beside a stopped reader / taking", stalled["ratio"], 0.7),
    }
    return {
        "writer": writer_figures,
        "decode": decode,
        "monitor_cpu_percent": cpu,
        "monitor_cpu_percent_runs": shares,
        "fast": fast,
        "fast_runs": runs,
        "fast_keeping_states_sim_seconds_per_wall_second": keeping,
        "fast_beside_stopped_reader": stalled,
        "rig_start_s": start,
        "rig_stop_s": stop,
        "transport_floor": floor,
        "fast_share_of_floor": share,
        "targets": targets,
    }


def _decode_figures(repeat: int, count: int = 5000) -> dict:
    """Microseconds a real RigState (the nominal rig's first, as the sim encodes it) takes to decode: the
    monitor's decoders against rosbags' deserializer, alternating, medians of ``repeat`` runs of ``count``."""
    import time

    from freefall_cli.transport_floor import tick_payloads
    from freefall_common.names import RIG_STATE, TOPIC_TYPES
    from freefall_common.typestore import rig_typestore
    from freefall_monitor.decoding import rig_decoders

    data, typename = tick_payloads()[0][RIG_STATE], TOPIC_TYPES[RIG_STATE]
    runs: dict[str, list[float]] = {"rig_decoder_us": [], "rosbags_us": []}
    for _ in range(repeat):
        for key, decode in (("rig_decoder_us", rig_decoders().decode), ("rosbags_us", rig_typestore().deserialize_cdr)):
            began = time.perf_counter()
            for _ in range(count):
                decode(data, typename)
            runs[key].append((time.perf_counter() - began) / count * 1e6)
    figures = {key: statistics.median(values) for key, values in runs.items()}
    return {**figures, "ratio": figures["rosbags_us"] / figures["rig_decoder_us"]}


FLOOR_TICKS = 5000  # ticks a transport-floor run sends (50 s of sim time at the default tick)


def _transport_floor(readers: int, repeat: int, ticks: int = FLOOR_TICKS) -> dict:
    """The fast sim's per-tick messages from a bare publisher to ``readers`` bare reader processes
    (:mod:`freefall_cli.transport_floor`): the ticks per second rclpy and Fast DDS alone allow (median of
    ``repeat`` runs), and the sim seconds per wall second that makes at the default tick."""

    from freefall_cli.transport_floor import TICK_PERIOD
    from freefall_rig.launching import NodeProcess, lease_domain

    floor = [sys.executable, "-m", "freefall_cli.transport_floor"]
    runs = []
    with node_logs() as log_dir, lease_domain() as lease:
        reader_procs = [
            NodeProcess([*floor, "read"], domain_id=lease.domain_id, log_path=log_dir / f"reader{k}.log").start()
            for k in range(readers)
        ]
        try:
            env = {**os.environ, "ROS_DOMAIN_ID": str(lease.domain_id)}
            for _ in range(repeat):
                done = subprocess.run(
                    [*floor, "publish", str(ticks), str(readers)],
                    env=env,
                    capture_output=True,
                    text=True,
                    timeout=180,
                    check=True,
                    preexec_fn=ends_with_this_process(),
                )
                runs.append(json.loads(done.stdout.splitlines()[-1]))
        finally:
            for proc in reader_procs:
                proc.stop()
    ticks_per_s = statistics.median(run["ticks_per_s"] for run in runs)
    return {
        "readers": readers,
        "ticks_per_s": ticks_per_s,
        "sim_seconds_per_wall_second": ticks_per_s * TICK_PERIOD,
        "all_acked": all(run["all_acked"] for run in runs),
    }


def _fast_recording(keep_states: bool = False) -> dict:
    """Both nodes in fast mode, the monitor recording, and a client that keeps no state as ``freefall rig``'s
    runner (``keep_states``: every state, as Rig's default): one extension's sim seconds per wall second (held, once
    the monitor has judged the run-up: from the sim resuming with the release to the monitor's report; the
    resume, in it, waits until the sim has the release), where its wall time per tick went (:func:`_run_times`:
    the sim's stepping thread on a CPU and waiting for one, and each process's CPU), the costs per tick of the
    rig running on after it (:func:`_fast_cost_per_tick`), how many of the sim's ticks the bag holds (every one,
    from the first tick to the end), and how long the rig took to start (s). The bag is removed."""
    import shutil
    import tempfile
    import time
    from pathlib import Path

    from freefall_cli.transport_floor import TICK_PERIOD
    from freefall_common.names import RIG_STATE
    from freefall_common.threads import os_thread_name
    from freefall_monitor.reading import read_messages
    from freefall_rig.client import stamp_seconds
    from freefall_rig.rig import Rig
    from freefall_sim.sim_node import STEPPING_THREAD

    stepper = os_thread_name(STEPPING_THREAD)
    work = Path(tempfile.mkdtemp(prefix="freefall-bench-"))
    try:
        rig = Rig("fast", bag_dir=work / "bag", keep_states=keep_states)
        starting = time.monotonic()
        with rig:
            start_s = time.monotonic() - starting  # both nodes up and the monitor following the sim
            # held, the release is stamped for the sim time it holds at: the extension starts as the ticking
            # resumes (a release sent to a sim running free lands some ticks after any reading of its time)
            released_at = rig.hold()
            # the monitor trails a free-running sim by up to fast_max_lead: what it has still to judge of the run-up
            # would be timed as part of the extension
            rig.wait_monitor_time(released_at)
            rig.release(at=released_at)
            pids = {**rig.node_pids, "client": os.getpid()}
            cpu_before = {name: _run_times(pid)[0] for name, pid in pids.items()}  # around the stepper's window
            stepper_before = _run_times(pids["sim"], stepper)
            began = time.monotonic()
            rig.resume()
            resumed = time.monotonic()
            report = rig.wait_report()
            wall = time.monotonic() - began
            stepper_after = _run_times(pids["sim"], stepper)
            cpu_after = {name: _run_times(pid)[0] for name, pid in pids.items()}
            locked_at = max(stamp_seconds(event.lock_time) for event in report.events)
            per_tick = _fast_cost_per_tick(rig)
            stopping = time.monotonic()
        stop_s = time.monotonic() - stopping  # the sim, then the monitor (closing the bag), then the client
        stamps = [stamp_seconds(m.header.stamp) for _, _, m in read_messages(work / "bag", {RIG_STATE})]
    finally:
        shutil.rmtree(work, ignore_errors=True)  # ~1.5 MB a run, left in /tmp before
    ticks = round((max(stamps) - min(stamps)) / TICK_PERIOD) + 1
    us_per_tick = 1e6 * TICK_PERIOD / (locked_at - released_at)  # us per tick of the extension, from s
    extension = {
        "wall": wall * us_per_tick,
        "stepper_on_cpu": (stepper_after[0] - stepper_before[0]) * us_per_tick,
        "stepper_waiting_for_cpu": (stepper_after[1] - stepper_before[1]) * us_per_tick,
        "cpu": {name: (cpu_after[name] - cpu_before[name]) * us_per_tick for name in pids},
    }
    return {
        "simulated_s": locked_at - released_at,
        "wall_s": wall,
        "resume_s": resumed - began,
        "rig_start_s": start_s,
        "rig_stop_s": stop_s,
        "sim_seconds_per_wall_second": (locked_at - released_at) / wall,
        "extension_us_per_tick": extension,
        "recorded_states": len(set(stamps)),
        "ticks": ticks,
        **per_tick,
    }


COST_WINDOW = 2.0  # s of wall time over which _fast_cost_per_tick counts
STOPPED_READER_WAIT = 3.0  # s a stopped reader is left before the sim's pace is measured (Fast DDS's shared
# memory transport judged a port whose reader stopped unresponsive after 1 s, and the writers slowed from then on)


def _fast_beside_stopped_reader() -> dict:
    """A fast rig running on (the monitor recording) beside a bare reader of the tick topics in a process of its
    own (:mod:`freefall_cli.transport_floor`): the sim seconds per wall second over COST_WINDOW s while the reader
    takes, and again once it has been stopped (SIGSTOP) for STOPPED_READER_WAIT s. A stopped reader must cost the
    rig nothing: its writers drop what it cannot take and go on."""
    import shutil
    import signal
    import tempfile
    import time
    from pathlib import Path

    from freefall_cli.transport_floor import READER_NODE
    from freefall_common.names import RIG_STATE
    from freefall_rig.launching import NodeProcess, wait_for
    from freefall_rig.rig import Rig

    work = Path(tempfile.mkdtemp(prefix="freefall-bench-"))
    try:
        with Rig("fast", bag_dir=work / "bag") as rig:
            reader = NodeProcess(
                [sys.executable, "-m", "freefall_cli.transport_floor", "read"],
                domain_id=rig.domain_id,
                log_path=work / "reader.log",
            ).start()
            try:
                topic = rig.client.node.resolve_topic_name(RIG_STATE)
                if not wait_for(
                    lambda: any(
                        info.node_name == READER_NODE for info in rig.client.node.get_subscriptions_info_by_topic(topic)
                    ),
                    30,
                ):
                    raise RuntimeError("the bare reader did not join the rig's domain within 30 s")
                rig.release()
                rig.wait_report()

                def pace() -> float:
                    began = rig.sim_now()
                    time.sleep(COST_WINDOW)
                    return (rig.sim_now() - began) / COST_WINDOW

                taking = pace()
                os.kill(reader.pid, signal.SIGSTOP)
                try:
                    time.sleep(STOPPED_READER_WAIT)
                    stopped = pace()
                finally:
                    os.kill(reader.pid, signal.SIGCONT)
            finally:
                reader.stop()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return {
        "taking_sim_seconds_per_wall_second": taking,
        "stopped_sim_seconds_per_wall_second": stopped,
        "ratio": stopped / taking,
    }


def _fast_cost_per_tick(rig: Rig) -> dict:
    """A fast rig running on (the monitor recording): the CPU time per tick of the sim, of the monitor and of
    this process (the rig's client), how often per tick the sim's Fast DDS event thread woke (it runs the
    writers' timers), and how many UDP datagrams this machine dropped meanwhile for want of room in a socket's
    receive buffer (Linux's RcvbufErrors, every process's: on a quiet machine, the rig's readers'), over
    COST_WINDOW s."""
    import time

    import psutil

    from freefall_cli.transport_floor import TICK_PERIOD

    pids = rig.node_pids
    processes = {
        "sim": psutil.Process(pids["sim"]),
        "monitor": psutil.Process(pids["monitor"]),
        "client": psutil.Process(),
    }

    def cpu() -> dict[str, float]:
        return {name: sum(process.cpu_times()[:2]) for name, process in processes.items()}

    def thread_cpu() -> dict[str, dict[str, float]]:  # s of CPU by OS thread name (the rig names its own)
        return {name: _cpu_by_thread(process.pid) for name, process in processes.items() if name != "client"}

    def event_thread_wakes() -> int:  # voluntary context switches of the sim's dds.ev.* threads
        total, tasks = 0, f"/proc/{pids['sim']}/task"
        for tid in os.listdir(tasks):
            with open(f"{tasks}/{tid}/comm") as comm, open(f"{tasks}/{tid}/status") as status:
                if comm.read().startswith("dds.ev"):
                    total += next(int(line.split()[1]) for line in status if line.startswith("voluntary_ctxt"))
        return total

    def receive_buffer_drops() -> int:
        with open("/proc/net/snmp") as snmp:
            header, values = [line.split() for line in snmp if line.startswith("Udp:")][:2]
        return int(values[header.index("RcvbufErrors")])

    before, threads_before = cpu(), thread_cpu()
    wakes_before, drops_before, sim_before = event_thread_wakes(), receive_buffer_drops(), rig.sim_now()
    time.sleep(COST_WINDOW)
    after, threads_after = cpu(), thread_cpu()
    wakes_after, drops_after, sim_after = event_thread_wakes(), receive_buffer_drops(), rig.sim_now()
    ticks = (sim_after - sim_before) / TICK_PERIOD
    return {
        "cpu_us_per_tick": {name: (after[name] - before[name]) / ticks * 1e6 for name in processes},
        "thread_cpu_us_per_tick": {
            name: {
                thread: (spent - threads_before[name].get(thread, 0.0)) / ticks * 1e6
                for thread, spent in sorted(threads_after[name].items(), key=lambda item: -item[1])
            }
            for name in threads_after
        },
        "sim_event_thread_wakes_per_tick": (wakes_after - wakes_before) / ticks,
        "udp_receive_buffer_drops": drops_after - drops_before,
        "steady_sim_seconds_per_wall_second": (sim_after - sim_before) / COST_WINDOW,
    }


def _run_times(pid: int, thread: str | None = None) -> tuple[float, float]:
    """(s on a CPU, s runnable and waiting for a CPU) of process ``pid``'s live threads, or of those named
    ``thread`` only, from Linux's per-thread schedstat (ns resolution, where the CPU times of /proc's stat
    count in 10 ms ticks: a fast extension lasts 0.2 s)."""
    on_cpu = waiting = 0
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/comm") as comm, open(f"/proc/{pid}/task/{tid}/schedstat") as stat:
                if thread is not None and comm.read().strip() != thread:
                    continue
                running, queued = stat.read().split()[:2]
        except FileNotFoundError:  # the thread ended meanwhile
            continue
        on_cpu += int(running)
        waiting += int(queued)
    return on_cpu * 1e-9, waiting * 1e-9


def _cpu_by_thread(pid: int) -> dict[str, float]:
    """CPU time (s, user and system) of process ``pid``'s live threads by OS name: the rig's own threads by what
    they do (freefall_common.threads), Fast DDS's together as ``dds``, the main thread as the process."""
    ticks_per_s = os.sysconf("SC_CLK_TCK")
    spent: dict[str, float] = {}
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/comm") as comm, open(f"/proc/{pid}/task/{tid}/stat") as stat:
                name, fields = comm.read().strip(), stat.read().rsplit(")", 1)[1].split()
        except FileNotFoundError:  # the thread ended meanwhile
            continue
        group = "dds" if name.startswith("dds.") else name
        spent[group] = spent.get(group, 0.0) + (int(fields[11]) + int(fields[12])) / ticks_per_s  # utime, stime
    return spent


def bench_sweep(count: int, repeat: int) -> dict:
    """Cases per second of an envelope sweep on the same cases: serially (once), on the local cores, and on a
    Dask cluster of as many single-threaded worker processes on loopback (TCP, started with the dask command);
    local and Dask ``repeat`` times each (local with no cluster running: an idle one takes 2-4 % of a core), and
    their medians compared."""
    import time

    from freefall_studies.cluster import loopback_cluster
    from freefall_studies.sweep import lhs_cases, parse_axis, run_sweep

    axes = [
        parse_axis(a)
        for a in ("airspeed=60:130", "altitude=0:4500", "roll-deg=-5:5", "load_factor=0.8:1.4", "temperature=0:40")
    ]
    points = lhs_cases(axes, count, seed=1)
    cores = os.cpu_count() or 1
    print(f"freefall bench sweep: {count} Latin-hypercube cases over 5 axes")
    figures: dict = {}

    walls: dict[str, list[float]] = {"serial": [], "parallel": [], "dask": []}

    def measure(label: str, workers: int, scheduler: str | None = None) -> None:
        began = time.perf_counter()
        run_sweep(points, workers=workers, scheduler=scheduler)
        walls[label].append(time.perf_counter() - began)

    measure("serial", 1)
    for _ in range(repeat):
        measure("parallel", cores)
    with loopback_cluster(cores) as address:
        for _ in range(repeat):
            measure("dask", cores, scheduler=address)
    for label, workers in (("serial", 1), ("parallel", cores), ("dask", cores)):
        wall = statistics.median(walls[label])
        figures[label] = {
            "workers": workers,
            "cases": count,
            "wall_s": wall,
            "cases_per_second": count / wall,
            "runs_cases_per_second": [count / w for w in walls[label]],
        }
        runs = ", ".join(f"{count / w:.1f}" for w in walls[label])
        print(f"  {label:<8} {workers} worker(s): {count / wall:.1f} cases/s (median of {runs})")
    figures["speedup"] = figures["parallel"]["cases_per_second"] / figures["serial"]["cases_per_second"]
    figures["dask_share_of_local"] = figures["dask"]["cases_per_second"] / figures["parallel"]["cases_per_second"]
    per_minute = 60 * figures["parallel"]["cases_per_second"]
    figures["targets"] = {
        "local_cases_per_minute": judged(f"cases per minute on {cores} local workers", per_minute, 10_000.0),
        "dask_share_of_local": judged("Dask cluster / local throughput", figures["dask_share_of_local"], 0.8),
    }
    return figures


WARM_UP_CYCLES = 20


def bench_soak(minutes: float) -> dict:
    """Reset/release cycles through both nodes (fast mode, recording) for ``minutes`` of wall time: cycles,
    failures, each node's RSS and CPU at the start, after a warm-up of WARM_UP_CYCLES (DDS writer histories and
    caches fill once) and at the end, RSS every minute, and how many distinct results the cycles gave (times,
    energies and peaks relative to each release: 1 when the rig is exactly repeatable)."""
    import tempfile
    import time

    import psutil

    from freefall_rig.rig import Rig, RigError

    work = Path(tempfile.mkdtemp(prefix="freefall-soak-"))
    print(f"freefall bench soak: {minutes:g} min of reset/release cycles, fast mode, recording into {work}")
    results: dict[tuple, int] = {}
    cycles = failures = 0
    errors: list[str] = []
    with Rig("fast", bag_dir=work / "bag") as rig:
        processes = {Path(node.argv[0]).name: psutil.Process(node.pid) for node in rig._nodes}

        def usage() -> dict[str, dict[str, float]]:
            return {
                name: {"rss_mib": proc.memory_info().rss / 2**20, "cpu_s": sum(proc.cpu_times()[:2])}
                for name, proc in processes.items()
            }

        began, start_usage = time.monotonic(), usage()
        warm_usage = start_usage
        samples: list[dict] = []
        while time.monotonic() - began < minutes * 60:
            if cycles == WARM_UP_CYCLES:
                warm_usage = usage()
            if time.monotonic() - began >= 60 * len(samples):
                samples.append({"minute": len(samples), **{n: u["rss_mib"] for n, u in usage().items()}})
            try:
                if cycles:
                    rig.reset()
                rig.release()
                report = rig.wait_report(count=cycles + 1, timeout=60)
                key = tuple(
                    (e.gear_id, e.extension_time, e.kinetic_energy_at_lock, e.peak_angular_velocity, e.peak_pressure)
                    for e in report.events
                )
                results[key] = results.get(key, 0) + 1
                failures += not report.passed
            except RigError as err:
                failures += 1
                errors.append(str(err))
                break  # the rig is not in a known state any more
            cycles += 1
        wall = time.monotonic() - began
        end_usage = usage()
    figures = {
        "minutes": wall / 60,
        "cycles": cycles,
        "failures": failures,
        "errors": errors,
        "distinct_results": len(results),
        "nodes": {
            name: {
                "rss_start_mib": start_usage[name]["rss_mib"],
                "rss_after_warm_up_mib": warm_usage[name]["rss_mib"],
                "rss_end_mib": end_usage[name]["rss_mib"],
                "rss_growth_mib": end_usage[name]["rss_mib"] - warm_usage[name]["rss_mib"],
                "cpu_percent": 100 * (end_usage[name]["cpu_s"] - start_usage[name]["cpu_s"]) / wall,
            }
            for name in processes
        },
        "rss_per_minute_mib": samples,
        "targets": {"failures": 0, "rss_growth_mib": "< 2 per node", "distinct_results": 1},
    }
    print(f"{cycles} cycles in {wall / 60:.1f} min, {failures} failure(s), {len(results)} distinct result(s)")
    for name, node in figures["nodes"].items():
        print(
            f"  {name:<14} RSS {node['rss_start_mib']:.1f} at start, {node['rss_after_warm_up_mib']:.1f} after "
            f"{WARM_UP_CYCLES} cycles, {node['rss_end_mib']:.1f} MiB at the end "
            f"({node['rss_growth_mib']:+.2f} since the warm-up), CPU {node['cpu_percent']:.0f}% of a core"
        )
    for error in errors:
        print(f"  error: {error}")
    return figures


# Each benchmark, called with the command line's options.
BENCHMARKS: dict[str, Callable[[argparse.Namespace], dict]] = {
    "model": lambda args: bench_model(args.repeat, args.min_seconds),
    "node": lambda args: bench_node(args.repeat),
    "monitor": lambda args: bench_monitor(args.repeat),
    "sweep": lambda args: bench_sweep(args.cases, args.repeat),
    "soak": lambda args: bench_soak(args.minutes),
}
