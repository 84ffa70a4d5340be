"""The sim node's messages, built from the core's state by pure functions (no node, no clock)."""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from freefall_common.faults import FAULTS, Target
from freefall_common.flight import FIELD_NAMES
from freefall_common.gears import GEAR_IDS, GEARS, Gear, Phase, Swing
from freefall_common.names import SIM_NODE
from freefall_interfaces.msg import ActuatorHydraulics, GearState, RigState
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


# The numbers of a state, in order: the stamp (sec, nanosec; the header's and the flight condition's), for each
# gear its GearState fields (release_time as sec, nanosec), the hydraulics, for each gear its actuator's
# hydraulics, the flight condition's fields, the reset count and the codes of the faults in force.
GEAR_STATE_FORMATS = "Bddd??ddddiIdd"
ACTUATOR_FORMATS = "dddd?"
STATE_FORMATS = (
    "iI" + len(GEAR_IDS) * GEAR_STATE_FORMATS + "dddd" + len(GEAR_IDS) * ACTUATOR_FORMATS + len(FIELD_NAMES) * "d" + "I"
)
# how many faults can be in force at once: each code but CLEAR_ALL's
MOST_FAULTS = sum(fault.target is not Target.CLEAR for fault in FAULTS)


class RigStates:
    """``/freefall/state``: the whole rig at a tick, as the CDR bytes of a ``freefall_interfaces/RigState``
    (what the sim publishes). Every gear (when released, the stamp of the release in ``release_stamps``, its
    peaks and, once locked, its solver-located lock), the hydraulics, the flight condition, the faults in force
    and which run of the sim this is (``session_id``).

    A :class:`freefall_sim.cdr.CdrTemplate` for each number of faults in force (the length of ``active_faults``
    shifts what follows it), all built here (~3-5 ms each), none while ticking: 13-16 us a tick, against ~79 us for
    rosbags' classes and encoder and more for rclpy's (their constructors and the field-by-field conversion
    to C)."""

    def __init__(self, session_id: str) -> None:
        self.session_id = session_id
        self._templates = [self._built(count) for count in range(MOST_FAULTS + 1)]  # by the number of faults

    def encode(self, core: RigCore, outputs: list[GearOutputs], stamp: Time, release_stamps: dict[str, Time]) -> bytes:
        """The state's CDR bytes."""
        faults = core.active_faults()
        return self._templates[len(faults)].encode(self._values(core, outputs, stamp, release_stamps) + faults)

    def _built(self, faults: int) -> CdrTemplate:
        """The template of a state with ``faults`` faults in force."""
        msg = RigState(session_id=self.session_id, active_faults=[0] * faults)
        msg.header.frame_id = FRAME
        msg.gears = [GearState(gear_id=g) for g in GEAR_IDS]
        msg.hydraulics.actuators = [ActuatorHydraulics(gear_id=g) for g in GEAR_IDS]
        return CdrTemplate(msg, STATE_FORMATS + "B" * faults, functools.partial(_fill_state, msg))

    @staticmethod
    def _values(core: RigCore, outputs: list[GearOutputs], stamp: Time, release_stamps: dict[str, Time]) -> list[float]:
        """The state's numbers, in the order of :data:`STATE_FORMATS` (the fault codes not included)."""
        values: list[float] = [stamp.sec, stamp.nanosec]
        for g, o, h in zip(GEAR_IDS, outputs, core.simulation.histories):
            lock, released = h.lock, release_stamps.get(g)
            values += (
                o.phase,
                o.angle,
                o.angular_velocity,
                o.kinetic_energy,
                o.uplock_sensor,
                o.downlock_sensor,
                o.actuator_stroke,
                o.actuator_force,
                lock.extension_time if lock else 0.0,
                lock.kinetic_energy_at_lock if lock else 0.0,
                released.sec if released else 0,
                released.nanosec if released else 0,
                h.peak_angular_velocity,
                h.peak_pressure,
            )
        system = core.simulation.system
        fluid = system.fluid
        values += (system.reservoir_pressure, fluid.temperature, fluid.density, fluid.dynamic_viscosity)
        for o in outputs:
            values += (
                o.extend_chamber_pressure,
                o.retract_chamber_pressure,
                o.extend_line_flow,
                o.retract_line_flow,
                o.cavitating,
            )
        flight = core.flight
        values += [getattr(flight, name) for name in FIELD_NAMES]
        values.append(core.resets)
        return values


def _fill_state(msg: RigState, values: Sequence[float]) -> None:
    """Write a state's numbers (:data:`STATE_FORMATS` order, then the codes of the faults in force) into
    ``msg``."""
    it = iter(values)
    stamp = Time(sec=int(next(it)), nanosec=int(next(it)))
    msg.header.stamp = msg.flight_condition.header.stamp = stamp
    for gear in msg.gears:
        gear.phase = int(next(it))
        gear.angle, gear.angular_velocity, gear.kinetic_energy = (float(next(it)) for _ in range(3))
        gear.uplock_sensor, gear.downlock_sensor = bool(next(it)), bool(next(it))
        gear.actuator_stroke, gear.actuator_force = float(next(it)), float(next(it))
        gear.extension_time, gear.kinetic_energy_at_lock = float(next(it)), float(next(it))
        gear.release_time = Time(sec=int(next(it)), nanosec=int(next(it)))
        gear.peak_angular_velocity, gear.peak_pressure = float(next(it)), float(next(it))
    hydraulics = msg.hydraulics
    hydraulics.reservoir_pressure, hydraulics.fluid_temperature = float(next(it)), float(next(it))
    hydraulics.fluid_density, hydraulics.fluid_viscosity = float(next(it)), float(next(it))
    for actuator in hydraulics.actuators:
        actuator.extend_chamber_pressure, actuator.retract_chamber_pressure = float(next(it)), float(next(it))
        actuator.extend_line_flow, actuator.retract_line_flow = float(next(it)), float(next(it))
        actuator.cavitating = bool(next(it))
    for name in FIELD_NAMES:
        setattr(msg.flight_condition, name, float(next(it)))
    msg.reset_count = int(next(it))
    msg.active_faults = [int(code) for code in it]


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
