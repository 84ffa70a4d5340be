"""``freefall_monitor``: judges each extension, shows the cockpit gear indication, records the bag.

A thin adapter: the judgement is :class:`freefall_monitor.monitor.Monitor` (pure), the recording
:mod:`freefall_monitor.recorder` (rosbags). Every recorded topic is taken raw by the intake
(:mod:`freefall_monitor.intake`, a thread of its own; CDR bytes go into the bag without a decode);
``/freefall/state`` and the release commands are also decoded for the checks, in the same handler and in the
same order as they are written, so a replay of the bag sees exactly what the node saw. The states are decoded
by rosbags, as a replay decodes them (2.4x faster than rclpy's decode, which builds its message objects field
by field: 20 against 48 us a state). The intake's thread also runs the periodic work (the 10 Hz indication and
watchdog, the diagnostics); the executor runs the services, and takes turns with the intake under one lock.
"""

from __future__ import annotations

import threading
import time
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, NoReturn

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import QoSProfile
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from freefall_common import names
from freefall_common.cockpit import GEAR_DATA_STALE, Light
from freefall_common.gears import DEFAULT_LIMITS, GEAR_IDS
from freefall_common.limits import LIMIT_FIELDS, GearLimits, LimitsError
from freefall_common.outcomes import Activity
from freefall_common.ros import (
    LATCHED,
    LATCHED_STATE,
    StartupError,
    declare_choice,
    declare_flag,
    declare_number,
    declare_numbers,
    declare_text,
    refuse_unknown_overrides,
    run_node_process,
    time_msg,
)
from freefall_common.stamps import nanoseconds
from freefall_interfaces.msg import (
    ExtensionReport,
    FaultCommand,
    FlightCondition,
    GearIndication,
    LockEvent,
    ReleaseCommand,
    ResetCommand,
    RigState,
    SimHeartbeat,
)
from freefall_interfaces.srv import Record
from freefall_monitor.bag import qos_profile
from freefall_monitor.checks import LIMITS_STATUS, GearVerdict, Report, State, limits_status_values
from freefall_monitor.decoding import rig_decoders
from freefall_monitor.intake import Intake
from freefall_monitor.monitor import Monitor, Watchdog
from freefall_monitor.recorder import BagRecorder, RecorderError

# Every recorded topic and its message class (the ROS type names are names.TOPIC_TYPES).
RECORDED_TOPICS = {
    names.RIG_STATE: RigState,
    names.JOINT_STATES: JointState,
    names.CLOCK: Clock,
    names.DIAGNOSTICS: DiagnosticArray,
    names.CMD_RELEASE: ReleaseCommand,
    names.CMD_FLIGHT_CONDITION: FlightCondition,
    names.CMD_FAULT: FaultCommand,
    names.CMD_RESET: ResetCommand,
    names.LOCK_EVENTS: LockEvent,
    names.REPORT: ExtensionReport,
    names.INDICATION: GearIndication,
    names.HEARTBEAT: SimHeartbeat,
    names.MARKERS: MarkerArray,
}
OWN_TOPICS = frozenset({names.LOCK_EVENTS, names.REPORT, names.INDICATION})  # only this node publishes them
INDICATION_PERIOD = 0.1  # s (10 Hz), plus at every change; the watchdog looks at the sim at the same period
DIAGNOSTICS_PERIOD = 1.0  # s, and at every change of the watchdog's verdict
CLOCK_JUMP = 1_000_000_000  # ns: the ROS clock going back by more than this is a restarted sim's time
INFINITE_NS = 9_223_372_036_854_775_807  # rmw's infinite duration
# Reader history per topic: a fast-mode sim outruns this Python node in bursts (and the machine may be busy);
# a deep history absorbs them, so that every tick reaches the checks and the bag (a test counts them). Deeper than
# the sim's writers (freefall_common.ros.TICK_HISTORY_DEPTH, which a client keeps): a fast sim keeps within
# fast_max_lead (at most half the writers' depth) of this monitor, so its backlog stays below either depth.
SUBSCRIPTION_DEPTH = 10_000
# The executor (services, and rclpy's own /clock reader under sim time) wakes at most this often (s): /clock comes
# once a tick, several kHz in fast mode, and each wake-up costs ~0.4 ms of Python (rclpy rebuilds its wait set);
# its reader keeps only the newest, and the services can wait this long. Nothing here reads the ROS clock under
# sim time but the diagnostics' stamp before the first state (the states tell the sim's time). A fast rig
# running on with the monitor recording, the executor's thread per tick (bench monitor), 3 runs each: 10.1-15.7
# us at 5 ms, 3.1-3.6 at 20 ms (the monitor 123-138 -> 110-123 us a tick).
EXECUTOR_WAKE_INTERVAL = 0.02
# The intake wakes at most this often (s) and takes what came meanwhile in one batch (it does not rest while it is
# behind): each wake-up costs 0.1-0.2 ms of CPU however few messages it takes, and a realtime sim sends its tick's
# two messages 100 times a second. A lock event, a report or an indication change comes up to this long after
# the state that caused it (half the indications' period); their stamps, and every time judged, are the states'.
# bench monitor (100 Hz with recording, median of 5 extensions): 11.7 % of a core without the rest, 7.4 % with it.
INTAKE_INTERVAL = 0.05
# Under sim time (fast and lockstep modes) the rest is shorter: a fast sim ticks at kHz, the monitor judges a tick
# faster than the sim makes it, so it catches up and rests, and the report on the lock tick waited up to the
# rest: 2-3 s of sim time at 50 ms. A fast extension (held, released, resumed, to the report), 3 x 5 runs each,
# alternating: 30.7 -> 36.0, 32.7 -> 36.5, 28.0 -> 31.3 sim s per wall s with 5 ms.
SIM_TIME_INTAKE_INTERVAL = 0.005


def qos_of(profile: QoSProfile) -> dict[str, Any]:
    """An rclpy QoS profile in rosbag2's form."""

    def ns(duration: Duration) -> int | None:
        value = duration.nanoseconds
        return None if value <= 0 or value >= INFINITE_NS else value  # 0 and the maximum both mean "never"

    return qos_profile(
        history=profile.history.name.lower(),
        depth=profile.depth,
        reliability=profile.reliability.name.lower(),
        durability=profile.durability.name.lower(),
        deadline_ns=ns(profile.deadline),
        lifespan_ns=ns(profile.lifespan),
        liveliness=profile.liveliness.name.lower(),
        liveliness_lease_ns=ns(profile.liveliness_lease_duration),
    )


def ros_time(stamp: Any) -> Time:
    """A decoded state's stamp (rosbags' Time) as the Time rclpy publishes."""
    return Time(sec=stamp.sec, nanosec=stamp.nanosec)


def lock_event_msg(verdict: GearVerdict, stamp: Time) -> LockEvent:
    """A verdict as the contract's LockEvent."""
    msg = LockEvent(
        gear_id=verdict.gear_id,
        release_time=time_msg(verdict.release_time),
        lock_time=time_msg(verdict.lock_time) if verdict.locked else Time(),
        extension_time=verdict.extension_time,
        kinetic_energy_at_lock=verdict.kinetic_energy_at_lock,
        peak_angular_velocity=verdict.peak_angular_velocity,
        peak_pressure=verdict.peak_pressure,
        time_ok=verdict.time_ok,
        energy_ok=verdict.energy_ok,
        detail=verdict.detail,
    )
    msg.header.stamp = stamp
    return msg


class MonitorNode(Node):
    """The rig's judge, indicator and recorder."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__(names.MONITOR_NODE, **kwargs)
        limits = self._declare_limits()
        self.stale_timeout = declare_number(
            self,
            "stale_timeout",
            1.0,
            0.05,
            60.0,
            "s",
            "with no sign of life from the sim before GEAR DATA STALE",
        )
        disagree = declare_number(
            self,
            "disagree_time",
            2.0,
            0.0,
            60.0,
            "s",
            "a sensor may disagree with the position before GEAR DISAGREE",
        )
        self.split_duration = declare_number(self, "split_duration", 60.0, 1.0, 86400.0, "s", "per file of a recording")
        self.split_size = declare_number(self, "split_size", 256.0, 1.0, 1e5, "MiB", "per file of a recording (mcap)")
        self.bag_dir = Path(declare_text(self, "bag_dir", "freefall_bags", "directory for new recordings")).expanduser()
        self.storage = declare_choice(self, "storage", "mcap", ("mcap", "sqlite3"), "bag storage")
        record_at_start = declare_flag(self, "record", True, "start recording at node start")
        bag_path = declare_text(
            self, "bag_path", "", "with record: the bag directory the recording at start creates (empty: under bag_dir)"
        )
        refuse_unknown_overrides(self)
        self.monitor = Monitor(limits, disagree)
        self._decode = rig_decoders().decode  # (CDR bytes, type name) -> a state for the checks
        self.recorder: BagRecorder | None = None
        self._resolved = {topic: self.resolve_topic_name(topic) for topic in RECORDED_TOPICS}
        self._last_ts = 0  # ns, the last log time given
        # the sim's time as the states handled tell it (ns): other topics' readers may run ahead or behind
        self._state_time_ns: int | None = None
        self._clock_offset = 0  # ns added to the ROS clock after it jumped back
        # whether the ROS clock is sim time (use_sim_time), looked at again at 10 Hz: rclpy's look takes the clock's
        # handle, and a look per recorded message was a tenth of a fast rig's intake
        self._sim_time = self.get_clock().ros_time_is_active
        self.watchdog = Watchdog(self.stale_timeout)
        self._stale: str | None = None  # why the sim's data is stale (GEAR DATA STALE shown), None while fresh
        self._indication: tuple[list[Light], list[str]] | None = None
        self._unmatched_before: set[str] = set()  # recorded topics with an unmatched publisher at the last look
        self._events_pub = self.create_publisher(LockEvent, names.LOCK_EVENTS, 10)
        self._report_pub = self.create_publisher(ExtensionReport, names.REPORT, LATCHED)
        self._indication_pub = self.create_publisher(GearIndication, names.INDICATION, LATCHED_STATE)
        self._diag_pub = self.create_publisher(DiagnosticArray, names.DIAGNOSTICS, 10)
        # the intake's thread and the executor's (the record service) take turns under this lock
        self._lock = threading.RLock()
        # the executor raises what ended the intake's thread (the node then stops, saying why)
        intake_failed = self.create_guard_condition(lambda: self._intake.check())
        # what this node publishes is recorded as it publishes it
        taken = [(topic, msg_class) for topic, msg_class in RECORDED_TOPICS.items() if topic not in OWN_TOPICS]
        self._intake = Intake(
            self,
            taken,
            SUBSCRIPTION_DEPTH,
            self._on_message,
            self._lock,
            on_failure=intake_failed.trigger,
            min_interval=SIM_TIME_INTAKE_INTERVAL if self._sim_time else INTAKE_INTERVAL,
        )
        self.create_service(Record, names.RECORD, self._on_record)
        # The periodic work runs on the intake's thread (it wakes for the states anyway), on the monotonic clock:
        # under sim time a ROS-clock timer would race in fast mode and stop in lockstep.
        self._intake.every(INDICATION_PERIOD, self._on_period)
        self._intake.every(DIAGNOSTICS_PERIOD, self._publish_diagnostics)
        if record_at_start:
            try:
                self.start_recording(Path(bag_path).expanduser() if bag_path else None)
            except (OSError, RecorderError) as err:
                key, value = ("bag_path", bag_path) if bag_path else ("bag_dir", str(self.bag_dir))
                raise StartupError(f"parameter {key} = {value!r}: cannot record there ({err})") from None
        self._intake.start()

    # ----- parameters -----------------------------------------------------------------------------
    def _declare_limits(self) -> dict[str, GearLimits]:
        arrays = {}
        for spec in LIMIT_FIELDS:
            default = [getattr(DEFAULT_LIMITS[g], spec.name) for g in GEAR_IDS]
            text = f"{spec.description}, per gear in the order {', '.join(GEAR_IDS)}"
            arrays[spec.name] = declare_numbers(self, spec.name, default, spec.low, spec.high, spec.unit, text)
        limits = {}
        for index, gear_id in enumerate(GEAR_IDS):
            try:
                limits[gear_id] = GearLimits(**{name: values[index] for name, values in arrays.items()})
            except LimitsError as err:
                raise StartupError(f"parameter {err} (index {index}, {gear_id})") from None
        return limits

    # ----- recording ------------------------------------------------------------------------------
    def start_recording(self, path: Path | None) -> Path:
        """Start a new recording (at ``path``, or a timestamped one under bag_dir), then close the current one. A
        new one that cannot start (RecorderError, OSError) leaves the current one recording: closed first, a bad
        path in a record request ended the recording for good."""
        if path is None:
            stamp = datetime.now(UTC).strftime("%Y%m%dT%H%M%S_%f")
            path = self.bag_dir / f"freefall_{stamp}"
        recorder = BagRecorder(
            path, storage=self.storage, split_duration=self.split_duration, split_size=int(self.split_size * 2**20)
        )
        self.stop_recording()
        for topic in RECORDED_TOPICS:
            recorder.add_topic(self.resolve_topic_name(topic), names.TOPIC_TYPES[topic], self._offered_qos(topic))
        self.recorder = recorder
        self._publish_diagnostics()  # the limits in force go into every recording from its start
        self.get_logger().info(f"recording to {path} ({self.storage})")
        return path

    def stop_recording(self) -> Path | None:
        """Close the current recording, if any; returns its path."""
        recorder, self.recorder = self.recorder, None
        if recorder is None:
            return None
        recorder.close()
        self.get_logger().info(f"recording closed: {recorder.path}")
        return recorder.path

    def _on_record(self, request: Record.Request, response: Record.Response) -> Record.Response:
        with self._lock:
            return self._record_request(request, response)

    def _record_request(self, request: Record.Request, response: Record.Response) -> Record.Response:
        try:
            if request.start:
                path = self.start_recording(Path(request.path).expanduser() if request.path else None)
                response.success, response.message, response.path = True, "recording", str(path)
            else:
                path = self.stop_recording()
                response.success = path is not None
                response.message = "stopped" if path else "was not recording"
                response.path = str(path or "")
        except (OSError, RecorderError) as err:
            still = f"; still recording to {self.recorder.path}" if self.recorder is not None else ""
            response.success, response.message = False, f"cannot record: {err}{still}"
        return response

    def _offered_qos(self, topic: str) -> list[dict[str, Any]]:
        """The QoS profiles the publishers of ``topic`` offer now (rosbag2's form)."""
        return [qos_of(info.qos_profile) for info in self.get_publishers_info_by_topic(self.resolve_topic_name(topic))]

    def _log_time(self) -> int:
        """Log time of the next message (ns): the ROS clock, except under sim time (fast and lockstep modes): the
        newest state's stamp (0 before the first), so that each state is logged at its own tick however far this
        node trails the sim (its ``/clock`` reader runs ahead of the state reader: a message logged at the clock
        before the first state pushed that state's log time up to 0.16 s later). Strictly increasing; when the
        clock goes back (a restarted sim's time starts again at 0) the recording goes on from where it was,
        keeping the new messages' spacing."""
        if self._sim_time:
            now = self._state_time_ns if self._state_time_ns is not None else 0
        else:
            now = self.get_clock().now().nanoseconds
        now += self._clock_offset
        if now <= self._last_ts:
            if now < self._last_ts - CLOCK_JUMP:
                self._clock_offset += self._last_ts - now  # the clock jumped back
            now = self._last_ts + 1
        self._last_ts = now
        return now

    def _publish(self, publisher: Publisher, topic: str, msg: object) -> None:
        """Publish one of this node's own messages, and record it (at its publish time)."""
        publisher.publish(msg)
        if self.recorder is not None:
            self._record(topic, serialize_message(msg), None)

    def _record(self, topic: str, data: bytes, publish_time_ns: int | None) -> None:
        recorder = self.recorder
        if recorder is None:
            return
        resolved = self._resolved[topic]  # a bag holds the names as they resolve (in the node's namespace)
        if not recorder.topics[resolved].count:  # the publishers known at the topic's first message
            recorder.add_topic(resolved, names.TOPIC_TYPES[topic], self._offered_qos(topic))
        log_time = self._log_time()
        recorder.write(resolved, log_time, data, publish_time_ns or log_time)

    def _on_message(self, topic: str, data: bytes, sent_ns: int) -> None:
        """Record one message of a recorded topic and hand what the checks read to the monitor."""
        if topic == names.DIAGNOSTICS and b"freefall_monitor" in data:  # our own, recorded as published
            array = deserialize_message(data, DiagnosticArray)
            if any(status.hardware_id == names.MONITOR_NODE for status in array.status):
                return
        state = self._decode(data, names.TOPIC_TYPES[topic]) if topic == names.RIG_STATE else None
        if state is not None:
            self._state_time_ns = nanoseconds(state.header.stamp)
        self._record(topic, data, sent_ns)
        if state is not None:
            self._on_state(state)
        elif topic == names.CMD_RELEASE:
            self._on_release(deserialize_message(data, ReleaseCommand))
        elif topic == names.HEARTBEAT:
            self._on_heartbeat(deserialize_message(data, SimHeartbeat))

    # ----- checks ---------------------------------------------------------------------------------
    def _on_release(self, msg: ReleaseCommand) -> None:
        self.monitor.release_commanded(msg, list(msg.gear_ids))

    def _on_heartbeat(self, msg: SimHeartbeat) -> None:
        self.watchdog.heartbeat(time.monotonic(), Activity(msg.activity), msg.detail)

    def _on_state(self, state: State) -> None:
        self.watchdog.state_arrived(time.monotonic())
        judgement = self.monitor.update(state)
        for verdict in judgement.lock_events:
            self._publish(self._events_pub, names.LOCK_EVENTS, lock_event_msg(verdict, ros_time(state.header.stamp)))
            self.get_logger().info(f"{verdict.gear_id}: {verdict.detail}")
        self._check_liveness()
        indication = (judgement.lights, judgement.messages)
        if indication != self._indication:
            self._indication = indication
            self._publish_indication()
        if judgement.report is not None:  # last: what the report sums up (events, indication) is out before it
            self._publish_report(judgement.report, ros_time(state.header.stamp))

    def _publish_report(self, report: Report, stamp: Time) -> None:
        msg = ExtensionReport(
            events=[lock_event_msg(v, stamp) for v in report.verdicts],
            failed_gear_ids=report.failed_gear_ids,
            passed=report.passed,
            summary=report.summary,
            outcome=int(report.outcome),
        )
        msg.header.stamp = stamp
        self._publish(self._report_pub, names.REPORT, msg)
        self.get_logger().info(f"report: {report.summary}")

    def _publish_indication(self) -> None:
        if self._indication is None:
            return
        lights, messages = self._indication
        msg = GearIndication(
            lights=[int(light) for light in lights], messages=messages + ([GEAR_DATA_STALE] if self._stale else [])
        )
        last = self.monitor.last_state
        msg.header.stamp = ros_time(last.header.stamp) if last is not None else Time()
        self._publish(self._indication_pub, names.INDICATION, msg)

    def _on_period(self) -> None:
        """10 Hz: the watchdog's look at the sim, the indication (also published at every change), and whether
        the ROS clock is sim time."""
        self._sim_time = self.get_clock().ros_time_is_active
        if not self._check_liveness():
            self._publish_indication()

    def _check_liveness(self) -> bool:
        """GEAR DATA STALE and an ERROR when the sim's data stops (a sim that waits on purpose is alive); True
        when that changed (the indication and the diagnostics are then published)."""
        problem = self.watchdog.problem(time.monotonic())
        if problem == self._stale:
            return False
        if problem is None:
            self.get_logger().info("freefall_sim is alive again")
        else:
            self.get_logger().error(problem)
        self._stale = problem
        self._publish_indication()
        self._publish_diagnostics()
        return True

    def _publish_diagnostics(self) -> None:
        if self.monitor.last_state is None:
            watchdog = DiagnosticStatus(level=DiagnosticStatus.WARN, message="no /freefall/state yet")
        elif self._stale:
            watchdog = DiagnosticStatus(level=DiagnosticStatus.ERROR, message=self._stale)
        else:
            watchdog = DiagnosticStatus(level=DiagnosticStatus.OK, message="freefall_sim alive")
        watchdog.name, watchdog.hardware_id = f"{names.MONITOR_NODE}: watchdog", names.MONITOR_NODE
        recorder = self.recorder
        # a publisher discovered and still not matched at the previous look: its QoS is incompatible
        unmatched = self._intake.unmatched()
        lost = [f"{t} from {d - m} of {d} publishers" for t, (d, m) in unmatched.items() if t in self._unmatched_before]
        self._unmatched_before = set(unmatched)
        recording = DiagnosticStatus(
            level=DiagnosticStatus.WARN if lost else DiagnosticStatus.OK,
            name=f"{names.MONITOR_NODE}: recording",
            hardware_id=names.MONITOR_NODE,
            message=(f"recording to {recorder.path}" if recorder else "not recording")
            + (f"; not receiving (incompatible QoS) {', '.join(lost)}" if lost else ""),
            values=[KeyValue(key=t, value=str(n)) for t, n in (recorder.counts.items() if recorder else [])],
        )
        limits = DiagnosticStatus(
            level=DiagnosticStatus.OK,
            name=LIMITS_STATUS,
            hardware_id=names.MONITOR_NODE,
            message="limits in force",
            values=[KeyValue(key=k, value=v) for k, v in limits_status_values(self.monitor.limits).items()],
        )
        array = DiagnosticArray(status=[watchdog, recording, limits])
        array.header.stamp = self._stamp_now()
        self._publish(self._diag_pub, names.DIAGNOSTICS, array)

    def _stamp_now(self) -> Time:
        """The time now: the ROS clock, except under sim time once a state came: the last state's stamp, as the
        indication's (the ROS clock, set by rclpy's /clock reader when the executor wakes, is then up to
        EXECUTOR_WAKE_INTERVAL of wall time old: a second of a fast sim's time)."""
        last = self.monitor.last_state
        if self._sim_time and last is not None:
            return ros_time(last.header.stamp)
        return self.get_clock().now().to_msg()

    def destroy_node(self) -> None:
        """Stop the intake, judge and record what it received and had not taken yet (a fast sim, stopped first, is
        up to fast_max_lead ahead: its last ticks wait in the readers), close the bag (quietly: at shutdown the
        log's publisher may be gone), then the node; the bag is closed whatever the last messages do. An intake
        whose thread failed is not drained: its handler failed, and it failing again hid why the node stops."""
        self._intake.stop()
        try:
            if self.context.ok() and self._intake.failure is None:
                self._intake.drain()
        finally:
            recorder, self.recorder = self.recorder, None
            if recorder is not None:
                recorder.close()
            super().destroy_node()


def main(args: list[str] | None = None) -> NoReturn:
    """Console entry point (``ros2 run freefall_monitor monitor_node``, ``freefall node monitor``)."""
    run_node_process(MonitorNode, names.MONITOR_NODE, args, EXECUTOR_WAKE_INTERVAL)


if __name__ == "__main__":
    main()
