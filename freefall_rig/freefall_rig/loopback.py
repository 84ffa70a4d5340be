"""Checks that the rig's DDS traffic stays on this machine (the loopback profile is in force and works)."""

from __future__ import annotations

import ipaddress
import os
import time
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import psutil

PROFILE_ENV = "FASTRTPS_DEFAULT_PROFILES_FILE"


def non_loopback_sockets(pid: int | None = None) -> list[str]:
    """Internet sockets of process ``pid`` (default: this one) bound to anything but a loopback address.

    An unbound socket (0.0.0.0 or ::, port 0, never bound) counts as non-loopback only if it has a port.
    """
    bad = []
    for conn in psutil.Process(pid or os.getpid()).net_connections(kind="inet"):
        if not conn.laddr:
            continue
        address = ipaddress.ip_address(conn.laddr.ip)
        if not address.is_loopback:
            bad.append(f"{conn.laddr.ip}:{conn.laddr.port} ({'udp' if conn.type == 2 else 'tcp'})")
    return bad


@dataclass(frozen=True)
class ProfileSummary:
    """What the Fast DDS profile in force says about transports."""

    path: Path
    whitelist: tuple[str, ...]
    transports: tuple[str, ...]  # the types of its transport descriptors (UDPv4, SHM, ...)
    builtin_transports: bool
    problems: tuple[str, ...]


def profile_in_force() -> ProfileSummary:
    """Read the Fast DDS XML profile named by FASTRTPS_DEFAULT_PROFILES_FILE and judge it."""
    raw = os.environ.get(PROFILE_ENV, "")
    path = Path(raw)
    problems = []
    whitelist: tuple[str, ...] = ()
    transports: tuple[str, ...] = ()
    builtin = True
    if not raw:
        problems.append(f"{PROFILE_ENV} is not set: Fast DDS uses every interface")
    elif not path.is_file():
        problems.append(f"{PROFILE_ENV}={raw} does not exist")
    else:
        try:
            root = ET.parse(path).getroot()
        except ET.ParseError as err:
            problems.append(f"{path}: not valid XML ({err})")
        else:
            whitelist = _child_texts(root, "interfaceWhiteList", "address")
            transports = _child_texts(root, "transport_descriptor", "type")
            builtin = not any(
                el.tag.endswith("useBuiltinTransports") and (el.text or "").strip() == "false" for el in root.iter()
            )
            if not whitelist or not all(_is_loopback(a) for a in whitelist):
                problems.append(f"interface whitelist {list(whitelist)} is not loopback-only")
            if builtin:
                problems.append("built-in transports are enabled (they bind other interfaces)")
            if "SHM" in transports:
                problems.append(
                    "a shared-memory transport: a reader that stops taking (a node held in a debugger) slows every "
                    "writer sending to it, the rig's too (the rig's profile says why it has none)"
                )
    return ProfileSummary(path, whitelist, transports, builtin, tuple(problems))


def _child_texts(root: ET.Element, parent: str, child: str) -> tuple[str, ...]:
    """The stripped texts of every ``child`` element of every ``parent`` element under ``root`` (tags matched
    without their XML namespace)."""
    return tuple(
        (element.text or "").strip()
        for outer in root.iter()
        if outer.tag.endswith(parent)
        for element in outer
        if element.tag.endswith(child)
    )


def _is_loopback(address: str) -> bool:
    try:
        return ipaddress.ip_address(address).is_loopback
    except ValueError:  # an interface name or a host name: not provably loopback
        return False


def exchange_probe(domain_id: int, timeout: float = 10.0) -> float:
    """Publish on one DDS participant and receive on another over loopback; returns the round time (s).

    Raises TimeoutError when nothing arrives within ``timeout`` s.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from std_msgs.msg import String

    contexts = []
    try:
        nodes = []
        for name in ("freefall_probe_pub", "freefall_probe_sub"):
            ctx = rclpy.Context()
            rclpy.init(context=ctx, domain_id=domain_id, signal_handler_options=rclpy.SignalHandlerOptions.NO)
            contexts.append(ctx)
            nodes.append(rclpy.create_node(name, context=ctx))
        received: list[str] = []
        nodes[1].create_subscription(String, "/freefall/probe", lambda m: received.append(m.data), 10)
        publisher = nodes[0].create_publisher(String, "/freefall/probe", 10)
        executor = SingleThreadedExecutor(context=contexts[1])
        executor.add_node(nodes[1])
        start = time.monotonic()
        while not received:
            if time.monotonic() - start > timeout:
                raise TimeoutError(f"no message crossed loopback DDS on domain {domain_id} in {timeout} s")
            publisher.publish(String(data="probe"))
            executor.spin_once(timeout_sec=0.05)
        return time.monotonic() - start
    finally:
        for ctx in contexts:
            ctx.try_shutdown()
