"""Bag recording, recovery and reading with rosbags (no ROS import: the node hands in CDR bytes).

A *recording* is a directory holding one or more rosbag2 bags, its *parts* ``<name>_0000``, ``<name>_0001``, ...
(rosbags writes one storage file per bag, so a split starts a new part). Each part opens on its own in
``ros2 bag``, Foxglove or PlotJuggler; ``freefall replay`` and ``freefall bag info`` read them all in order.

Crash safety. rosbags' mcap writer keeps the open chunk in memory and writes the summary, footer and
``metadata.yaml`` only at close; its sqlite3 writer commits only at close. The recorder therefore closes the
mcap chunk every ``flush_interval`` (0.5 s) and flushes the file, and splits at ``split_duration`` /
``split_size``; a SIGKILL loses at most the last flush interval. :func:`recover` makes such a truncated part
open again by re-writing every complete record it holds into a fresh, closed bag (as ``mcap recover`` does).
For sqlite3 the split is the only protection: use short splits.
"""

from __future__ import annotations

import shutil
import struct
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from rosbags.rosbag2 import Reader, ReaderError, StoragePlugin, Writer

from freefall_monitor.bag import rig_typestore

__all__ = ["BagRecorder", "ReaderError", "bag_info", "parts_of", "read_messages", "recover"]
MCAP_MAGIC = b"\x89MCAP0\r\n"
BAG_VERSION = 9


@dataclass
class Part:
    """One open bag of a recording."""

    path: Path
    writer: Writer
    connections: dict
    started: float  # time.monotonic()


class BagRecorder:
    """Writes serialized messages into a recording, split by duration or size, flushed periodically."""

    def __init__(self, path: Path, *, storage: str = "mcap", split_duration: float = 60.0,
                 split_size: int = 256 * 2**20, flush_interval: float = 0.5) -> None:
        if storage not in ("mcap", "sqlite3"):
            raise ValueError(f"storage {storage!r}: allowed mcap, sqlite3")
        self.path = Path(path)
        if self.path.exists() and any(self.path.iterdir()):
            raise FileExistsError(f"{self.path} exists and is not empty")
        self.path.mkdir(parents=True, exist_ok=True)
        self.storage = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
        self.split_duration, self.split_size, self.flush_interval = split_duration, split_size, flush_interval
        self.topics: dict[str, str] = {}  # topic -> msgtype
        self.counts: dict[str, int] = {}
        self.parts: list[Path] = []
        self._part: Part | None = None
        self._last_flush = time.monotonic()

    def add_topic(self, topic: str, msgtype: str) -> None:
        """Record ``topic`` of ``msgtype`` (ROS name, e.g. ``freefall_interfaces/msg/RigState``)."""
        self.topics[topic] = msgtype
        self.counts.setdefault(topic, 0)
        if self._part is not None:
            self._connect(self._part, topic)

    def write(self, topic: str, timestamp_ns: int, data: bytes) -> None:
        """Append one serialized (CDR) message."""
        part = self._part or self._open_part()
        if (time.monotonic() - part.started > self.split_duration
                or (self.storage is StoragePlugin.MCAP and self._size(part) > self.split_size)):
            self._close_part()
            part = self._open_part()
        part.writer.write(part.connections[topic], timestamp_ns, data)
        self.counts[topic] += 1
        if time.monotonic() - self._last_flush >= self.flush_interval:
            self.flush()

    def flush(self) -> None:
        """Put everything written so far into the file (an mcap chunk is closed and flushed)."""
        self._last_flush = time.monotonic()
        part = self._part
        if part is None or self.storage is not StoragePlugin.MCAP:
            return
        storage = part.writer.storage  # rosbags McapWriter: close the chunk now rather than at 1 MiB
        if storage.chunk.bio.tell():
            storage.close_chunk()
        storage.bio.flush()

    def close(self) -> None:
        """Close the open part (the recording is then complete)."""
        self._close_part()

    def _open_part(self) -> Part:
        path = self.path / f"{self.path.name}_{len(self.parts):04d}"
        writer = Writer(path, version=BAG_VERSION, storage_plugin=self.storage)
        writer.open()
        part = Part(path, writer, {}, time.monotonic())
        for topic in self.topics:
            self._connect(part, topic)
        self.parts.append(path)
        self._part = part
        return part

    def _connect(self, part: Part, topic: str) -> None:
        part.connections[topic] = part.writer.add_connection(topic, self.topics[topic], typestore=rig_typestore())

    def _close_part(self) -> None:
        if self._part is not None:
            self._part.writer.close()
            self._part = None

    @staticmethod
    def _size(part: Part) -> int:
        return part.writer.storage.bio.tell()


def parts_of(path: Path) -> list[Path]:
    """The bags of a recording in order (a single bag directory is its own only part)."""
    path = Path(path)
    if (path / "metadata.yaml").exists() or list(path.glob("*.mcap")) or list(path.glob("*.db3")):
        return [path]
    parts = sorted(p for p in path.iterdir() if p.is_dir() and not p.name.startswith("."))
    if not parts:
        raise FileNotFoundError(f"{path}: no bag in it")
    return parts


def read_messages(path: Path, topics: set[str] | None = None) -> Iterator[tuple[str, int, object]]:
    """``(topic, bag timestamp ns, deserialized message)`` of every part of a recording, in order."""
    store = rig_typestore()
    for part in parts_of(path):
        with Reader(part) as reader:
            wanted = [c for c in reader.connections if topics is None or c.topic in topics]
            for connection, timestamp, data in reader.messages(connections=wanted):
                yield connection.topic, timestamp, store.deserialize_cdr(data, connection.msgtype)


def bag_info(path: Path) -> dict:
    """Topics with types and counts, duration and storage of a recording."""
    topics: dict[str, dict] = {}
    start, end, storages = None, None, set()
    for part in parts_of(path):
        storages.add("mcap" if list(part.glob("*.mcap")) else "sqlite3")
        with Reader(part) as reader:
            for connection in reader.connections:
                entry = topics.setdefault(connection.topic, {"type": connection.msgtype, "count": 0})
                entry["count"] += connection.msgcount
            if reader.message_count:
                start = reader.start_time if start is None else min(start, reader.start_time)
                end = reader.end_time if end is None else max(end, reader.end_time)
    return {"path": str(path), "parts": len(parts_of(path)), "storage": sorted(storages), "topics": topics,
            "duration": (end - start) * 1e-9 if start is not None else 0.0,
            "messages": sum(t["count"] for t in topics.values())}


def _records(data: bytes, offset: int) -> Iterator[tuple[int, bytes]]:
    """``(opcode, body)`` of each complete mcap record from ``offset``; stops at the first truncated one."""
    while offset + 9 <= len(data):
        opcode, length = data[offset], struct.unpack_from("<Q", data, offset + 1)[0]
        if offset + 9 + length > len(data):
            return
        yield opcode, data[offset + 9:offset + 9 + length]
        offset += 9 + length


def _string(body: bytes, offset: int) -> tuple[str, int]:
    length = struct.unpack_from("<I", body, offset)[0]
    return body[offset + 4:offset + 4 + length].decode(), offset + 4 + length


def recover(part: Path) -> dict:
    """Make a bag part whose writer was killed open again, keeping every complete message.

    Returns what was done: ``{"path", "recovered": bool, "messages": n}``. A part that opens already is left as
    it is. The truncated file is kept beside the new bag as ``<name>.mcap.truncated``.
    """
    part = Path(part)
    try:
        with Reader(part) as reader:
            return {"path": str(part), "recovered": False, "messages": reader.message_count}
    except Exception:  # noqa: BLE001 - any reader error means it needs recovering
        pass
    files = list(part.glob("*.mcap")) + list(part.glob("*.mcap.truncated"))
    if not files:
        raise FileNotFoundError(f"{part}: no mcap file to recover (sqlite3 parts cannot be recovered: their "
                                "writer commits only at close)")
    source = files[0]
    data = source.read_bytes()
    if not data.startswith(MCAP_MAGIC):
        raise ValueError(f"{source}: not an mcap file")
    schemas: dict[int, tuple[str, str]] = {}  # id -> (name, definition)
    channels: dict[int, tuple[str, int]] = {}  # id -> (topic, schema id)
    messages: list[tuple[int, int, bytes]] = []

    def take(opcode: int, body: bytes) -> None:
        if opcode == 0x03:  # schema
            schema_id = struct.unpack_from("<H", body, 0)[0]
            name, offset = _string(body, 2)
            _, offset = _string(body, offset)  # encoding
            length = struct.unpack_from("<I", body, offset)[0]
            schemas[schema_id] = (name, body[offset + 4:offset + 4 + length].decode())
        elif opcode == 0x04:  # channel
            channel_id, schema_id = struct.unpack_from("<HH", body, 0)
            topic, _ = _string(body, 4)
            channels[channel_id] = (topic, schema_id)
        elif opcode == 0x05:  # message
            channel_id, _, log_time, _ = struct.unpack_from("<HIQQ", body, 0)
            messages.append((channel_id, log_time, body[22:]))
        elif opcode == 0x06:  # chunk: uncompressed chunks only (the recorder writes no compression)
            offset = 8 + 8 + 8 + 4
            compression, offset = _string(body, offset)
            size = struct.unpack_from("<Q", body, offset)[0]
            if compression:
                return
            inner = body[offset + 8:offset + 8 + size]
            for inner_opcode, inner_body in _records(inner, 0):
                take(inner_opcode, inner_body)

    for opcode, body in _records(data, len(MCAP_MAGIC)):
        take(opcode, body)
    work = part.parent / f".{part.name}.recover"
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir()
    fresh = work / part.name
    store = rig_typestore()
    with Writer(fresh, version=BAG_VERSION, storage_plugin=StoragePlugin.MCAP) as writer:
        connections = {cid: writer.add_connection(topic, schemas[sid][0], typestore=store)
                       for cid, (topic, sid) in channels.items() if sid in schemas}
        for cid, log_time, payload in messages:
            if cid in connections:
                writer.write(connections[cid], log_time, payload)
    shutil.move(str(source), str(fresh / f"{part.name}.mcap.truncated"))  # kept for forensics, never read
    shutil.rmtree(part)
    fresh.rename(part)
    work.rmdir()
    return {"path": str(part), "recovered": True, "messages": len(messages)}
