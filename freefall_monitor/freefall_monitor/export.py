"""A recording as CSV (no ROS): one file per topic, every field flattened to a column, units in the header.

Columns are dotted field paths with array indices (``gears[1].angle``), after ``log_time`` (s, the recording's
clock). A field's unit comes from its message definition: the rig's messages give it as the first word of the
field's comment; the standard messages the rig uses have theirs in ``STANDARD_UNITS``. Arrays that change length
between messages get the columns of the longest, left empty where a message has fewer elements.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np

from freefall_common.typestore import interface_definitions
from freefall_monitor.reading import Scan, read_messages

# Units of the standard messages' fields as the rig fills them (SI; the contract's).
STANDARD_UNITS = {
    ("sensor_msgs/msg/JointState", "position"): "rad",
    ("sensor_msgs/msg/JointState", "velocity"): "rad/s",
    ("sensor_msgs/msg/JointState", "effort"): "N m",
    ("builtin_interfaces/msg/Time", "sec"): "s",
    ("builtin_interfaces/msg/Time", "nanosec"): "ns",
    ("geometry_msgs/msg/Point", "x"): "m",
    ("geometry_msgs/msg/Point", "y"): "m",
    ("geometry_msgs/msg/Point", "z"): "m",
    ("geometry_msgs/msg/Vector3", "x"): "m",
    ("geometry_msgs/msg/Vector3", "y"): "m",
    ("geometry_msgs/msg/Vector3", "z"): "m",
}
FLOAT_FIELD = re.compile(r"^\s*float(32|64)(\[\])?\s+(?P<name>\w+)\s*(?:#\s*(?P<comment>.*))?$")


def rig_units() -> dict[tuple[str, str], str]:
    """``(message type, field) -> unit`` of every floating-point field of the rig's own messages."""
    units = {}
    for msgtype, text in interface_definitions().items():
        for line in text.splitlines():
            match = FLOAT_FIELD.match(line)
            if match and match["comment"]:
                units[(msgtype, match["name"])] = re.split(r"[\s,]", match["comment"].strip(), maxsplit=1)[0]
    return units


def flatten(message: Any, units: dict[tuple[str, str], str], prefix: str = "") -> Iterator[tuple[str, str, Any]]:
    """``(column, unit, value)`` of every leaf field of a deserialized message, depth first in field order."""
    msgtype = message.__msgtype__
    for name in message.__dataclass_fields__:
        if name == "__msgtype__":
            continue
        value = getattr(message, name)
        path = f"{prefix}{name}"
        unit = units.get((msgtype, name), STANDARD_UNITS.get((msgtype, name), ""))
        if hasattr(value, "__msgtype__"):
            yield from flatten(value, units, path + ".")
        elif isinstance(value, (list, tuple, np.ndarray)):
            for index, item in enumerate(value):
                if hasattr(item, "__msgtype__"):
                    yield from flatten(item, units, f"{path}[{index}].")
                else:
                    yield f"{path}[{index}]", unit, item.item() if isinstance(item, np.generic) else item
        else:
            yield path, unit, value


def export_csv(bag: Path, out_dir: Path) -> tuple[dict[str, Path], Scan]:
    """Write one CSV per topic of ``bag`` into ``out_dir``; returns ``{topic: file}`` and what of the recording
    was damaged (its readable messages are all written). The file is the topic's name with ``/`` as ``__``
    (``/freefall/state`` -> ``freefall__state.csv``)."""
    units = rig_units()
    rows: dict[str, list[dict[str, Any]]] = {}
    columns: dict[str, dict[str, str]] = {}  # per topic: column -> unit, in first-seen order
    scan = Scan("", [])
    for topic, log_time_ns, message in read_messages(bag, scan=scan):
        row = {"log_time": log_time_ns * 1e-9}
        seen = columns.setdefault(topic, {"log_time": "s"})
        for column, unit, value in flatten(message, units):
            row[column] = value
            seen.setdefault(column, unit)
        rows.setdefault(topic, []).append(row)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = {}
    for topic, topic_rows in rows.items():
        path = out_dir / (topic.strip("/").replace("/", "__") + ".csv")
        names = list(columns[topic])
        with path.open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow([f"{c} ({columns[topic][c]})" if columns[topic][c] else c for c in names])
            writer.writerows([row.get(c, "") for c in names] for row in topic_rows)
        written[topic] = path
    return written, scan
