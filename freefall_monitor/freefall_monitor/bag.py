"""rosbag2 bags for the rig, as rosbag2 itself writes them (no ROS import).

A *recording* is one rosbag2 bag: a directory ``NAME`` holding ``metadata.yaml`` (rosbag2's version 9) and the
storage files it lists, ``NAME_0.mcap``, ``NAME_1.mcap``, ... (or ``.db3`` with sqlite3). In every mcap file the
header's profile is ``ros2``, schemas are ``ros2msg`` definitions with their dependencies, messages are CDR, and
each channel carries the publishers' ``offered_qos_profiles`` and its ``topic_type_hash`` (RIHS01), so
``ros2 bag``, Foxglove, PlotJuggler and rosbags open it as they open a bag of ``ros2 bag record``.

The rig's custom types come from the installed ``freefall_interfaces`` ``.msg`` files (the one definition of
them), registered on top of the stock ROS 2 Jazzy typestore of rosbags (:mod:`freefall_common.typestore`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import yaml

from freefall_common.typestore import rig_typestore

BAG_VERSION: Literal[9] = 9  # rosbag2's metadata version in ROS 2 Jazzy
ROS_DISTRO = "jazzy"
METADATA = "metadata.yaml"
EXTENSIONS = {"mcap": ".mcap", "sqlite3": ".db3"}
INFINITE = {"sec": 9223372036, "nsec": 854775807}  # rosbag2's spelling of an infinite QoS duration


@functools.cache
def message_definition(msgtype: str) -> str:
    """The ``ros2msg`` definition of ``msgtype`` with its dependencies, as rosbag2 puts it in an mcap schema."""
    return rig_typestore().generate_msgdef(msgtype, ros_version=2)[0]


@functools.cache
def type_hash(msgtype: str) -> str:
    """The RIHS01 type hash of ``msgtype`` (rosbag2's ``type_description_hash``)."""
    return rig_typestore().hash_rihs01(msgtype)


def qos_profile(
    *,
    history: str,
    depth: int,
    reliability: str,
    durability: str,
    deadline_ns: int | None = None,
    lifespan_ns: int | None = None,
    liveliness: str = "automatic",
    liveliness_lease_ns: int | None = None,
) -> dict[str, Any]:
    """One offered QoS profile in rosbag2's version-9 form (policies as words, durations as sec/nsec; None:
    infinite)."""

    def duration(ns: int | None) -> dict[str, int]:
        return dict(INFINITE) if ns is None else {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}

    return {
        "history": history,
        "depth": depth,
        "reliability": reliability,
        "durability": durability,
        "deadline": duration(deadline_ns),
        "lifespan": duration(lifespan_ns),
        "liveliness": liveliness,
        "liveliness_lease_duration": duration(liveliness_lease_ns),
        "avoid_ros_namespace_conventions": False,
    }


def qos_yaml(profiles: list[dict[str, Any]]) -> str:
    """Profiles as the YAML text an mcap channel's ``offered_qos_profiles`` holds."""
    return yaml.safe_dump(profiles, sort_keys=False) if profiles else ""


@dataclass
class TopicRecord:
    """A topic of a recording: its type, offered QoS and message count."""

    name: str
    msgtype: str
    offered_qos: list[dict[str, Any]] = field(default_factory=list)
    count: int = 0


@dataclass
class FileRecord:
    """One storage file of a recording and the span of its messages (log times, ns)."""

    name: str  # relative to the recording
    count: int = 0
    start_ns: int | None = None
    end_ns: int | None = None

    @property
    def span_ns(self) -> int:
        """Last minus first log time (ns); 0 for an empty file."""
        return 0 if self.start_ns is None or self.end_ns is None else self.end_ns - self.start_ns

    def add(self, log_time_ns: int) -> None:
        """Count one more message logged at ``log_time_ns``."""
        self.count += 1
        self.start_ns = log_time_ns if self.start_ns is None else min(self.start_ns, log_time_ns)
        self.end_ns = log_time_ns if self.end_ns is None else max(self.end_ns, log_time_ns)


def metadata_document(storage: str, files: list[FileRecord], topics: list[TopicRecord]) -> dict[str, Any]:
    """The ``metadata.yaml`` of a recording, as rosbag2 (Jazzy, version 9) writes it."""
    starts = [f.start_ns for f in files if f.start_ns is not None]
    ends = [f.end_ns for f in files if f.end_ns is not None]
    start = min(starts) if starts else 0
    return {
        "rosbag2_bagfile_information": {
            "version": BAG_VERSION,
            "storage_identifier": storage,
            "duration": {"nanoseconds": (max(ends) - start) if ends else 0},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(f.count for f in files),
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": t.name,
                        "type": t.msgtype,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": t.offered_qos,
                        "type_description_hash": type_hash(t.msgtype),
                    },
                    "message_count": t.count,
                }
                for t in topics
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f.name for f in files],
            "files": [
                {
                    "path": f.name,
                    "starting_time": {"nanoseconds_since_epoch": f.start_ns or 0},
                    "duration": {"nanoseconds": f.span_ns},
                    "message_count": f.count,
                }
                for f in files
            ],
            "custom_data": {},
            "ros_distro": ROS_DISTRO,
        }
    }


def write_metadata(path: Path, storage: str, files: list[FileRecord], topics: list[TopicRecord]) -> None:
    """Write ``path/metadata.yaml`` whole or not at all (a crash in between leaves the previous one)."""
    text = yaml.safe_dump(metadata_document(storage, files, topics), sort_keys=False)
    temporary = path / f".{METADATA}.tmp"
    temporary.write_text(text)
    temporary.replace(path / METADATA)
