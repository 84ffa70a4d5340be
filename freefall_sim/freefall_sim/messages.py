"""The sim node's messages, built from the core's state by pure functions (no node, no clock)."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from freefall_common.flight import FIELD_NAMES
from freefall_common.gears import GEAR_IDS, GEARS, Gear, Phase, Swing
from freefall_common.names import RIG_STATE, SIM_NODE, TOPIC_TYPES
from freefall_common.typestore import rig_typestore
from freefall_sim.cdr import CdrTemplate
from freefall_sim.model import GearOutputs
from freefall_sim.rig_core import RigCore

FRAME = "aircraft"
MARKER_RATE = 30.0  # Hz of the rig's clock: the display rate of the gear markers
# Display geometry only (frame `aircraft`, REP 103: x forward, y left, z up): where the pivots sit.
NOSE_PIVOT_X = 10.5  # m ahead of the main gears' pivots (E-Jet-class wheelbase)
MAIN_PIVOT_Y = 2.5  # m from the centreline (half the track)
WHEEL_DIAMETER, WHEEL_WIDTH = 0.7, 0.25  # m, drawn size of each gear's wheel
PHASE_COLOURS = {
    Phase.UPLOCKED: ColorRGBA(r=0.55, g=0.55, b=0.6, a=1.0),
    Phase.IN_TRANSIT: ColorRGBA(r=0.9, g=0.15, b=0.1, a=1.0),
    Phase.DOWNLOCKED: ColorRGBA(r=0.1, g=0.75, b=0.2, a=1.0),
}
ACTUATOR_COLOUR = ColorRGBA(r=0.95, g=0.75, b=0.1, a=1.0)


RIG_STATE_TYPE = TOPIC_TYPES[RIG_STATE]


@functools.cache
def _types() -> Any:
    """The rosbags message classes of the rig's typestore (``freefall_common.typestore``), by ROS type name."""
    return rig_typestore().types


def rig_state(
    core: RigCore, outputs: list[GearOutputs], stamp: Time, session_id: str, release_stamps: dict[str, Time]
) -> Any:
    """The whole rig now: every gear (when released, the stamp of the release in ``release_stamps``, its peaks
    and, once locked, its solver-located lock), the hydraulics, the flight condition, the faults in force and
    which run of the sim this is; a rosbags RigState, which :func:`encode_state` turns into the CDR bytes the
    sim publishes.

    rosbags' classes and encoder, not rclpy's: a RigState built and published through rclpy's generated classes
    cost ~67 us a tick in a warm process (their constructors and the field-by-field conversion to C), this
    and :func:`encode_state` ~36 us."""
    types = _types()
    ros_time, gear_state = types["builtin_interfaces/msg/Time"], types["freefall_interfaces/msg/GearState"]
    actuator_hydraulics = types["freefall_interfaces/msg/ActuatorHydraulics"]
    now = ros_time(sec=stamp.sec, nanosec=stamp.nanosec)
    never = ros_time(sec=0, nanosec=0)
    system = core.simulation.system
    fluid = system.fluid
    gears = []
    for g, o, h in zip(GEAR_IDS, outputs, core.simulation.histories):
        released = release_stamps.get(g)
        gears.append(
            gear_state(
                gear_id=g,
                phase=int(o.phase),
                angle=o.angle,
                angular_velocity=o.angular_velocity,
                kinetic_energy=o.kinetic_energy,
                uplock_sensor=o.uplock_sensor,
                downlock_sensor=o.downlock_sensor,
                actuator_stroke=o.actuator_stroke,
                actuator_force=o.actuator_force,
                extension_time=h.lock.extension_time if h.lock else 0.0,
                kinetic_energy_at_lock=h.lock.kinetic_energy_at_lock if h.lock else 0.0,
                release_time=never if released is None else ros_time(sec=released.sec, nanosec=released.nanosec),
                peak_angular_velocity=h.peak_angular_velocity,
                peak_pressure=h.peak_pressure,
            )
        )
    hydraulics = types["freefall_interfaces/msg/HydraulicState"](
        reservoir_pressure=system.reservoir_pressure,
        fluid_temperature=fluid.temperature,
        fluid_density=fluid.density,
        fluid_viscosity=fluid.dynamic_viscosity,
        actuators=[
            actuator_hydraulics(
                gear_id=g,
                extend_chamber_pressure=o.extend_chamber_pressure,
                retract_chamber_pressure=o.retract_chamber_pressure,
                extend_line_flow=o.extend_line_flow,
                retract_line_flow=o.retract_line_flow,
                cavitating=o.cavitating,
            )
            for g, o in zip(GEAR_IDS, outputs)
        ],
    )
    header = types["std_msgs/msg/Header"]
    flight = types["freefall_interfaces/msg/FlightCondition"](
        header=header(stamp=now, frame_id=""), **{name: getattr(core.flight, name) for name in FIELD_NAMES}
    )
    return types[RIG_STATE_TYPE](
        header=header(stamp=now, frame_id=FRAME),
        gears=gears,
        hydraulics=hydraulics,
        flight_condition=flight,
        active_faults=np.array(core.active_faults(), dtype=np.uint8),
        session_id=session_id,
        reset_count=core.resets,
    )


def encode_state(state: Any) -> bytes:
    """A :func:`rig_state` as the CDR bytes of a ``freefall_interfaces/RigState`` (what rclpy publishes raw)."""
    return bytes(rig_typestore().serialize_cdr(state, RIG_STATE_TYPE))


class JointStates:
    """``/joint_states`` coherent with the state stamped ``stamp`` (same header): angle, velocity and actuator
    torque per gear; as a message (:meth:`message`, the same object each time) or as its CDR bytes
    (:meth:`encode`, what the sim publishes: 7 us to encode and publish, against 12-29 us for the message)."""

    def __init__(self) -> None:
        zeros = [0.0] * len(GEAR_IDS)
        self._msg = JointState(name=list(GEAR_IDS), position=zeros, velocity=zeros, effort=zeros)
        self._msg.header.frame_id = FRAME
        self._template = CdrTemplate(self._msg, "iI" + 3 * len(GEAR_IDS) * "d", self._fill)

    @staticmethod
    def _values(stamp: Time, outputs: list[GearOutputs]) -> list[float]:
        """Stamp (sec, nanosec), then the angles, the angular velocities and the actuator torques."""
        return [
            stamp.sec,
            stamp.nanosec,
            *(o.angle for o in outputs),
            *(o.angular_velocity for o in outputs),
            *(o.actuator_torque for o in outputs),
        ]

    def _fill(self, values: Sequence[float]) -> None:
        n = len(GEAR_IDS)
        self._msg.header.stamp.sec, self._msg.header.stamp.nanosec = int(values[0]), int(values[1])
        self._msg.position, self._msg.velocity = values[2 : 2 + n], values[2 + n : 2 + 2 * n]
        self._msg.effort = values[2 + 2 * n : 2 + 3 * n]

    def message(self, stamp: Time, outputs: list[GearOutputs]) -> JointState:
        """The joint states as a message."""
        self._fill(self._values(stamp, outputs))
        return self._msg

    def encode(self, stamp: Time, outputs: list[GearOutputs]) -> bytes:
        """The joint states as the CDR bytes of the message."""
        return self._template.encode(self._values(stamp, outputs))


class SimClock:
    """``/clock`` at ``stamp`` as the CDR bytes of a ``rosgraph_msgs/Clock`` (4 us to encode and publish, against
    7-13 us for the message)."""

    def __init__(self) -> None:
        self._msg = Clock()
        self._template = CdrTemplate(self._msg, "iI", self._fill)

    def _fill(self, values: Sequence[float]) -> None:
        self._msg.clock.sec, self._msg.clock.nanosec = int(values[0]), int(values[1])

    def encode(self, stamp: Time) -> bytes:
        """The clock message's bytes."""
        return self._template.encode((stamp.sec, stamp.nanosec))


def status(name: str, level: bytes, message: str, values: dict[str, str]) -> DiagnosticStatus:
    """A diagnostics status of the sim node (``name`` after ``freefall_sim: ``)."""
    return DiagnosticStatus(
        level=level,
        name=f"{SIM_NODE}: {name}",
        hardware_id=SIM_NODE,
        message=message,
        values=[KeyValue(key=k, value=v) for k, v in values.items()],
    )


def _placed(gear: Gear, u: float, v: float) -> tuple[float, float, float]:
    """A point of ``gear``'s swing plane (``u`` along the stowed gear, ``v`` square to it, up; m) in the aircraft
    frame (x, y, z; m). A nose gear stows forward (+x); a main gear stows inboard."""
    if gear.swing is Swing.LONGITUDINAL:
        return NOSE_PIVOT_X + u, 0.0, v
    return 0.0, gear.side * (MAIN_PIVOT_Y - u), v


def _set(point: Point, x: float, y: float, z: float) -> None:
    point.x, point.y, point.z = x, y, z


# The numbers a drawing changes, in order: the stamp (sec, nanosec), then for each gear the leg's colour (r, g,
# b, a) and five points (x, y, z each): the leg's pivot and foot, the wheel's centre, the actuator's two ends.
POINTS_PER_GEAR = 5
DRAWING_FORMATS = "iI" + len(GEARS) * ("ffff" + POINTS_PER_GEAR * "ddd")


class GearDrawing:
    """Each gear drawn at its angle in frame ``aircraft``: leg (a line, coloured by phase), wheel and actuator
    (barrel end on the structure to the rod end on the leg), as RViz and Foxglove's 3D panel show.

    One MarkerArray, built once and redrawn: a new one took ~160 us to build (rosidl's constructors build every
    nested field of nine markers), a redraw moves its points in ~10 us. :meth:`draw` returns the same array
    each time, so publish (or copy) it before the next draw. :meth:`encode` gives the same drawing as CDR
    bytes (:class:`freefall_sim.cdr.CdrTemplate`): what the sim publishes, 7-10 times cheaper than rclpy's
    conversion of the array."""

    def __init__(self) -> None:
        self._header = Header(frame_id=FRAME)  # one header for every marker: one stamp to set a draw
        half = math.sqrt(0.5)
        markers = []
        for index, gear in enumerate(GEARS):

            def marker(
                kind: int, number: int, colour: ColorRGBA, first: int = 3 * index, ns: str = gear.gear_id
            ) -> Marker:
                m = Marker(ns=ns, id=first + number, type=kind, action=Marker.ADD, color=colour)
                m.header = self._header
                m.pose.orientation.w = 1.0
                return m

            leg = marker(Marker.LINE_LIST, 0, PHASE_COLOURS[Phase.UPLOCKED])
            leg.scale.x = 0.12
            leg.points = [Point(), Point()]
            wheel = marker(Marker.CYLINDER, 1, ColorRGBA(r=0.1, g=0.1, b=0.1, a=1.0))
            # a cylinder's axis is its z: turned onto the axle, square to the swing plane (y: nose, x: mains)
            if gear.swing is Swing.LONGITUDINAL:
                wheel.pose.orientation.x, wheel.pose.orientation.w = half, half
            else:
                wheel.pose.orientation.y, wheel.pose.orientation.w = half, half
            wheel.scale.x = wheel.scale.y = WHEEL_DIAMETER
            wheel.scale.z = WHEEL_WIDTH
            actuator = marker(Marker.LINE_LIST, 2, ACTUATOR_COLOUR)
            actuator.scale.x = 0.06
            actuator.points = [Point(), Point()]
            markers += [leg, wheel, actuator]
        self._array = MarkerArray(markers=markers)
        self._template = CdrTemplate(self._array, DRAWING_FORMATS, self._fill)

    def draw(self, core: RigCore, outputs: list[GearOutputs], stamp: Time) -> MarkerArray:
        """The markers of the gears at ``outputs`` (geometry from ``core``'s model), stamped ``stamp``."""
        self._fill(self._values(core, outputs, stamp))
        return self._array

    def encode(self, core: RigCore, outputs: list[GearOutputs], stamp: Time) -> bytes:
        """:meth:`draw`'s markers as the CDR bytes of the MarkerArray (what rclpy publishes raw)."""
        return self._template.encode(self._values(core, outputs, stamp))

    @staticmethod
    def _values(core: RigCore, outputs: list[GearOutputs], stamp: Time) -> list[float]:
        """The drawing's changing numbers, in the order of :data:`DRAWING_FORMATS`."""
        values: list[float] = [stamp.sec, stamp.nanosec]
        for gear, out, model in zip(GEARS, outputs, core.simulation.system.gears):
            act = model.actuator
            alpha = out.angle
            leg_end = (model.body.length * math.cos(alpha), -model.body.length * math.sin(alpha))
            rod_angle = act.gear_attachment_angle - alpha
            rod_end = (
                act.gear_attachment_radius * math.cos(rod_angle),
                act.gear_attachment_radius * math.sin(rod_angle),
            )
            colour = PHASE_COLOURS[out.phase]
            values += (colour.r, colour.g, colour.b, colour.a)
            for u, v in ((0.0, 0.0), leg_end, leg_end, (act.structure_x, act.structure_y), rod_end):
                values += _placed(gear, u, v)
        return values

    def _fill(self, values: Sequence[float]) -> None:
        """Write the changing numbers (:data:`DRAWING_FORMATS` order) into the array."""
        self._header.stamp.sec, self._header.stamp.nanosec = int(values[0]), int(values[1])
        markers, per_gear = self._array.markers, 4 + 3 * POINTS_PER_GEAR
        for index in range(len(GEARS)):
            leg, wheel, actuator = markers[3 * index : 3 * index + 3]
            first = 2 + index * per_gear
            leg.color = ColorRGBA(r=values[first], g=values[first + 1], b=values[first + 2], a=values[first + 3])
            points = (leg.points[0], leg.points[1], wheel.pose.position, actuator.points[0], actuator.points[1])
            for k, point in enumerate(points):
                _set(point, *values[first + 4 + 3 * k : first + 7 + 3 * k])


def gear_markers(core: RigCore, outputs: list[GearOutputs], stamp: Time) -> MarkerArray:
    """The gears drawn at ``outputs`` in a MarkerArray of their own (see :class:`GearDrawing`)."""
    return GearDrawing().draw(core, outputs, stamp)
