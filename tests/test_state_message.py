"""``/freefall/state`` as the sim encodes it (a template for each number of faults in force): rclpy decodes it
into the core's state at that tick, field for field, through faults that come and go and a reset; the rig's
client keeps the states as those bytes and builds each once, when it is first read."""

import pytest
from builtin_interfaces.msg import Time
from rclpy.serialization import deserialize_message

from freefall_common.faults import FAULTS
from freefall_common.flight import FIELD_NAMES
from freefall_common.gears import GEAR_IDS
from freefall_common.ros import time_msg
from freefall_interfaces.msg import RigState
from freefall_rig.client import KeptMessages
from freefall_sim.messages import FRAME, RigStates
from freefall_sim.model import Phase, load_nominal
from freefall_sim.rig_core import Reset, RigCore, SetFlightCondition, validate_fault

CODE = {fault.name: fault.code for fault in FAULTS}


def encoded(core: RigCore, session: str = "s") -> bytes:
    return RigStates(session).encode(core, core.outputs(), time_msg(core.time), {})


def test_the_encoded_state_is_the_core_at_that_tick_field_for_field():
    core, states = RigCore(load_nominal(), 0.01), RigStates("a-session")
    core.submit(validate_fault("nose_gear", CODE["RESTRICTOR_CLOG"], 0.5))
    core.submit(validate_fault("right_main_gear", CODE["UPLOCK_JAM"], 0.0))
    core.submit(SetFlightCondition(core.flight.replaced({"roll": 0.05, "true_airspeed": 80.0})))
    core.tick()
    core.submit(core.validate_release(("nose_gear", "left_main_gear")))
    released = {g: time_msg(core.time) for g in ("nose_gear", "left_main_gear")}
    # faults that come and go while the gears move: each set in force has a layout of its own
    changes = {
        150: validate_fault("left_main_gear", CODE["DOWNLOCK_SENSOR_FAIL"], 0.0),
        300: validate_fault("", CODE["RESERVOIR_PRESSURE_LOSS"], 0.2),
        450: validate_fault("left_main_gear", CODE["CLEAR_ALL"], 0.0),
    }
    seen_locked = seen_moving = False
    fault_sets, ticks = set(), 0
    while core.time < 20.0 and not seen_locked:
        if ticks in changes:
            core.submit(changes[ticks])
        core.tick()
        ticks += 1
        stamp = time_msg(core.time)
        state = deserialize_message(states.encode(core, core.outputs(), stamp, released), RigState)
        assert (state.header.stamp, state.header.frame_id) == (stamp, FRAME)
        assert (state.session_id, state.reset_count) == ("a-session", core.resets)
        assert list(state.active_faults) == core.active_faults()
        fault_sets.add(tuple(state.active_faults))
        assert state.flight_condition.header.stamp == stamp
        assert [getattr(state.flight_condition, f) for f in FIELD_NAMES] == [
            getattr(core.flight, f) for f in FIELD_NAMES
        ]
        system = core.simulation.system
        hydraulics = state.hydraulics
        assert (hydraulics.reservoir_pressure, hydraulics.fluid_temperature) == (
            system.reservoir_pressure,
            system.fluid.temperature,
        )
        assert (hydraulics.fluid_density, hydraulics.fluid_viscosity) == (
            system.fluid.density,
            system.fluid.dynamic_viscosity,
        )
        for gear_id, gear, actuator, out, history in zip(
            GEAR_IDS, state.gears, hydraulics.actuators, core.outputs(), core.simulation.histories
        ):
            assert (gear.gear_id, actuator.gear_id) == (gear_id, gear_id)
            assert gear.phase == out.phase
            for name in ("angle", "angular_velocity", "kinetic_energy", "actuator_stroke", "actuator_force"):
                assert getattr(gear, name) == getattr(out, name), name
            assert (gear.uplock_sensor, gear.downlock_sensor) == (out.uplock_sensor, out.downlock_sensor)
            assert (gear.peak_angular_velocity, gear.peak_pressure) == (
                history.peak_angular_velocity,
                history.peak_pressure,
            )
            assert gear.release_time == released.get(gear_id, Time())
            lock = history.lock
            assert (gear.extension_time, gear.kinetic_energy_at_lock) == (
                (lock.extension_time, lock.kinetic_energy_at_lock) if lock else (0.0, 0.0)
            )
            for name in ("extend_chamber_pressure", "retract_chamber_pressure", "extend_line_flow"):
                assert getattr(actuator, name) == getattr(out, name), name
            assert (actuator.retract_line_flow, actuator.cavitating) == (out.retract_line_flow, out.cavitating)
            seen_moving |= out.phase == Phase.IN_TRANSIT
            seen_locked |= lock is not None and lock.kinetic_energy_at_lock > 0.0
    assert seen_moving and seen_locked and len(fault_sets) == 4
    assert state.gears[GEAR_IDS.index("right_main_gear")].phase == Phase.UPLOCKED  # jammed and not released
    core.submit(Reset())
    core.tick()
    state = deserialize_message(states.encode(core, core.outputs(), time_msg(core.time), {}), RigState)
    assert (state.reset_count, list(state.active_faults)) == (1, [])
    assert [g.phase for g in state.gears] == [Phase.UPLOCKED] * 3 and state.gears[0].release_time == Time()


@pytest.mark.parametrize("session", ["", "x" * 64])
def test_strings_of_any_length_keep_the_encoding_aligned(session):
    """The CDR layout shifts with the strings' lengths (alignment of what follows them)."""
    core = RigCore(load_nominal(), 0.01)
    core.tick()
    state = deserialize_message(encoded(core, session), RigState)
    assert state.session_id == session
    assert [g.angle for g in state.gears] == [o.angle for o in core.outputs()]
    assert state.hydraulics.fluid_density == core.simulation.system.fluid.density


def test_the_client_builds_a_kept_state_once_and_only_when_it_is_read(monkeypatch):
    import rclpy.serialization

    core, states = RigCore(load_nominal(), 0.01), []
    for _ in range(4):
        core.tick()
        states.append(encoded(core))
    built = []

    def counting(data, msg_type):
        built.append(data)
        return deserialize_message(data, msg_type)

    monkeypatch.setattr(rclpy.serialization, "deserialize_message", counting)
    kept = KeptMessages(RigState)
    kept.extend(states[:3])
    kept.extend(states[3:])
    assert len(kept) == 4 and built == []  # kept, counted, not built
    last = kept[-1]
    assert built == [states[3]]
    assert (last.header.stamp.sec, last.header.stamp.nanosec) == (0, 40_000_000)  # the 4th tick's state
    assert kept[3] is last and built == [states[3]]  # the same object, not built again
    assert [s.header.stamp.nanosec for s in kept[1:3]] == [20_000_000, 30_000_000]
    assert [s.header.stamp.nanosec for s in kept] == [10_000_000, 20_000_000, 30_000_000, 40_000_000]
    assert len(built) == 4  # each built once, whatever read it
    with pytest.raises(IndexError, match="message 4: 4 kept"):
        kept[4]
