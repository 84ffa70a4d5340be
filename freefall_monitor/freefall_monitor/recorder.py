"""Bag recording (no ROS import: the node hands in CDR bytes, times and the publishers' QoS).

One recording is one rosbag2 bag (:mod:`freefall_monitor.bag`), split into files by the recorded time
(``split_duration``, in log time as rosbag2's ``max_bag_duration``) and by size (``split_size``). mcap files are
written by :mod:`freefall_monitor.mcap_writer`, laid out as the mcap library lays them out: every
``flush_interval`` (0.5 s of wall time) the open chunk is closed and the file flushed, so a SIGKILL loses at
most that much, and ``freefall bag recover`` makes the cut file whole again. ``metadata.yaml`` is rewritten at
every new file and at close. sqlite3 files are written by rosbags, which commits only when a file is closed:
with sqlite3 a crash loses the open file (use short splits).
"""

from __future__ import annotations

import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from rosbags.rosbag2 import StoragePlugin
from rosbags.rosbag2 import Writer as RosbagsWriter
from rosbags.rosbag2.metadata import parse_qos

from freefall_common.typestore import rig_typestore
from freefall_monitor.bag import (
    BAG_VERSION,
    EXTENSIONS,
    FileRecord,
    TopicRecord,
    message_definition,
    qos_yaml,
    type_hash,
    write_metadata,
)
from freefall_monitor.mcap_writer import ChunkedMcapWriter

CHUNK_SIZE = 1 << 20  # bytes: a chunk closes at this size, or at the flush interval, whichever comes first


class RecorderError(ValueError):
    """A recording that cannot start (the message names the path and why)."""


@dataclass
class _McapFile:
    """One open mcap file of the recording."""

    stream: IO[bytes]
    writer: ChunkedMcapWriter
    schemas: dict[str, int] = field(default_factory=dict)  # msgtype -> schema id
    channels: dict[str, int] = field(default_factory=dict)  # topic -> channel id

    def size(self) -> int:
        return self.writer.size


@dataclass
class _SqliteFile:
    """One open sqlite3 file, written by rosbags into a hidden directory until it is closed."""

    directory: Path
    writer: RosbagsWriter
    connections: dict[str, Any] = field(default_factory=dict)  # topic -> rosbags Connection


class BagRecorder:
    """Writes serialized messages into one rosbag2 bag, split into files, flushed periodically."""

    def __init__(
        self,
        path: Path,
        *,
        storage: str = "mcap",
        split_duration: float = 60.0,
        split_size: int = 256 * 2**20,
        flush_interval: float = 0.5,
    ) -> None:
        if storage not in EXTENSIONS:
            raise RecorderError(f"storage {storage!r}: allowed {', '.join(EXTENSIONS)}")
        self.path = Path(path)
        if self.path.exists() and (not self.path.is_dir() or any(self.path.iterdir())):
            raise RecorderError(f"{self.path} exists and is not an empty directory")
        try:
            self.path.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            raise RecorderError(f"{self.path}: cannot create the recording ({err.strerror})") from None
        self.storage = storage
        self.split_duration_ns = int(split_duration * 1e9)
        self.split_size, self.flush_interval = split_size, flush_interval
        self.topics: dict[str, TopicRecord] = {}
        self.files: list[FileRecord] = []
        self._open: _McapFile | _SqliteFile | None = None
        self._last_flush = time.monotonic()

    @property
    def counts(self) -> dict[str, int]:
        """Messages recorded per topic."""
        return {name: topic.count for name, topic in self.topics.items()}

    def add_topic(self, topic: str, msgtype: str, offered_qos: list[dict[str, Any]] | None = None) -> None:
        """Record ``topic`` of ``msgtype`` (ROS name); ``offered_qos`` are its publishers' profiles (rosbag2's
        form, :func:`freefall_monitor.bag.qos_profile`), which can still change until its first message."""
        record = self.topics.setdefault(topic, TopicRecord(topic, msgtype))
        if offered_qos is not None and not record.count:
            record.offered_qos = offered_qos

    def write(self, topic: str, log_time_ns: int, data: bytes, publish_time_ns: int | None = None) -> None:
        """Append one serialized (CDR) message logged at ``log_time_ns`` (and sent at ``publish_time_ns``)."""
        if self._due_for_split(log_time_ns):
            self._close_file()
        if self._open is None:
            self._open_file()
        record = self.topics[topic]
        if isinstance(self._open, _McapFile):
            channel = self._channel(self._open, record)
            self._open.writer.add_message(channel, log_time_ns, data, publish_time_ns or log_time_ns)
        else:
            assert self._open is not None
            connection = self._open.connections.get(topic)
            if connection is None:
                connection = self._open.writer.add_connection(
                    topic,
                    record.msgtype,
                    typestore=rig_typestore(),
                    offered_qos_profiles=parse_qos(record.offered_qos),  # type: ignore[arg-type]  # rosbag2's dict form
                )
                self._open.connections[topic] = connection
            self._open.writer.write(connection, log_time_ns, data)
        record.count += 1
        self.files[-1].add(log_time_ns)
        if time.monotonic() - self._last_flush >= self.flush_interval:
            self.flush()

    def flush(self) -> None:
        """Put everything written so far into the file (mcap: the open chunk is closed)."""
        self._last_flush = time.monotonic()
        if isinstance(self._open, _McapFile):
            self._open.writer.flush()

    def close(self) -> None:
        """Close the open file and write the final ``metadata.yaml`` (the recording is then complete)."""
        self._close_file()
        write_metadata(self.path, self.storage, self.files, list(self.topics.values()))

    # ----- files --------------------------------------------------------------------------------------
    def _due_for_split(self, log_time_ns: int) -> bool:
        if self._open is None or not self.files or self.files[-1].start_ns is None:
            return False
        if log_time_ns - self.files[-1].start_ns >= self.split_duration_ns:
            return True
        return isinstance(self._open, _McapFile) and self._open.size() >= self.split_size

    def _open_file(self) -> None:
        name = f"{self.path.name}_{len(self.files)}{EXTENSIONS[self.storage]}"
        self.files.append(FileRecord(name))
        if self.storage == "mcap":
            stream = (self.path / name).open("wb")
            mcap = ChunkedMcapWriter(stream, chunk_size=CHUNK_SIZE)
            mcap.start(profile="ros2", library="freefall_rig")
            self._open = _McapFile(stream, mcap)
        else:
            directory = self.path / f".{name}.part"
            sqlite = RosbagsWriter(directory, version=BAG_VERSION, storage_plugin=StoragePlugin.SQLITE3)
            sqlite.open()
            self._open = _SqliteFile(directory, sqlite)
        write_metadata(self.path, self.storage, self.files, list(self.topics.values()))

    def _channel(self, file: _McapFile, record: TopicRecord) -> int:
        channel = file.channels.get(record.name)
        if channel is None:
            schema = file.schemas.get(record.msgtype)
            if schema is None:
                schema = file.writer.register_schema(
                    record.msgtype, "ros2msg", message_definition(record.msgtype).encode()
                )
                file.schemas[record.msgtype] = schema
            metadata = {
                "offered_qos_profiles": qos_yaml(record.offered_qos),
                "topic_type_hash": type_hash(record.msgtype),
            }
            channel = file.writer.register_channel(record.name, "cdr", schema, metadata)
            file.channels[record.name] = channel
        return channel

    def _close_file(self) -> None:
        file, self._open = self._open, None
        if isinstance(file, _McapFile):
            file.writer.finish()
            file.stream.close()
        elif isinstance(file, _SqliteFile):
            file.writer.close()
            produced = next(file.directory.glob("*.db3"))
            produced.replace(self.path / self.files[-1].name)
            shutil.rmtree(file.directory, ignore_errors=True)
