"""The recorder's MCAP writer writes, byte for byte, the file the mcap library's Writer writes (uncompressed)."""

import io
import random

import pytest
from mcap.reader import make_reader
from mcap.writer import CompressionType, Writer

from freefall_monitor.mcap_writer import ChunkedMcapWriter


def operations(seed: int) -> list[tuple]:
    """A random recording: schemas and channels registered along the way, messages of 0-3000 bytes on them with
    log times that mostly rise but sometimes go back, and flushes at random points."""
    rng = random.Random(seed)
    ops: list[tuple] = [("schema", "pkg/msg/A", "ros2msg", b"float64 x"), ("channel", "/a", "cdr", 1, {"k": "v"})]
    schemas, channels, log_time = 1, 1, rng.randrange(10**12)
    for _ in range(rng.randrange(50, 400)):
        roll = rng.random()
        if roll < 0.03:
            schemas += 1
            ops.append(("schema", f"pkg/msg/T{schemas}", "ros2msg", rng.randbytes(rng.randrange(0, 500))))
        elif roll < 0.07:
            channels += 1
            metadata = {"offered_qos_profiles": "- history: keep_last", "n": str(channels)}
            ops.append(("channel", f"/topic_{channels}", "cdr", rng.randrange(1, schemas + 1), metadata))
        elif roll < 0.10:
            ops.append(("flush",))
        else:
            log_time += rng.randrange(-5_000_000, 20_000_000)
            size = rng.choice([0, 1, 7, 8, 144, 800, rng.randrange(3000)])
            ops.append(("message", rng.randrange(1, channels + 1), log_time, rng.randbytes(size), log_time - 17))
    return ops


def write(writer, ops: list[tuple]) -> None:
    writer.start("ros2", "freefall_rig")
    for op in ops:
        if op[0] == "schema":
            writer.register_schema(*op[1:])
        elif op[0] == "channel":
            writer.register_channel(*op[1:])
        elif op[0] == "flush":
            writer.flush()
        else:
            writer.add_message(*op[1:])
        if isinstance(writer, ChunkedMcapWriter):
            assert writer.size == writer._stream.tell()
    writer.finish()
    if isinstance(writer, ChunkedMcapWriter):
        assert writer.size == writer._stream.tell()


@pytest.mark.parametrize("seed", range(12))
@pytest.mark.parametrize("chunk_size", [1, 300, 4096, 1 << 20])
def test_the_file_is_the_mcap_librarys_byte_for_byte(seed, chunk_size):
    ops = operations(seed)
    ours, theirs = io.BytesIO(), io.BytesIO()
    write(ChunkedMcapWriter(ours, chunk_size=chunk_size), ops)
    write(Writer(theirs, chunk_size=chunk_size, compression=CompressionType.NONE), ops)
    assert ours.getvalue() == theirs.getvalue()


def test_a_file_with_schemas_and_channels_but_no_message_is_the_librarys_too():
    ops = [("schema", "pkg/msg/A", "ros2msg", b""), ("channel", "/a", "cdr", 1, {}), ("flush",)]
    ours, theirs = io.BytesIO(), io.BytesIO()
    write(ChunkedMcapWriter(ours), ops)
    write(Writer(theirs, compression=CompressionType.NONE), ops)
    assert ours.getvalue() == theirs.getvalue()


def test_a_reader_gets_every_message_back_in_order_from_the_chunks_and_their_indexes():
    ops = operations(99)
    stream = io.BytesIO()
    write(ChunkedMcapWriter(stream, chunk_size=500), ops)
    sent = [(op[2], op[1], op[3]) for op in ops if op[0] == "message"]
    stream.seek(0)
    got = [(m.log_time, m.channel_id, m.data) for _, _, m in make_reader(stream).iter_messages(log_time_order=True)]
    assert [t for t, _, _ in got] == sorted(t for t, _, _ in sent)  # through the summary's chunk indexes
    assert sorted(got) == sorted(sent)
    stream.seek(0)
    summary = make_reader(stream).get_summary()
    assert summary is not None and summary.statistics.message_count == len(sent)
    assert summary.statistics.chunk_count == len(summary.chunk_indexes) > 1
