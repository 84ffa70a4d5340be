"""A chunked, uncompressed MCAP writer for the recorder's hot path (no ROS import).

It lays a file out record for record as the mcap library's ``Writer`` does with ``CompressionType.NONE`` and
its other defaults (every index, statistics, summary offsets, chunk and summary CRCs; a test checks the bytes
are the same), and writes the records other than messages with that library's record classes. A message is
appended to the open chunk with one ``struct`` pack, and a chunk's times, message indexes and counts are summed
up when it closes: the library builds a record object per message, packs each field on its own and keeps the
statistics message by message. The recorder (``freefall bench monitor`` prints its rate against a plain rosbags
writer's) went from 0.68-0.70 times the rosbags writer's rate to 1.17-1.38 times (two runs each, side by side).
"""

from __future__ import annotations

import itertools
import struct
import zlib
from typing import IO

from mcap.data_stream import RecordBuilder
from mcap.opcode import Opcode
from mcap.records import (
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.writer import MCAP0_MAGIC

# opcode, record length, channel id, sequence, log time, publish time (the data follows)
_MESSAGE_HEAD = struct.Struct("<BQHIQQ")
_MESSAGE = Opcode.MESSAGE.value
# opcode, record length, channel id, length of the (log time, offset) pairs that follow
_INDEX_HEAD = struct.Struct("<BQHI")
_MESSAGE_FIELDS = _MESSAGE_HEAD.size - 9  # the record length counts what follows the opcode and length


def _encoded(record: McapRecord) -> bytes:
    builder = RecordBuilder()
    record.write(builder)
    return builder.end()


class ChunkedMcapWriter:
    """Writes an MCAP file to ``stream`` (binary, positioned at its start): schemas, channels and messages go
    into chunks of about ``chunk_size`` bytes; :meth:`flush` closes the open chunk, :meth:`finish` writes the
    summary and the footer."""

    def __init__(self, stream: IO[bytes], chunk_size: int = 1 << 20) -> None:
        self._stream, self._chunk_size = stream, chunk_size
        self.size = 0  # bytes written to the stream (the open chunk not counted): its size, without a system call
        self._schemas: list[Schema] = []
        self._channels: list[Channel] = []
        self._chunk_indexes: list[ChunkIndex] = []
        # messages per channel id in the closed chunks, in the order of each one's first
        self._message_counts: dict[int, int] = {}
        self._chunk = bytearray()  # the open chunk's records
        self._chunk_index: dict[int, list[tuple[int, int]]] = {}  # channel id -> (log time, offset in chunk)

    def start(self, profile: str, library: str) -> None:
        """Write the magic and the header record."""
        self._write(MCAP0_MAGIC)
        self._write(_encoded(Header(profile, library)))

    def register_schema(self, name: str, encoding: str, data: bytes) -> int:
        """A new schema (into the open chunk); returns its id (1, 2, ...)."""
        schema = Schema(id=len(self._schemas) + 1, name=name, encoding=encoding, data=data)
        self._schemas.append(schema)
        self._add_to_chunk(schema)
        return schema.id

    def register_channel(self, topic: str, message_encoding: str, schema_id: int, metadata: dict[str, str]) -> int:
        """A new channel (into the open chunk); returns its id (1, 2, ...)."""
        channel = Channel(
            id=len(self._channels) + 1,
            topic=topic,
            message_encoding=message_encoding,
            schema_id=schema_id,
            metadata=metadata,
        )
        self._channels.append(channel)
        self._add_to_chunk(channel)
        return channel.id

    def add_message(self, channel_id: int, log_time: int, data: bytes, publish_time: int) -> None:
        """Append one message (times in ns) to the open chunk; the chunk closes once it exceeds its size. (The
        chunk's times and the statistics are summed up from its message indexes when it closes.)"""
        chunk = self._chunk
        index = self._chunk_index.get(channel_id)
        if index is None:
            index = self._chunk_index[channel_id] = []
        index.append((log_time, len(chunk)))
        chunk += _MESSAGE_HEAD.pack(_MESSAGE, _MESSAGE_FIELDS + len(data), channel_id, 0, log_time, publish_time)
        chunk += data
        if len(chunk) > self._chunk_size:
            self._close_chunk()

    def flush(self) -> None:
        """Close the open chunk (if it holds a message) and flush the stream."""
        self._close_chunk()
        self._stream.flush()

    def finish(self) -> None:
        """Close the open chunk, then write the data end, the summary, its offsets, the footer and the magic
        (the stream is left open)."""
        self._close_chunk()
        self._write(_encoded(DataEnd(0)))
        summary_start = self.size
        summary = bytearray()
        offsets = []
        statistics = Statistics(
            attachment_count=0,
            channel_count=len(self._channels),
            channel_message_counts=self._message_counts,
            chunk_count=len(self._chunk_indexes),
            message_count=sum(self._message_counts.values()),
            message_end_time=max((index.message_end_time for index in self._chunk_indexes), default=0),
            message_start_time=min((index.message_start_time for index in self._chunk_indexes), default=0),
            metadata_count=0,
            schema_count=len(self._schemas),
        )
        groups: list[tuple[Opcode, list[McapRecord]]] = [
            (Opcode.SCHEMA, list(self._schemas)),
            (Opcode.CHANNEL, list(self._channels)),
            (Opcode.STATISTICS, [statistics]),
            (Opcode.CHUNK_INDEX, list(self._chunk_indexes)),
            (Opcode.ATTACHMENT_INDEX, []),
            (Opcode.METADATA_INDEX, []),
        ]
        for opcode, records in groups:
            group_start = len(summary)
            for record in records:
                summary += _encoded(record)
            offsets.append(SummaryOffset(opcode, summary_start + group_start, len(summary) - group_start))
        summary_offset_start = summary_start + len(summary)
        for offset in offsets:
            summary += _encoded(offset)
        footer_head = struct.pack("<BQQQ", Opcode.FOOTER, 8 + 8 + 4, summary_start, summary_offset_start)
        summary_crc = zlib.crc32(footer_head, zlib.crc32(summary))
        self._write(summary)
        self._write(_encoded(Footer(summary_start, summary_offset_start, summary_crc)))
        self._write(MCAP0_MAGIC)

    def _write(self, data: bytes | bytearray) -> None:
        self._stream.write(data)
        self.size += len(data)

    def _add_to_chunk(self, record: McapRecord) -> None:
        self._chunk += _encoded(record)
        if len(self._chunk) > self._chunk_size:
            self._close_chunk()

    def _close_chunk(self) -> None:
        """Write the open chunk and its message indexes, if it holds a message (schemas and channels alone wait
        for one, as in the mcap library)."""
        if not self._chunk_index:
            return
        data = bytes(self._chunk)
        start = min(min(index)[0] for index in self._chunk_index.values())
        end = max(max(time for time, _ in index) for index in self._chunk_index.values())
        chunk = _encoded(
            Chunk(
                compression="",
                data=data,
                message_start_time=start,
                message_end_time=end,
                uncompressed_crc=zlib.crc32(data),
                uncompressed_size=len(data),
            )
        )
        chunk_start = self.size
        self._write(chunk)
        indexes = bytearray()
        offsets = {}
        for channel_id, index in self._chunk_index.items():
            offsets[channel_id] = chunk_start + len(chunk) + len(indexes)
            length = 2 + 4 + 16 * len(index)
            indexes += _INDEX_HEAD.pack(Opcode.MESSAGE_INDEX, length, channel_id, 16 * len(index))
            indexes += struct.pack(f"<{2 * len(index)}Q", *itertools.chain.from_iterable(index))
            self._message_counts[channel_id] = self._message_counts.get(channel_id, 0) + len(index)
        self._write(indexes)
        self._chunk_indexes.append(
            ChunkIndex(
                message_start_time=start,
                message_end_time=end,
                chunk_start_offset=chunk_start,
                chunk_length=len(chunk),
                message_index_offsets=offsets,
                message_index_length=len(indexes),
                compression="",
                compressed_size=len(data),
                uncompressed_size=len(data),
            )
        )
        self._chunk = bytearray()
        self._chunk_index = {}
