"""``freefall_sim``: the real-time simulation node (a thin ROS adapter around :mod:`freefall_sim.rig_core`).

Modes (parameter ``mode``):

- ``realtime``: a stepping thread ticks at ``publish_rate`` against the wall clock scaled by
  ``real_time_factor``. Tick k is due at ``start + k / (rate * factor)``; a late tick is caught up at once (no
  drift) and counted as an overrun on ``/diagnostics``. Stamps are the node's clock.
- ``fast``: ticks back to back, as fast as the machine and the monitor allow: the sim keeps within
  ``fast_max_lead`` s of sim time of the last state ``freefall_monitor`` has judged (the stamp of its
  ``/freefall/indication``), so the monitor and its bag see every tick; with no monitor, or one silent for
  ``MONITOR_PATIENCE``, it runs free. Publishes ``/clock`` with the sim time, and stamps are sim time.
- ``lockstep``: ticks only when ``/freefall_sim/step`` asks; publishes ``/clock``; stamps are sim time.

Every tick publishes ``/freefall/state`` and ``/joint_states`` with the same stamp; ``/freefall/heartbeat`` says
at 10 Hz of wall time what the sim is doing (ticking, waiting for a step or for the monitor, stopped on an
error), so a monitor tells a sim that waits on purpose from one that died. An error in the stepping (the
solver cannot go on) stops the ticking with an ERROR on ``/diagnostics`` naming it; ``/freefall_sim/reset``
starts it again. Commands are validated in
the subscription callback (a bad one is rejected whole, logged and reported on ``/diagnostics``) and applied at
the start of the next tick. A command whose header stamp lies in the future (sim time in fast/lockstep, the
node's clock in realtime) waits for that time: scripted scenarios are then exact in every mode. The reset is
both: ``/freefall/cmd/reset`` at its stamp, the reset service at the next tick (and it clears what was scheduled).
"""

from __future__ import annotations

import os
import statistics
import threading
import time
import uuid
from collections import deque
from collections.abc import Callable
from typing import NoReturn

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from visualization_msgs.msg import MarkerArray

from freefall_common import names
from freefall_common.gears import GEAR_IDS, Phase
from freefall_common.outcomes import Activity
from freefall_common.ros import (
    LATCHED_STATE,
    TICK_HISTORY_DEPTH,
    StartupError,
    declare_choice,
    declare_flag,
    declare_number,
    declare_text,
    number_problem,
    refuse_unknown_overrides,
    run_node_process,
    subscribers_matched,
    time_msg,
    unknown_parameter,
)
from freefall_common.stamps import seconds
from freefall_common.threads import NamedThread
from freefall_interfaces.msg import (
    FaultCommand,
    GearIndication,
    ReleaseCommand,
    ResetCommand,
    RigState,
    SimHeartbeat,
)
from freefall_interfaces.msg import FlightCondition as FlightConditionMsg
from freefall_interfaces.srv import Hold, Step
from freefall_sim.messages import (
    MARKER_RATE,
    GearDrawing,
    JointStates,
    RigStates,
    SimClock,
    status,
)
from freefall_sim.model import GearOutputs, ParameterError, cross_check, load_parameters
from freefall_sim.model.extension import warm_up
from freefall_sim.model.params import ParameterSet
from freefall_sim.pacing import MonitorPace, RealtimeSchedule, paced_lead
from freefall_sim.rig_core import (
    Command,
    CommandRejected,
    Release,
    Reset,
    RigCore,
    validate_fault,
    validate_flight_condition,
)

QOS_DEPTH = 10  # contract: reliable, keep-last 10
DIAGNOSTICS_PERIOD = 1.0  # s of wall time
MAX_STEP_TICKS = 1_000_000
# Fast mode keeps pace with the monitor (its indications carry the stamp of the last state it judged, at 10 Hz of
# wall time and at every change): a Python monitor handles ~3 messages a tick at well under the sim's ~2000
# ticks/s, and a queue that grows without end first slows it further, then loses ticks. A monitor whose
# indications stop for this long is taken as gone, and the sim runs free.
MONITOR_PATIENCE = 1.0  # s of wall time
# s of wall time between looks at the monitor's progress (fast mode waiting for it) and, ten times as long, at a
# hold; a resume, an indication of the monitor's and a stop end the wait at once (_nap)
FAST_MODE_WAIT = 1e-3
HEARTBEAT_PERIOD = 0.1  # s of wall time
# At a stop, how long the readers get to acknowledge what was published (s of wall time): rmw_fastrtps sends
# from a thread of its own, which trails a fast sim, and a stop cut the unsent tail (up to ~1.8 s of sim time
# of /clock, in 2 of 28 test runs two at a time) off the monitor's bag.
DELIVERY_TIMEOUT = 2.0
STEPPING_THREAD = "freefall-sim-stepper"  # the thread that ticks (NamedThread: "sim-stepper" at the OS level)
MARKER_PERIOD_NS = round(1e9 / MARKER_RATE)  # ns of the rig's clock between gear markers
REAL_TIME_FACTOR = ("real_time_factor", 1.0, 0.01, 100.0, "1")  # name, default, range, unit (changes at run time)
# SCHED_FIFO priority of the realtime stepping thread: above every normally scheduled process (a busy machine
# does not delay a tick: p99 lateness 4.1 -> 0.5 ms beside two CPU hogs on two cores), below the kernel's
# interrupt threads (50). Only that thread: it sleeps between ticks, and the node's other threads (executor,
# DDS) may be busy without starving the machine.
REALTIME_PRIORITY = ("realtime_priority", 40, 0, 98, "")  # name, default, range, unit (0: normal scheduling)


class SimNode(Node):
    """The rig's simulation node."""

    def __init__(self, **kwargs: object) -> None:
        # Undeclared names reach the set-parameters callbacks, which refuse them naming them (rclpy would say
        # only "not declared"); overrides of undeclared names are refused at start.
        super().__init__(names.SIM_NODE, allow_undeclared_parameters=True, **kwargs)
        self.mode = declare_choice(self, "mode", names.REALTIME, names.MODES, "stepping")
        self.rate = declare_number(self, "publish_rate", 100.0, 1.0, 1000.0, "Hz", "ticks (and states) per second")
        self.real_time_factor = declare_number(
            self, *REAL_TIME_FACTOR, "sim seconds per wall second (realtime mode)", read_only=False
        )
        self.realtime_priority = declare_number(
            self,
            *REALTIME_PRIORITY,
            "realtime mode: SCHED_FIFO priority of the stepping thread, so that other processes do not delay its "
            "ticks; 0 = normal scheduling; where the system refuses it, a warning and normal scheduling",
        )
        if not self.realtime_priority.is_integer():
            low, high = REALTIME_PRIORITY[2:4]
            raise StartupError(
                f"parameter realtime_priority = {self.realtime_priority!r}: a whole number in [{low}, {high}]"
            )
        self._priority_in_force = 0  # the stepping thread's SCHED_FIFO priority (0: normal scheduling)
        self._scheduling = "normal"  # the same in words, with why when the system refused the priority
        self.fast_max_lead = declare_number(
            self,
            "fast_max_lead",
            10.0,
            0.0,
            3600.0,
            "s",
            "fast mode: most sim time ahead of the monitor's last judged state, at most half the tick topics' "
            f"history ({TICK_HISTORY_DEPTH // 2} ticks); 0 = run free",
        )
        self.wait_for_monitor = declare_flag(
            self,
            "wait_for_monitor",
            False,
            "tick only once freefall_monitor subscribes to the tick topics, so its recording starts at the first "
            "tick (lockstep: the first step is refused until then)",
        )
        params_file = declare_text(
            self,
            "model_params_file",
            "",
            "model parameter YAML (layout of config/nominal.yaml); empty = the packaged nominal set",
        )
        try:
            base = load_parameters(params_file or None)
        except ParameterError as err:
            raise StartupError(f"model_params_file: {err}") from None
        params = self._declare_model_parameters(base)
        refuse_unknown_overrides(self)
        self.core = RigCore(params, 1.0 / self.rate)
        warm_up()  # load the compiled model now, not in the tick of the first release
        self._lock = threading.Lock()
        self._scheduled: list[tuple[float, int, Command]] = []  # (due time, arrival order, command)
        self._arrivals = 0
        self._rejected = 0
        self._late = 0  # commands whose stamp had passed by more than a tick when they arrived
        self._last_rejection = ""
        self._overruns = 0
        self._lateness: deque[float] = deque(maxlen=2000)  # s, realtime ticks
        self._tick_cost: deque[float] = deque(maxlen=2000)  # s of wall time per tick
        self._stop = threading.Event()
        # set, after what it tells has changed, by a resume, an indication and a stop: ends the stepping's nap
        self._wake = threading.Event()
        self._reset_done = threading.Event()
        self._rebase = False  # set when real_time_factor changes: the realtime schedule restarts
        self._held = threading.Event()  # set by /freefall_sim/hold: no tick until it is cleared
        self._hold_at: float | None = None  # s: a hold asked for at this sim time (Hold with until)
        self._pace = MonitorPace(paced_lead(self.fast_max_lead, self.rate, TICK_HISTORY_DEPTH), MONITOR_PATIENCE)
        self._paced = 0.0  # s of wall time fast mode waited for the monitor
        self._activity = Activity.TICKING
        self._failure: str | None = None  # why the stepping stopped (then nothing ticks until a reset)
        self.session_id = uuid.uuid4().hex  # tells this run of the node from any other (RigState.session_id)
        self._release_stamps: dict[str, Time] = {}  # stamp of each released gear's release (GearState)
        self._tick_stamp = self._stamp()  # stamp of the last tick (the next release happens at it)

        depth = QOS_DEPTH if self.mode == names.REALTIME else TICK_HISTORY_DEPTH
        self._state_pub = self.create_publisher(RigState, names.RIG_STATE, depth)
        self._joint_pub = self.create_publisher(JointState, names.JOINT_STATES, depth)
        self._diag_pub = self.create_publisher(DiagnosticArray, names.DIAGNOSTICS, QOS_DEPTH)
        self._heartbeat_pub = self.create_publisher(SimHeartbeat, names.HEARTBEAT, QOS_DEPTH)
        self._clock_pub = self.create_publisher(Clock, names.CLOCK, depth) if self.mode != names.REALTIME else None
        self._marker_pub = self.create_publisher(MarkerArray, names.MARKERS, depth)
        # the tick messages are published as CDR bytes (freefall_sim.cdr): rclpy's conversion of the markers
        # alone cost 200-370 us a drawing
        self._drawing, self._joint_states, self._sim_clock = GearDrawing(), JointStates(), SimClock()
        # its templates are built here (~45 ms with rclpy's type support), not in the first tick: a realtime sim
        # that built its state encoder in its first tick started 20-24 ticks behind, overruns for the rest of its run
        self._states = RigStates(self.session_id)
        self._markers_due = 0  # ns of the rig's clock: the next gear markers are drawn at this stamp or after
        self._drawn_phases: tuple[Phase, ...] = ()  # each gear's phase as last drawn: a change is drawn at once
        self.create_subscription(ReleaseCommand, names.CMD_RELEASE, self._on_release, QOS_DEPTH)
        self.create_subscription(FlightConditionMsg, names.CMD_FLIGHT_CONDITION, self._on_flight_condition, QOS_DEPTH)
        self.create_subscription(FaultCommand, names.CMD_FAULT, self._on_fault, QOS_DEPTH)
        self.create_subscription(ResetCommand, names.CMD_RESET, self._on_reset_command, QOS_DEPTH)
        if self.mode == names.FAST and self.fast_max_lead > 0:
            self.create_subscription(GearIndication, names.INDICATION, self._on_indication, LATCHED_STATE)
        self.create_service(Trigger, names.RESET, self._on_reset)
        self.create_service(Step, names.STEP, self._on_step)
        self.create_service(Hold, names.HOLD, self._on_hold)
        self.add_pre_set_parameters_callback(self._pre_set_parameters)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        # The executor's timers publish them only while no stepping thread runs (lockstep, after a failure): a
        # stepping thread publishes them itself between ticks (see _publish_due).
        self._own_timers = (
            self.create_timer(DIAGNOSTICS_PERIOD, self._publish_diagnostics),
            self.create_timer(HEARTBEAT_PERIOD, self._publish_heartbeat),
        )
        self._diagnostics_due = self._heartbeat_due = 0.0  # time.monotonic() of their next publication
        self._thread: threading.Thread | None = None
        # Logged before the stepping starts: rclpy's first log call resolves the real path of every imported
        # module (thousands of lstat calls), and each call gives up the GIL, which a fast stepping thread then
        # holds for up to the interpreter's switch interval (5 ms): logged after it, the node took 10-50 s to
        # finish starting, its executor (commands, services, Ctrl-C) idle all that time.
        self.get_logger().info(f"{self.mode} mode, {self.rate:g} Hz, parameters {params.origin}")
        self._start_stepping()

    # ----- parameters -----------------------------------------------------------------------------
    def _declare_model_parameters(self, base: ParameterSet) -> ParameterSet:
        """Every model parameter as a ROS parameter (descriptor: unit, range, source); returns the set in force
        after command-line overrides, validated."""
        values = {}
        for key, p in base.items():
            if isinstance(p.value, float):
                descriptor = ParameterDescriptor(
                    description=f"{p.unit}; {p.source}",
                    dynamic_typing=True,
                    additional_constraints=f"allowed {p.allowed}",
                    floating_point_range=[FloatingPointRange(from_value=p.minimum, to_value=p.maximum)],
                )
            else:
                descriptor = ParameterDescriptor(description=p.source, additional_constraints=f"allowed {p.allowed}")
            try:
                values[key] = self.declare_parameter(key, p.value, descriptor).value
            except ParameterException:  # an override rclpy refuses (type, range): say it in the model's words
                values[key] = self._parameter_overrides[key].value
        try:
            params = base.with_values(values, "ROS parameter", text=False)
            cross_check(params)
        except ParameterError as err:
            raise StartupError(str(err)) from None
        return params

    def _parameter_problem(self, changes: list[Parameter]) -> str | None:
        """Why a run-time change of these parameters is refused (None: allowed). Numbers only (a string is
        refused, not converted), in range, physical now (hardware changes only with every gear up-locked)."""
        model = {}
        for p in changes:
            if p.name in self.core.params:
                model[p.name] = p.value
            elif p.name == REAL_TIME_FACTOR[0]:
                problem = number_problem(p.name, p.value, *REAL_TIME_FACTOR[2:])
                if problem:
                    return problem
            elif p.name in self._parameters:
                return f"{p.name} is read-only (set it at start: -p {p.name}:=VALUE)"
            else:
                return unknown_parameter(self, p.name)
        if model:
            try:
                self.core.validate_parameters(model)
            except CommandRejected as err:
                return str(err)
        return None

    def _pre_set_parameters(self, changes: list[Parameter]) -> list[Parameter]:
        """Count and report every refused change, also those rclpy itself refuses (read-only, range)."""
        with self._lock:
            problem = self._parameter_problem(changes)
        if problem:
            self._reject(f"parameter change refused: {problem}")
        return changes

    def _on_set_parameters(self, changes: list[Parameter]) -> SetParametersResult:
        with self._lock:
            problem = self._parameter_problem(changes)
            if problem:  # counted by _pre_set_parameters
                return SetParametersResult(successful=False, reason=problem)
            model = {p.name: p.value for p in changes if p.name in self.core.params}
            if model:
                self.core.submit(self.core.validate_parameters(model))
        for p in changes:
            if p.name == REAL_TIME_FACTOR[0]:
                self.real_time_factor = float(p.value)
                self._rebase = True
        return SetParametersResult(successful=True)

    # ----- commands -------------------------------------------------------------------------------
    def _accept(self, what: str, stamp: Time, build: Callable[[], Command]) -> None:
        """Validate a command and schedule it (or reject it, logged and on /diagnostics)."""
        try:
            with self._lock:
                command = build()
                due, now = seconds(stamp), self._now()
                self._arrivals += 1
                if due <= now:
                    if due > 0.0 and now - due > self.core.tick_period:  # stamped for a time already past
                        self._late += 1
                        self.get_logger().warning(
                            f"{what} stamped for {due:.3f} s arrived at {now:.3f} s: applied at the next tick, late"
                        )
                    self.core.submit(command)
                else:
                    self._scheduled.append((due, self._arrivals, command))
                    self._scheduled.sort(key=lambda item: item[:2])
        except CommandRejected as err:
            self._reject(f"{what} rejected: {err}")

    def _on_release(self, msg: ReleaseCommand) -> None:
        self._accept("release", msg.header.stamp, lambda: self.core.validate_release(list(msg.gear_ids)))

    def _on_flight_condition(self, msg: FlightConditionMsg) -> None:
        self._accept("flight condition", msg.header.stamp, lambda: validate_flight_condition(msg))

    def _on_fault(self, msg: FaultCommand) -> None:
        self._accept("fault", msg.header.stamp, lambda: validate_fault(msg.gear_id, msg.fault, msg.magnitude))

    def _on_reset_command(self, msg: ResetCommand) -> None:
        self._accept("reset", msg.header.stamp, self._stamped_reset)

    def _stamped_reset(self) -> Reset:
        """A reset at a time of its own; refused while the stepping is stopped (no tick would apply it)."""
        if self._failure is not None:
            service = names.service_of(names.SIM_NODE, names.RESET)
            raise CommandRejected(f"the stepping stopped ({self._failure}): only the service {service} starts it again")
        return Reset()

    def _on_indication(self, msg: GearIndication) -> None:
        self._pace.heard(seconds(msg.header.stamp), time.monotonic())
        self._wake.set()

    def _reject(self, text: str) -> None:
        self._rejected += 1
        self._last_rejection = text
        self.get_logger().warning(text)
        self._publish_diagnostics(extra=status("commands", DiagnosticStatus.WARN, text, self._command_counts()))

    def _command_counts(self) -> dict[str, str]:
        return {"rejected": str(self._rejected), "late": str(self._late)}

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        with self._lock:
            self._scheduled.clear()
            self.core.submit(Reset())
            self._reset_done.clear()
            recovered, self._failure = self._failure, None
        if recovered:
            self.get_logger().info(f"reset after the stepping stopped ({recovered}): stepping again")
            self._start_stepping()
        if self.mode == names.LOCKSTEP or self._held.is_set():  # held: the one tick of the reset, still held
            self._guarded_tick()
        elif not self._reset_done.wait(timeout=5.0):
            response.success, response.message = False, "reset queued but no tick ran within 5 s"
            return response
        response.success = True
        response.message = f"all gears up-locked, faults cleared at sim time {self.core.time:.3f} s"
        return response

    def _on_hold(self, request: Hold.Request, response: Hold.Response) -> Hold.Response:
        """Hold (``hold`` true: now, or once the sim reaches ``until``) or resume the ticking; a scripted run sends
        its stamped commands while held, so none can arrive after its time however fast the sim runs. Lockstep
        ticks only on steps anyway."""
        until = seconds(request.until)
        if request.hold and until > 0.0:
            with self._lock:
                self._hold_at, now = until, self.core.time
            response.success, response.sim_time = True, time_msg(now)
            response.message = f"holding once at sim time {until:.3f} s (now {now:.3f} s)"
            return response
        if request.hold:
            self._held.set()
        else:
            self._held.clear()  # (a hold due at a later sim time stays due)
            self._wake.set()
        with self._lock:  # a tick in progress ends before the answer
            now = self.core.time
        response.success, response.sim_time = True, time_msg(now)
        response.message = f"{'held' if request.hold else 'ticking'} at sim time {now:.3f} s"
        return response

    def _on_step(self, request: Step.Request, response: Step.Response) -> Step.Response:
        if self.mode != names.LOCKSTEP:
            response.success, response.message = False, f"step works in lockstep mode only (mode is {self.mode})"
        elif not 1 <= request.ticks <= MAX_STEP_TICKS:
            response.success = False
            response.message = f"ticks {request.ticks}: allowed 1..{MAX_STEP_TICKS}"
        elif self._failure is not None:
            response.success = False
            response.message = f"the stepping stopped: {self._failure}; call /freefall_sim/reset to start again"
        elif self.wait_for_monitor and self.core.ticks == 0 and not self._monitor_subscribed():
            response.success = False
            response.message = "wait_for_monitor: no tick until freefall_monitor subscribes to the tick topics"
        else:
            done = 0
            while done < request.ticks and self._guarded_tick():
                done += 1
            response.success = done == request.ticks
            response.message = f"{done} tick(s)" + (
                "" if response.success else f"; the stepping stopped: {self._failure}"
            )
        response.sim_time = time_msg(self.core.time)
        return response

    # ----- stepping -------------------------------------------------------------------------------
    def _now(self) -> float:
        """The time a command stamp is compared with: sim time, or the node's clock in realtime mode."""
        if self.mode == names.REALTIME:
            return self.get_clock().now().nanoseconds * 1e-9
        return self.core.time

    def _start_stepping(self) -> None:
        """Start the stepping thread (realtime and fast modes; lockstep ticks in its step service)."""
        self._activity = Activity.WAITING_FOR_STEP if self.mode == names.LOCKSTEP else Activity.TICKING
        if self.mode != names.LOCKSTEP:
            if self._thread is not None:
                self._thread.join(timeout=5.0)
            self._thread = NamedThread(target=self._run, name=STEPPING_THREAD, daemon=True)
            self._thread.start()

    def _run(self) -> None:
        for timer in self._own_timers:
            timer.cancel()
        try:
            if not self._waited_for_monitor():
                return
            if self.mode == names.REALTIME:
                self._realtime_loop()
            else:
                self._fast_loop()
        except Exception as err:  # noqa: BLE001 - any error ends the stepping in a clear, reported state
            if self.context.ok() and not self._stop.is_set():  # not a shutdown invalidating the context
                self._fail(err)
        finally:
            # the stepping failed (not a stop, not a shutdown): the executor's timers take over until a reset
            if not self._stop.is_set() and self.context.ok():
                for timer in self._own_timers:
                    timer.reset()

    def _publish_due(self) -> None:
        """The heartbeat and the diagnostics, each when its period has passed, from the stepping thread between
        ticks. Published by the executor's timers, they held the GIL now and then just as a tick fell due (the
        diagnostics sort the lateness record), and the realtime node's late ticks (p99) were theirs."""
        now = time.monotonic()
        if now >= self._heartbeat_due:
            self._heartbeat_due = now + HEARTBEAT_PERIOD
            self._publish_heartbeat()
        if now >= self._diagnostics_due:
            self._diagnostics_due = now + DIAGNOSTICS_PERIOD
            self._publish_diagnostics()

    def _sleep_until(self, due: float) -> bool:
        """Wait for time.monotonic() to reach ``due`` (publishing what falls due meanwhile, at slow tick rates);
        False when the node stops."""
        while (delay := due - time.monotonic()) > 0:
            if self._stop.wait(min(delay, HEARTBEAT_PERIOD)):
                return False
            if delay > HEARTBEAT_PERIOD:
                self._publish_due()
        return True

    def _guarded_tick(self) -> bool:
        """One tick on the caller's thread (lockstep); False when it failed (the stepping then stops)."""
        try:
            self._tick()
            return True
        except Exception as err:  # noqa: BLE001 - any error ends the stepping in a clear, reported state
            self._fail(err)
            return False

    def _fail(self, err: Exception) -> None:
        self._failure = f"{type(err).__name__}: {err}"
        self._activity = Activity.FAILED
        self.get_logger().error(
            f"stepping stopped at sim time {self.core.time:.3f} s: {self._failure}; call /freefall_sim/reset to "
            "start again"
        )
        self._publish_diagnostics()
        self._publish_heartbeat()

    def _wait_while_held(self) -> bool:
        """Block while /freefall_sim/hold holds the sim; False when the node stops meanwhile."""
        while self._held.is_set():
            self._activity = Activity.HELD
            self._publish_due()
            if self._nap(FAST_MODE_WAIT * 10):
                return False
        self._activity = Activity.TICKING
        return True

    def _realtime_loop(self) -> None:
        """Tick on the wall clock scaled by real_time_factor; catch up late ticks (published once)."""
        self._raise_priority()
        schedule = RealtimeSchedule(1.0 / (self.rate * self.real_time_factor), time.monotonic())
        while not self._stop.is_set() and self.context.ok():
            if self._held.is_set():
                if not self._wait_while_held():
                    break
                self._rebase = True  # resume from now: a hold is not an overrun
            if self._rebase:  # real_time_factor changed, or a hold ended: restart the schedule from now
                self._rebase = False
                schedule.rebase(1.0 / (self.rate * self.real_time_factor), time.monotonic())
            due = schedule.next_due()
            if not self._sleep_until(due):
                break
            now = time.monotonic()
            self._lateness.append(max(now - due, 0.0))
            behind = schedule.missed(due, now)
            self._overruns += behind
            for _ in range(behind):
                self._tick(publish=False, unless_held=True)
            self._tick(unless_held=True)
            self._publish_due()

    def _raise_priority(self) -> None:
        """Put the calling (stepping) thread on SCHED_FIFO at realtime_priority, or say why the system refused."""
        priority = int(self.realtime_priority)
        if priority == 0:
            return
        try:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        except OSError as err:
            if self._scheduling == "normal":  # once, not at every restart of the stepping
                self.get_logger().warning(
                    f"realtime_priority {priority}: the system refused SCHED_FIFO ({err.strerror}); ticks run at "
                    f"normal priority, and a busy machine delays them. Allow it with an rtprio limit of at least "
                    f"{priority} (ulimit -r shows it; /etc/security/limits.conf sets it) or CAP_SYS_NICE; "
                    "realtime_priority:=0 asks for none"
                )
            self._scheduling = f"normal (SCHED_FIFO {priority} refused: {err.strerror})"
            return
        self._priority_in_force, self._scheduling = priority, f"SCHED_FIFO {priority}"

    def _waited_for_monitor(self) -> bool:
        """With wait_for_monitor, before the first tick: until freefall_monitor subscribes (heartbeats and
        diagnostics go on meanwhile). False if the node stopped first."""
        if self.wait_for_monitor and self.core.ticks == 0:
            self._activity = Activity.WAITING_FOR_MONITOR
            while not self._monitor_subscribed():
                self._publish_due()
                if self._stop.wait(FAST_MODE_WAIT * 10):
                    return False
            self._activity = Activity.TICKING
        return True

    def _fast_loop(self) -> None:
        """Tick back to back, handing the GIL over between ticks, within fast_max_lead of the monitor."""
        while not self._stop.is_set() and self.context.ok():
            if not self._wait_while_held():
                break
            began = time.monotonic()
            waiting, changed = self._pace.must_wait(self.core.time, began)
            if changed:
                if self._pace.following:
                    self.get_logger().info("freefall_monitor follows again: fast mode keeps pace with it")
                else:
                    self.get_logger().warning(
                        f"no indication from freefall_monitor for {MONITOR_PATIENCE:g} s: fast mode runs free"
                    )
            self._activity = Activity.WAITING_FOR_MONITOR if waiting else Activity.TICKING
            if waiting:
                if self._nap(FAST_MODE_WAIT):
                    break
                self._paced += time.monotonic() - began
            else:
                # Between ticks the GIL goes to the executor's thread (commands, services) if it waits for it:
                # sched_yield drops it and lets that thread run. Not a timed wait: Event.wait(0.1 ms) slept
                # 0.15-0.3 ms, as long as the tick itself, and halved fast mode's speed.
                os.sched_yield()
                if self._stop.is_set():
                    break
                self._tick(unless_held=True)
            self._publish_due()

    def _nap(self, timeout: float) -> bool:
        """Wait up to ``timeout`` s, less if woken (a resume, an indication, a stop); True if the node stops.
        A wake that comes between the caller's look and this wait ends it at once (the event stays set)."""
        self._wake.wait(timeout)
        self._wake.clear()
        return self._stop.is_set()

    def _monitor_subscribed(self) -> bool:
        """Whether freefall_monitor (in this namespace) subscribes to every tick topic, and is matched."""
        publishers = (self._state_pub, self._joint_pub, self._clock_pub)  # no /clock in realtime mode
        return all(subscribers_matched(self, p, names.MONITOR_NODE) for p in publishers if p is not None)

    def _tick(self, publish: bool = True, unless_held: bool = False) -> None:
        """One tick; with ``unless_held`` none if a hold came since the caller looked (the hold's answer then gave
        the time before this tick, and commands stamped for that time must still find the sim there)."""
        began = time.perf_counter()
        with self._lock:
            now = self._now()
            self._hold_if_due(now)  # a hold asked for at a time already past
            if unless_held and self._held.is_set():
                return
            while self._scheduled and self._scheduled[0][0] <= now + 1e-12:
                self.core.submit(self._scheduled.pop(0)[2])
            result = self.core.tick()
            for command in result.applied:  # a release applies at the start of the tick: at the last tick's stamp
                if isinstance(command, Reset):
                    self._release_stamps.clear()
                elif isinstance(command, Release):
                    for gear_id in command.gear_ids:
                        self._release_stamps.setdefault(gear_id, self._tick_stamp)
            self._tick_stamp = self._stamp()
            # held from this tick on if it reached the hold's time, before its state is out: a reset asked for on
            # seeing that state finds the sim held (held at the next tick's start, the reset waited for a tick)
            self._hold_if_due(seconds(self._tick_stamp))
            outputs = self.core.outputs()
            if any(isinstance(c, Reset) for c in result.applied):
                self._reset_done.set()
            if publish:
                self._publish_state(outputs, self._tick_stamp)
        self._tick_cost.append(time.perf_counter() - began)
        for lock in result.locks:
            self.get_logger().info(
                f"{lock.gear_id} down-locked {lock.extension_time:.3f} s after release, "
                f"{lock.kinetic_energy_at_lock:.2f} J"
            )

    def _hold_if_due(self, now: float) -> None:
        """Hold from here if a hold was asked for at ``now`` (s, stamp time) or before (Hold with ``until``)."""
        if self._hold_at is not None and now >= self._hold_at - 1e-9:
            self._hold_at = None
            self._held.set()

    def _stamp(self) -> Time:
        if self.mode == names.REALTIME:
            return self.get_clock().now().to_msg()
        return time_msg(self.core.time)

    def _publish_state(self, outputs: list[GearOutputs], stamp: Time) -> None:
        if self._clock_pub is not None:
            self._clock_pub.publish(self._sim_clock.encode(stamp))
        self._state_pub.publish(self._states.encode(self.core, outputs, stamp, self._release_stamps))
        self._joint_pub.publish(self._joint_states.encode(stamp, outputs))
        now = stamp.sec * 1_000_000_000 + stamp.nanosec
        phases = tuple(o.phase for o in outputs)
        clock_went_back = now < self._markers_due - MARKER_PERIOD_NS
        if now >= self._markers_due or phases != self._drawn_phases or clock_went_back:
            self._markers_due, self._drawn_phases = now + MARKER_PERIOD_NS, phases
            self._marker_pub.publish(self._drawing.encode(self.core, outputs, stamp))

    # ----- diagnostics ----------------------------------------------------------------------------
    def _publish_diagnostics(self, extra: DiagnosticStatus | None = None) -> None:
        with self._lock:
            outputs = self.core.outputs()
            phases = ", ".join(f"{g}={o.phase.name}" for g, o in zip(GEAR_IDS, outputs))
            cavitating = [g for g, o in zip(GEAR_IDS, outputs) if o.cavitating]
            sim_time, steps = self.core.time, self.core.simulation.steps
            lateness, cost = sorted(self._lateness), list(self._tick_cost)
            active = self.core.active_faults()
        model = status(
            "model",
            DiagnosticStatus.OK,
            phases,
            {"sim_time": f"{sim_time:.3f}", "cavitating": ",".join(cavitating) or "none", "active_faults": str(active)},
        )
        timing = {"mode": self.mode, "solver_steps": str(steps), "overruns": str(self._overruns)}
        if self.mode == names.REALTIME:
            timing["scheduling"] = self._scheduling
            timing["realtime_priority_in_force"] = str(self._priority_in_force)
        if self.mode == names.FAST:
            timing["waited_for_monitor_s"] = f"{self._paced:.3f}"
            judged = self._pace.judged
            if judged is not None:
                timing["monitor_judged_s"] = f"{judged:.3f}"
        if cost:
            timing["tick_cost_median_ms"] = f"{statistics.median(cost) * 1e3:.3f}"
        if lateness:
            timing["lateness_median_ms"] = f"{statistics.median(lateness) * 1e3:.3f}"
            timing["lateness_p99_ms"] = f"{lateness[int(0.99 * (len(lateness) - 1))] * 1e3:.3f}"
        if self._failure is not None:
            solver = status("timing", DiagnosticStatus.ERROR, f"stepping stopped: {self._failure}", timing)
        else:
            solver = status(
                "timing",
                DiagnosticStatus.WARN if self._overruns else DiagnosticStatus.OK,
                f"{self._overruns} overrun tick(s)" if self._overruns else "on time",
                timing,
            )
        commands = extra or status(
            "commands", DiagnosticStatus.OK, self._last_rejection or "no command rejected", self._command_counts()
        )
        array = DiagnosticArray(status=[model, solver, commands])
        array.header.stamp = self._stamp()
        self._diag_pub.publish(array)

    def _publish_heartbeat(self) -> None:
        if self._failure is not None:
            activity, detail = Activity.FAILED, self._failure
        elif self.mode == names.LOCKSTEP:
            activity, detail = Activity.WAITING_FOR_STEP, "ticks on /freefall_sim/step"
        elif self._held.is_set():
            activity, detail = Activity.HELD, "held on /freefall_sim/hold"
        else:
            activity = self._activity
            detail = "freefall_monitor to subscribe or catch up" if activity is Activity.WAITING_FOR_MONITOR else ""
        msg = SimHeartbeat(session_id=self.session_id, activity=int(activity), detail=detail)
        msg.header.stamp = self._stamp()
        self._heartbeat_pub.publish(msg)

    def destroy_node(self) -> None:
        """Stop the stepping thread, let the readers take what was published (within DELIVERY_TIMEOUT), then
        destroy the node."""
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        if self.context.ok():
            deadline = time.monotonic() + DELIVERY_TIMEOUT
            for publisher in self.publishers:
                left = max(deadline - time.monotonic(), 0.0)
                publisher.wait_for_all_acked(Duration(seconds=left))
        super().destroy_node()


def main(args: list[str] | None = None) -> NoReturn:
    """Console entry point (``ros2 run freefall_sim sim_node``, ``freefall node sim``)."""
    run_node_process(SimNode, names.SIM_NODE, args)


if __name__ == "__main__":
    main()
