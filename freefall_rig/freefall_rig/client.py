"""A client of the rig's topics and services: what a test (or a user's own script) drives the nodes with.

:class:`RigClient` runs its own rclpy context on a given domain, keeps every ``RigState`` (and diagnostics,
indications, lock events, reports) it receives, taken by a reader thread off rclpy's executor (a fast sim sends
states at 1-5 kHz; the states are kept as CDR bytes and each is built the first time it is read),
and publishes commands; an executor thread serves its service calls. A command
can carry a stamp (``at=``, seconds of sim time in fast/lockstep mode) so that the sim node applies it exactly at
that time, whatever the wall-clock timing of the publisher.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, overload

from freefall_common import names
from freefall_common.flight import FIELD_NAMES, FlightConditionError
from freefall_common.stamps import Stamp, seconds
from freefall_common.threads import NamedThread

if TYPE_CHECKING:
    from rclpy.client import Client

    from freefall_common.reader import Batch
    from freefall_interfaces.msg import RigState

DEFAULT_TIMEOUT = 30.0  # s of wall time
COMMAND_MATCH_TIMEOUT = 10.0  # s of wall time a command waits for the sim to be matched to its publisher
SPIN_PERIOD = 0.1  # s: how soon the spinning thread sees close()
# The sim's newest heartbeats kept (10 s of them). Their reader is as deep: 10 deep, a client whose reader falls
# behind taking a fast sim's states (up to 1 s, seen on a loaded machine) would lose the older ones.
HEARTBEATS_KEPT = 100
# The reader of a client on a fast rig wakes at most this often (s) and takes what came meanwhile in one batch
# (not while behind): each wake-up costs ~0.1 ms of CPU however little it takes, and a fast sim sends a state
# and a clock 2000-3000 times a second. Measured with the monitor recording, 5 alternating runs each: the
# client's CPU 40-44 -> 17-20 % of a core, the rig 25.1 -> 29.2 sim s/s (medians). What the client holds is
# then up to this much wall time old (a fast sim's clock 0.1-0.2 s of sim time).
FAST_MODE_READ_INTERVAL = 0.005
# A wait (wait_for) looks at its condition again as soon as the reader keeps messages or a service answers, and
# at least this often (s) for anything else it may look at (the ROS graph, a node's process). It slept this long
# between looks before: a service call took 5.2 ms, of which the answer needed 0.3.
WAIT_POLL = 0.005


def stamp_seconds(stamp: Stamp) -> float:
    """A message stamp in seconds."""
    return seconds(stamp)


class KeptMessages(Sequence):
    """Messages of one type kept as CDR bytes, each deserialized the first time it is read (and kept so: the same
    object at every read). A fast sim sends ~2000 states a second; building each as rclpy does when it takes them
    cost the client ~40 % of a core, which the monitor and the sim lacked, though a run reads few of them."""

    def __init__(self, msg_type: type) -> None:
        self._type = msg_type
        self._raw: list[bytes] = []  # extended by the reader's thread only
        self._built: dict[int, object] = {}

    def extend(self, raw: Sequence[bytes]) -> None:
        """Keep more messages (CDR bytes), in the order received."""
        self._raw.extend(raw)

    def __len__(self) -> int:
        return len(self._raw)

    @overload
    def __getitem__(self, index: int) -> object: ...

    @overload
    def __getitem__(self, index: slice) -> list[object]: ...

    def __getitem__(self, index: int | slice) -> object | list[object]:
        if isinstance(index, slice):
            return [self[k] for k in range(*index.indices(len(self._raw)))]
        if index < 0:
            index += len(self._raw)
        if not 0 <= index < len(self._raw):
            raise IndexError(f"message {index}: {len(self._raw)} kept")
        built = self._built.get(index)
        if built is None:
            from rclpy.serialization import deserialize_message

            # setdefault: two threads building the same message both get the one kept
            built = self._built.setdefault(index, deserialize_message(self._raw[index], self._type))
        return built

    def __iter__(self) -> Iterator[object]:
        return (self[k] for k in range(len(self._raw)))


class RigClient:
    """Publishes the rig's commands and records what the nodes publish, on one ROS domain."""

    def __init__(
        self,
        domain_id: int,
        name: str = "freefall_client",
        namespace: str = "",
        listener: str = names.SIM_NODE,
        min_interval: float = 0.0,
        clock: bool = False,
        states: bool = True,
    ) -> None:
        """``min_interval``: at least this long (s) from one wake-up of the reader that took messages to the next,
        unless behind (0: at once; a fast rig's client uses :data:`FAST_MODE_READ_INTERVAL`). ``clock``: also
        read ``/clock`` (:meth:`sim_clock`), which a fast or lockstep sim publishes every tick: one more message a
        tick for the sim to send and this process to take (`freefall bench monitor` prints the CPU per tick of
        each; the states alone tell the sim's time as nearly, since each wake-up takes every state waiting).
        ``states``: read and keep every RigState. False: only those that come until :meth:`wait_for_sim` has the
        first, for the flight condition in force, which the client then keeps as it commands it; a fast sim then
        sends this process no datagram a tick (`freefall bench monitor` measures the pace with and without)."""
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from rosgraph_msgs.msg import Clock

        from freefall_common.reader import Reader
        from freefall_common.ros import LATCHED, TICK_HISTORY_DEPTH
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

        self.keeps_states = states
        # the flight condition in force, as this client commanded it (a client that keeps no state; None before
        # wait_for_sim read it from the first state)
        self._flight_in_force: dict[str, float] | None = None
        self._lock = threading.Lock()
        # bumped when the reader keeps messages or a service answers: a wait looks again at once
        self._news = threading.Condition()
        self._news_count = 0
        self.states = KeptMessages(RigState)
        self.state_arrivals: list[float] = []  # time.monotonic() at which each state arrived
        self.diagnostics: list = []
        self.indications: list = []
        self.lock_events: list = []
        self.reports: list = []
        self.heartbeats: deque = deque(maxlen=HEARTBEATS_KEPT)  # the sim's newest SimHeartbeat messages
        # wall-clock time (time.time() s) at which each of the diagnostics and heartbeats kept was published (its
        # DDS source timestamp): their rates as the sim kept them, however late a busy client took them
        self.diagnostics_published: list[float] = []
        self.heartbeats_published: deque[float] = deque(maxlen=HEARTBEATS_KEPT)
        self.states_published: list[float] = []  # the same for each state kept
        # (time.monotonic(), sim time) of the newest /clock sample (with ``clock``)
        self.clock_samples: deque[tuple[float, float]] = deque(maxlen=1)
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain_id, signal_handler_options=rclpy.SignalHandlerOptions.NO)
        self.listener = listener  # the node that takes the commands (freefall_sim, or a stand-in)
        # no parameter services: nothing sets a client's parameters, and each service is one more entity that
        # rclpy's executor waits on at every wake-up
        self.node = rclpy.create_node(name, namespace=namespace, context=self.context, start_parameter_services=False)
        node = self.node
        self._release = node.create_publisher(ReleaseCommand, names.CMD_RELEASE, 10)
        self._flight = node.create_publisher(FlightCondition, names.CMD_FLIGHT_CONDITION, 10)
        self._fault = node.create_publisher(FaultCommand, names.CMD_FAULT, 10)
        self._reset = node.create_publisher(ResetCommand, names.CMD_RESET, 10)
        # the low-rate topics: everything a run sends (states: as deep as the sim's writers, see TICK_HISTORY_DEPTH)
        depth = 10_000
        kept = QoSProfile(
            depth=depth, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
        )
        # topic -> where its messages are kept (the reader takes up to TAKE_LIMIT of each topic a wake-up: on a busy
        # machine the kept states can trail the sim, the depth-1 /clock does not)
        self._stores: dict[str, list | deque] = {}
        self._publication_times = {
            names.DIAGNOSTICS: self.diagnostics_published,
            names.HEARTBEAT: self.heartbeats_published,
            names.RIG_STATE: self.states_published,
        }
        self._reader = Reader(node, self._keep, name="freefall-client-reader", min_interval=min_interval)
        for msg_type, topic, qos, store in (
            (RigState, names.RIG_STATE, TICK_HISTORY_DEPTH, self.states),  # raw: see KeptMessages
            (DiagnosticArray, names.DIAGNOSTICS, depth, self.diagnostics),
            (GearIndication, names.INDICATION, kept, self.indications),
            (LockEvent, names.LOCK_EVENTS, depth, self.lock_events),
            (ExtensionReport, names.REPORT, LATCHED, self.reports),
            (SimHeartbeat, names.HEARTBEAT, HEARTBEATS_KEPT, self.heartbeats),
            *([(Clock, names.CLOCK, 1, None)] if clock else []),
        ):
            if topic == names.RIG_STATE:  # every state waiting, each wake-up: the newest kept is the newest received
                self._reader.subscribe(msg_type, topic, qos, raw=True, limit=None)
            else:  # low-rate topics, but /clock: one ends the reader's rest (a wait for a report sees it at once)
                self._reader.subscribe(msg_type, topic, qos, batched=topic == names.CLOCK)
            if store is not None:
                self._stores[topic] = store
        self._reader.start()
        self._executor = SingleThreadedExecutor(context=self.context)
        self._executor.add_node(node)
        # one service client per (type, service), kept: a new one must first be matched to the server (a few ms,
        # and up to 0.2 s when discovery is busy), and lockstep runs call the step service many times
        self._service_clients: dict[tuple[type, str], Client] = {}
        self._spinning = threading.Event()
        self._spinning.set()
        self._thread = NamedThread(target=self._spin, name="freefall-client", daemon=True)
        self._thread.start()

    def _keep(self, batch: Batch) -> None:
        """Keep what the reader took: every message of each topic, the newest /clock."""
        arrived = time.monotonic()
        with self._lock:
            for topic, taken in batch:
                messages = [message for message, _ in taken]
                if topic == names.CLOCK:
                    self.clock_samples.append((arrived, stamp_seconds(messages[-1].clock)))
                    continue
                self._stores[topic].extend(messages)
                if topic == names.RIG_STATE:
                    self.state_arrivals.extend([arrived] * len(messages))
                if topic in self._publication_times:
                    self._publication_times[topic].extend(info["source_timestamp"] * 1e-9 for _, info in taken)
        self._tell_news()

    def _tell_news(self, *_: object) -> None:
        """Wake the waits (:meth:`wait_for`): something they may look at has changed."""
        with self._news:
            self._news_count += 1
            self._news.notify_all()

    def sim_clock(self) -> tuple[float, float] | None:
        """``(time.monotonic(), sim time)`` of the newest /clock received (None before one came, in realtime mode,
        which has no /clock, and for a client made without ``clock``)."""
        with self._lock:
            return self.clock_samples[-1] if self.clock_samples else None

    def _spin(self) -> None:
        from freefall_common.ros import spin_while

        spin_while(self._executor, self._spinning, SPIN_PERIOD)

    # ----- waiting ----------------------------------------------------------------------------------
    def wait_for(
        self,
        predicate: Callable[[], bool],
        timeout: float = DEFAULT_TIMEOUT,
        what: str = "condition",
    ) -> None:
        """Until ``predicate`` is true, looked at again whenever the reader keeps messages or a service answers,
        and every WAIT_POLL s; TimeoutError naming ``what`` after ``timeout`` s of wall time."""
        deadline = time.monotonic() + timeout
        while True:
            with self._news:
                seen = self._news_count
            if predicate():
                return
            self._reader.check()  # a reader that failed takes nothing more: say so, not time out
            left = deadline - time.monotonic()
            if left < 0:
                raise TimeoutError(f"no {what} within {timeout:g} s")
            with self._news:
                if self._news_count == seen:  # nothing new since the look: wait for news
                    self._news.wait(min(WAIT_POLL, left))

    def wait_for_state(
        self, predicate: Callable[[object], bool], timeout: float = DEFAULT_TIMEOUT, what: str = "state", after: int = 0
    ) -> object:
        """The first recorded RigState (from index ``after``) for which ``predicate`` holds."""
        found: list = []
        looked = [after]  # states before this index were tried: each poll looks at the new ones only

        def look() -> bool:
            with self._lock:
                kept = len(self.states)
            while looked[0] < kept:  # built here, on the caller's thread: the reader's thread goes on taking
                state = self.states[looked[0]]
                if predicate(state):
                    found.append(state)
                    return True
                looked[0] += 1
            return False

        self.wait_for(look, timeout, what)
        return found[0]

    def wait_for_latest(
        self, predicate: Callable[[object], bool], timeout: float = DEFAULT_TIMEOUT, what: str = "state"
    ) -> object:
        """The newest RigState received, once ``predicate`` holds for it. For a condition that lasts once met (a
        gear down-locked, a command in force): each poll builds one state, where :meth:`wait_for_state` builds
        every state it looks at, and a free-running fast sim sends thousands a second (a busy client that
        looked at each fell further behind the longer it looked)."""
        found: list = []

        def look() -> bool:
            state = self.latest()
            if state is not None and predicate(state):
                found.append(state)
                return True
            return False

        self.wait_for(look, timeout, what)
        return found[0]

    def wait_for_sim(self, timeout: float = DEFAULT_TIMEOUT) -> None:
        """Until the sim node publishes states and has discovered this client's command publishers. A client that
        keeps no state then takes the flight condition in force from the first and stops reading states."""
        self.wait_for(lambda: self.latest() is not None, timeout, "RigState from freefall_sim")
        if not self.keeps_states and self._flight_in_force is None:
            condition = self.latest().flight_condition  # type: ignore[union-attr]  # waited for above
            self._flight_in_force = {key: float(getattr(condition, key)) for key in FIELD_NAMES}
            dropped = self._reader.unsubscribe(names.RIG_STATE)
            self.wait_for(dropped.is_set, timeout, "the client's state reader to stop")
        self.wait_for(
            lambda: all(p.get_subscription_count() > 0 for p in (self._release, self._flight, self._fault)),
            timeout,
            "freefall_sim subscribed to the command topics",
        )

    def latest(self) -> RigState | None:
        """The last RigState received (None before the first)."""
        with self._lock:
            kept = len(self.states)
        return self.states[kept - 1] if kept else None  # type: ignore[return-value]

    def state_count(self) -> int:
        """How many RigStates were received so far (without building them: a mark for ``after=``)."""
        with self._lock:
            return len(self.states)

    def arrival(self, state: object, after: int = 0) -> float:
        """``time.monotonic()`` at which the client's reader took ``state``, one of the kept states (looked up
        from index ``after``): when it came, however late a busy caller looked at it."""
        return self.state_arrivals[self._index(state, after, "arrival")]

    def published(self, state: object, after: int = 0) -> float:
        """When the sim published ``state``, one of the kept states (looked up from index ``after``): its DDS
        source timestamp (s, the sim's system clock), whatever this client's own pace."""
        return self.states_published[self._index(state, after, "published")]

    def _index(self, state: object, after: int, caller: str) -> int:
        with self._lock:
            kept = len(self.states)
        for index in range(after, kept):
            if self.states[index] is state:
                return index
        raise ValueError(f"{caller}: the state is not one this client kept")

    def snapshot(self) -> list:
        """A copy of every RigState received so far."""
        with self._lock:
            kept = len(self.states)
        return self.states[:kept]

    def diagnostic_value(self, key: str) -> float | None:
        """The newest value of ``key`` in any /diagnostics status received (None before there is one)."""
        with self._lock:
            arrays = list(self.diagnostics)
        for array in reversed(arrays):
            for status in array.status:
                for kv in status.values:
                    if kv.key == key:
                        return float(kv.value)
        return None

    # ----- commands ---------------------------------------------------------------------------------
    def release(self, gear_ids: Sequence[str] = (), at: float | None = None) -> None:
        """Publish a ReleaseCommand (empty = all gears), applied at sim time ``at`` if given."""
        from freefall_interfaces.msg import ReleaseCommand

        msg = ReleaseCommand(gear_ids=list(gear_ids))
        self._stamped(msg, at)
        self._send(self._release, msg)

    def set_flight_condition(self, at: float | None = None, **fields: float) -> None:
        """Publish a FlightCondition: the last state's condition (for a client that keeps no state, the one in
        force as it commanded it) with ``fields`` changed."""
        from freefall_interfaces.msg import FlightCondition

        msg = FlightCondition()
        if self._flight_in_force is not None:  # a client that keeps no state: the condition it commanded
            for key, value in self._flight_in_force.items():
                setattr(msg, key, value)
        elif (state := self.latest()) is not None:  # a copy: the recorded state must not change
            for key in FIELD_NAMES:
                setattr(msg, key, getattr(state.flight_condition, key))
        for key, value in fields.items():
            if key not in FIELD_NAMES:
                raise FlightConditionError(f"{key}: not a flight-condition field; allowed: {', '.join(FIELD_NAMES)}")
            setattr(msg, key, float(value))
        self._stamped(msg, at)
        self._send(self._flight, msg)
        if self._flight_in_force is not None:
            self._flight_in_force.update((key, float(value)) for key, value in fields.items())

    def fault(self, gear_id: str, fault: int, magnitude: float = 0.0, at: float | None = None) -> None:
        """Publish a FaultCommand (``gear_id`` empty = all gears)."""
        from freefall_interfaces.msg import FaultCommand

        msg = FaultCommand(gear_id=gear_id, fault=fault, magnitude=float(magnitude))
        self._stamped(msg, at)
        self._send(self._fault, msg)

    def reset_command(self, at: float | None = None) -> None:
        """Publish a ResetCommand: the reset at sim time ``at`` if given (else at the next tick); :meth:`reset`
        calls the service instead."""
        from freefall_interfaces.msg import ResetCommand

        msg = ResetCommand()
        self._stamped(msg, at)
        self._send(self._reset, msg)

    def publish_raw(self, topic: str, msg: object) -> None:
        """Publish an already built command message on one of the command topics."""
        publisher = {
            names.CMD_RELEASE: self._release,
            names.CMD_FLIGHT_CONDITION: self._flight,
            names.CMD_FAULT: self._fault,
            names.CMD_RESET: self._reset,
        }[topic]
        self._send(publisher, msg)

    def wait_delivered(self, timeout: float = DEFAULT_TIMEOUT) -> None:
        """Until every command published so far is in the sim's subscription queues (acknowledged by their
        reliable readers); TimeoutError after ``timeout`` s. The sim's executor takes queued messages before
        service requests, so a ``step`` or ``reset`` called next finds them received."""
        from rclpy.duration import Duration

        for publisher in (self._release, self._flight, self._fault, self._reset):
            if not publisher.wait_for_all_acked(Duration(seconds=timeout)):
                raise TimeoutError(f"commands on {publisher.topic_name} not acknowledged within {timeout:g} s")

    def _send(self, publisher: object, msg: object) -> None:
        """Publish once the ``listener`` (the sim) can receive it (at most COMMAND_MATCH_TIMEOUT s of waiting: a
        test may well command a rig whose sim is down)."""
        from freefall_common.ros import subscribers_matched

        deadline = time.monotonic() + COMMAND_MATCH_TIMEOUT
        while not subscribers_matched(self.node, publisher, self.listener) and time.monotonic() < deadline:
            time.sleep(0.01)
        publisher.publish(msg)

    @staticmethod
    def _stamped(msg: object, at: float | None) -> None:
        if at is not None:
            from freefall_common.ros import time_msg

            msg.header.stamp = time_msg(at)

    # ----- services ---------------------------------------------------------------------------------
    def call(self, srv_type: type, service: str, request: object, timeout: float = DEFAULT_TIMEOUT) -> object:
        """Call a service and return its response (TimeoutError if it does not answer)."""
        with self._lock:
            client = self._service_clients.get((srv_type, service))
            if client is None:
                client = self._service_clients[srv_type, service] = self.node.create_client(srv_type, service)
        if not client.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"service {service} not available within {timeout:g} s")
        future = client.call_async(request)
        future.add_done_callback(self._tell_news)
        self.wait_for(future.done, timeout, f"answer from {service}")
        return future.result()

    def reset(self) -> object:
        """Call the sim's reset service, once the commands published before it are in the sim's queues (as
        :meth:`step`): a release sent just before the reset is cleared by it, not applied after it. Returns the
        Trigger response."""
        from std_srvs.srv import Trigger

        self.wait_delivered()
        return self.call(Trigger, names.service_of(names.SIM_NODE, names.RESET), Trigger.Request())

    def hold(self, held: bool, until: float = 0.0) -> object:
        """Call the sim's hold service (true: stop ticking, or with ``until`` (s) once the sim reaches that time;
        false: tick again); returns the Hold response."""
        from freefall_common.ros import time_msg
        from freefall_interfaces.srv import Hold

        request = Hold.Request(hold=held, until=time_msg(until))
        return self.call(Hold, names.service_of(names.SIM_NODE, names.HOLD), request)

    def step(self, ticks: int) -> object:
        """Call the sim's step service (lockstep mode), once the commands published before it are in the sim's
        queues (which it takes before a service request): a release sent just before the step ticks in it.
        Returns the Step response."""
        from freefall_interfaces.srv import Step

        self.wait_delivered()
        return self.call(Step, names.service_of(names.SIM_NODE, names.STEP), Step.Request(ticks=ticks))

    def set_parameters(self, node_name: str, **values: object) -> list:
        """Set parameters of a node; returns one SetParametersResult per value."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        request = SetParameters.Request(
            parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
        )
        return self.call(SetParameters, f"{node_name}/set_parameters", request).results

    def close(self) -> None:
        """Stop the reader and executor threads and shut the context down (idempotent)."""
        self._reader.stop()
        self._spinning.clear()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        if self._executor is not None:
            self._executor.shutdown(timeout_sec=2.0)
            self._executor = None
        if self.context is not None:
            self.node.destroy_node()
            self.context.try_shutdown()
            self.context = None

    def __enter__(self) -> RigClient:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
