"""Reading recordings (no ROS import): their messages in order, their summary, and what in them is damaged.

Every mcap file is read with the mcap library, chunk by chunk, each chunk's CRC checked. A file that was
closed is read through its summary (chunk offsets, message indexes), so damage in one chunk loses that chunk
only, and the messages it held are counted from its index: topic, time span and number. A file whose writer
was killed (no summary) is read from the start until it breaks off. What cannot be read is listed as
:class:`Damage`, never skipped silently; ``freefall bag recover`` rewrites such files from what can be read.
sqlite3 files are read by rosbags.
"""

from __future__ import annotations

import io
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, ChunkIndex, Message, MessageIndex, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from rosbags.rosbag2 import Reader

from freefall_monitor.bag import EXTENSIONS, METADATA
from freefall_monitor.decoding import rig_decoders

__all__ = ["Damage", "RecordingError", "Scan", "bag_info", "messages", "read_messages", "recording_files"]


class RecordingError(ValueError):
    """A path that is not a readable recording; the message says why and what to do."""


@dataclass(frozen=True)
class Damage:
    """What of a recording cannot be read."""

    file: str
    what: str  # in words
    topic: str | None = None  # None: not known (the file breaks off)
    start_ns: int | None = None  # span of the lost messages (log time)
    end_ns: int | None = None
    count: int | None = None  # messages lost; None: not known

    def describe(self) -> str:
        """One line for people."""
        parts = [f"{self.file}: {self.what}"]
        if self.topic is not None:
            parts.append(f"{self.count if self.count is not None else 'some'} message(s) of {self.topic} lost")
        if self.start_ns is not None and self.end_ns is not None:
            parts.append(f"log time {self.start_ns * 1e-9:.3f}-{self.end_ns * 1e-9:.3f} s")
        return ", ".join(parts)

    def as_dict(self) -> dict[str, Any]:
        """The JSON form (times in s)."""
        return {
            "file": self.file,
            "what": self.what,
            "topic": self.topic,
            "start": None if self.start_ns is None else self.start_ns * 1e-9,
            "end": None if self.end_ns is None else self.end_ns * 1e-9,
            "count": self.count,
        }


@dataclass
class RawMessage:
    """A message as stored: topic, type, log time (ns), CDR bytes."""

    topic: str
    msgtype: str
    log_time_ns: int
    data: bytes


@dataclass
class FileScan:
    """What one storage file gave."""

    messages: list[RawMessage] = field(default_factory=list)
    damage: list[Damage] = field(default_factory=list)
    complete: bool = True  # closed properly (summary and footer)
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)


def recording_files(path: Path) -> tuple[str, list[Path]]:
    """``(storage, files)`` of a recording, in order; RecordingError saying what is wrong otherwise."""
    path = Path(path)
    if not path.exists():
        raise RecordingError(f"{path}: no such recording")
    if not path.is_dir():
        raise RecordingError(f"{path}: is a file; a recording is the directory that holds {METADATA}")
    metadata = path / METADATA
    if metadata.exists():
        try:
            info = yaml.safe_load(metadata.read_text())["rosbag2_bagfile_information"]
            storage = str(info["storage_identifier"])
            files = [path / Path(name).name for name in info["relative_file_paths"]]
        except (OSError, UnicodeDecodeError, yaml.YAMLError, KeyError, TypeError) as err:
            reason = " ".join(str(err).split())  # (yaml's errors span lines, with a caret under the column)
            raise RecordingError(
                f"{metadata}: not a rosbag2 metadata file ({reason}); try: freefall bag recover {path}"
            ) from None
        missing = [f.name for f in files if not f.exists()]
        if missing:
            raise RecordingError(
                f"{path}: files listed in {METADATA} are missing: {', '.join(missing)}; "
                f"try: freefall bag recover {path}"
            )
        return storage, files
    for storage, extension in EXTENSIONS.items():
        files = sorted(path.glob(f"*{extension}"), key=lambda f: (len(f.name), f.name))
        if files:
            raise RecordingError(
                f"{path}: has {len(files)} {storage} file(s) but no {METADATA} (its recorder was killed?); "
                f"run: freefall bag recover {path}"
            )
    raise RecordingError(f"{path}: not a recording (no {METADATA} and no .mcap or .db3 files)")


def scan_mcap(file: Path) -> FileScan:
    """Every readable message of an mcap file, and what is damaged."""
    result = FileScan()
    with file.open("rb") as stream:
        summary = _summary(stream)
        if summary is not None and summary.chunk_indexes:
            result.schemas, result.channels = dict(summary.schemas), dict(summary.channels)
            for index in summary.chunk_indexes:
                _read_indexed_chunk(stream, file.name, index, result)
            if summary.statistics is not None:
                _count_unindexed_losses(file.name, summary.statistics.channel_message_counts, result)
        else:
            result.complete = summary is not None
            stream.seek(0)
            _read_linearly(stream, file.name, result)
    result.messages.sort(key=lambda m: m.log_time_ns)
    return result


def _summary(stream: IO[bytes]) -> Any:
    try:
        return make_reader(stream).get_summary()
    except (McapError, ValueError, EOFError, OSError, KeyError, IndexError, AssertionError):  # cut or corrupt end
        return None


def _take(records: list[Any], file: str, result: FileScan) -> None:
    for record in records:
        if isinstance(record, Schema):
            result.schemas[record.id] = record
        elif isinstance(record, Channel):
            result.channels[record.id] = record
        elif isinstance(record, Message):
            channel = result.channels.get(record.channel_id)
            schema = result.schemas.get(channel.schema_id) if channel is not None else None
            if channel is None or schema is None:
                result.damage.append(Damage(file, f"a message on unknown channel {record.channel_id}", count=1))
                continue
            result.messages.append(RawMessage(channel.topic, schema.name, record.log_time, bytes(record.data)))


def _read_indexed_chunk(stream: IO[bytes], file: str, index: ChunkIndex, result: FileScan) -> None:
    try:
        stream.seek(index.chunk_start_offset)
        raw = stream.read(index.chunk_length)
        chunk = next(iter(StreamReader(io.BytesIO(raw), skip_magic=True, emit_chunks=True).records))
        if not isinstance(chunk, Chunk):
            raise McapError("no chunk at the indexed offset")
        records = breakup_chunk(chunk, validate_crc=True)
    except Exception as err:  # noqa: BLE001 - any failure to read the chunk is damage, counted from its index
        lost = {channel_id: len(times) for channel_id, times in (_message_index(stream, index) or {}).items()}
        what = f"chunk at byte {index.chunk_start_offset} unreadable ({type(err).__name__}: {err})"
        if not lost:
            result.damage.append(Damage(file, what, None, index.message_start_time, index.message_end_time))
        for channel_id, count in lost.items():
            channel = result.channels.get(channel_id)
            topic = channel.topic if channel is not None else f"channel {channel_id}"
            result.damage.append(Damage(file, what, topic, index.message_start_time, index.message_end_time, count))
        return
    _take(records, file, result)
    # The chunk is whole; its message index (what seeking readers use) must be too, and agree with it.
    in_chunk: dict[int, list[int]] = {}
    for record in records:
        if isinstance(record, Message):
            in_chunk.setdefault(record.channel_id, []).append(record.log_time)
    indexed = _message_index(stream, index)
    if indexed is not None:
        indexed = {channel_id: times for channel_id, times in indexed.items() if times}
    if index.message_index_offsets and indexed != {k: sorted(v) for k, v in in_chunk.items()}:
        what = (
            f"message index of the chunk at byte {index.chunk_start_offset} damaged "
            "(its messages were read from the chunk itself)"
        )
        result.damage.append(Damage(file, what, None, index.message_start_time, index.message_end_time, 0))


def _count_unindexed_losses(file: str, expected: dict[int, int], result: FileScan) -> None:
    """Chunks whose message index is damaged too lose messages the index cannot count: the file's statistics
    (how many messages each channel has) say how many, in one entry per topic."""
    unknown = [d for d in result.damage if d.count is None]
    if not unknown:
        return
    read: dict[str, int] = {}
    for message in result.messages:
        read[message.topic] = read.get(message.topic, 0) + 1
    for channel_id, total in expected.items():
        channel = result.channels.get(channel_id)
        if channel is None:
            continue
        counted = sum(d.count or 0 for d in result.damage if d.topic == channel.topic)
        lost = total - read.get(channel.topic, 0) - counted
        if lost > 0:
            starts = [d.start_ns for d in unknown if d.start_ns is not None]
            ends = [d.end_ns for d in unknown if d.end_ns is not None]
            what = "lost in chunks whose index is damaged too (counted from the file's statistics)"
            result.damage.append(
                Damage(file, what, channel.topic, min(starts, default=None), max(ends, default=None), lost)
            )


def _message_index(stream: IO[bytes], index: ChunkIndex) -> dict[int, list[int]] | None:
    """The sorted log times (ns) of each channel's messages in a chunk, from its message index records (None
    when those are unreadable)."""
    times = {}
    for channel_id, offset in index.message_index_offsets.items():
        try:
            stream.seek(offset)
            raw = stream.read(index.message_index_length)
            record = next(iter(StreamReader(io.BytesIO(raw), skip_magic=True).records))
        except Exception:  # noqa: BLE001 - an unreadable index only leaves the count unknown
            return None
        if not isinstance(record, MessageIndex) or record.channel_id != channel_id:
            return None
        times[channel_id] = sorted(log_time for log_time, _offset in record.records)
    return times


def _read_linearly(stream: IO[bytes], file: str, result: FileScan) -> None:
    """A file without a summary: records from the start, each chunk's CRC checked, until the file breaks off."""
    reader = StreamReader(stream, emit_chunks=True)
    records = iter(reader.records)
    while True:
        try:
            record = next(records)
        except StopIteration:
            return
        except Exception as err:  # noqa: BLE001 - the file breaks off here (killed writer, or damage)
            where = stream.tell()
            last = max((m.log_time_ns for m in result.messages), default=None)
            result.damage.append(
                Damage(file, f"breaks off near byte {where} ({type(err).__name__}); the rest is lost", None, last)
            )
            return
        try:
            _take(breakup_chunk(record, validate_crc=True) if isinstance(record, Chunk) else [record], file, result)
        except Exception as err:  # noqa: BLE001 - one unreadable chunk: its messages are lost, the rest is read
            span = (record.message_start_time, record.message_end_time) if isinstance(record, Chunk) else (None, None)
            result.damage.append(Damage(file, f"chunk unreadable ({type(err).__name__}: {err})", None, *span))


@dataclass
class Scan:
    """A whole recording's damage, filled in while its messages are read (:func:`messages`)."""

    storage: str
    files: list[Path]
    damage: list[Damage] = field(default_factory=list)
    incomplete: list[str] = field(default_factory=list)  # files whose writer did not close them


def wanted_as(topic: str, topics: set[str] | None) -> str | None:
    """The name a recorded ``topic`` is read as: itself when no topics are asked for; else the asked name it is,
    or the asked relative name it resolves from in any namespace (``/rig_a/freefall/state`` is
    ``freefall/state``); None when it is not asked for."""
    if topics is None or topic in topics:
        return topic
    return next((name for name in topics if not name.startswith("/") and topic.endswith("/" + name)), None)


def messages(path: Path, topics: set[str] | None = None, scan: Scan | None = None) -> Iterator[RawMessage]:
    """Every readable message of a recording (only ``topics``, when given: absolute names, or relative ones
    matched in any namespace, and then named so) in log-time order, one file at a time in memory; what is
    damaged goes into ``scan``."""
    storage, files = recording_files(path)
    scan = scan if scan is not None else Scan(storage, files)
    scan.storage, scan.files = storage, files
    if storage == "mcap":
        for file in files:
            result = scan_mcap(file)
            scan.damage += result.damage
            if not result.complete:
                scan.incomplete.append(file.name)
            names = {m.topic: wanted_as(m.topic, topics) for m in result.messages}
            for message in result.messages:
                if (name := names[message.topic]) is not None:
                    message.topic = name
                    yield message
        return
    with Reader(Path(path)) as reader:
        wanted = {c.id: name for c in reader.connections if (name := wanted_as(c.topic, topics)) is not None}
        connections = [c for c in reader.connections if c.id in wanted]
        for connection, timestamp, data in reader.messages(connections=connections):
            yield RawMessage(wanted[connection.id], connection.msgtype, timestamp, bytes(data))


def read_messages(
    path: Path, topics: set[str] | None = None, scan: Scan | None = None
) -> Iterator[tuple[str, int, Any]]:
    """``(topic, log time ns, deserialized message)`` of every readable message of a recording, in order."""
    decode = rig_decoders().decode
    for message in messages(path, topics, scan):
        yield message.topic, message.log_time_ns, decode(message.data, message.msgtype)


def bag_info(path: Path) -> dict[str, Any]:
    """Topics with types and counts, duration (of the recorded log times), storage, files and damage."""
    found = Scan("", [])
    topics: dict[str, dict[str, Any]] = {}
    first = last = None
    count = 0
    for message in messages(path, scan=found):
        entry = topics.setdefault(message.topic, {"type": message.msgtype, "count": 0})
        entry["count"] += 1
        count += 1
        first = message.log_time_ns if first is None else min(first, message.log_time_ns)
        last = message.log_time_ns if last is None else max(last, message.log_time_ns)
    return {
        "path": str(path),
        "storage": found.storage,
        "files": [f.name for f in found.files],
        "topics": topics,
        "start": None if first is None else first * 1e-9,
        "duration": 0.0 if first is None or last is None else (last - first) * 1e-9,
        "messages": count,
        "damage": [d.as_dict() for d in found.damage],
        "incomplete_files": found.incomplete,
    }
