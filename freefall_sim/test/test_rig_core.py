"""The sim node's logic without ROS: every fault acts as its failure would and on nothing else."""

import functools

import pytest

from freefall_common.faults import FAULTS
from freefall_common.gears import GEAR_IDS
from freefall_sim.model import Phase, load_nominal, run_extension
from freefall_sim.rig_core import CommandRejected, Reset, RigCore, SetFlightCondition, validate_fault

pytestmark = pytest.mark.unit

CODE = {fault.name: fault.code for fault in FAULTS}  # FaultCommand constants by name

NOSE, LEFT, RIGHT = GEAR_IDS
TICK = 0.01


@functools.cache
def run(faults: tuple = (), max_time: float = 30.0):
    """Faults (gear_id, code, magnitude) one tick before a release of every gear; returns lock times (s after
    release, None if not locked), the outputs at the end and the core."""
    core = RigCore(load_nominal(), TICK)
    for gear_id, code, magnitude in faults:
        core.submit(validate_fault(gear_id, code, magnitude))
    core.tick()
    core.submit(core.validate_release(()))
    release_time = core.time
    locks = {}
    sensor_history = []
    while core.time < release_time + max_time and len(locks) < 3:
        for lock in core.tick().locks:
            locks[lock.gear_id] = lock.lock_time - release_time
        sensor_history.append([(o.uplock_sensor, o.downlock_sensor, o.phase) for o in core.outputs()])
        if (
            all(g.faults.uplock_jammed or g.phase is Phase.DOWNLOCKED for g in core.simulation.system.gears)
            and core.time > release_time + 10
        ):
            break
    return {g: locks.get(g) for g in GEAR_IDS}, core.outputs(), core, sensor_history


def unchanged(times, gear_ids, rel=0.005):
    baseline = run()[0]
    for gear_id in gear_ids:
        assert times[gear_id] == pytest.approx(baseline[gear_id], rel=rel), gear_id


def test_restrictor_clog_slows_that_gear_only():
    times, _, core, _ = run(((NOSE, CODE["RESTRICTOR_CLOG"], 0.3),))
    assert times[NOSE] > run()[0][NOSE] + 0.5
    unchanged(times, (LEFT, RIGHT))
    assert core.active_faults() == [CODE["RESTRICTOR_CLOG"]]


def test_actuator_leak_bypasses_the_damper_of_that_gear_only():
    times, _, _, _ = run(((LEFT, CODE["ACTUATOR_LEAK"], 1e5),))
    assert times[LEFT] < run()[0][LEFT] - 0.3  # fluid leaks past the piston instead of the restrictor
    unchanged(times, (NOSE, RIGHT))


def test_friction_increase_slows_that_gear_only():
    times, _, _, _ = run(((RIGHT, CODE["FRICTION_INCREASE"], 5.0),))
    assert times[RIGHT] > run()[0][RIGHT] + 0.3
    unchanged(times, (NOSE, LEFT))


def test_uplock_jam_keeps_the_gear_stowed_and_the_others_fall():
    times, outputs, _, _ = run(((NOSE, CODE["UPLOCK_JAM"], 0.0),))
    assert times[NOSE] is None
    nose = outputs[GEAR_IDS.index(NOSE)]
    assert nose.phase is Phase.UPLOCKED and nose.angle == 0.0 and nose.uplock_sensor
    unchanged(times, (LEFT, RIGHT))


def test_downlock_sensor_failure_changes_the_sensor_not_the_physics():
    times, outputs, _, history = run(((LEFT, CODE["DOWNLOCK_SENSOR_FAIL"], 0.0),))
    assert times == run()[0]  # identical physics, to the last bit
    left, right = outputs[GEAR_IDS.index(LEFT)], outputs[GEAR_IDS.index(RIGHT)]
    assert left.phase is Phase.DOWNLOCKED and not left.downlock_sensor
    assert right.downlock_sensor
    assert not any(step[GEAR_IDS.index(LEFT)][1] for step in history)


def test_uplock_sensor_failure_reports_false_while_stowed():
    core = RigCore(load_nominal(), TICK)
    core.submit(validate_fault(RIGHT, CODE["UPLOCK_SENSOR_FAIL"], 0.0))
    core.tick()
    outputs = core.outputs()
    assert outputs[GEAR_IDS.index(RIGHT)].phase is Phase.UPLOCKED
    assert not outputs[GEAR_IDS.index(RIGHT)].uplock_sensor
    assert outputs[GEAR_IDS.index(LEFT)].uplock_sensor
    times, _, _, _ = run(((RIGHT, CODE["UPLOCK_SENSOR_FAIL"], 0.0),))
    assert times == run()[0]


def test_reservoir_pressure_loss_drops_the_boundary_pressure_and_starves_the_refill():
    times, _, core, _ = run((("", CODE["RESERVOIR_PRESSURE_LOSS"], 1.0),))
    system = core.simulation.system
    assert system.reservoir_pressure == pytest.approx(system.ambient_pressure)
    assert times != run()[0]
    assert core.active_faults() == [CODE["RESERVOIR_PRESSURE_LOSS"]]


def test_clear_all_and_reset_remove_faults():
    core = RigCore(load_nominal(), TICK)
    for fault in (
        (NOSE, CODE["UPLOCK_JAM"], 0.0),
        (LEFT, CODE["RESTRICTOR_CLOG"], 0.5),
        ("", CODE["RESERVOIR_PRESSURE_LOSS"], 0.5),
    ):
        core.submit(validate_fault(*fault))
    core.tick()
    assert core.active_faults() == [CODE["UPLOCK_JAM"], CODE["RESTRICTOR_CLOG"], CODE["RESERVOIR_PRESSURE_LOSS"]]
    core.submit(validate_fault(NOSE, CODE["CLEAR_ALL"], 0.0))
    core.tick()
    assert core.active_faults() == [CODE["RESTRICTOR_CLOG"], CODE["RESERVOIR_PRESSURE_LOSS"]]
    core.submit(Reset())
    core.tick()
    assert core.active_faults() == []
    assert core.simulation.system.reservoir_pressure == pytest.approx(load_nominal().number("reservoir.pressure"))


@pytest.mark.parametrize(
    ("gear_id", "code", "magnitude", "words"),
    [
        ("nose_gear", 9, 0.0, "fault 9"),
        ("tail", CODE["UPLOCK_JAM"], 0.0, "gear_id 'tail'"),
        ("nose_gear", CODE["RESTRICTOR_CLOG"], 0.0, "(0, 1]"),
        ("nose_gear", CODE["ACTUATOR_LEAK"], 0.5, "[1, 1e+06]"),
        ("nose_gear", CODE["FRICTION_INCREASE"], float("nan"), "magnitude nan"),
        ("nose_gear", CODE["RESERVOIR_PRESSURE_LOSS"], 0.5, "gear_id must be empty"),
        ("", CODE["RESERVOIR_PRESSURE_LOSS"], 1.5, "[0, 1]"),
    ],
)
def test_bad_faults_are_rejected_by_field(gear_id, code, magnitude, words):
    with pytest.raises(CommandRejected, match=None) as err:
        validate_fault(gear_id, code, magnitude)
    assert words in str(err.value)


def test_releases_are_validated_against_queued_commands():
    core = RigCore(load_nominal(), TICK)
    core.submit(core.validate_release(["nose_gear"]))
    with pytest.raises(CommandRejected, match="already released"):
        core.validate_release(["nose_gear"])  # queued, not yet applied: still a double release
    with pytest.raises(CommandRejected, match=r"gear_ids\[1\]"):
        core.validate_release(["left_main_gear", "nose"])
    with pytest.raises(CommandRejected, match="twice"):
        core.validate_release(["left_main_gear", "left_main_gear"])
    core.submit(Reset())
    core.validate_release(["nose_gear"])  # a queued reset makes it releasable again


def extension_through_the_core(release_tick: int, flight_change_tick: int | None = None) -> list:
    """Every tick's outputs of a core that releases all gears at ``release_tick`` (and rolls 0.05 rad at
    ``flight_change_tick``), up to all three locks, and the lock events."""
    core = RigCore(load_nominal(), TICK)
    outputs, locks = [], []
    for tick in range(1, release_tick + 3000):
        if tick == release_tick:
            core.submit(core.validate_release(()))
        if tick == flight_change_tick:
            core.submit(SetFlightCondition(core.flight.replaced({"roll": 0.05})))
        locks += core.tick().locks
        outputs.append(core.outputs())
        if len(locks) == 3:
            return [outputs, locks]
    raise AssertionError("not all gears locked")


@pytest.mark.parametrize("release_tick", [1, 2, 37, 2500])
def test_a_release_at_any_tick_gives_the_offline_extension_bit_for_bit(release_tick):
    offline = run_extension(load_nominal(), load_nominal().nominal_flight()).gears
    _, locks = extension_through_the_core(release_tick)
    for lock in locks:
        assert lock.extension_time == offline[lock.gear_id].extension_time
        assert lock.kinetic_energy_at_lock == offline[lock.gear_id].kinetic_energy_at_lock


def test_the_same_commands_at_the_same_ticks_give_bit_identical_outputs():
    assert extension_through_the_core(40, 300) == extension_through_the_core(40, 300)
    assert extension_through_the_core(40, 300) != extension_through_the_core(40, 301)  # the comparison can fail
