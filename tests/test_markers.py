"""The gear markers (``/freefall/markers``): drawn where the model says the gear and its actuator are, and
recorded at their display rate."""

import math

import pytest
from builtin_interfaces.msg import Time
from rclpy.serialization import deserialize_message, serialize_message
from visualization_msgs.msg import MarkerArray

from freefall_common import names
from freefall_common.gears import GEAR_IDS, GEARS, Phase, Swing
from freefall_sim.messages import FRAME, MARKER_RATE, PHASE_COLOURS, GearDrawing, gear_markers
from freefall_sim.model import load_nominal
from freefall_sim.rig_core import RigCore


def distance(a, b) -> float:
    return math.dist((a.x, a.y, a.z), (b.x, b.y, b.z))


@pytest.mark.parametrize("alpha", [0.0, 0.4, 1.0, math.pi / 2])
def test_markers_draw_each_leg_and_actuator_where_the_model_has_them(alpha):
    core = RigCore(load_nominal(), 0.01)
    outputs = [out._replace(angle=alpha) for out in core.outputs()]  # drawn at the angle given
    stamp = Time(sec=12, nanosec=5)
    drawn = gear_markers(core, outputs, stamp)
    assert len(drawn.markers) == 3 * len(GEARS)
    for index, (gear, model) in enumerate(zip(GEARS, core.simulation.system.gears)):
        leg, wheel, actuator = drawn.markers[3 * index : 3 * index + 3]
        assert {m.header.frame_id for m in (leg, wheel, actuator)} == {FRAME}
        assert leg.header.stamp == stamp
        pivot, foot = leg.points
        assert distance(pivot, foot) == pytest.approx(model.body.length, rel=1e-12)
        # the leg swings down from stowed: forward for the nose gear, inboard for a main gear
        assert foot.z - pivot.z == pytest.approx(-model.body.length * math.sin(alpha), abs=1e-12)
        along = foot.x - pivot.x if gear.swing is Swing.LONGITUDINAL else -gear.side * (foot.y - pivot.y)
        assert along == pytest.approx(model.body.length * math.cos(alpha), abs=1e-12)
        assert distance(wheel.pose.position, foot) == 0.0
        # the actuator as drawn is as long as the model's actuator at that angle
        assert distance(*actuator.points) == pytest.approx(model.actuator.length_and_arm(alpha)[0], rel=1e-12)
        assert leg.color == PHASE_COLOURS[Phase.UPLOCKED]
    # the main gears mirror each other about the centreline
    left, right = drawn.markers[3:6], drawn.markers[6:9]
    for a, b in zip(left[0].points + left[2].points, right[0].points + right[2].points):
        assert (a.x, a.y, a.z) == pytest.approx((b.x, -b.y, b.z))


def test_a_drawing_redrawn_or_encoded_is_the_same_as_one_drawn_afresh():
    core = RigCore(load_nominal(), 0.01)
    drawing = GearDrawing()
    phases = [Phase.UPLOCKED, Phase.IN_TRANSIT, Phase.DOWNLOCKED, Phase.IN_TRANSIT]
    for step, (alpha, phase) in enumerate(zip([0.0, 0.7, math.pi / 2, 0.2], phases)):
        outputs = [out._replace(angle=alpha + 0.1 * i, phase=phase) for i, out in enumerate(core.outputs())]
        stamp = Time(sec=step, nanosec=10 * step + 999_999_000 * (step % 2))
        # what the sim publishes: the bytes of the template, as rclpy decodes them
        published = deserialize_message(drawing.encode(core, outputs, stamp), MarkerArray)
        redrawn = drawing.draw(core, outputs, stamp)
        afresh = gear_markers(core, outputs, stamp)
        # compared as messages: rclpy's serializer leaves CDR's alignment padding as its buffer had it, so the
        # bytes of two equal messages differ there once the process has serialized others
        assert redrawn == afresh
        assert published == deserialize_message(serialize_message(afresh), MarkerArray)  # colours in float32
        assert all(leg.header.stamp == stamp for leg in published.markers)
        assert all(leg.color == PHASE_COLOURS[phase] for leg in redrawn.markers[0::3])


def test_a_recording_holds_the_markers_at_their_display_rate_and_each_phase_change_at_once(rig_factory):
    from freefall_monitor.reading import read_messages
    from freefall_rig.client import stamp_seconds

    rig = rig_factory("fast")
    rig.release()
    report = rig.wait_report()
    locked_at = max(stamp_seconds(event.lock_time) for event in report.events)
    rig.wait_sim_time(locked_at + 3.0 / MARKER_RATE)  # the markers drawn after the last lock are recorded
    bag = rig.bag
    rig.stop()
    drawn = {stamp_seconds(m.markers[0].header.stamp): m.markers for _, _, m in read_messages(bag, {names.MARKERS})}
    states = [msg for _, _, msg in read_messages(bag, {names.RIG_STATE})]
    changes = {
        stamp_seconds(after.header.stamp): [Phase(g.phase) for g in after.gears]
        for before, after in zip(states, states[1:])
        if [g.phase for g in before.gears] != [g.phase for g in after.gears]
    }
    assert len(changes) >= 3  # the release, the nose gear's lock, the mains' lock (one tick: they are symmetric)
    for stamp, phases in changes.items():  # drawn on the tick the phase changed, in the new phase's colour
        legs = drawn[stamp][0::3]
        for leg, phase in zip(legs, phases):
            colour = PHASE_COLOURS[phase]
            assert (leg.color.r, leg.color.g, leg.color.b) == pytest.approx((colour.r, colour.g, colour.b))
    stamps = sorted(drawn)
    tick = 0.01  # s, the sim's default tick: markers go out on the first tick at or after their due time
    for a, b in zip(stamps, stamps[1:]):
        assert b - a <= 1.0 / MARKER_RATE + tick + 1e-9
        assert b - a >= 1.0 / MARKER_RATE - 1e-9 or b in changes  # sooner only for a phase change
    duration = stamp_seconds(states[-1].header.stamp) - stamp_seconds(states[0].header.stamp)
    assert len(drawn) >= 0.95 * duration / (1.0 / MARKER_RATE + tick)  # from the first tick to the last
    last = drawn[stamps[-1]]
    for index, gear_id in enumerate(GEAR_IDS):
        assert last[3 * index].ns == gear_id
        pivot, foot = last[3 * index].points
        assert foot.z < pivot.z - 1.0  # hanging down
        assert last[3 * index].color.g > last[3 * index].color.r  # green: down-locked
