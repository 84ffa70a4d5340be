"""``freefall_monitor``: judges each extension, shows the cockpit gear indication, records the bag.

A thin adapter: the judgement is :mod:`freefall_monitor.checks` (pure), the recording
:mod:`freefall_monitor.recorder` (rosbags). Every recorded topic is subscribed raw (CDR bytes go into the bag
without a decode); ``/freefall/state`` and the release commands are also decoded for the checks, in the same
callback and in the same order as they are written, so a replay of the bag sees exactly what the node saw.
"""

from __future__ import annotations

import math
import time
from datetime import datetime, timezone
from pathlib import Path

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from freefall_interfaces.msg import (
    ExtensionReport,
    FaultCommand,
    FlightCondition,
    GearIndication,
    LockEvent,
    ReleaseCommand,
    RigState,
)
from freefall_interfaces.srv import Record
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from freefall_monitor.checks import (
    DEFAULT_LIMITS,
    GEAR_DATA_STALE,
    LIMITS_STATUS,
    ExtensionJudge,
    GearIndicator,
    GearLimits,
    GearVerdict,
    Report,
    release_time_of,
)
from freefall_monitor.recorder import BagRecorder
from freefall_sim import names
from freefall_sim.ros_common import StartupError, run_node, time_msg

# Every recorded topic and its message class (the ROS type names are names.TOPIC_TYPES).
RECORDED_TOPICS = {names.RIG_STATE: RigState, names.JOINT_STATES: JointState, names.CLOCK: Clock,
                   names.DIAGNOSTICS: DiagnosticArray, names.CMD_RELEASE: ReleaseCommand,
                   names.CMD_FLIGHT_CONDITION: FlightCondition, names.CMD_FAULT: FaultCommand,
                   names.LOCK_EVENTS: LockEvent, names.REPORT: ExtensionReport, names.INDICATION: GearIndication}
INDICATION_PERIOD = 0.1  # s (10 Hz), plus at every change
WATCHDOG_PERIOD = 0.1  # s
# Reader history per topic: a fast-mode sim outruns this Python node in bursts (and the machine may be busy);
# a deep history absorbs them, so that every tick reaches the checks and the bag (a test counts them).
SUBSCRIPTION_DEPTH = 10_000
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)


def lock_event_msg(verdict: GearVerdict, stamp: Time) -> LockEvent:
    """A verdict as the contract's LockEvent."""
    msg = LockEvent(gear_id=verdict.gear_id, release_time=time_msg(verdict.release_time),
                    lock_time=time_msg(verdict.lock_time) if verdict.locked else Time(),
                    extension_time=verdict.extension_time, kinetic_energy_at_lock=verdict.kinetic_energy_at_lock,
                    peak_angular_velocity=verdict.peak_angular_velocity, peak_pressure=verdict.peak_pressure,
                    time_ok=verdict.time_ok, energy_ok=verdict.energy_ok, detail=verdict.detail)
    msg.header.stamp = stamp
    return msg


class MonitorNode(Node):
    """The rig's judge, indicator and recorder."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__(names.MONITOR_NODE, **kwargs)
        limits = self._declare_limits()
        self.stale_timeout = self._number("stale_timeout", 1.0, 0.05, 60.0, "s without /freefall/state before "
                                          "the watchdog trips")
        disagree = self._number("disagree_time", 2.0, 0.0, 60.0, "s a gear sensor may disagree with the position")
        self.split_duration = self._number("split_duration", 60.0, 1.0, 86400.0, "s per bag part")
        self.split_size = self._number("split_size", 256.0, 1.0, 1e5, "MiB per bag part (mcap)")
        self.bag_dir = Path(self.declare_parameter("bag_dir", "freefall_bags", ParameterDescriptor(
            description="directory for new recordings", read_only=True)).value).expanduser()
        self.storage = self.declare_parameter("storage", "mcap", ParameterDescriptor(
            description="bag storage: mcap | sqlite3", read_only=True)).value
        if self.storage not in ("mcap", "sqlite3"):
            raise StartupError(f"parameter storage = {self.storage!r}: allowed mcap, sqlite3")
        record_at_start = self.declare_parameter("record", True, ParameterDescriptor(
            description="start recording at node start", read_only=True)).value
        self.judge = ExtensionJudge(limits)
        self.indicator = GearIndicator(limits, disagree)
        self.recorder: BagRecorder | None = None
        self._last_ts = 0
        self._last_state: RigState | None = None
        self._last_state_arrival: float | None = None
        self._stale = False
        self._indication: tuple[list[int], list[str]] | None = None
        self._events_pub = self.create_publisher(LockEvent, names.LOCK_EVENTS, 10)
        self._report_pub = self.create_publisher(ExtensionReport, names.REPORT, LATCHED)
        self._indication_pub = self.create_publisher(GearIndication, names.INDICATION, 10)
        self._diag_pub = self.create_publisher(DiagnosticArray, names.DIAGNOSTICS, 10)
        for topic, msg_class in RECORDED_TOPICS.items():
            qos = LATCHED if topic == names.REPORT else SUBSCRIPTION_DEPTH
            self.create_subscription(msg_class, topic, self._recorder_callback(topic), qos, raw=True)
        self.create_service(Record, names.RECORD, self._on_record)
        self.create_timer(INDICATION_PERIOD, self._publish_indication)
        self.create_timer(WATCHDOG_PERIOD, self._watchdog)
        self.create_timer(1.0, self._publish_diagnostics)
        if record_at_start:
            self.start_recording(None)

    # ----- parameters -----------------------------------------------------------------------------
    def _number(self, name: str, default: float, low: float, high: float, text: str) -> float:
        value = self.declare_parameter(name, default, ParameterDescriptor(
            description=text, dynamic_typing=True, read_only=True)).value
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                math.isfinite(value) and low <= value <= high):
            raise StartupError(f"parameter {name} = {value!r}: allowed [{low:g}, {high:g}]")
        return float(value)

    def _declare_limits(self) -> dict[str, GearLimits]:
        arrays = {}
        for field in ("max_extension_time", "lock_energy_min", "lock_energy_max"):
            default = [getattr(DEFAULT_LIMITS[g], field) for g in names.GEAR_IDS]
            unit = "s" if field == "max_extension_time" else "J"
            value = list(self.declare_parameter(field, default, ParameterDescriptor(
                description=f"{field} ({unit}) per gear, in gear order {', '.join(names.GEAR_IDS)}",
                read_only=True)).value)
            if len(value) != len(names.GEAR_IDS) or not all(
                    isinstance(v, (int, float)) and math.isfinite(v) and v >= 0 for v in value):
                raise StartupError(f"parameter {field} = {value!r}: three finite values >= 0 ({unit}), one per "
                                   f"gear in the order {', '.join(names.GEAR_IDS)}")
            arrays[field] = [float(v) for v in value]
        limits = {}
        for index, gear_id in enumerate(names.GEAR_IDS):
            low, high = arrays["lock_energy_min"][index], arrays["lock_energy_max"][index]
            if low > high:
                raise StartupError(f"parameter lock_energy_min[{index}] ({low:g} J) is above lock_energy_max[{index}] "
                                   f"({high:g} J) for {gear_id}")
            limits[gear_id] = GearLimits(arrays["max_extension_time"][index], low, high)
        return limits

    # ----- recording ------------------------------------------------------------------------------
    def start_recording(self, path: Path | None) -> Path:
        """Start a new recording (at ``path``, or a timestamped one under bag_dir); stops the current one."""
        self.stop_recording()
        if path is None:
            stamp = datetime.now(timezone.utc).strftime("%Y%m%dT%H%M%S_%f")
            path = self.bag_dir / f"freefall_{stamp}"
        recorder = BagRecorder(path, storage=self.storage, split_duration=self.split_duration,
                               split_size=int(self.split_size * 2**20))
        for topic in RECORDED_TOPICS:
            recorder.add_topic(topic, names.TOPIC_TYPES[topic])
        self.recorder = recorder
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
        try:
            if request.start:
                path = self.start_recording(Path(request.path).expanduser() if request.path else None)
                response.success, response.message, response.path = True, "recording", str(path)
            else:
                path = self.stop_recording()
                response.success = path is not None
                response.message = "stopped" if path else "was not recording"
                response.path = str(path or "")
        except (OSError, ValueError) as err:
            response.success, response.message = False, f"cannot record: {err}"
        return response

    def _recorder_callback(self, topic: str):  # noqa: ANN202 - rclpy callback
        def callback(data: bytes) -> None:
            if self.recorder is not None:
                now = self.get_clock().now().nanoseconds
                self._last_ts = max(now, self._last_ts + 1)  # strictly increasing: replay keeps this order
                self.recorder.write(topic, self._last_ts, data)
            if topic == names.RIG_STATE:
                self._on_state(deserialize_message(data, RigState))
            elif topic == names.CMD_RELEASE:
                self._on_release(deserialize_message(data, ReleaseCommand))
        return callback

    # ----- checks ---------------------------------------------------------------------------------
    def _on_release(self, msg: ReleaseCommand) -> None:
        if self._last_state is not None:
            pulled = release_time_of(msg, self._last_state)
            self.judge.command_release(pulled, list(msg.gear_ids))
            self.indicator.command_release(pulled, list(msg.gear_ids))

    def _on_state(self, state: RigState) -> None:
        self._last_state = state
        self._last_state_arrival = time.monotonic()
        resets = self.judge.resets
        finished, report = self.judge.update(state)
        if self.judge.resets != resets:  # the rig was reset: so is the indication
            self.indicator.reset()
        for verdict in finished:
            self._events_pub.publish(lock_event_msg(verdict, state.header.stamp))
            self.get_logger().info(f"{verdict.gear_id}: {verdict.detail}")
        if report is not None:
            self._publish_report(report, state.header.stamp)
        indication = self.indicator.update(state)
        if self._stale:
            self._stale = False
            self.get_logger().info("/freefall/state is back")
        if indication != self._indication:
            self._indication = indication
            self._publish_indication()

    def _publish_report(self, report: Report, stamp: Time) -> None:
        msg = ExtensionReport(events=[lock_event_msg(v, stamp) for v in report.verdicts],
                              failed_gear_ids=report.failed_gear_ids, passed=report.passed, summary=report.summary)
        msg.header.stamp = stamp
        self._report_pub.publish(msg)
        self.get_logger().info(f"report: {report.summary}")

    def _publish_indication(self) -> None:
        if self._indication is None:
            return
        lights, messages = self._indication
        msg = GearIndication(lights=lights, messages=messages + ([GEAR_DATA_STALE] if self._stale else []))
        msg.header.stamp = self._last_state.header.stamp if self._last_state is not None else Time()
        self._indication_pub.publish(msg)

    def _watchdog(self) -> None:
        if self._last_state_arrival is None or self._stale:
            return
        if time.monotonic() - self._last_state_arrival > self.stale_timeout:
            self._stale = True
            self.get_logger().error(f"/freefall/state stale for more than {self.stale_timeout:g} s")
            self._publish_indication()
            self._publish_diagnostics()

    def _publish_diagnostics(self) -> None:
        if self._last_state_arrival is None:
            watchdog = DiagnosticStatus(level=DiagnosticStatus.WARN, message="no /freefall/state yet")
        elif self._stale:
            watchdog = DiagnosticStatus(level=DiagnosticStatus.ERROR,
                                        message=f"/freefall/state stale for more than {self.stale_timeout:g} s")
        else:
            watchdog = DiagnosticStatus(level=DiagnosticStatus.OK, message="/freefall/state fresh")
        watchdog.name, watchdog.hardware_id = f"{names.MONITOR_NODE}: watchdog", names.MONITOR_NODE
        recorder = self.recorder
        recording = DiagnosticStatus(
            level=DiagnosticStatus.OK, name=f"{names.MONITOR_NODE}: recording", hardware_id=names.MONITOR_NODE,
            message=f"recording to {recorder.path}" if recorder else "not recording",
            values=[KeyValue(key=t, value=str(n)) for t, n in (recorder.counts.items() if recorder else [])])
        limits = DiagnosticStatus(
            level=DiagnosticStatus.OK, name=LIMITS_STATUS, hardware_id=names.MONITOR_NODE, message="limits in force",
            values=[KeyValue(key=f"{g}.{f}", value=repr(getattr(lim, f))) for g, lim in self.judge.limits.items()
                    for f in ("max_extension_time", "lock_energy_min", "lock_energy_max")])
        array = DiagnosticArray(status=[watchdog, recording, limits])
        array.header.stamp = self.get_clock().now().to_msg()
        self._diag_pub.publish(array)

    def destroy_node(self) -> None:
        """Close the bag (quietly: at shutdown the log's publisher may be gone), then the node."""
        recorder, self.recorder = self.recorder, None
        if recorder is not None:
            recorder.close()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """Console entry point (``ros2 run freefall_monitor monitor_node``, ``freefall node monitor``)."""
    return run_node(MonitorNode, names.MONITOR_NODE, args)


if __name__ == "__main__":
    raise SystemExit(main())
