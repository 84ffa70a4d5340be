"""docs/interface.md is the interface as built: its tables are compared with the nodes themselves (every topic,
QoS, service and parameter they create, in each stepping mode) and with the .msg/.srv files (every field, its
type, and the unit its comment gives), so the reference cannot drift from the code."""

import os
import re
from pathlib import Path

import pytest
from doctables import DOC, documented
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

from freefall_common import names
from freefall_sim.model import load_nominal

ROOT = Path(os.environ["FREEFALL_ROOT"])
INTERFACES = ROOT / "freefall_interfaces"
NONE = "—"  # an empty cell
FLOATS = ("float32", "float64")
# What every rclpy node creates by itself (logging, parameter events and services, type descriptions).
INFRASTRUCTURE_TOPICS = ("/rosout", "/parameter_events")
INFRASTRUCTURE_SERVICE_PACKAGES = ("rcl_interfaces", "type_description_interfaces")
INFRASTRUCTURE_PARAMETERS = ("use_sim_time", "start_type_description_service")
MSG_LINE = re.compile(
    r"^(?P<type>\S+)\s+(?P<name>\w+)(?:=(?P<constant>\S+)|\s+(?P<default>[^#\s]+))?\s*(?:#\s*(?P<comment>.*))?$"
)


# ----- what the nodes create ----------------------------------------------------------------------
def qos_words(profile: object) -> str:
    reliability = "reliable" if profile.reliability == ReliabilityPolicy.RELIABLE else "best effort"
    durability = "transient local" if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL else "volatile"
    return f"{reliability}, {durability}"


def depth_words(by_mode: dict[str, int]) -> str:
    """``10`` when every mode has it at depth 10, else e.g. ``10 (realtime); 2000 (fast, lockstep)``."""
    if len(by_mode) == len(names.MODES) and len(set(by_mode.values())) == 1:
        return str(next(iter(by_mode.values())))
    groups: dict[int, list[str]] = {}
    for mode in names.MODES:
        if mode in by_mode:
            groups.setdefault(by_mode[mode], []).append(mode)
    return "; ".join(f"{depth} ({', '.join(modes)})" for depth, modes in groups.items())


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> dict:
    """Topics, QoS, services and parameters of a default monitor and of a sim in each mode."""
    from freefall_monitor.monitor_node import MonitorNode
    from freefall_rig.launching import InProcessNode, lease_domain
    from freefall_sim.sim_node import SimNode

    nodes: dict[str, object] = {}
    entities: dict[tuple, dict[str, int]] = {}  # (direction, topic, type, node, qos) -> {mode: depth}
    services: set[tuple[str, str, str]] = set()
    cwd = Path.cwd()
    os.chdir(tmp_path_factory.mktemp("monitor"))  # its default bag_dir is relative
    try:
        with lease_domain() as lease:
            for mode in names.MODES:
                overrides = [] if mode == names.REALTIME else [Parameter("mode", value=mode)]

                def factory(context: object, overrides: list = overrides) -> list:
                    return [SimNode(context=context, parameter_overrides=overrides), MonitorNode(context=context)]

                handle = InProcessNode(factory, domain_id=lease.domain_id).start()
                try:
                    for node in handle.nodes:
                        if mode == names.REALTIME:
                            nodes[node.get_name()] = inspect_parameters(node)
                        for direction, items in (("pub", node.publishers), ("sub", node.subscriptions)):
                            for item in items:
                                if item.topic_name in INFRASTRUCTURE_TOPICS:
                                    continue
                                kind = item.msg_type.__module__.split(".")[0] + "/msg/" + item.msg_type.__name__
                                key = (direction, item.topic_name, kind, node.get_name(), qos_words(item.qos_profile))
                                entities.setdefault(key, {})[mode] = item.qos_profile.depth
                        for service in node.services:
                            package = service.srv_type.__module__.split(".")[0]
                            if package not in INFRASTRUCTURE_SERVICE_PACKAGES:
                                kind = f"{package}/srv/{service.srv_type.__name__}"
                                services.add((service.service_name, kind, node.get_name()))
                finally:
                    handle.stop()
    finally:
        os.chdir(cwd)
    return {"parameters": nodes, "entities": entities, "services": services}


def inspect_parameters(node: object) -> dict[str, tuple[str, ...] | None]:
    """Each declared parameter as the doc's row: (name, type, unit, range, default, set at); None for the
    model's parameters (docs/parameters.md has them)."""
    model_keys = set(load_nominal().keys())
    rows: dict[str, tuple[str, ...] | None] = {}
    for name in node._parameters:
        if name in INFRASTRUCTURE_PARAMETERS:
            continue
        if name in model_keys:
            rows[name] = None
            continue
        parameter = node.get_parameter(name)
        descriptor = node.describe_parameter(name)
        ranges = descriptor.floating_point_range
        stated = re.search(r"\(([^()]*)\)$", descriptor.description) if ranges else None
        unit = stated.group(1) if stated else NONE  # a number with no unit says none
        if ranges:
            span = f"[{ranges[0].from_value:g}, {ranges[0].to_value:g}]"
        elif descriptor.additional_constraints.startswith("one of "):
            span = descriptor.additional_constraints.removeprefix("one of ")
        else:
            span = NONE
        rows[name] = (
            name,
            {"DOUBLE": "double", "DOUBLE_ARRAY": "double[]", "INTEGER": "integer", "STRING": "string", "BOOL": "bool"}[
                parameter.type_.name
            ],
            unit,
            span,
            value_words(parameter.value),
            "start" if descriptor.read_only else "start, run time",
        )
    return rows


def value_words(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return f"{value:g}"
    if isinstance(value, str):
        return value or "(empty)"
    return ", ".join(f"{v:g}" for v in value)


def test_every_published_topic_is_documented_with_its_type_and_qos(built):
    expected = {
        (topic, kind, node, qos, depth_words(modes))
        for (direction, topic, kind, node, qos), modes in built["entities"].items()
        if direction == "pub"
    }
    assert set(documented("published topics", 5)) == expected


def test_the_nodes_use_every_topic_of_the_names_module_with_its_type(built):
    used = {(topic, kind) for _direction, topic, kind, _node, _qos in built["entities"]}
    assert used == {(names.absolute(topic), kind) for topic, kind in names.TOPIC_TYPES.items()}


def test_every_subscription_is_documented_with_its_qos(built):
    expected = {
        (topic, node, qos, depth_words(modes))
        for (direction, topic, _kind, node, qos), modes in built["entities"].items()
        if direction == "sub"
    }
    assert set(documented("subscriptions", 4)) == expected


def test_every_service_is_documented_with_its_type(built):
    assert set(documented("services", 3)) == built["services"]


@pytest.mark.parametrize("node", [names.SIM_NODE, names.MONITOR_NODE])
def test_every_parameter_is_documented_with_unit_range_and_default(built, node):
    declared = built["parameters"][node]
    own = {row for row in declared.values() if row is not None}
    assert own, "the node declares none of its own parameters"
    assert set(documented(f"parameters of {node}", 6)) == own
    model = {name for name, row in declared.items() if row is None}
    if node == names.SIM_NODE:  # the model's parameters (docs/parameters.md) are all parameters of the sim
        assert model == set(load_nominal().keys())
        assert "parameters.md" in DOC.read_text()
    else:
        assert not model


# ----- the message definitions ----------------------------------------------------------------------
def definition_rows(path: Path) -> dict[str, list[tuple[str, str, str]]]:
    """(name, type, unit from the comment) of each line of a .msg, or of a .srv's request and response."""
    parts: dict[str, list[tuple[str, str, str]]] = {}
    part = f"{path.parent.name}/{path.stem}"
    if path.suffix == ".srv":
        part += " request"
    parts[part] = []
    for raw in path.read_text().splitlines():
        line = raw.strip()
        if line == "---":
            part = part.replace(" request", " response")
            parts[part] = []
            continue
        if not line or line.startswith("#"):
            continue
        match = MSG_LINE.match(line)
        assert match, f"{path.name}: cannot read line {line!r}"
        kind = match["type"]
        if match["constant"] is not None:
            kind = f"{kind} = {match['constant']}"
        elif match["default"] is not None:
            kind = f"{kind} (default {match['default']})"
        comment = match["comment"] or ""
        unit = re.split(r"[\s,]", comment, maxsplit=1)[0] if match["type"] in FLOATS and not match["constant"] else NONE
        parts[part].append((match["name"], kind, unit))
    return parts


DEFINITIONS = sorted([*(INTERFACES / "msg").glob("*.msg"), *(INTERFACES / "srv").glob("*.srv")])


@pytest.mark.parametrize("path", DEFINITIONS, ids=[p.name for p in DEFINITIONS])
def test_every_field_is_documented_with_its_type_and_unit(path):
    for part, rows in definition_rows(path).items():
        for _name, _kind, unit in rows:
            assert unit != "", f"{path.name}: a floating-point field without a unit in its comment"
        assert documented(part, 3) == rows, f"docs/interface.md '### {part}' differs from {path.name}"


def test_units_are_si_or_named_exceptions():
    allowed = {"s", "m", "m/s", "rad", "rad/s", "J", "N", "Pa", "kg/m^3", "m^3/s", "Pa*s", "g", "1", "degC", NONE}
    for path in DEFINITIONS:
        for rows in definition_rows(path).values():
            for name, _kind, unit in rows:
                assert unit in allowed, f"{path.name}: {name} in {unit!r}"
