"""The tick messages the sim publishes as bytes (``freefall_sim.cdr``): each decodes as the message rclpy
would have sent, and a template refuses a message it cannot encode."""

import math

import pytest
from builtin_interfaces.msg import Time
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from freefall_common.gears import GEAR_IDS
from freefall_sim.cdr import CdrTemplate
from freefall_sim.messages import FRAME, JointStates, SimClock
from freefall_sim.model import load_nominal
from freefall_sim.rig_core import RigCore

STAMPS = [Time(sec=0, nanosec=0), Time(sec=7, nanosec=999_999_999), Time(sec=2**31 - 1, nanosec=1)]


def wire(msg: object) -> object:
    """``msg`` as a reader gets it through rclpy (float32 fields rounded)."""
    return deserialize_message(serialize_message(msg), type(msg))


@pytest.mark.parametrize("stamp", STAMPS)
def test_joint_states_encoded_are_the_message_and_follow_the_state(stamp):
    core = RigCore(load_nominal(), 0.01)
    outputs = [
        out._replace(angle=0.3 * i, angular_velocity=-1.5 + i, actuator_torque=1e4 * (i - 1))
        for i, out in enumerate(core.outputs())
    ]
    joints = JointStates()
    published = deserialize_message(joints.encode(stamp, outputs), JointState)
    assert published == wire(joints.message(stamp, outputs))
    assert published.header.stamp == stamp and published.header.frame_id == FRAME
    assert list(published.name) == list(GEAR_IDS)
    assert list(published.position) == [o.angle for o in outputs]
    assert list(published.velocity) == [o.angular_velocity for o in outputs]
    assert list(published.effort) == [o.actuator_torque for o in outputs]


@pytest.mark.parametrize("stamp", STAMPS)
def test_the_clock_encoded_carries_the_stamp(stamp):
    assert deserialize_message(SimClock().encode(stamp), Clock).clock == stamp


def test_a_template_refuses_a_message_whose_layout_follows_its_values():
    header = Header()

    def fill_frame(values):  # the string's length changes with the value: no fixed layout
        header.stamp.sec = int(values[0])
        header.frame_id = "x" * (int(values[0]) % 7 + 1)

    with pytest.raises(ValueError, match="layout"):
        CdrTemplate(header, "i", fill_frame)


def test_a_template_refuses_a_slot_its_fill_does_not_write():
    header = Header()

    def fill_sec_only(values):
        header.stamp.sec = int(values[0])

    with pytest.raises(ValueError, match="slot 1"):
        CdrTemplate(header, "iI", fill_sec_only)
    with pytest.raises(ValueError, match="allowed"):
        CdrTemplate(header, "q", fill_sec_only)


@pytest.mark.parametrize("phase, up, down", [(0, False, False), (1, True, False), (2, False, True), (255, True, True)])
def test_a_template_writes_one_byte_fields_between_wide_ones(phase, up, down):
    from freefall_interfaces.msg import GearState

    gear = GearState(gear_id="nose_gear")

    def fill(values):
        gear.phase, gear.angle = int(values[0]), values[1]
        gear.uplock_sensor, gear.downlock_sensor = bool(values[2]), bool(values[3])
        gear.release_time.sec = int(values[4])

    template = CdrTemplate(gear, "Bd??i", fill)
    decoded = deserialize_message(template.encode((phase, -0.25, up, down, 42)), GearState)
    assert (decoded.phase, decoded.angle, decoded.uplock_sensor, decoded.downlock_sensor) == (phase, -0.25, up, down)
    assert (decoded.gear_id, decoded.release_time.sec, decoded.kinetic_energy) == ("nose_gear", 42, 0.0)
    with pytest.raises(ValueError, match="4 values for a template of 5 slots"):
        template.encode((phase, -0.25, up, down))

    def fill_no_phase(values):
        gear.angle = values[1]

    with pytest.raises(ValueError, match="slot 0"):
        CdrTemplate(gear, "Bd", fill_no_phase)


@pytest.mark.parametrize("dirty", range(1, 6))
def test_a_padding_byte_that_turns_on_once_is_not_a_slot(monkeypatch, dirty):
    """rclpy leaves CDR's alignment padding as its buffer held it: here the padding byte after a GearState's
    phase reads 1 in one serialization (the ``dirty``-th) of those a template is built from. It is not taken
    for a one-byte slot: a fill that never writes the phase is refused, and the phase slot is found where the
    phase is. (Before the slots were switched twice, the second serialization's chance byte was taken: a
    fresh clone's CI run failed on the refusal once.)"""
    import freefall_sim.cdr as cdr
    from freefall_interfaces.msg import GearState

    gear = GearState(gear_id="nose_gear")
    phase_at = serialize_message(gear).index(b"nose_gear") + len(b"nose_gear") + 1  # after the terminator
    calls = []

    def once_dirty(msg):
        data = bytearray(serialize_message(msg))
        calls.append(len(calls))
        data[phase_at + 1] = 1 if len(calls) == dirty else 0  # padding: up to the 8-aligned angle
        return bytes(data)

    monkeypatch.setattr(cdr, "serialize_message", once_dirty)

    def fill_no_phase(values):
        gear.angle = values[1]

    with pytest.raises(ValueError, match="slot 0"):
        CdrTemplate(gear, "Bd", fill_no_phase)

    def fill(values):
        gear.phase, gear.angle = int(values[0]), values[1]

    calls.clear()
    template = CdrTemplate(gear, "Bd", fill)
    decoded = deserialize_message(template.encode((7, -0.25)), GearState)
    assert (decoded.phase, decoded.angle, decoded.gear_id) == (7, -0.25, "nose_gear")


def test_a_one_byte_field_that_two_slots_set_is_taken_for_neither():
    """The one-byte slots are found together, each by the pattern of serializations it is set in; here the
    downlock sensor is set from the uplock's slot or its own, so it turns on in both patterns, and the third
    slot, written nowhere else, is refused. (With the slots numbered 1, 2, 3 in binary as the patterns, the
    field would read 2 | 3 = 3 and be taken for the third slot alone: a template that ignored the second.)"""
    from freefall_interfaces.msg import GearState

    gear = GearState(gear_id="nose_gear")

    def fill(values):
        gear.phase, gear.uplock_sensor = int(values[0]), bool(values[1])
        gear.downlock_sensor = bool(values[1] or values[2])

    with pytest.raises(ValueError, match="slot 2"):
        CdrTemplate(gear, "B??", fill)


def test_a_template_writes_a_number_shared_by_several_fields_everywhere():
    from visualization_msgs.msg import Marker, MarkerArray

    shared = Header(frame_id=FRAME)
    array = MarkerArray(markers=[Marker(ns=str(k)) for k in range(3)])
    for marker in array.markers:
        marker.header = shared

    def fill(values):
        shared.stamp.sec, shared.stamp.nanosec = int(values[0]), int(values[1])
        array.markers[1].pose.position.x = values[2]

    template = CdrTemplate(array, "iId", fill)
    decoded = deserialize_message(template.encode((5, 6, math.pi)), MarkerArray)
    assert [m.header.stamp for m in decoded.markers] == [Time(sec=5, nanosec=6)] * 3
    assert [m.pose.position.x for m in decoded.markers] == [0.0, math.pi, 0.0]
