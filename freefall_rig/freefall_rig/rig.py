"""The launch-free rig: ``freefall_sim`` and ``freefall_monitor`` on a private ROS domain, driven from Python.

Example (a user's own test)::

    from freefall_rig.rig import Rig

    with Rig(mode="fast") as rig:
        rig.set_flight_condition(roll=0.05)
        rig.release()
        report = rig.wait_report()
        assert report.passed, report.summary

The nodes run as subprocesses (``in_process=True`` runs them in this process instead), on a ROS domain leased
for this rig alone (or the ``domain`` given, where a user's own nodes can join it), in the root namespace (or
``namespace``: two rigs can share a domain), with the loopback DDS profile of the environment. Leaving the
``with`` block, an exception, Ctrl-C or SIGTERM all stop the nodes and close the bag (the monitor closes it on
SIGINT).
"""

from __future__ import annotations

import contextlib
import signal
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from freefall_common import names
from freefall_common.faults import BY_CODE, FaultError, Target, fault_named
from freefall_common.gears import Phase, gear_index
from freefall_rig.client import FAST_MODE_READ_INTERVAL, RigClient, stamp_seconds
from freefall_rig.launching import DomainLease, InProcessNode, NodeProcess, lease_domain, node_executable

if TYPE_CHECKING:
    from freefall_interfaces.msg import ExtensionReport, GearIndication, RigState


def _ros_args(params: dict[str, object], remaps: list[str]) -> list[str]:
    args = ["--ros-args"]
    for key, value in params.items():
        args += ["-p", f"{key}:={_ros_value(value)}"]
    for remap in remaps:
        args += ["-r", remap]
    return args


def _ros_value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_ros_value(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def namespace_error(namespace: str) -> str | None:
    """Why ``namespace`` cannot be a rig's, by ROS's rules as rclpy checks them; None when it can ("" or "/" is the
    root namespace; a trailing "/" is dropped)."""
    if not namespace:
        return None
    if not namespace.startswith("/"):
        return "an absolute namespace, e.g. /rig_a"
    from rclpy.exceptions import InvalidNamespaceException
    from rclpy.validate_namespace import validate_namespace

    try:
        validate_namespace(namespace.rstrip("/") or "/")
    except InvalidNamespaceException as err:  # its first line: "Invalid namespace: <reason>:"
        return str(err).splitlines()[0].removeprefix("Invalid namespace: ").rstrip(":") + ", e.g. /rig_a"
    return None


class RigError(RuntimeError):
    """The rig could not start or a wait timed out (the message says which)."""


class Rig:
    """Both nodes and a client, on a private domain. Use as a context manager."""

    def __init__(
        self,
        mode: str = "fast",
        *,
        bag_dir: str | Path | None = None,
        sim_params: dict | None = None,
        monitor_params: dict | None = None,
        in_process: bool = False,
        log_dir: str | Path | None = None,
        start_timeout: float = 30.0,
        namespace: str = "",
        domain: int | None = None,
        keep_states: bool = True,
    ) -> None:
        """``keep_states``: the client reads and keeps every state (:meth:`latest_state`, :meth:`wait_phase`,
        ``client.states``). False, in fast mode only: it reads only those of its start, and the sim sends it no
        datagram a tick (over an extension, 6 rounds alternating: 49.7 -> 55.2 sim s per wall s; `freefall bench
        monitor` measures both); :attr:`sim_time` is then the newest time heard, and the calls that need states
        refuse (RigError)."""
        if mode not in names.MODES:
            raise ValueError(f"mode {mode!r}: allowed {', '.join(names.MODES)}")
        if not keep_states and mode != names.FAST:
            raise ValueError(
                f"keep_states=False in mode {mode!r}: fast mode only (a {mode} rig's states cost the sim little)"
            )
        reason = namespace_error(namespace)
        if reason:
            raise ValueError(f"namespace {namespace!r}: {reason}")
        self.mode = mode
        self.namespace = namespace.rstrip("/")  # "" = the root namespace
        self.domain = domain  # None: a domain leased for this rig alone
        self.bag = Path(bag_dir) if bag_dir else Path(tempfile.mkdtemp(prefix="freefall-bag-")) / "bag"
        self.log_dir = Path(log_dir) if log_dir else self.bag.parent / "logs"
        # the sim's first tick waits for the monitor, so the recording starts at the first tick
        self.sim_params = {"mode": mode, "wait_for_monitor": True, **(sim_params or {})}
        self.monitor_params = dict(monitor_params or {})
        self.in_process = in_process
        self.keep_states = keep_states
        self.start_timeout = start_timeout
        self._answered_at: float | None = None  # sim time (s) of the newest hold or resume answer
        self._held = False  # held by hold(), or at the time of hold_at() once wait_held_at() saw it
        self.client: RigClient | None = None
        self._lease: DomainLease | None = None
        self._nodes: list[NodeProcess | InProcessNode] = []
        self._previous_handlers: dict[int, object] = {}

    # ----- life cycle -------------------------------------------------------------------------------
    def start(self) -> Rig:
        """Start the monitor and the sim (at once: the sim's first tick waits for the monitor) and wait until both
        talk; returns self."""
        try:
            if self.domain is None:
                self._lease = lease_domain()
            self._install_signal_handlers()
            domain = self._lease.domain_id if self._lease is not None else self.domain
            self.log_dir.mkdir(parents=True, exist_ok=True)
            if self.bag.exists():
                raise RigError(f"bag {self.bag} exists already; give a new path")
            self.bag.parent.mkdir(parents=True, exist_ok=True)
            # In fast and lockstep modes the monitor is on the sim's clock: its bag's log times and its diagnostics'
            # stamps are sim time, so a recording's duration is the time it recorded. It records from its start (its
            # readers take nothing before its recorder is open), to the bag asked for.
            monitor = {
                "bag_dir": str(self.bag.parent),
                "use_sim_time": self.mode != names.REALTIME,
                **self.monitor_params,
                "record": True,
                "bag_path": str(self.bag),
            }
            self._start_node("monitor", monitor, domain)
            # the sim's first tick waits for the monitor's readers (wait_for_monitor): the two starts overlap
            self._start_node("sim", self.sim_params, domain)
            interval = FAST_MODE_READ_INTERVAL if self.mode == names.FAST else 0.0  # lockstep steps wait for states
            self.client = RigClient(
                domain, name="freefall_rig", namespace=self.namespace, min_interval=interval, states=self.keep_states
            )
            self._wait(lambda: self.client.node.count_publishers(names.INDICATION) > 0, "freefall_monitor to start")
            if self.mode == names.LOCKSTEP:
                self._wait(lambda: self.client.node.count_publishers(names.RIG_STATE) > 0, "freefall_sim to start")
                self._wait(lambda: self.client._release.get_subscription_count() > 0, "freefall_sim to subscribe")
                self._first_step()
            self.client.wait_for_sim(self.start_timeout)
            self._wait(lambda: self.client.indications, "freefall_monitor to follow the sim")
            return self
        except BaseException:
            self.stop()
            raise

    def _remaps(self, which: str, params: dict) -> list[str]:
        """A node's remappings: into the rig's namespace, and a sim-time monitor onto this rig's clock."""
        if not self.namespace:
            return []
        remaps = [f"__ns:={self.namespace}"]
        if which == "monitor" and params.get("use_sim_time"):
            remaps.append(f"/{names.CLOCK}:={names.absolute(names.CLOCK, self.namespace)}")
        return remaps

    def _start_node(self, which: str, params: dict, domain: int) -> None:
        remaps = self._remaps(which, params)
        if self.in_process:
            from rclpy.parameter import Parameter

            overrides = [Parameter(k, value=v) for k, v in params.items()]
            from freefall_monitor.monitor_node import MonitorNode
            from freefall_sim.sim_node import SimNode

            node_class = SimNode if which == "sim" else MonitorNode
            cli = ["--ros-args", *[a for r in remaps for a in ("-r", r)]] if remaps else None
            node = InProcessNode(
                lambda context: node_class(context=context, parameter_overrides=overrides, cli_args=cli),
                domain_id=domain,
            )
            self._nodes.append(node)
            node.start()
            return
        proc = NodeProcess(
            [node_executable(*names.EXECUTABLES[which]), *_ros_args(params, remaps)],
            domain_id=domain,
            log_path=self.log_dir / f"{which}.log",
        )
        self._nodes.append(proc)
        proc.start()

    def stop(self) -> None:
        """Stop the sim, then the monitor (closing the bag), then the client (idempotent)."""
        for node in reversed(self._nodes):  # sim first: the monitor records to the end
            with contextlib.suppress(Exception):
                node.stop()
        self._nodes = []
        if self.client is not None:
            with contextlib.suppress(Exception):
                self.client.close()
            self.client = None
        if self._lease is not None:
            self._lease.release()
            self._lease = None
        self._restore_signal_handlers()

    def __enter__(self) -> Rig:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def _install_signal_handlers(self) -> None:
        """SIGTERM becomes KeyboardInterrupt in the main thread, so ``with`` blocks unwind and stop the nodes."""
        import threading

        if threading.current_thread() is not threading.main_thread():
            return

        def interrupt(signum: int, frame: object) -> None:
            raise KeyboardInterrupt(f"signal {signum}")

        self._previous_handlers[signal.SIGTERM] = signal.signal(signal.SIGTERM, interrupt)

    def _restore_signal_handlers(self) -> None:
        for signum, handler in self._previous_handlers.items():
            with contextlib.suppress(Exception):
                signal.signal(signum, handler)
        self._previous_handlers = {}

    def _wait(self, predicate: Callable[[], object], what: str, timeout: float | None = None) -> None:
        """Wait for ``predicate``; RigError at once when a node exits meanwhile, or after ``timeout`` s."""

        def ready() -> bool:
            self._check_alive()
            return bool(predicate())

        try:
            self.client.wait_for(ready, timeout or self.start_timeout, what)
        except TimeoutError as err:
            raise RigError(str(err)) from None

    def _check_alive(self) -> None:
        """RigError naming a node process that exited (its refusal, when it refused to start)."""
        for node in self._nodes:
            if isinstance(node, NodeProcess) and not node.is_running():
                name = Path(node.argv[0]).name
                log = node.log_text()
                refusals = [line for line in log.splitlines() if "refusing to start:" in line]
                if refusals:
                    raise RigError(refusals[-1].strip())
                raise RigError(f"{name} exited ({node.returncode}); the end of its log:\n{log[-2000:]}")

    @property
    def node_pids(self) -> dict[str, int]:
        """Process id of each node the rig runs as a process of its own (``sim``, ``monitor``; none in process)."""
        return {
            which: node.pid
            for node in self._nodes
            if isinstance(node, NodeProcess)
            for which, (_, executable) in names.EXECUTABLES.items()
            if Path(node.argv[0]).name == executable
        }

    # ----- commands ---------------------------------------------------------------------------------
    @property
    def domain_id(self) -> int:
        """The ROS domain the rig runs on (its leased one, or the one it was given)."""
        if self._lease is not None:
            return self._lease.domain_id
        if self.domain is None:
            raise RigError("the rig is not started")
        return self.domain

    @property
    def sim_time(self) -> float:
        """Stamp (s) of the latest state: sim time in fast/lockstep, the node clock in realtime. A rig that keeps
        no state: the newest sim time it heard, from the sim's heartbeats (10 Hz of wall time, held or not), the
        monitor's indications (the last state it judged) and the answers of hold and resume; each is a time the
        sim has reached, at most ~0.1 s of wall time old."""
        if self.keep_states:
            return stamp_seconds(self.client.latest().header.stamp)
        client = self.client
        heard = [self._answered_at] if self._answered_at is not None else []
        for kept in (client.heartbeats, client.indications):
            if kept:
                heard.append(stamp_seconds(kept[-1].header.stamp))
        return max(heard, default=0.0)

    def _need_states(self, what: str) -> None:
        if not self.keep_states:
            raise RigError(f"{what} reads the sim's states, and this rig keeps none (made with keep_states=False)")

    def sim_now(self) -> float:
        """The sim's time now (s), as nearly as the rig can tell: the newest state's stamp in fast and lockstep
        modes (the client's reader takes every state waiting at each wake-up, at most FAST_MODE_READ_INTERVAL s
        apart), the node clock in realtime."""
        if self.mode == names.REALTIME:
            return time.time()
        return self.sim_time

    def release(self, gear_ids: Sequence[str] = (), at: float | None = None) -> None:
        """Pull the free-fall handle for ``gear_ids`` (empty = all), now or at stamp time ``at`` (s)."""
        self.client.release(gear_ids, at=at)

    def set_flight_condition(self, at: float | None = None, **fields: float) -> None:
        """Change fields of the flight condition in force (SI units, radians). Without ``at`` it returns once
        the sim's state shows the new condition: commands on different topics have no order of their own, so a
        release sent next would otherwise race it."""
        if at is None and self.mode != names.LOCKSTEP:
            self._need_states("set_flight_condition without at")
        self.client.set_flight_condition(at=at, **fields)
        if at is None and self.mode != names.LOCKSTEP:
            wanted = {k: float(v) for k, v in fields.items()}
            self._wait(
                lambda: all(getattr(self.client.latest().flight_condition, k) == v for k, v in wanted.items()),
                "the new flight condition in the sim's state",
            )

    def inject_fault(self, gear_id: str, fault: int | str, magnitude: float = 0.0, at: float | None = None) -> None:
        """Inject a FaultCommand (code or name, as in :data:`freefall_common.faults.FAULTS`); ``gear_id`` empty =
        all gears."""
        try:
            kind = fault_named(fault) if isinstance(fault, str) else BY_CODE[int(fault)]
        except (FaultError, KeyError):
            raise RigError(f"fault {fault!r}: not a fault of the fault table") from None
        # as set_flight_condition: without at, once the sim's state shows it
        waits = at is None and self.mode != names.LOCKSTEP and kind.target is not Target.CLEAR
        if waits:
            self._need_states("inject_fault without at")
        self.client.fault(gear_id, kind.code, magnitude, at=at)
        if waits:
            self._wait(lambda: kind.code in self.client.latest().active_faults, f"fault {kind.name} in the sim's state")

    def hold(self) -> float:
        """Fast mode: stop the sim's ticking (commands sent now can all arrive before their stamps); returns
        the sim time it holds at. Realtime and lockstep: nothing to hold (wall time, or steps, rule); returns
        the sim's time as nearly as known."""
        if self.mode != names.FAST:
            return self.sim_now()
        response = self.client.hold(True)
        if not response.success:
            raise RigError(f"hold failed: {response.message}")
        self._held = True
        self._answered_at = stamp_seconds(response.sim_time)
        return self._answered_at

    def hold_at(self, t: float) -> None:
        """Fast mode (whose hold :meth:`resume` ends): have the sim hold once it reaches sim time ``t`` (s),
        wherever its monitor is (it runs up to fast_max_lead ahead of it); it ticks on until then (once resumed,
        if held)."""
        response = self.client.hold(True, until=t)
        if not response.success:
            raise RigError(f"hold at {t:.3f} s failed: {response.message}")
        self._answered_at = stamp_seconds(response.sim_time)

    def wait_held_at(self, t: float) -> None:
        """After :meth:`hold_at`: return once the sim holds at ``t`` (its state of that tick received, or for a rig
        that keeps no state a time heard at or past it); RigError after :meth:`allowance` of ``t``."""
        # held at the first tick at or after t (stamps are whole ticks; 1 us for their rounding)
        self._wait(lambda: self.sim_time >= t - 1e-6, f"the sim held at {t:.3f} s", self.allowance(t))
        self._held = True

    def allowance(self, t: float) -> float:
        """How long (s of wall time) a wait for the sim to reach ``t`` (s) may take: 3 s per s of sim time still to
        go, at least ``start_timeout``."""
        return max(self.start_timeout, 3 * (t - self.sim_now()))

    def resume(self) -> None:
        """End a :meth:`hold`, once every command sent meanwhile has reached the sim."""
        if self.mode != names.FAST:
            return
        self.client.wait_delivered()
        response = self.client.hold(False)
        if not response.success:
            raise RigError(f"resume failed: {response.message}")
        self._held = False
        self._answered_at = stamp_seconds(response.sim_time)

    def reset(self, at: float | None = None) -> float:
        """All gears back to up-locked, faults cleared: at stamp time ``at`` (s; a ResetCommand, as the other
        commands), or now (the sim's reset service: at its next tick, which a lockstep or held sim takes at once;
        it also restarts a stepping stopped on an error). Returns once the sim's states show it (their
        ``reset_count``), so that no state of before it is read after it: the stamp (s) of the first that does,
        the reset's tick. Lockstep: ``at`` is refused (the steps to it come after the call; step, then reset).
        A rig that keeps no state resets now only, held: :meth:`_reset_held`."""
        if not self.keep_states:
            return self._reset_held(at)
        if at is not None and self.mode == names.LOCKSTEP:
            raise RigError(
                "reset(at=...) in lockstep mode: nothing steps to that time while it waits; step, then reset()"
            )
        newest = max(0, self.client.state_count() - 1)
        resets_before = self.client.latest().reset_count
        timeout = self.start_timeout
        if at is None:
            response = self.client.reset()
            if not response.success:
                raise RigError(f"reset failed: {response.message}")
        else:
            self.client.reset_command(at)
            timeout = self.allowance(at)
        try:
            state = self.client.wait_for_state(
                lambda s: s.reset_count > resets_before, timeout, "the reset in the sim's state", newest
            )
        except TimeoutError as err:
            self._check_alive()
            raise RigError(str(err)) from None
        return stamp_seconds(state.header.stamp)

    def _reset_held(self, at: float | None) -> float:
        """The reset of a rig that keeps no state: a held sim's reset is one tick, taken at once, and the answer
        of a hold after it is that tick's time (s; the sim is held for it, and resumed after when it was not)."""
        if at is not None:
            raise RigError(
                "reset(at=...) waits for the reset in the sim's states, and this rig keeps none (made with "
                "keep_states=False): reset() resets now"
            )
        was_held = self._held
        self.hold()
        response = self.client.reset()
        if not response.success:
            raise RigError(f"reset failed: {response.message}")
        reset_at = self.hold()
        if not was_held:
            self.resume()
        return reset_at

    def _first_step(self) -> None:
        """Lockstep: the first tick, once the sim takes it (with wait_for_monitor it refuses until the monitor
        subscribes; a state published before that would be lost to the monitor, and no other would come)."""
        last_answer = "none"

        def stepped() -> bool:
            nonlocal last_answer
            response = self.client.step(1)
            last_answer = response.message
            return bool(response.success)

        try:
            self._wait(stepped, "freefall_sim's first step")
        except RigError as err:
            raise RigError(f"{err}; its last answer: {last_answer}") from None

    def step(self, ticks: int) -> None:
        """Advance ``ticks`` ticks (lockstep mode)."""
        response = self.client.step(ticks)
        if not response.success:
            raise RigError(f"step failed: {response.message}")

    # ----- observation ------------------------------------------------------------------------------
    def latest_state(self) -> RigState:
        """The last RigState received."""
        self._need_states("latest_state")
        return self.client.latest()

    def indication(self) -> GearIndication | None:
        """The last GearIndication received."""
        return self.client.indications[-1] if self.client.indications else None

    def indication_messages(self, until: float | None = None) -> list[str]:
        """Every indication message seen so far, each once, in order; with ``until`` (s), only those of the
        indications stamped at or before it (the monitor stamps each with the last state it judged)."""
        seen: list[str] = []
        for msg in list(self.client.indications):
            if until is not None and stamp_seconds(msg.header.stamp) > until:
                continue
            for text in msg.messages:
                if text not in seen:
                    seen.append(text)
        return seen

    def wait_phase(self, gear_id: str, phase: str, timeout: float = 60.0) -> RigState:
        """Wait until ``gear_id`` is in ``phase`` (UPLOCKED, IN_TRANSIT, DOWNLOCKED) in the newest state received
        or one after it (at once when it already is); returns that state. States from before the call are not
        looked at: a second extension's wait is for its own lock."""
        self._need_states("wait_phase")
        index, wanted = gear_index(gear_id), Phase[phase]
        newest = max(0, self.client.state_count() - 1)
        try:
            return self.client.wait_for_state(
                lambda s: s.gears[index].phase == wanted, timeout, f"{gear_id} {phase}", after=newest
            )
        except TimeoutError as err:
            self._check_alive()
            raise RigError(str(err)) from None

    def wait_report(self, timeout: float = 120.0, count: int = 1) -> ExtensionReport:
        """Wait for the monitor's ``count``-th ExtensionReport of this run and return it."""
        self._wait(lambda: len(self.client.reports) >= count, f"extension report #{count}", timeout)
        return self.client.reports[count - 1]

    def wait_sim_time(self, t: float, timeout: float = 120.0) -> None:
        """Wait until the sim's stamps reach ``t`` (s) and the monitor has judged the states up to then, so
        :meth:`indication` and :meth:`indication_messages` show what the cockpit showed at ``t`` (in fast mode
        the monitor can trail the sim by many ticks)."""
        self._wait(lambda: self.sim_time >= t, f"sim time {t:.2f} s", timeout)
        self.wait_monitor_time(t, timeout)

    def late_commands(self, t: float, timeout: float = 10.0) -> int:
        """How many commands reached the sim after their stamp had passed (so took effect late), as its first
        diagnostics stamped at or after sim time ``t`` (s) count them (the sim publishes them every second)."""
        found: list[int] = []

        def counted() -> bool:
            for array in list(self.client.diagnostics):
                if stamp_seconds(array.header.stamp) < t:
                    continue
                for status in array.status:
                    if status.name == f"{names.SIM_NODE}: commands":
                        found[:] = [int(kv.value) for kv in status.values if kv.key == "late"]
                        return bool(found)
            return False

        self._wait(counted, f"the sim's diagnostics after sim time {t:.2f} s", timeout)
        return found[0]

    def wait_monitor_time(self, t: float, timeout: float = 30.0) -> None:
        """Wait until the monitor has judged the states up to sim time ``t`` (s): its indications carry the
        stamp of the last state it processed (at every change and at 10 Hz). In fast mode the sim runs ahead
        of the monitor, so what the monitor shows about ``t`` can come after the sim reached it."""

        def caught_up() -> bool:
            indications = self.client.indications
            return bool(indications) and stamp_seconds(indications[-1].header.stamp) >= t

        self._wait(caught_up, f"the monitor's indication of sim time {t:.2f} s", timeout)
