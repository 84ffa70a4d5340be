"""Every message and service of the contract: through rclpy on loopback DDS, and through rosbags into an mcap
bag (custom types registered from freefall_interfaces' own .msg/.srv files) and back, unchanged."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import rclpy
from msgtools import filled, plain
from rclpy.executors import SingleThreadedExecutor
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import Reader, StoragePlugin, Writer

import freefall_interfaces.msg as ffmsg
import freefall_interfaces.srv as ffsrv
from freefall_common.typestore import interface_definitions, rig_typestore
from freefall_rig.launching import lease_domain

MESSAGES = [
    "FlightCondition",
    "ReleaseCommand",
    "FaultCommand",
    "ResetCommand",
    "GearState",
    "ActuatorHydraulics",
    "HydraulicState",
    "RigState",
    "LockEvent",
    "ExtensionReport",
    "GearIndication",
    "SimHeartbeat",
]
SERVICES = ["Step", "Record", "Hold"]


def test_package_defines_exactly_the_contract():
    names = set(interface_definitions())
    expected = {f"freefall_interfaces/msg/{m}" for m in MESSAGES}
    expected |= {f"freefall_interfaces/srv/{s}_{half}" for s in SERVICES for half in ("Request", "Response")}
    assert names == expected


class Peers:
    """Two DDS participants on a leased domain: ``a`` publishes/serves, ``b`` subscribes/calls."""

    def __init__(self, domain_id: int) -> None:
        self.contexts = []
        self.nodes = []
        for name in ("peer_a", "peer_b"):
            ctx = rclpy.Context()
            rclpy.init(context=ctx, domain_id=domain_id, signal_handler_options=rclpy.SignalHandlerOptions.NO)
            self.contexts.append(ctx)
            self.nodes.append(rclpy.create_node(name, context=ctx))
        self.a, self.b = self.nodes
        self.executors = []
        for ctx, node in zip(self.contexts, self.nodes):
            executor = SingleThreadedExecutor(context=ctx)
            executor.add_node(node)
            self.executors.append(executor)

    def spin_until(self, done, timeout: float = 10.0, between=None) -> bool:
        deadline = time.monotonic() + timeout
        while not done():
            if time.monotonic() > deadline:
                return False
            if between:
                between()
            for executor in self.executors:
                executor.spin_once(timeout_sec=0.01)
        return True

    def entities(self) -> set:
        """Every publisher, subscription, service and client of both nodes."""
        return {e for n in self.nodes for e in (*n.publishers, *n.subscriptions, *n.services, *n.clients)}

    def destroy_since(self, before: set) -> None:
        """Destroy what the nodes have made since ``before`` (:meth:`entities`): a test's endpoints and
        services end with it, not answer the next test's calls in a repeated run."""
        for node in self.nodes:
            for made, destroy in (
                (node.publishers, node.destroy_publisher),
                (node.subscriptions, node.destroy_subscription),
                (node.services, node.destroy_service),
                (node.clients, node.destroy_client),
            ):
                for entity in [e for e in made if e not in before]:
                    destroy(entity)

    def close(self) -> None:
        for ctx in self.contexts:
            ctx.try_shutdown()


@pytest.fixture(scope="module")
def shared_peers() -> Iterator[Peers]:
    with lease_domain() as lease:
        pair = Peers(lease.domain_id)
        yield pair
        pair.close()


@pytest.fixture
def peers(shared_peers: Peers) -> Iterator[Peers]:
    """The module's two peers, with what a test makes on them destroyed after it."""
    before = shared_peers.entities()
    yield shared_peers
    shared_peers.destroy_since(before)


@pytest.mark.parametrize("name", MESSAGES)
def test_message_through_dds_and_an_mcap_bag(name: str, peers: Peers, tmp_path: Path):
    msg_cls = getattr(ffmsg, name)
    typename = f"freefall_interfaces/msg/{name}"
    topic = f"/test/{name.lower()}"
    sent = filled(msg_cls)

    decoded, raw = [], []
    peers.b.create_subscription(msg_cls, topic, decoded.append, 10)
    peers.b.create_subscription(msg_cls, topic, raw.append, 10, raw=True)
    pub = peers.a.create_publisher(msg_cls, topic, 10)
    assert peers.spin_until(lambda: decoded and raw, between=lambda: pub.publish(sent)), f"{name} never arrived"
    assert decoded[0] == sent

    # The bytes on the wire decode with rosbags' types built from the .msg files, and encode back identically.
    store = rig_typestore()
    via_rosbags = store.deserialize_cdr(raw[0], typename)
    assert plain(via_rosbags) == plain(sent)
    assert bytes(store.serialize_cdr(via_rosbags, typename)) == bytes(raw[0])

    bag = tmp_path / "bag"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection(topic, typename, typestore=store)
        writer.write(conn, 42, raw[0])
    with Reader(bag) as reader:
        [(conn, stamp, data)] = list(reader.messages())
        assert (conn.topic, conn.msgtype, stamp) == (topic, typename, 42)
        assert plain(store.deserialize_cdr(data, typename)) == plain(sent)
        # The definition travels with the bag (what ros2 bag, Foxglove and PlotJuggler decode with).
        top_level = conn.msgdef.data.split("\n=====")[0]
        assert [line.split()[1] for line in top_level.splitlines() if line and "=" not in line.split()[1]] == list(
            msg_cls.get_fields_and_field_types()
        )


@pytest.mark.parametrize("name", SERVICES)
def test_service_through_dds_and_an_mcap_bag(name: str, peers: Peers, tmp_path: Path):
    srv_cls = getattr(ffsrv, name)
    request, reply = filled(srv_cls.Request), filled(srv_cls.Response)
    served = []

    def serve(req, resp):
        served.append(req)
        return reply

    peers.a.create_service(srv_cls, f"/test/{name.lower()}", serve)
    client = peers.b.create_client(srv_cls, f"/test/{name.lower()}")
    assert peers.spin_until(client.service_is_ready), f"{name} service never appeared"
    future = client.call_async(request)
    assert peers.spin_until(future.done), f"{name} call never answered"
    assert served == [request]
    assert future.result() == reply

    store = rig_typestore()
    bag = tmp_path / "bag"
    halves = {"Request": request, "Response": reply}
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        for stamp, (half, msg) in enumerate(halves.items()):
            typename = f"freefall_interfaces/srv/{name}_{half}"
            conn = writer.add_connection(f"/test/{name.lower()}/{half.lower()}", typename, typestore=store)
            writer.write(conn, stamp, serialize_message(msg))
    with Reader(bag) as reader:
        back = {
            conn.msgtype.rsplit("_", 1)[1]: store.deserialize_cdr(data, conn.msgtype)
            for conn, _, data in reader.messages()
        }
    assert {half: plain(msg) for half, msg in back.items()} == {half: plain(msg) for half, msg in halves.items()}
