"""The console's ROS side: a node that follows the rig's topics and sends the operator's commands.

Every name is relative, so the console follows the rig of its own namespace. The web side never touches ROS
objects: it reads :meth:`ConsoleBridge.snapshot` (plain data) and hands operator commands (plain dicts) to
:meth:`ConsoleBridge.command`, which validates them with the rig's own tables before anything is published.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from typing import Any

from rclpy.node import Node
from rclpy.serialization import deserialize_message
from std_srvs.srv import Trigger

from freefall_common import names
from freefall_common.faults import BY_CODE, FAULTS, FaultError, validate_fault
from freefall_common.flight import BY_NAME, FIELD_NAMES, FLIGHT_FIELDS, FlightCondition, FlightConditionError
from freefall_common.gears import GEAR_IDS, GEARS, Phase
from freefall_common.reader import Batch, Reader
from freefall_common.ros import LATCHED, LATCHED_STATE, subscribers_matched
from freefall_interfaces.msg import (
    ExtensionReport,
    FaultCommand,
    GearIndication,
    LockEvent,
    ReleaseCommand,
    RigState,
)
from freefall_interfaces.msg import FlightCondition as FlightConditionMsg
from freefall_interfaces.srv import Record

LIGHTS = {GearIndication.OFF: "OFF", GearIndication.RED: "RED", GearIndication.GREEN: "GREEN"}
OUTCOMES = {
    ExtensionReport.JUDGED: "JUDGED",
    ExtensionReport.INTERRUPTED: "INTERRUPTED",
    ExtensionReport.NOT_JUDGED: "NOT_JUDGED",
}
COMMAND_TOPICS = (names.CMD_RELEASE, names.CMD_FLIGHT_CONDITION, names.CMD_FAULT)
STATE_DEPTH = 2000  # a fast sim's bursts: the console keeps only the newest, but must not stall the publisher
# The states come at the sim's tick rate (100 Hz and more) and a page shows them at 10 Hz: they are taken raw off
# the executor (a Reader) and only the newest is decoded, when a snapshot asks. Decoded in the executor, every
# one of them, the console took 17-18 % of a core beside an idle realtime rig, more than the sim.
EVENTS_KEPT = 30  # lock events shown
Reply = Callable[[bool, str], None]


class CommandError(ValueError):
    """An operator command that cannot be sent (the message names the field and what is allowed)."""


def stamp_seconds(stamp: Any) -> float:
    """A ROS time stamp as seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def vocabulary() -> dict[str, Any]:
    """What the page needs to build its controls: gears, flight-condition fields, faults (from the rig's tables)."""
    return {
        "gears": [{"id": g.gear_id, "label": g.label} for g in GEARS],
        "flight": [
            {"name": f.name, "unit": f.unit, "low": f.low, "high": f.high, "angle": f.angle, "label": f.description}
            for f in FLIGHT_FIELDS
        ],
        "faults": [
            {
                "code": f.code,
                "name": f.name,
                "effect": f.effect,
                "target": f.target.name,
                "magnitude": None
                if f.magnitude is None
                else {"meaning": f.magnitude.meaning, "low": f.magnitude.low, "high": f.magnitude.high},
            }
            for f in FAULTS
        ],
    }


class ConsoleBridge(Node):
    """Follows state, indication, report and lock events; publishes release, flight-condition and fault
    commands; calls the sim's reset and the monitor's record services."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(names.CONSOLE_NODE, **kwargs)
        self._lock = threading.Lock()
        self._state_raw: bytes | None = None  # the newest state, CDR
        self._state: RigState | None = None  # the newest state decoded (by _newest_state)
        self._decoded_raw: bytes | None = None  # the CDR _state was decoded from
        self._state_wall = 0.0  # time.monotonic() of the last state
        self._indication: GearIndication | None = None
        self._report: ExtensionReport | None = None
        self._events: deque[LockEvent] = deque(maxlen=EVENTS_KEPT)
        self._recording = ""  # path the monitor said it records to, "" when stopped or not known
        self.create_subscription(GearIndication, names.INDICATION, self._keep("_indication"), LATCHED_STATE)
        self.create_subscription(ExtensionReport, names.REPORT, self._keep("_report"), LATCHED)
        self.create_subscription(LockEvent, names.LOCK_EVENTS, self._on_event, 10)
        self._release = self.create_publisher(ReleaseCommand, names.CMD_RELEASE, 10)
        self._flight = self.create_publisher(FlightConditionMsg, names.CMD_FLIGHT_CONDITION, 10)
        self._fault = self.create_publisher(FaultCommand, names.CMD_FAULT, 10)
        self._command_publishers = dict(zip(COMMAND_TOPICS, (self._release, self._flight, self._fault)))
        self._reset = self.create_client(Trigger, names.service_of(names.SIM_NODE, names.RESET))
        self._record = self.create_client(Record, names.service_of(names.MONITOR_NODE, names.RECORD))
        self._reader = Reader(self, self._on_states, name="freefall-console-reader")
        self._reader.subscribe(RigState, names.RIG_STATE, STATE_DEPTH, raw=True)
        self._reader.start()

    def destroy_node(self) -> None:
        """Stop taking states, then destroy the node."""
        self._reader.stop()
        super().destroy_node()

    # ----- what the page shows ------------------------------------------------------------------
    def _keep(self, attribute: str) -> Callable[[Any], None]:
        def callback(msg: Any) -> None:
            with self._lock:
                setattr(self, attribute, msg)

        return callback

    def _on_states(self, batch: Batch) -> None:
        ((_topic, taken),) = batch  # the one topic the reader takes
        with self._lock:
            self._state_raw, self._state_wall = taken[-1][0], time.monotonic()  # type: ignore[assignment]  # raw

    def _newest_state(self) -> RigState | None:
        """The newest state, decoded once (call holding the lock)."""
        if self._state_raw is not self._decoded_raw:
            self._state = deserialize_message(self._state_raw, RigState)
            self._decoded_raw = self._state_raw
        return self._state

    def _on_event(self, msg: LockEvent) -> None:
        with self._lock:
            self._events.append(msg)

    def sim_listens(self, topic: str) -> bool:
        """Whether this namespace's freefall_sim can receive a command on ``topic`` (one sent before is lost)."""
        return subscribers_matched(self, self._command_publishers[topic], names.SIM_NODE)

    def snapshot(self) -> dict[str, Any]:
        """The rig now, as plain data (SI units)."""
        with self._lock:
            state, indication, report = self._newest_state(), self._indication, self._report
            events, age, recording = list(self._events), time.monotonic() - self._state_wall, self._recording
        out: dict[str, Any] = {
            "state": None,
            "indication": None,
            "report": None,
            "recording": recording,
            "sim_listening": all(self.sim_listens(t) for t in COMMAND_TOPICS),
        }
        releases = []
        if state is not None:
            releases = [stamp_seconds(g.release_time) for g in state.gears if stamp_seconds(g.release_time) > 0]
            out["state"] = {
                "time": stamp_seconds(state.header.stamp),
                "age": age,  # s of wall time since it arrived
                "session": state.session_id,
                "resets": state.reset_count,
                "gears": [
                    {
                        "id": g.gear_id,
                        "phase": Phase(g.phase).name,
                        "angle": g.angle,
                        "angular_velocity": g.angular_velocity,
                        "kinetic_energy": g.kinetic_energy,
                        "uplock_sensor": g.uplock_sensor,
                        "downlock_sensor": g.downlock_sensor,
                        "extension_time": g.extension_time,
                        "kinetic_energy_at_lock": g.kinetic_energy_at_lock,
                        "extend_chamber_pressure": a.extend_chamber_pressure,
                        "retract_chamber_pressure": a.retract_chamber_pressure,
                        "cavitating": a.cavitating,
                    }
                    for g, a in zip(state.gears, state.hydraulics.actuators)
                ],
                "flight": {name: getattr(state.flight_condition, name) for name in FIELD_NAMES},
                "fluid_temperature": state.hydraulics.fluid_temperature,
                "reservoir_pressure": state.hydraulics.reservoir_pressure,
                "faults": [BY_CODE[c].name if c in BY_CODE else str(c) for c in state.active_faults],
            }
        if indication is not None:
            out["indication"] = {
                "lights": [LIGHTS.get(light, "OFF") for light in indication.lights],
                "messages": list(indication.messages),
            }
        if report is not None:
            reported = stamp_seconds(report.header.stamp)
            out["report"] = {
                "passed": report.passed,
                "summary": report.summary,
                "failed_gear_ids": list(report.failed_gear_ids),
                "outcome": OUTCOMES.get(report.outcome, str(report.outcome)),
                "time": reported,
                # a release after the report: it is the last extension's, not the one in progress
                "current": not any(r > reported for r in releases),
            }
        out["events"] = [
            {
                "gear_id": e.gear_id,
                "extension_time": e.extension_time,
                "kinetic_energy_at_lock": e.kinetic_energy_at_lock,
                "time_ok": e.time_ok,
                "energy_ok": e.energy_ok,
                "detail": e.detail,
            }
            for e in events
        ]
        return out

    # ----- what the operator does ---------------------------------------------------------------
    def command(self, command: dict[str, Any], reply: Reply) -> None:
        """Validate and send one operator command; ``reply(ok, text)`` comes now or, for a service, when it
        answers (from the node's thread). Raises CommandError naming what is wrong."""
        op = command.get("op")
        handlers = {
            "release": self._do_release,
            "flight": self._do_flight,
            "fault": self._do_fault,
            "reset": self._do_reset,
            "record": self._do_record,
        }
        if not isinstance(op, str) or op not in handlers:  # (a list or an object is no key: it raised TypeError)
            raise CommandError(f"op {op!r}: allowed {', '.join(handlers)}")
        topic = {"release": names.CMD_RELEASE, "flight": names.CMD_FLIGHT_CONDITION, "fault": names.CMD_FAULT}.get(op)
        if topic is not None and not self.sim_listens(topic):
            raise CommandError(
                f"{op}: {names.SIM_NODE} does not listen on {self.resolve_topic_name(topic)} (yet): is the rig running "
                "in this console's namespace and ROS domain?"
            )
        handlers[op](command, reply)

    def _do_release(self, command: dict[str, Any], reply: Reply) -> None:
        gears = command.get("gears") or []
        if not isinstance(gears, list) or any(g not in GEAR_IDS for g in gears):
            raise CommandError(f"gears {gears!r}: a list of gear ids from {', '.join(GEAR_IDS)} (empty = all)")
        self._release.publish(ReleaseCommand(gear_ids=list(gears)))
        reply(True, f"handle pulled: {', '.join(gears) if gears else 'all gears'}")

    def _do_flight(self, command: dict[str, Any], reply: Reply) -> None:
        given = command.get("fields")
        if not isinstance(given, dict) or not given:
            raise CommandError("fields: a mapping of flight-condition fields to values (SI, radians)")
        unknown = [k for k in given if k not in BY_NAME]
        if unknown:
            raise CommandError(f"flight field {', '.join(unknown)}: allowed {', '.join(FIELD_NAMES)}")
        with self._lock:
            state = self._newest_state()
            current = state.flight_condition if state is not None else None
        base = {name: getattr(current, name) for name in FIELD_NAMES} if current is not None else {}
        try:
            condition = FlightCondition(**{**base, **{k: BY_NAME[k].check(v) for k, v in given.items()}})
        except FlightConditionError as err:
            raise CommandError(str(err)) from None
        msg = FlightConditionMsg(**{name: getattr(condition, name) for name in FIELD_NAMES})
        self._flight.publish(msg)
        reply(True, "flight condition sent: " + ", ".join(f"{k} = {v:g} {BY_NAME[k].unit}" for k, v in given.items()))

    def _do_fault(self, command: dict[str, Any], reply: Reply) -> None:
        gear_id, code, magnitude = command.get("gear", ""), command.get("code"), command.get("magnitude", 0.0)
        if not isinstance(code, int) or isinstance(code, bool):
            raise CommandError(
                f"code {code!r}: a FaultCommand constant, one of {', '.join(str(f.code) for f in FAULTS)}"
            )
        if not isinstance(magnitude, (int, float)) or isinstance(magnitude, bool) or not math.isfinite(magnitude):
            raise CommandError(f"magnitude {magnitude!r}: a finite number")
        if not isinstance(gear_id, str):
            raise CommandError(f"gear {gear_id!r}: a gear id or empty")
        try:
            fault = validate_fault(gear_id, code, float(magnitude))
        except FaultError as err:
            raise CommandError(str(err)) from None
        self._fault.publish(FaultCommand(gear_id=gear_id, fault=code, magnitude=float(magnitude)))
        reply(
            True,
            f"fault sent: {fault.name} on {gear_id or 'the rig'}" + (f", {magnitude:g}" if fault.magnitude else ""),
        )

    def _do_reset(self, command: dict[str, Any], reply: Reply) -> None:
        self._call(self._reset, Trigger.Request(), "reset", reply)

    def _do_record(self, command: dict[str, Any], reply: Reply) -> None:
        start = command.get("start")
        if not isinstance(start, bool):
            raise CommandError(f"start {start!r}: true (start recording) or false (stop)")

        def done(ok: bool, text: str) -> None:
            if ok:
                with self._lock:
                    self._recording = text if start else ""
            reply(ok, ("recording to " + text) if ok and start else (text or "recording stopped"))

        self._call(self._record, Record.Request(path="", start=start), "record", done, field="path")

    def _call(self, client: Any, request: Any, what: str, reply: Reply, field: str = "message") -> None:
        if not client.service_is_ready():
            raise CommandError(f"{what}: the service {client.srv_name} is not available (is the rig running?)")
        future = client.call_async(request)

        def finished(_: Any) -> None:
            response = future.result()
            if response is None:
                reply(False, f"{what}: no answer")
            elif not response.success:
                reply(False, f"{what}: {response.message}")
            else:
                reply(True, getattr(response, field) or response.message or what + " done")

        future.add_done_callback(finished)
