"""What the rig's ROS nodes share: stamps as messages, and the console entry point's life cycle.

With :mod:`freefall_common.reader`, the only modules of :mod:`freefall_common` that import ROS.
"""

from __future__ import annotations

import contextlib
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from difflib import get_close_matches
from typing import NoReturn

import rclpy
from builtin_interfaces.msg import Time
from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.exceptions import ParameterException
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription

from freefall_common import names
from freefall_common.stamps import split
from freefall_common.threads import NamedThread

# Results kept for late joiners (the report): reliable, transient-local, the last one.
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
# State a late joiner should see at once (the indication): reliable, transient-local, the last ten.
LATCHED_STATE = QoSProfile(
    depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
# History of the tick topics in fast and lockstep modes, where ticks come back to back (~1 kHz). The sim's writers
# keep this many: a lost UDP datagram is re-sent from the writer's history when the reader asks (at the next
# heartbeat, every 20 ms in setup/fastdds_loopback.xml), so it must hold more than that long; 10 (the contract's depth,
# kept in realtime mode) lasts 10 ms there. The rig's client, which the sim does not wait for, keeps no more: what the
# writer has dropped cannot be asked for again, and Fast DDS 2.14 answers each writer heartbeat by looking up every
# missing sample in the reader's whole history under the reader's lock. With a 10,000-deep client state reader,
# two fast rigs in one test on a busy machine saw one rig's states trickle in at a second of sim time per 15 s of
# wall time, the client idle, its event thread found (gdb) in that lookup and its receive thread waiting on the
# lock; with 2000 they catch up. The price: a client whose thread takes less than a fast sim sends (no monitor to
# pace the sim, a machine too busy) loses the oldest of its states once 2000 wait.
TICK_HISTORY_DEPTH = 2000


SIGNAL_POLL = 0.05  # s: how often a spin looks for a stop request between callbacks (a node's main thread: a signal)
# A node process's executor spins on a thread of its own, waiting this long at most (s): a stop request wakes it
# (a guard condition), so it need not look for one. The main thread looks for signals instead, every SIGNAL_POLL
# (a Python signal handler runs in the main thread, and only once a blocking call there returns): a timed wait on a
# lock there costs ~0.02 ms of CPU, where each wake-up of the executor rebuilds its wait set in Python, 0.2-0.7 ms.
NODE_SPIN_PERIOD = 1.0


class StartupError(RuntimeError):
    """A node cannot start with these parameters (the message names the bad one)."""


def time_msg(seconds: float) -> Time:
    """``builtin_interfaces/Time`` of ``seconds``."""
    sec, nanosec = split(seconds)
    return Time(sec=sec, nanosec=nanosec)


def _override(node: Node, name: str) -> object:
    """The value a parameter override (``-p name:=value``) gives ``name``, or None."""
    override = node._parameter_overrides.get(name)
    return None if override is None else override.value


def _declare(node: Node, name: str, default: object, descriptor: ParameterDescriptor, allowed: str) -> object:
    """Declare a parameter; an override rclpy refuses (type, descriptor range) -> StartupError naming it."""
    try:
        return node.declare_parameter(name, default, descriptor).value
    except ParameterException:
        raise StartupError(f"parameter {name} = {_override(node, name)!r}: allowed {allowed}") from None


def _span(low: float, high: float, unit: str) -> str:
    """``[low, high] unit`` in words (no trailing space for a number with no unit)."""
    return f"[{low:g}, {high:g}] {unit}".rstrip()


def number_descriptor(text: str, low: float, high: float, unit: str, read_only: bool) -> ParameterDescriptor:
    """The descriptor of a number in [low, high] (its range for introspection; ints accepted too)."""
    return ParameterDescriptor(
        description=f"{text} ({unit})" if unit else text,
        additional_constraints=f"allowed {_span(low, high, unit)}",
        dynamic_typing=True,
        read_only=read_only,
        floating_point_range=[FloatingPointRange(from_value=low, to_value=high)],
    )


def number_problem(name: str, value: object, low: float, high: float, unit: str) -> str | None:
    """Why ``value`` is not a number in [low, high] for parameter ``name``, or None."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return f"{name} = {value!r} is not a number; allowed {_span(low, high, unit)}"
    if not (math.isfinite(value) and low <= value <= high):
        return f"{name} = {value!r} is out of range; allowed {_span(low, high, unit)}"
    return None


def declare_number(
    node: Node, name: str, default: float, low: float, high: float, unit: str, text: str, read_only: bool = True
) -> float:
    """A numeric parameter in [low, high] (unit); StartupError naming it when its override is not."""
    value = _declare(node, name, default, number_descriptor(text, low, high, unit, read_only), f"[{low:g}, {high:g}]")
    problem = number_problem(name, value, low, high, unit)
    if problem:
        raise StartupError(f"parameter {problem}")
    return float(value)  # type: ignore[arg-type]  # checked above (mypy does not follow number_problem)


def declare_numbers(
    node: Node, name: str, default: list[float], low: float, high: float, unit: str, text: str
) -> list[float]:
    """A read-only array of ``len(default)`` numbers in [low, high]; StartupError naming it otherwise."""
    descriptor = ParameterDescriptor(
        description=f"{text} ({unit})",
        additional_constraints=f"each in [{low:g}, {high:g}] {unit}",
        read_only=True,
        # For introspection: rclpy enforces ranges on scalars only; each element is checked below.
        floating_point_range=[FloatingPointRange(from_value=low, to_value=high)],
    )
    values = _declare(node, name, default, descriptor, f"{len(default)} numbers in [{low:g}, {high:g}] {unit}")
    if not isinstance(values, (list, tuple)) or len(values) != len(default):
        raise StartupError(f"parameter {name} = {values!r}: {len(default)} numbers in [{low:g}, {high:g}] {unit}")
    for index, value in enumerate(values):
        problem = number_problem(f"{name}[{index}]", value, low, high, unit)
        if problem:
            raise StartupError(f"parameter {problem}")
    return [float(v) for v in values]


def declare_choice(node: Node, name: str, default: str, choices: tuple[str, ...], text: str) -> str:
    """A read-only word among ``choices``; StartupError naming it otherwise."""
    allowed = ", ".join(choices)
    descriptor = ParameterDescriptor(
        description=f"{text} (one of {allowed})", additional_constraints=f"one of {allowed}", read_only=True
    )
    value = _declare(node, name, default, descriptor, allowed)
    if value not in choices:
        raise StartupError(f"parameter {name} = {value!r}: allowed {allowed}")
    return str(value)


def declare_flag(node: Node, name: str, default: bool, text: str) -> bool:
    """A read-only true/false parameter; StartupError naming it otherwise."""
    value = _declare(node, name, default, ParameterDescriptor(description=text, read_only=True), "true, false")
    return bool(value)


def declare_text(node: Node, name: str, default: str, text: str) -> str:
    """A read-only string parameter; StartupError naming it otherwise."""
    return str(_declare(node, name, default, ParameterDescriptor(description=text, read_only=True), "a string"))


def unknown_parameter(node: Node, name: str) -> str:
    """``name`` is not a parameter of ``node``, in words, with the nearest ones it has."""
    near = get_close_matches(name, list(node._parameters), n=3)
    return f"{name} is not a parameter of {node.get_name()}" + (f"; did you mean {', '.join(near)}?" if near else "")


def refuse_unknown_overrides(node: Node) -> None:
    """StartupError when a ``-p name:=value`` names no declared parameter (a typo would be ignored silently)."""
    unknown = sorted(set(node._parameter_overrides) - set(node._parameters))
    if unknown:
        raise StartupError("parameter " + "; ".join(unknown_parameter(node, name) for name in unknown))


def subscribers_matched(node: Node, publisher: Publisher, listener: str | None = None) -> bool:
    """Whether ``publisher``'s topic has a subscriber (node ``listener`` of ``node``'s namespace among them, when
    given) and every subscriber discovered on it is matched to the publisher: a message published before that
    is lost to the unmatched (reliable, volatile readers get only what was published after they matched; one
    matched reader says nothing of another)."""
    infos = node.get_subscriptions_info_by_topic(publisher.topic_name)
    if listener is not None and not any(
        i.node_name == listener and i.node_namespace == node.get_namespace() for i in infos
    ):
        return False
    return bool(infos) and publisher.get_subscription_count() >= len(infos)


def publishers_matched(node: Node, subscription: Subscription) -> tuple[int, int]:
    """The subscription's side of the same rule: (publishers ``node`` discovered on its topic, publishers matched
    to it). Fewer matched than discovered, for longer than discovery takes, is an incompatible QoS."""
    return len(node.get_publishers_info_by_topic(subscription.topic_name)), subscription.get_publisher_count()


def take_waiting(subscription: Subscription, limit: int | None) -> list[tuple[object, dict[str, int]]]:
    """Up to ``limit`` (None: every one) messages waiting on ``subscription``, oldest first, each with its
    message info (a dict with ``source_timestamp`` and ``received_timestamp``, ns): what the executor would hand
    its callback one wake-up at a time, taken in one go."""
    taken: list[tuple[object, dict[str, int]]] = []
    with subscription.handle:
        while limit is None or len(taken) < limit:
            message = subscription.handle.take_message(subscription.msg_type, subscription.raw)
            if message is None:
                break
            taken.append(message)
    return taken


def spin_while(
    executor: Executor, running: threading.Event, period: float = SIGNAL_POLL, wake_interval: float = 0.0
) -> None:
    """Spin ``executor`` on this thread until ``running`` is cleared (seen within ``period`` s) or its context is
    shut down, then return; shut the executor down only after that. Shut down from another thread in the middle
    of a callback, an executor raises InvalidHandle in the spinning one (rclpy destroys its guard condition
    under it).

    ``wake_interval``: at least this long (s) from one spin (one callback) to the next; what comes meanwhile
    waits (a depth-1 reader such as rclpy's /clock keeps its newest message), and a topic at a fast sim's tick
    rate costs one wake-up an interval, not one a message (each rebuilds the executor's wait set in Python)."""
    began = 0.0
    with contextlib.suppress(ExternalShutdownException):
        while running.is_set():
            if wake_interval:
                time.sleep(max(0.0, began + wake_interval - time.monotonic()))
                began = time.monotonic()
            executor.spin_once(timeout_sec=period)


def run_node(
    make_node: Callable[[], Node], label: str, args: list[str] | None = None, wake_interval: float = 0.0
) -> int:
    """Init rclpy, build the node, spin until SIGINT/SIGTERM (``wake_interval`` as :func:`spin_while`), tear down.
    2 when the node refuses to start; a callback's exception ends the spin and is raised here.

    The executor spins on a thread of its own (see NODE_SPIN_PERIOD). A signal only asks the spin to stop: the
    callback running when it arrives completes (rclpy's own handler would raise KeyboardInterrupt inside it, e.g.
    between publishing a message and recording it)."""
    reason = names.domain_error(os.environ.get("ROS_DOMAIN_ID"))
    if reason:  # (rcl's own refusal is a traceback, or for a domain over 232 Fast DDS's error lines)
        print(f"{label}: refusing to start: {reason}", flush=True)
        return 2
    rclpy.init(args=args, signal_handler_options=rclpy.SignalHandlerOptions.NO)
    running = threading.Event()
    running.set()
    wake: list[Callable[[], None]] = []  # the spin's stop guard, once there is one

    def stop(*_: object) -> None:
        running.clear()
        for trigger in wake:
            trigger()

    previous = {sig: signal.signal(sig, stop) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        try:
            node = make_node()
        except StartupError as err:
            print(f"{label}: refusing to start: {err}", flush=True)
            rclpy.try_shutdown()
            return 2
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        wake.append(node.create_guard_condition(lambda: None).trigger)  # work for the executor: its spin returns
        failures: list[BaseException] = []

        def spin() -> None:
            try:
                spin_while(executor, running, NODE_SPIN_PERIOD, wake_interval)
            except BaseException as err:  # noqa: BLE001 - raised again in the main thread below
                failures.append(err)

        spinner = NamedThread(target=spin, name=f"{label}-spin")
        spinner.start()  # returns at once if a signal came while the node was built
        try:
            while spinner.is_alive():
                spinner.join(SIGNAL_POLL)
        finally:
            stop()
            spinner.join()
            executor.shutdown()
            node.destroy_node()
            rclpy.try_shutdown()
        if failures:
            raise failures[0]
        return 0
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


def run_node_process(
    make_node: Callable[[], Node], label: str, args: list[str] | None = None, wake_interval: float = 0.0
) -> NoReturn:
    """A node process's entry point: :func:`run_node`, then the process ends with its status at once.

    Once run_node returns, the node is destroyed (a monitor's bag closed), rclpy is shut down (the DDS participant
    has told the others that it leaves) and rclpy's logging is flushed: what is left is the interpreter freeing its
    modules (numba's and LLVM's among them) and Fast DDS's static destructors, one of which sleeps 0.1 s. That took
    a sim 0.35-0.5 s and the monitor ~0.3 s, and a rig stopping its nodes one after the other waited for each.
    Python's own output buffers are flushed first. An exception from run_node ends the process as usual (its
    traceback printed, status 1)."""
    status = run_node(make_node, label, args, wake_interval)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)
