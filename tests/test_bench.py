"""The benchmark scripts run and print their figures (what the speed targets are measured with; no timing is
asserted here)."""

import json
import os
import shutil
import subprocess
import sys

import pytest


def bench(*argv: str) -> dict:
    result = subprocess.run(
        [sys.executable, "-m", "freefall_cli", "bench", "--repeat", "1", "--cases", "40", "--json", *argv],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout)


def test_bench_model_measures_every_solver_on_the_same_extension():
    figures = bench("model", "--min-seconds", "0")
    for case in ("nominal (20 C)", "cold fluid (-40 C)"):
        solvers = figures["cases"][case]
        assert set(solvers) == {"Radau", "scipy-Radau", "RK45"}
        times = {s["nose_extension_time"] for s in solvers.values()}
        assert max(times) - min(times) < 0.01  # the same physics whichever solver
        assert all(s["solver_steps"] > 0 and s["real_time_ratio"] > 0 for s in solvers.values())


def test_bench_sweep_compares_serial_local_and_a_dask_cluster_on_the_same_cases():
    figures = bench("sweep", "--repeat", "3")
    assert {figures[way]["cases"] for way in ("serial", "parallel", "dask")} == {40}
    assert all(figures[way]["cases_per_second"] > 0 for way in ("serial", "parallel", "dask"))
    # local and Dask measured --repeat times each, their medians compared; serial once, as the reference
    assert [len(figures[way]["runs_cases_per_second"]) for way in ("serial", "parallel", "dask")] == [1, 3, 3]
    for way in ("parallel", "dask"):
        assert figures[way]["cases_per_second"] == sorted(figures[way]["runs_cases_per_second"])[1]
    share = figures["targets"]["dask_share_of_local"]
    assert share["value"] == figures["dask"]["cases_per_second"] / figures["parallel"]["cases_per_second"]
    assert share["met"] == (share["value"] >= 0.8)


def test_the_transport_floor_sends_the_sims_tick_messages_and_its_readers_acknowledge_them_all():
    from rclpy.serialization import deserialize_message

    from freefall_cli.bench import _transport_floor
    from freefall_cli.transport_floor import TICK_PERIOD, TICK_TOPICS, tick_payloads
    from freefall_common import names
    from freefall_sim.messages import MARKER_RATE

    payloads, marker_every = tick_payloads()
    assert set(payloads) == set(TICK_TOPICS)
    decoded = {topic: deserialize_message(data, TICK_TOPICS[topic]) for topic, data in payloads.items()}
    # one tick's real messages, each decoded as its topic's type: all at the tick's stamp
    stamps = {
        (stamp.sec, stamp.nanosec)
        for stamp in (
            decoded[names.CLOCK].clock,
            decoded[names.RIG_STATE].header.stamp,
            decoded[names.JOINT_STATES].header.stamp,
            *(marker.header.stamp for marker in decoded[names.MARKERS].markers),
        )
    }
    assert len(stamps) == 1 and stamps.pop() > (0, 0)
    # the markers at the sim's cadence: the first tick at or after 1 / MARKER_RATE
    assert (marker_every - 1) * TICK_PERIOD < 1.0 / MARKER_RATE <= marker_every * TICK_PERIOD
    floor = _transport_floor(readers=1, repeat=1, ticks=500)  # a short burst: the suite runs realtime rigs beside
    assert floor["all_acked"]  # every message of every tick reached the reader before the clock stopped
    assert floor["ticks_per_s"] > 0.0


def test_a_benchmarks_node_logs_are_removed_after_it_and_kept_when_it_fails(capsys):
    from freefall_cli.bench import node_logs

    with node_logs() as done:
        (done / "sim.log").write_text("ticking")
    assert not done.exists()
    with pytest.raises(TimeoutError), node_logs() as failed:
        (failed / "sim.log").write_text("no state within 30 s")
        raise TimeoutError("no RigState")
    try:
        assert (failed / "sim.log").read_text() == "no state within 30 s"
        assert str(failed) in capsys.readouterr().err  # named, to be read
    finally:
        shutil.rmtree(failed, ignore_errors=True)


def offline_nominal_extension() -> float:
    """s from the release to the last gear's solver-located lock, the model alone (no ROS)."""
    from freefall_sim.model import load_nominal
    from freefall_sim.model.extension import run_extension

    params = load_nominal()
    return max(g.extension_time for g in run_extension(params, params.nominal_flight()).gears.values())


def test_bench_nodes_lone_fast_sim_times_the_models_extension(node_process, ros_domain):
    """Held, released at the held time and resumed, the lone fast sim simulates the offline model's nominal
    extension (from the held time to the last solver-located lock), and its wall time ends no later than the
    client had the state showing that lock."""
    from freefall_cli.bench import _lone_fast_extension
    from freefall_common import names
    from freefall_rig.client import RigClient
    from freefall_rig.launching import node_executable

    node_process([node_executable(*names.EXECUTABLES["sim"]), "--ros-args", "-p", "mode:=fast"], name="sim")
    client = RigClient(ros_domain, name="bench_client")
    try:
        client.wait_for_sim(20)
        run = _lone_fast_extension(client)
    finally:
        client.close()
    assert (
        abs(run["simulated_s"] - offline_nominal_extension()) <= 1e-9
    )  # (release + extension time) - held: rounding only
    assert 0 < run["wall_s"] <= run["client_wall_s"]


def test_bench_nodes_lockstep_calls_step_the_sim_a_tick_each(node_process, ros_domain):
    """Each timed step call of the lockstep figure is one tick of the sim (its states say so), and its baseline
    calls a service of the same node."""
    from freefall_cli.bench import _lockstep_calls
    from freefall_common import names
    from freefall_rig.client import RigClient, stamp_seconds
    from freefall_rig.launching import node_executable

    node_process([node_executable(*names.EXECUTABLES["sim"]), "--ros-args", "-p", "mode:=lockstep"], name="sim")
    client = RigClient(ros_domain, name="bench_client")
    try:
        run = _lockstep_calls(client, 20)
        client.wait_for(lambda: client.state_count() == 21, 10, "a state for every step")  # with the first
        stamps = [round(stamp_seconds(state.header.stamp) / 0.01) for state in client.states]
    finally:
        client.close()
    assert stamps == list(range(1, 22))
    assert run["calls"] == 20 and run["step_ms"] > 0 and run["get_parameters_ms"] > 0


def test_bench_monitors_fast_run_times_the_models_extension_and_counts_its_costs():
    """The fast run with the monitor recording: the simulated time is the offline model's nominal extension,
    the bag holds every tick, the extension's wall time per tick is split as a scheduler can split it, and the
    costs per tick of the rig running on name each of its processes (their pids from the rig) and the sim's DDS
    event thread."""
    import psutil

    from freefall_cli.bench import _fast_recording

    run = _fast_recording()
    offline = offline_nominal_extension()
    assert abs(run["simulated_s"] - offline) <= 1e-9
    assert run["recorded_states"] == run["ticks"] > offline / 0.01
    assert set(run["cpu_us_per_tick"]) == {"sim", "monitor", "client"}
    assert all(cost > 0 for cost in run["cpu_us_per_tick"].values())
    # each node's own threads are named at the OS level (its main thread bears the process's name)
    assert {"sim-stepper", "sim-spin", "dds"} <= set(run["thread_cpu_us_per_tick"]["sim"])
    assert {"intake", "monitor-spin", "dds"} <= set(run["thread_cpu_us_per_tick"]["monitor"])
    stepping = run["thread_cpu_us_per_tick"]["sim"]["sim-stepper"]
    assert stepping == max(run["thread_cpu_us_per_tick"]["sim"].values()) <= run["cpu_us_per_tick"]["sim"] * 1.05
    assert run["sim_event_thread_wakes_per_tick"] > 0  # its writers' timers run there: the thread was found
    # the extension's wall time per tick, and where it went: one thread is on a CPU or waiting for one at most
    # all the wall time, and within its process; the three processes at most on every core all the time (5 %
    # more: the counts are read just after the wall time is, and a busy machine can delay the reads)
    spent = run["extension_us_per_tick"]
    assert spent["wall"] == pytest.approx(1e4 / run["sim_seconds_per_wall_second"])  # us per 10 ms tick
    assert spent["stepper_on_cpu"] > 0 and spent["stepper_waiting_for_cpu"] >= 0
    assert spent["stepper_on_cpu"] + spent["stepper_waiting_for_cpu"] <= spent["wall"] * 1.05
    assert spent["stepper_on_cpu"] <= spent["cpu"]["sim"]
    assert all(cost > 0 for cost in spent["cpu"].values())
    assert sum(spent["cpu"].values()) <= spent["wall"] * os.cpu_count() * 1.05
    assert run["steady_sim_seconds_per_wall_second"] > 0
    assert run["rig_start_s"] > 0 and run["rig_stop_s"] > 0
    assert isinstance(run["udp_receive_buffer_drops"], int) and run["udp_receive_buffer_drops"] >= 0  # a count
    assert not [p for p in psutil.Process().children(recursive=True) if "_node" in " ".join(p.cmdline())]


def test_bench_monitors_fast_pace_beside_a_reader_it_stops(monkeypatch):
    """The pace of a fast rig beside a bare reader, while it takes and once stopped: both measured on a rig that
    runs on, and the stopped reader is gone afterwards (continued, then stopped as every node process is)."""
    import psutil

    from freefall_cli import bench as bench_module

    monkeypatch.setattr(bench_module, "COST_WINDOW", 0.5)
    monkeypatch.setattr(bench_module, "STOPPED_READER_WAIT", 0.5)
    figures = bench_module._fast_beside_stopped_reader()
    assert figures["taking_sim_seconds_per_wall_second"] > 0 and figures["stopped_sim_seconds_per_wall_second"] > 0
    assert (
        figures["ratio"]
        == figures["stopped_sim_seconds_per_wall_second"] / figures["taking_sim_seconds_per_wall_second"]
    )
    assert not [p for p in psutil.Process().children(recursive=True) if "transport_floor" in " ".join(p.cmdline())]
