"""Recovery of a recording whose recorder was killed, or whose files are damaged (no ROS import).

Each mcap file that was not closed, or that has damage, is rewritten with the mcap library from every message
that can be read (:mod:`freefall_monitor.reading`: chunk CRCs checked, compressed chunks included); the
original is kept beside it as ``<file>.damaged`` (not part of the bag). Then ``metadata.yaml`` is written
afresh from the files, as rosbag2 writes it; one that could not be read, or that lists files that are not there,
is rewritten too (kept as ``metadata.yaml.damaged``). A recording that needs nothing is left as it is. sqlite3 files are
committed only when closed: an open one is lost with its recorder and cannot be recovered.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import yaml
from mcap.writer import CompressionType
from mcap.writer import Writer as McapWriter

from freefall_monitor.bag import METADATA, FileRecord, TopicRecord, write_metadata
from freefall_monitor.reading import Damage, FileScan, RecordingError, recording_files, scan_mcap
from freefall_monitor.recorder import CHUNK_SIZE


def _mcap_files(path: Path) -> tuple[list[Path], bool]:
    """The recording's mcap files in order, and whether its metadata.yaml lists them (one that cannot be read, lists
    files that are missing, or is missing does not)."""
    listed = True
    try:
        storage, files = recording_files(path)
    except RecordingError:
        if not path.is_dir():
            raise
        listed = False
        files = sorted(path.glob("*.mcap"), key=lambda f: (len(f.name), f.name))
        storage = "mcap" if files else ("sqlite3" if list(path.glob("*.db3")) else "")
    if storage == "sqlite3":
        raise RecordingError(
            f"{path}: a sqlite3 recording cannot be recovered (sqlite3 files are committed only when closed)"
        )
    if not files:
        raise RecordingError(f"{path}: no mcap file to recover")
    return files, listed


def _rewrite(file: Path, scan: FileScan) -> None:
    """Write the readable messages of ``file`` into a new, closed mcap file in its place."""
    fresh = file.with_name(f".{file.name}.recovering")
    with fresh.open("wb") as stream:
        writer = McapWriter(stream, chunk_size=CHUNK_SIZE, compression=CompressionType.NONE)
        writer.start(profile="ros2", library="freefall_rig recover")
        schema_ids = {
            sid: writer.register_schema(schema.name, schema.encoding, schema.data)
            for sid, schema in scan.schemas.items()
        }
        channel_ids = {}
        for channel in scan.channels.values():
            if channel.schema_id in schema_ids:
                channel_ids[channel.topic] = writer.register_channel(
                    channel.topic, channel.message_encoding, schema_ids[channel.schema_id], dict(channel.metadata)
                )
        for message in scan.messages:
            writer.add_message(channel_ids[message.topic], message.log_time_ns, message.data, message.log_time_ns)
        writer.finish()
    file.replace(file.with_name(f"{file.name}.damaged"))
    fresh.replace(file)


def recover(path: Path) -> dict[str, Any]:
    """Make a recording open again, keeping every message that can be read.

    Returns ``{"path", "rewritten": [file names], "metadata_rewritten": bool, "messages": n, "damage": [what could
    not be kept]}``.
    """
    path = Path(path)
    files, listed = _mcap_files(path)
    rewritten: list[str] = []
    damage: list[Damage] = []
    records: list[FileRecord] = []
    topics: dict[str, TopicRecord] = {}
    for file in files:
        scan = scan_mcap(file)
        if scan.damage or not scan.complete:
            damage += scan.damage
            _rewrite(file, scan)
            rewritten.append(file.name)
        record = FileRecord(file.name)
        types = {
            channel.topic: scan.schemas[channel.schema_id].name
            for channel in scan.channels.values()
            if channel.schema_id in scan.schemas
        }
        for channel in scan.channels.values():
            if channel.topic in types and channel.topic not in topics:
                qos = yaml.safe_load(channel.metadata.get("offered_qos_profiles", "") or "[]") or []
                topics[channel.topic] = TopicRecord(channel.topic, types[channel.topic], qos)
        for message in scan.messages:
            record.add(message.log_time_ns)
            topics[message.topic].count += 1
        records.append(record)
    metadata = path / METADATA
    if not listed and metadata.exists():  # unreadable, or naming files that are not there: kept, for forensics
        metadata.replace(path / f"{METADATA}.damaged")
    if rewritten or not listed:
        write_metadata(path, "mcap", records, list(topics.values()))
    for part in path.glob(".*.part"):  # a sqlite3 file its recorder never closed: nothing in it is committed
        shutil.rmtree(part, ignore_errors=True)
    return {
        "path": str(path),
        "rewritten": rewritten,
        "metadata_rewritten": bool(rewritten) or not listed,
        "messages": sum(r.count for r in records),
        "damage": [d.as_dict() for d in damage],
    }
