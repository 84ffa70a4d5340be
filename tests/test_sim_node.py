"""freefall_sim as a real node (subprocess, launch-free): timing modes, commands, faults, parameters, fuzz."""

import math
import os
import random
import statistics
import time

import pytest

from freefall_common import names
from freefall_common.gears import GEAR_IDS
from freefall_interfaces.msg import FaultCommand, FlightCondition, ReleaseCommand
from freefall_rig.client import RigClient, stamp_seconds
from freefall_rig.launching import node_executable
from freefall_sim.model import load_nominal, run_extension

SIM_NODE = node_executable(*names.EXECUTABLES["sim"])
TICK = 0.01  # s at the default 100 Hz
IN_TRANSIT, DOWNLOCKED, UPLOCKED = 1, 2, 0


@pytest.fixture
def start_sim(node_process, ros_domain):
    """Factory: start freefall_sim with ROS parameters, and a client connected to it."""
    clients = []

    def start(mode: str = "fast", wrapper: tuple[str, ...] = (), **params: object):
        """``wrapper``: a command the node runs under (it execs the node: same process)."""
        args = [f"mode:={mode}"] + [f"{k}:={v}" for k, v in params.items()]
        argv = [*wrapper, str(SIM_NODE), "--ros-args"] + [a for arg in args for a in ("-p", arg)]
        proc = node_process(argv, name="sim")
        client = RigClient(ros_domain, clock=True)  # a test of the sim's /clock reads it
        clients.append(client)
        if mode == "lockstep":
            client.wait_for(lambda: client.node.count_publishers(names.RIG_STATE) > 0, 20, "freefall_sim")
            client.wait_for(lambda: client._release.get_subscription_count() > 0, 20, "command subscription")
            client.step(1)
        client.wait_for_sim(timeout=20)
        return proc, client

    yield start
    for client in clients:
        client.close()


def soon(client: RigClient, delay: float) -> float:
    """A sim time ``delay`` s after the last state received (fast mode runs ahead while a test sets up)."""
    return stamp_seconds(client.latest().header.stamp) + delay


def gear(state, gear_id: str):
    return state.gears[GEAR_IDS.index(gear_id)]


def extension_times(states) -> dict[str, float]:
    """Release-to-lock time per gear from a state stream: first IN_TRANSIT stamp minus one tick is the
    release tick; first DOWNLOCKED stamp bounds the lock from above by one tick."""
    times = {}
    for gear_id in GEAR_IDS:
        moving = [s for s in states if gear(s, gear_id).phase == IN_TRANSIT]
        locked = [s for s in states if gear(s, gear_id).phase == DOWNLOCKED]
        if moving and locked:
            release = stamp_seconds(moving[0].header.stamp) - TICK
            times[gear_id] = stamp_seconds(locked[0].header.stamp) - release
    return times


def offline(**flight_changes: float) -> dict[str, float]:
    params = load_nominal()
    flight = params.nominal_flight().replaced(flight_changes)
    return {g: r.extension_time for g, r in run_extension(params, flight).gears.items()}


def all_locked(state) -> bool:
    return all(g.phase == DOWNLOCKED for g in state.gears)


def test_release_locks_every_gear_at_the_offline_times(start_sim):
    # lockstep, as the roll test: beside two CPU hogs a free-running fast sim (no monitor to pace it) outran the
    # starved client by more than its 2000 states, and the lost one was the nose gear's first locked state
    _, client = start_sim("lockstep")
    release_at = soon(client, 1.0)
    client.release(at=release_at)
    client.wait_delivered()
    client.step(1100)
    client.wait_for_state(all_locked, 60, "all gears down-locked")
    measured = extension_times(client.snapshot())
    for gear_id, expected in offline().items():
        # the lock happens inside the tick whose end-of-tick state first shows it
        assert 0.0 <= measured[gear_id] - expected <= TICK + 1e-9, gear_id
    release_stamp = stamp_seconds(next(s for s in client.snapshot() if s.gears[0].phase == IN_TRANSIT).header.stamp)
    assert release_stamp >= release_at + TICK - 1e-6  # never before its stamp


def test_stamped_commands_apply_exactly_at_their_sim_time(start_sim):
    _, client = start_sim("lockstep")
    now = stamp_seconds(client.latest().header.stamp)
    client.set_flight_condition(roll=0.05, at=now + 0.30)
    client.release(["nose_gear"], at=now + 0.50)
    client.wait_delivered()  # both in the sim's queues; nothing moves without a step
    client.step(100)
    client.wait_for(lambda: stamp_seconds(client.latest().header.stamp) >= now + 1.0 - 1e-9, 10, "100 ticks")
    states = client.snapshot()
    rolled = next(s for s in states if s.flight_condition.roll != 0.0)
    moving = next(s for s in states if s.gears[0].phase == IN_TRANSIT)
    assert stamp_seconds(rolled.header.stamp) == pytest.approx(now + 0.30 + TICK, abs=1e-6)
    assert stamp_seconds(moving.header.stamp) == pytest.approx(now + 0.50 + TICK, abs=1e-6)
    assert gear(moving, "left_main_gear").phase == UPLOCKED


def test_a_stamped_reset_applies_at_its_time_and_the_commands_after_it_still_do(start_sim):
    _, client = start_sim("lockstep")
    now = stamp_seconds(client.latest().header.stamp)
    resets = client.latest().reset_count
    client.fault("nose_gear", FaultCommand.UPLOCK_JAM, at=now + 0.05)
    client.release(at=now + 0.10)
    client.reset_command(at=now + 0.50)
    client.set_flight_condition(roll=0.05, at=now + 0.70)  # after the reset: still applies
    client.wait_delivered()
    client.step(100)
    client.wait_for(lambda: stamp_seconds(client.latest().header.stamp) >= now + 1.0 - 1e-9, 10, "100 ticks")
    states = client.snapshot()
    before = [s for s in states if s.reset_count == resets]
    reset = next(s for s in states if s.reset_count == resets + 1)
    assert stamp_seconds(reset.header.stamp) == pytest.approx(now + 0.50 + TICK, abs=1e-6)
    assert gear(before[-1], "left_main_gear").phase == IN_TRANSIT and before[-1].active_faults  # until then
    assert all(g.phase == UPLOCKED and g.release_time.sec == g.release_time.nanosec == 0 for g in reset.gears)
    assert not reset.active_faults
    rolled = next(s for s in states if s.flight_condition.roll != 0.0)
    assert stamp_seconds(rolled.header.stamp) == pytest.approx(now + 0.70 + TICK, abs=1e-6)


def test_fast_mode_runs_far_faster_than_real_time(start_sim):
    _, client = start_sim("fast")
    first = client.latest()
    client.release()
    last = client.wait_for_state(all_locked, 60, "all gears down-locked")
    simulated = stamp_seconds(last.header.stamp) - stamp_seconds(first.header.stamp)
    assert simulated > 8.0
    # the sim's own pace: the wall time between its publishing the two states (their DDS source timestamps), not
    # when this client got round to them (a client starved by the tests beside it once took 5 s to read a
    # 0.35 s extension)
    sent = [client.published(state) for state in (first, last)]
    assert sent[1] - sent[0] < 0.5 * simulated, sent


def test_a_fast_sim_nobody_reads_serves_its_services_from_the_start(node_process, in_process):
    """A lone fast sim, its ticks read by no one, answers a reset (applied at its next tick) once the service
    shows up. Its start once logged after the stepping began: the stepping thread, publishing to no reader,
    held the GIL while that one line's thousands of system calls each waited for it; the node took 30-37 s to
    finish starting, its executor (commands, services, Ctrl-C) idle behind it."""
    import rclpy
    from std_srvs.srv import Trigger

    from freefall_rig.launching import wait_for

    proc = node_process([str(SIM_NODE), "--ros-args", "-p", "mode:=fast"], name="sim")
    probe = in_process(lambda context: rclpy.create_node("probe", context=context)).node  # no tick topic read
    reset = probe.create_client(Trigger, names.service_of(names.SIM_NODE, names.RESET))
    assert reset.wait_for_service(timeout_sec=20), proc.log_text()
    answer = reset.call_async(Trigger.Request())
    assert wait_for(answer.done, 10), f"no answer to a reset in 10 s; the sim's log:\n{proc.log_text()}"
    assert answer.result().success


def test_realtime_mode_tracks_the_wall_clock(start_sim):
    rate = 100.0  # Hz
    _, client = start_sim("realtime", publish_rate=rate)
    client.release()
    moving = client.wait_for_state(lambda s: s.gears[0].phase == IN_TRANSIT, 10, "release")
    locked = client.wait_for_state(all_locked, 30, "all gears down-locked")
    # realtime stamps are the node's clock: the extension took its simulated time (known offline) on it
    simulated = max(offline().values())
    assert stamp_seconds(locked.header.stamp) - stamp_seconds(moving.header.stamp) == pytest.approx(simulated, rel=0.02)
    # and each state went out when its stamp says, by the DDS clock of its publication (not when a busy client took
    # it: once 0.76 s late, in a whole suite on two cores); a single tick may go out late on a busy machine (0.3 s
    # was seen with three realtime sims on two cores), the run as a whole may not
    with client._lock:
        kept = list(zip(client.states, client.states_published))
    first, last = (next(i for i, (s, _) in enumerate(kept) if s is state) for state in (moving, locked))
    delays = [published - stamp_seconds(s.header.stamp) for s, published in kept[first : last + 1]]
    # the extension's ticks, each once (the realtime writer keeps 10: a client behind by more may miss a few)
    assert 0.9 * simulated * rate <= len(delays) <= simulated * rate + 2, len(delays)
    assert 0.0 <= statistics.median(delays) < 1.0 / rate, statistics.median(delays)


def fifo_threads(pid: int) -> list[int]:
    """SCHED_FIFO priority of each thread of process ``pid`` that runs on that policy."""
    from pathlib import Path

    priorities = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        try:
            if os.sched_getscheduler(int(task.name)) == os.SCHED_FIFO:
                priorities.append(os.sched_getparam(int(task.name)).sched_priority)
        except ProcessLookupError:  # a thread that ended meanwhile
            continue
    return priorities


# Runs a command without the capability that lets root raise a thread's scheduling priority (util-linux).
WITHOUT_SYS_NICE = ("setpriv", "--bounding-set=-sys_nice", "--inh-caps=-sys_nice")


@pytest.mark.parametrize(
    ("asked", "wrapper"),
    [(None, ()), (0, ()), (7, ()), (None, WITHOUT_SYS_NICE)],
    ids=["default", "none", "7", "refused"],
)
def test_the_realtime_stepping_thread_runs_at_the_priority_asked_or_diagnostics_say_why_not(start_sim, asked, wrapper):
    """One thread, the stepping one, on SCHED_FIFO at realtime_priority (default 40), and /diagnostics saying
    so; where the system refuses it (no rtprio limit), normal scheduling and the refusal in the diagnostics."""
    params = {} if asked is None else {"realtime_priority": asked}
    proc, client = start_sim("realtime", wrapper, **params)
    client.wait_for(lambda: client.diagnostic_value("realtime_priority_in_force") is not None, 10, "diagnostics")
    in_force = client.diagnostic_value("realtime_priority_in_force")
    with client._lock:
        words = [kv.value for a in client.diagnostics for s in a.status for kv in s.values if kv.key == "scheduling"]
    expected = 40 if asked is None else asked
    if in_force:
        assert in_force == expected and words[-1] == f"SCHED_FIFO {expected}"
        assert fifo_threads(proc.pid) == [expected]
    else:  # asked for none, or refused by the system, which must then be said
        assert expected == 0 or ("refused" in words[-1] and "refused SCHED_FIFO" in proc.log_text()), words[-1]
        assert fifo_threads(proc.pid) == []
    if wrapper:
        assert not in_force


@pytest.mark.parametrize("value", ["40.5", "99", "-1"])
def test_a_bad_realtime_priority_is_refused_at_start_naming_it(node_process, value):
    proc = node_process([str(SIM_NODE), "--ros-args", "-p", f"realtime_priority:={value}"], name="sim")
    deadline = time.monotonic() + 20
    while proc.is_running() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.returncode == 2
    assert "realtime_priority" in proc.log_text() and "[0, 98]" in proc.log_text()


@pytest.mark.parametrize("mode", ["realtime", "fast"])
def test_heartbeat_and_diagnostics_keep_their_rates_while_ticking_and_held(start_sim, mode):
    """A stepping thread publishes them between its ticks and while held (the executor's timers only when no
    thread steps): 10 Hz and 1 Hz of wall time in each state, counted by when the sim published them (a busy
    client takes them late, a fast sim's thousands of states a second first) over the window as it was (a
    loaded machine wakes the test up to a second late from a 2 s sleep)."""
    from freefall_interfaces.msg import SimHeartbeat

    _, client = start_sim(mode)

    def over(seconds: float) -> tuple[list, int, float]:
        began = time.time()
        time.sleep(seconds)
        ended = time.time()
        client.wait_for(
            lambda: client.heartbeats_published[-1] >= ended and client.diagnostics_published[-1] >= ended,
            10,
            "a heartbeat and diagnostics published after the window",
        )
        with client._lock:
            beats = [b for b, t in zip(client.heartbeats, client.heartbeats_published) if began <= t < ended]
            arrays = sum(began <= t < ended for t in client.diagnostics_published)
        return beats, arrays, ended - began

    def rates_kept(beats: list, arrays: int, window: float) -> bool:
        return 6.0 <= len(beats) / window <= 14.0 and abs(arrays - window) <= 1.5  # 10 Hz and 1 Hz

    ticking, diagnostics, window = over(2.0)
    assert rates_kept(ticking, diagnostics, window), (len(ticking), diagnostics, window)
    assert all(b.activity == SimHeartbeat.TICKING for b in ticking)
    assert client.hold(True).success
    time.sleep(0.3)  # the heartbeats sent before the hold took effect
    held, diagnostics, window = over(2.0)
    assert rates_kept(held, diagnostics, window), (len(held), diagnostics, window)
    assert all(b.activity == SimHeartbeat.HELD for b in held)


def test_a_fast_sim_holds_at_the_time_its_hold_answered(start_sim):
    """No tick after the hold's answer, wherever it falls between the stepping thread's ticks (the thread hands
    the GIL to the services just before it ticks): a command stamped for the answered time and sent while held
    must find the sim there."""
    _, client = start_sim("fast")
    for _ in range(8):
        held = stamp_seconds(client.hold(True).sim_time)
        client.wait_for(
            lambda at=held: stamp_seconds(client.latest().header.stamp) >= at, 20, "the states up to the hold"
        )
        time.sleep(0.05)  # a tick after the answer would be on its way by now
        assert stamp_seconds(client.latest().header.stamp) == held
        assert client.sim_clock()[1] == held
        client.hold(False)
        time.sleep(0.02)


def test_a_fast_sim_holds_at_the_sim_time_asked_and_a_reset_while_held_takes_its_one_tick(start_sim):
    """Hold with ``until``: the sim ticks on up to that time and holds there (a scenario's reset is made there:
    a fast sim runs ahead of its monitor); a reset while held is applied in one tick, and the sim stays held."""
    _, client = start_sim("fast")
    now = stamp_seconds(client.hold(True).sim_time)
    until = now + 2.005  # between two ticks: held at the first at or after it
    assert client.hold(True, until=until).success
    client.hold(False)
    held = client.wait_for_latest(lambda s: stamp_seconds(s.header.stamp) >= until - 1e-6, 20, "the sim at until")
    held_at = stamp_seconds(held.header.stamp)
    assert held_at == pytest.approx(now + 2.01, abs=1e-6)
    time.sleep(0.3)  # a ticking fast sim would be seconds further
    assert stamp_seconds(client.latest().header.stamp) == held_at
    resets = held.reset_count
    assert client.reset().success
    reset = client.wait_for_latest(lambda s: s.reset_count == resets + 1, 10, "the reset's tick")
    assert stamp_seconds(reset.header.stamp) == pytest.approx(held_at + TICK, abs=1e-6)
    time.sleep(0.3)
    assert client.latest().header.stamp == reset.header.stamp  # still held
    client.hold(False)
    client.wait_for_latest(lambda s: stamp_seconds(s.header.stamp) > held_at + 1.0, 20, "ticking again")


def test_a_reset_on_seeing_the_state_of_the_hold_finds_the_sim_held(in_process, ros_domain):
    """The sim held only at the start of the tick after the one that reached ``until``: a reset asked for on
    seeing that tick's state, before the stepping thread got there (a busy machine), waited for a tick that the
    hold then never made ("no tick ran within 5 s"). Here the thread dawdles after each tick from ``until`` on."""
    from rclpy.parameter import Parameter

    from freefall_sim.sim_node import SimNode

    handle = in_process(lambda context: SimNode(context=context, parameter_overrides=[Parameter("mode", value="fast")]))
    node = handle.node
    client = RigClient(ros_domain)
    try:
        client.wait_for_sim(timeout=20)
        now = stamp_seconds(client.hold(True).sim_time)
        until = now + 0.5
        publish_due = node._publish_due

        def dawdling() -> None:  # between two ticks of the stepping thread
            if node.core.time >= until - 1e-9:
                time.sleep(0.5)
            publish_due()

        node._publish_due = dawdling
        assert client.hold(True, until=until).success
        client.hold(False)
        held = client.wait_for_latest(lambda s: stamp_seconds(s.header.stamp) >= until - 1e-6, 20, "the state at until")
        response = client.reset()
        assert response.success, response.message
        reset = client.wait_for_latest(lambda s: s.reset_count == held.reset_count + 1, 10, "the reset's tick")
        assert stamp_seconds(reset.header.stamp) == pytest.approx(stamp_seconds(held.header.stamp) + TICK, abs=1e-6)
    finally:
        client.close()


def test_a_held_fast_sim_ticks_again_as_soon_as_it_is_resumed_and_stops_at_once(in_process, ros_domain, monkeypatch):
    """A held sim looks at its hold every 10 ms, and a resume (or a stop) does not wait for the next look: here
    the looks are 60 s apart, and the sim still ticks again within the wait's 20 s."""
    from rclpy.parameter import Parameter

    from freefall_sim import sim_node
    from freefall_sim.sim_node import SimNode

    handle = in_process(lambda context: SimNode(context=context, parameter_overrides=[Parameter("mode", value="fast")]))
    stepping = handle.node._thread
    client = RigClient(ros_domain)
    try:
        client.wait_for_sim(timeout=20)
        monkeypatch.setattr(sim_node, "FAST_MODE_WAIT", 6.0)  # a look at the hold every 60 s
        held_at = stamp_seconds(client.hold(True).sim_time)
        client.wait_for_latest(lambda s: stamp_seconds(s.header.stamp) >= held_at - 1e-6, 20, "the state held at")
        time.sleep(0.2)  # the stepping thread is in its wait
        assert client.hold(False).success
        client.wait_for_latest(lambda s: stamp_seconds(s.header.stamp) > held_at + TICK / 2, 20, "a tick after resume")
        client.hold(True)
    finally:
        client.close()
    began = time.monotonic()
    handle.stop()  # the stepping thread, held again, is woken to stop
    assert time.monotonic() - began < 4.0  # (it is joined for 5 s at most)
    assert not stepping.is_alive()


@pytest.mark.parametrize("roll", [0.08, -0.08])
def test_roll_before_release_separates_the_main_gears_mirrored(start_sim, roll):
    # lockstep: the stream is what the test steps (12 s, every state kept); a fast sim with no monitor to pace it
    # ran 70 s of sim time past a client starved beside two CPU hogs, and the states it had no room for were lost
    _, client = start_sim("lockstep")
    client.set_flight_condition(roll=roll, at=soon(client, 0.5))
    client.release(at=soon(client, 1.0))
    client.wait_delivered()
    client.step(1200)
    client.wait_for_state(all_locked, 60, "all gears down-locked")
    times = extension_times(client.snapshot())
    expected = offline(roll=roll)
    upper, lower = ("left_main_gear", "right_main_gear") if roll > 0 else ("right_main_gear", "left_main_gear")
    assert times[upper] - times[lower] > 0.5  # right wing down: the left gear climbs its last degrees
    for gear_id in GEAR_IDS:
        assert 0.0 <= times[gear_id] - expected[gear_id] <= TICK + 1e-9
    assert client.latest().flight_condition.roll == pytest.approx(roll)


def test_uplock_jam_holds_only_that_gear_and_reset_clears_it(start_sim):
    _, client = start_sim("lockstep")
    client.fault("nose_gear", FaultCommand.UPLOCK_JAM, at=soon(client, 0.2))
    client.release(at=soon(client, 0.5))
    client.wait_delivered()
    client.step(1000)
    state = client.wait_for_state(lambda s: gear(s, "left_main_gear").phase == DOWNLOCKED, 20, "mains locked")
    assert gear(state, "nose_gear").phase == UPLOCKED and gear(state, "nose_gear").angle == 0.0
    assert gear(state, "nose_gear").uplock_sensor  # the jammed uplock is still made
    assert list(state.active_faults) == [FaultCommand.UPLOCK_JAM]
    mark = client.state_count()
    assert client.reset().success
    after = client.wait_for_state(
        lambda s: all(g.phase == UPLOCKED for g in s.gears) and not s.active_faults, 10, "reset state", after=mark
    )
    assert all(g.angle == 0.0 and g.uplock_sensor for g in after.gears)
    client.release()
    client.step(1000)
    client.wait_for_state(all_locked, 20, "second extension locked")


def test_downlock_sensor_failure_reports_false_while_locked(start_sim):
    _, client = start_sim("lockstep")
    client.fault("right_main_gear", FaultCommand.DOWNLOCK_SENSOR_FAIL, at=soon(client, 0.1))
    client.release(at=soon(client, 0.2))
    client.wait_delivered()
    client.step(1000)
    state = client.wait_for_state(all_locked, 20, "all gears down-locked")
    assert not gear(state, "right_main_gear").downlock_sensor
    assert gear(state, "left_main_gear").downlock_sensor and gear(state, "nose_gear").downlock_sensor
    times = extension_times(client.snapshot())
    assert times["right_main_gear"] == pytest.approx(times["left_main_gear"])  # the physics is untouched


def late_count(client: RigClient) -> int | None:
    """The sim's count of late commands in the newest diagnostics that carry it."""
    for array in reversed(list(client.diagnostics)):
        for status in array.status:
            for kv in status.values:
                if kv.key == "late":
                    return int(kv.value)
    return None


def test_a_command_stamped_in_the_past_is_applied_at_once_and_counted_late(start_sim):
    _, client = start_sim("lockstep")
    client.wait_for(lambda: late_count(client) == 0, 10, "diagnostics with late = 0")
    now = stamp_seconds(client.step(100).sim_time)
    client.set_flight_condition(roll=0.05)  # unstamped: now, not late
    client.release(["nose_gear"], at=now - 0.5)  # its time has passed
    client.wait_delivered()
    client.step(1)
    client.wait_for_state(
        lambda s: gear(s, "nose_gear").phase == IN_TRANSIT and s.flight_condition.roll != 0.0,
        10,
        "both commands applied at the next tick",
    )
    client.wait_for(lambda: late_count(client) == 1, 10, "late = 1 on /diagnostics")


def test_lockstep_advances_only_on_step(start_sim):
    _, client = start_sim("lockstep")
    before = client.latest()
    time.sleep(0.3)  # a window of wall time in which a ticking sim would publish ~30 states
    assert client.latest().header.stamp == before.header.stamp  # nothing moves without a step
    response = client.step(50)
    assert response.success
    assert stamp_seconds(response.sim_time) == pytest.approx(stamp_seconds(before.header.stamp) + 50 * TICK)
    client.release()
    client.step(1000)
    client.wait_for_state(all_locked, 10, "all gears down-locked")
    measured = extension_times(client.snapshot())
    for gear_id, expected in offline().items():  # the same physics as the other modes
        assert 0.0 <= measured[gear_id] - expected <= TICK + 1e-9


def test_a_lockstep_sim_waiting_for_the_monitor_refuses_its_first_step_until_the_monitor_subscribes(
    node_process, ros_domain
):
    # A state stepped out before the monitor matched the sim would be lost to it, and no other would come.
    node_process([str(SIM_NODE), "--ros-args", "-p", "mode:=lockstep", "-p", "wait_for_monitor:=true"], name="sim")
    client = RigClient(ros_domain)
    try:
        client.wait_for(lambda: client.node.count_publishers(names.RIG_STATE) > 0, 20, "freefall_sim")
        refused = client.step(1)
        assert not refused.success and "wait_for_monitor" in refused.message
        assert stamp_seconds(refused.sim_time) == 0.0 and client.latest() is None  # no tick taken
        monitor = node_executable(*names.EXECUTABLES["monitor"])
        node_process([str(monitor), "--ros-args", "-p", "record:=false"], name="monitor")
        client.wait_for(lambda: client.step(1).success, 20, "the first step, once the monitor subscribes")
        client.wait_for_sim(timeout=20)
        assert stamp_seconds(client.snapshot()[0].header.stamp) == pytest.approx(TICK)  # the first tick's state
    finally:
        client.close()


@pytest.mark.parametrize("mode", ["realtime", "fast"])
def test_a_sim_waiting_for_the_monitor_ticks_only_once_the_monitor_subscribes(node_process, ros_domain, mode):
    """Meanwhile its heartbeats say it waits and no state comes; then every tick's state comes from the first: at
    the sim's first diagnostics since, one state for each tick it had made (its model's time over the tick, bar a
    realtime sim's late ticks, caught up without publishing)."""
    from freefall_interfaces.msg import SimHeartbeat

    node_process([str(SIM_NODE), "--ros-args", "-p", f"mode:={mode}", "-p", "wait_for_monitor:=true"], name="sim")
    client = RigClient(ros_domain)
    try:
        client.wait_for(lambda: len(client.heartbeats) >= 3, 20, "three heartbeats (10 Hz)")
        assert client.heartbeats[-1].activity == SimHeartbeat.WAITING_FOR_MONITOR
        assert client.latest() is None  # no tick yet
        monitor = node_executable(*names.EXECUTABLES["monitor"])
        node_process([str(monitor), "--ros-args", "-p", "record:=false"], name="monitor")
        client.wait_for_sim(timeout=20)

        def ticking() -> dict[str, str] | None:
            for diagnostics in list(client.diagnostics):
                values = {kv.key: kv.value for status in diagnostics.status for kv in status.values}
                if float(values.get("sim_time", 0.0)) > 0.0:
                    return {**values, "stamp": str(stamp_seconds(diagnostics.header.stamp))}
            return None

        client.wait_for(lambda: ticking() is not None, 20, "the sim's diagnostics while it ticks")
        values = ticking()
        stamp = float(values["stamp"])
        before = [0]  # the states up to the diagnostics' stamp, counted as they are looked at (in the order taken):

        def counted_past(state: object) -> bool:  # each built once (a fast sim sends thousands a second)
            if stamp_seconds(state.header.stamp) > stamp:
                return True
            before[0] += 1
            return False

        client.wait_for_state(counted_past, 20, "a state after them")
        made = round(float(values["sim_time"]) / TICK) - int(values["overruns"])
        assert before[0] == made, values
    finally:
        client.close()


def test_bad_commands_are_rejected_by_name_and_change_nothing(start_sim):
    _, client = start_sim("lockstep")
    client.publish_raw(names.CMD_RELEASE, ReleaseCommand(gear_ids=["tail_gear"]))
    bad_flight = FlightCondition(true_airspeed=float("nan"), normal_load_factor=1.0)
    client.publish_raw(names.CMD_FLIGHT_CONDITION, bad_flight)
    client.publish_raw(names.CMD_FAULT, FaultCommand(gear_id="nose_gear", fault=2, magnitude=7.0))
    client.wait_for(
        lambda: sum("rejected" in s.message for d in client.diagnostics for s in d.status) >= 3,
        10,
        "three rejections on /diagnostics",
    )
    messages = [s.message for d in client.diagnostics for s in d.status if "rejected" in s.message]
    assert any("tail_gear" in m for m in messages)
    assert any("true_airspeed" in m for m in messages)
    assert any("magnitude 7" in m and "RESTRICTOR_CLOG" in m for m in messages)
    client.step(5)
    state = client.latest()
    assert all(g.phase == UPLOCKED for g in state.gears) and not state.active_faults
    assert state.flight_condition.true_airspeed == pytest.approx(90.0)
    client.release(["nose_gear"])
    client.step(2)
    client.release(["nose_gear"])  # already released: rejected, the run goes on
    client.wait_for(
        lambda: any("already released" in s.message for d in client.diagnostics for s in d.status),
        10,
        "double-release rejection",
    )


def test_parameters_change_when_physical_and_are_refused_otherwise(start_sim):
    _, client = start_sim("lockstep")
    result = client.set_parameters(names.SIM_NODE, **{"nose_gear.restrictor_retract_diameter": 2.8e-3})
    assert result[0].successful  # hardware change while every gear is up-locked
    client.release()
    client.step(3)
    result = client.set_parameters(names.SIM_NODE, **{"nose_gear.mass": 300.0})
    assert not result[0].successful and "up-locked" in result[0].reason
    result = client.set_parameters(names.SIM_NODE, **{"fluid.temperature": -90.0})
    assert not result[0].successful  # the descriptor's range, in rclpy's words
    assert "fluid.temperature" in result[0].reason and "-40" in result[0].reason and "70" in result[0].reason
    result = client.set_parameters(names.SIM_NODE, **{"fluid.temperature": 10.0})
    assert result[0].successful  # the reservoir temperature may drift during an extension
    stepped = client.step(2)
    # the step's answer can come before its states: judge the state of the last tick stepped
    after = client.wait_for_state(
        lambda s: stamp_seconds(s.header.stamp) >= stamp_seconds(stepped.sim_time), 10, "the stepped tick's state"
    )
    assert after.hydraulics.fluid_temperature == pytest.approx(10.0)


def test_bad_start_parameter_is_refused_naming_it(node_process):
    proc = node_process([str(SIM_NODE), "--ros-args", "-p", "fluid.temperature:=-99.0"], name="sim")
    deadline = time.monotonic() + 20
    while proc.is_running() and time.monotonic() < deadline:
        time.sleep(0.05)
    assert proc.returncode == 2
    assert "fluid.temperature" in proc.log_text() and "[-40, 70] degC" in proc.log_text()


def random_command(rng: random.Random):
    """A random, often malformed, command message and its topic."""

    def number() -> float:
        return rng.choice(
            [
                float("nan"),
                float("inf"),
                -float("inf"),
                1e300,
                -1e300,
                0.0,
                -1.0,
                rng.uniform(-1e3, 1e3),
                rng.uniform(0, 1),
            ]
        )

    def gear_id() -> str:
        return rng.choice(["", "nose_gear", "left_main_gear", "x", "NOSE_GEAR", "gear;drop", "a" * 32])

    kind = rng.randrange(3)
    if kind == 0:
        return names.CMD_RELEASE, ReleaseCommand(gear_ids=[gear_id() for _ in range(rng.randrange(5))])
    if kind == 1:
        return names.CMD_FLIGHT_CONDITION, FlightCondition(
            true_airspeed=number(),
            pressure_altitude=number(),
            roll=number(),
            pitch=number(),
            angle_of_attack=number(),
            normal_load_factor=number(),
        )
    return names.CMD_FAULT, FaultCommand(gear_id=gear_id(), fault=rng.randrange(256), magnitude=number())


def test_fuzzed_commands_neither_crash_nor_corrupt_the_node(start_sim):
    proc, client = start_sim("fast")
    rng = random.Random(20261214)
    for _ in range(3000):
        client.publish_raw(*random_command(rng))
    # One last, recognisable bad command per topic: once all three are rejected the fuzz has been digested.
    client.publish_raw(names.CMD_RELEASE, ReleaseCommand(gear_ids=["end-of-fuzz"]))
    client.publish_raw(names.CMD_FAULT, FaultCommand(gear_id="end-of-fuzz"))
    client.publish_raw(names.CMD_FLIGHT_CONDITION, FlightCondition(roll=12345.0, normal_load_factor=1.0))

    def digested() -> bool:  # each marker's own rejection (diagnostics repeat the last one every second)
        seen = " ".join(s.message for d in client.diagnostics for s in d.status)
        return all(f in seen for f in ("gear_ids[0]: 'end-of-fuzz'", "gear_id 'end-of-fuzz'", "roll = 12345"))

    client.wait_for(digested, 30, "the end-of-fuzz markers rejected")
    assert proc.is_running()
    state = client.latest()
    for g in state.gears:
        assert math.isfinite(g.angle) and 0.0 <= g.angle <= math.pi / 2 + 1e-9
        assert math.isfinite(g.kinetic_energy) and g.kinetic_energy >= 0.0
    flight = state.flight_condition
    assert all(
        math.isfinite(getattr(flight, f))
        for f in ("true_airspeed", "pressure_altitude", "roll", "pitch", "angle_of_attack", "normal_load_factor")
    )
    # after a reset the node still flies a nominal extension exactly
    assert client.reset().success
    client.set_flight_condition(
        true_airspeed=90.0,
        pressure_altitude=1524.0,
        roll=0.0,
        pitch=0.0698,
        angle_of_attack=0.0698,
        normal_load_factor=1.0,
    )
    # commands on different topics have no order: wait until the nominal condition is in force, every gear
    # up-locked (the stream after it is all post-reset); both conditions last, so the newest state tells
    client.wait_for_latest(
        lambda s: (
            s.flight_condition.normal_load_factor == 1.0
            and s.flight_condition.true_airspeed == 90.0
            and s.flight_condition.roll == 0.0
            and s.flight_condition.pitch == 0.0698
            and s.flight_condition.pressure_altitude == 1524.0
            and all(g.phase == UPLOCKED for g in s.gears)
        ),
        60,
        "the nominal flight condition, gears up",
    )
    client.release()
    # the sim's own solver-located locks (a client that falls behind a fast sim may lose states, so the
    # stream's tick stamps are not used here): bit for bit the offline extension
    locked = client.wait_for_latest(all_locked, 60, "all gears down-locked")
    for gear_id, expected in offline().items():
        assert gear(locked, gear_id).extension_time == expected


def test_a_solver_failure_stops_the_stepping_with_an_error_naming_it_and_a_reset_recovers(in_process, ros_domain):
    from diagnostic_msgs.msg import DiagnosticStatus
    from rclpy.parameter import Parameter

    from freefall_interfaces.msg import SimHeartbeat
    from freefall_sim.model import SolverError
    from freefall_sim.sim_node import SimNode

    handle = in_process(lambda context: SimNode(context=context, parameter_overrides=[Parameter("mode", value="fast")]))
    node = handle.node
    client = RigClient(ros_domain)
    try:
        client.wait_for_sim(timeout=20)

        def forced(tau_end: float) -> None:
            raise SolverError("Radau failed (forced by the test)")

        node.core.simulation._step = forced  # the next step of the integration fails
        client.release()

        def reported() -> bool:
            errors = [s for d in client.diagnostics for s in d.status if s.level == DiagnosticStatus.ERROR]
            beats = list(client.heartbeats)
            return (
                any("forced by the test" in s.message for s in errors)
                and bool(beats)
                and beats[-1].activity == SimHeartbeat.FAILED
            )

        client.wait_for(reported, 10, "an ERROR naming the failure and a FAILED heartbeat")
        failed_at = stamp_seconds(client.heartbeats[-1].header.stamp)  # the sim's time when it stopped
        time.sleep(0.5)  # a window in which a ticking fast sim would go on by seconds of sim time
        assert stamp_seconds(client.latest().header.stamp) <= failed_at + 1e-9, "the stepping stopped"
        assert handle.node.context.ok()  # the node itself stays up
        client.reset_command()  # no tick would apply it: refused, naming the service that restarts the stepping
        client.wait_for(
            lambda: any(
                "only the service freefall_sim/reset" in s.message for d in client.diagnostics for s in d.status
            ),
            10,
            "the reset command refused",
        )
        del node.core.simulation._step
        assert client.reset().success
        mark = client.state_count()
        client.release()
        locked = client.wait_for_state(all_locked, 60, "a whole extension after the reset", after=mark)
        assert gear(locked, "nose_gear").extension_time == offline()["nose_gear"]
    finally:
        client.close()
