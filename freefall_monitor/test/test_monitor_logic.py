"""The monitor's judgement on synthetic state streams (no ROS): restarts, resets, late joins, foreign streams."""

from types import SimpleNamespace

import pytest

from freefall_common.cockpit import GEAR_NOT_DOWN
from freefall_common.gears import GEAR_IDS, Phase
from freefall_common.outcomes import Activity, Outcome
from freefall_common.stamps import split
from freefall_monitor.monitor import Monitor, Watchdog

pytestmark = pytest.mark.unit
TICK = 0.01


def stamp(seconds: float) -> SimpleNamespace:
    sec, nanosec = split(seconds)
    return SimpleNamespace(sec=sec, nanosec=nanosec)


def gear(gear_id: str, phase: Phase, released: float | None, extension: float = 0.0) -> SimpleNamespace:
    down = phase is Phase.DOWNLOCKED
    return SimpleNamespace(
        gear_id=gear_id,
        phase=int(phase),
        angle=1.5708 if down else (0.0 if phase is Phase.UPLOCKED else 0.8),
        angular_velocity=0.0 if phase is not Phase.IN_TRANSIT else 0.3,
        kinetic_energy=0.0,
        uplock_sensor=phase is Phase.UPLOCKED,
        downlock_sensor=down,
        extension_time=extension if down else 0.0,
        kinetic_energy_at_lock=20.0 if down else 0.0,
        release_time=stamp(released) if released is not None else stamp(0.0),
        peak_angular_velocity=0.4 if released is not None else 0.0,
        peak_pressure=2e6 if released is not None else 0.0,
    )


def state(t: float, gears: list, session: str = "a" * 32, resets: int = 0) -> SimpleNamespace:
    actuators = [SimpleNamespace(extend_chamber_pressure=4e5, retract_chamber_pressure=4e5) for _ in gears]
    return SimpleNamespace(
        header=SimpleNamespace(stamp=stamp(t)),
        gears=gears,
        hydraulics=SimpleNamespace(actuators=actuators),
        session_id=session,
        reset_count=resets,
    )


def extension(release: float, lock_after: float, until: float, **ids: object) -> list:
    """States of an extension released at ``release`` whose gears lock ``lock_after`` s later, up to ``until``."""
    states, t = [], 1.0
    while t <= until + 1e-9:
        if t <= release:
            gears = [gear(g, Phase.UPLOCKED, None) for g in GEAR_IDS]
        elif t < release + lock_after:
            gears = [gear(g, Phase.IN_TRANSIT, release) for g in GEAR_IDS]
        else:
            gears = [gear(g, Phase.DOWNLOCKED, release, lock_after) for g in GEAR_IDS]
        states.append(state(t, gears, **ids))
        t = round(t + TICK, 9)
    return states


def run(monitor: Monitor, states: list) -> tuple[list, set[str]]:
    reports, messages = [], set()
    for s in states:
        judgement = monitor.update(s)
        if judgement.report is not None:
            reports.append(judgement.report)
        messages |= set(judgement.messages)
    return reports, messages


def test_a_whole_extension_is_judged_from_the_sims_own_fields():
    reports, messages = run(Monitor(), extension(1.5, 7.0, 10.0))
    assert [r.outcome for r in reports] == [Outcome.JUDGED]
    assert reports[0].passed and not messages
    assert all(v.extension_time == 7.0 for v in reports[0].verdicts)  # the sim's own time, not a difference


def test_a_sim_restarted_mid_extension_interrupts_it_and_the_next_one_is_judged():
    first = extension(1.5, 7.0, 4.0)  # killed 2.5 s into the extension
    second = extension(3.0, 7.0, 20.0, session="b" * 32)  # a new sim: its own time, gears up-locked at first
    reports, messages = run(Monitor(), first + second)
    assert [r.outcome for r in reports] == [Outcome.INTERRUPTED, Outcome.JUDGED]
    assert "restarted" in reports[0].summary and not reports[0].passed
    assert "its last state 2.500 s after the release" in reports[0].summary  # the old sim's clock
    assert set(reports[0].failed_gear_ids) == set(GEAR_IDS)  # not judged, so not passed either
    assert reports[1].passed
    assert GEAR_NOT_DOWN not in messages  # never for gears the new sim reports up-locked and not released


def test_a_reset_mid_extension_interrupts_it():
    monitor = Monitor()
    before = extension(1.5, 7.0, 3.0)
    after = [state(3.0 + k * TICK, [gear(g, Phase.UPLOCKED, None) for g in GEAR_IDS], resets=1) for k in range(1, 2000)]
    reports, messages = run(monitor, before + after)
    assert [r.outcome for r in reports] == [Outcome.INTERRUPTED]
    assert "reset" in reports[0].summary and GEAR_NOT_DOWN not in messages
    assert "the rig was reset at 3.010 s, 1.510 s after the release" in reports[0].summary  # its tick, and when


def test_a_monitor_that_joins_mid_extension_judges_it_and_says_so():
    reports, _ = run(Monitor(), extension(1.5, 7.0, 12.0)[300:])  # first state 3.5 s after the release
    assert [r.outcome for r in reports] == [Outcome.JUDGED]
    assert reports[0].passed and "joined" in reports[0].summary


def test_a_foreign_stream_joined_mid_extension_is_reported_not_judged():
    states = extension(1.5, 7.0, 12.0, session="")[300:]
    for s in states:
        for g in s.gears:
            g.release_time, g.extension_time = stamp(0.0), 0.0  # a source that does not say
    reports, _ = run(Monitor(), states)
    assert [r.outcome for r in reports] == [Outcome.NOT_JUDGED]
    assert not reports[0].passed and "joined after the release" in reports[0].summary


def test_a_release_the_sim_does_not_apply_never_shows_gear_not_down():
    monitor = Monitor()
    static = [state(1.0 + k * TICK, [gear(g, Phase.UPLOCKED, None) for g in GEAR_IDS]) for k in range(3000)]
    monitor.update(static[0])
    monitor.release_commanded(SimpleNamespace(header=SimpleNamespace(stamp=stamp(0.0))), [])  # refused by the sim
    reports, messages = run(monitor, static[1:])
    assert not reports and GEAR_NOT_DOWN not in messages


def test_a_jammed_uplock_shows_gear_not_down_and_times_out():
    monitor = Monitor()
    jammed = [state(1.0 + k * TICK, [gear(g, Phase.UPLOCKED, 1.0) for g in GEAR_IDS]) for k in range(1700)]
    reports, messages = run(monitor, jammed)
    assert GEAR_NOT_DOWN in messages
    assert reports and reports[0].outcome is Outcome.JUDGED and not reports[0].passed
    assert all("not down-locked" in v.detail for v in reports[0].verdicts)


def test_the_watchdog_tells_a_waiting_sim_from_a_dead_one():
    dog = Watchdog(stale_timeout=1.0)
    assert dog.problem(0.0) is None  # nothing seen yet: no sim, not a stale one
    dog.state_arrived(0.0)
    assert dog.problem(0.5) is None
    dog.heartbeat(1.5, Activity.WAITING_FOR_STEP, "")
    assert dog.problem(2.0) is None  # a lockstep sim waiting for a step is alive
    assert "no heartbeat" in dog.problem(3.0)  # and a silent one is not
    dog.heartbeat(3.1, Activity.TICKING, "")
    assert "no /freefall/state" in dog.problem(3.2)  # ticking but no state reaches the monitor
    dog.heartbeat(3.3, Activity.FAILED, "SolverError: boom")
    assert "SolverError: boom" in dog.problem(3.4)


def staggered(releases: dict[str, float], lock_after: float, until: float) -> list:
    """States of gears released at their own times (sim-stamped), each locking ``lock_after`` s later."""
    states, t = [], 1.0
    while t <= until + 1e-9:
        gears = []
        for g in GEAR_IDS:
            released = releases.get(g)
            if released is None or t <= released:
                gears.append(gear(g, Phase.UPLOCKED, None))
            elif t < released + lock_after:
                gears.append(gear(g, Phase.IN_TRANSIT, released))
            else:
                gears.append(gear(g, Phase.DOWNLOCKED, released, lock_after))
        states.append(state(t, gears))
        t = round(t + TICK, 9)
    return states


@pytest.mark.parametrize(("mains_at", "covered"), [(3.0, [set(GEAR_IDS)]), (12.0, [{"nose_gear"}, set(GEAR_IDS[1:])])])
def test_gears_released_after_a_report_make_an_extension_of_their_own(mains_at, covered):
    # the nose is released alone and locks at 8.5 s; the mains follow before (one extension) or after its report
    releases = {"nose_gear": 1.5, "left_main_gear": mains_at, "right_main_gear": mains_at}
    reports, _ = run(Monitor(), staggered(releases, 7.0, mains_at + 9.0))
    assert [{v.gear_id for v in r.verdicts} for r in reports] == covered
    assert all(r.outcome is Outcome.JUDGED and r.passed for r in reports)


def test_a_reset_interrupts_the_gears_released_after_a_report():
    releases = {"nose_gear": 1.5, "left_main_gear": 12.0, "right_main_gear": 12.0}
    before = staggered(releases, 7.0, 14.0)
    after = [state(14.0 + k * TICK, [gear(g, Phase.UPLOCKED, None) for g in GEAR_IDS], resets=1) for k in range(1, 50)]
    reports, _ = run(Monitor(), before + after)
    assert [r.outcome for r in reports] == [Outcome.JUDGED, Outcome.INTERRUPTED]
    assert set(reports[1].failed_gear_ids) == set(GEAR_IDS[1:]) and "reset" in reports[1].summary
