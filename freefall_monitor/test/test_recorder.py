"""The recorder writes one rosbag2 bag as rosbag2 does; readers see damage; recovery keeps what can be read."""

import os
import signal
import subprocess
import sys
import time

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader

from freefall_common import names
from freefall_monitor.bag import qos_profile, type_hash
from freefall_monitor.reading import RecordingError, bag_info, read_messages
from freefall_monitor.recorder import BagRecorder
from freefall_monitor.recovery import recover

STATE = names.RIG_STATE
LATCHED = qos_profile(history="keep_last", depth=1, reliability="reliable", durability="transient_local")


def state_bytes(stamp: int) -> bytes:
    """A serialized RigState stamped ``stamp`` s."""
    from rclpy.serialization import serialize_message

    from freefall_interfaces.msg import RigState

    msg = RigState()
    msg.header.stamp.sec = stamp
    return serialize_message(msg)


def record(path, count: int, **options) -> BagRecorder:
    recorder = BagRecorder(path, **options)
    recorder.add_topic(STATE, names.TOPIC_TYPES[STATE], [LATCHED])
    for i in range(count):
        recorder.write(STATE, (i + 1) * 100_000_000, state_bytes(i), publish_time_ns=i + 7)  # 10 Hz of log time
    recorder.close()
    return recorder


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_a_recording_is_one_bag_split_into_files_by_recorded_time(tmp_path, storage):
    bag = tmp_path / "rec"
    record(bag, 30, storage=storage, split_duration=1.0)  # 3 s of log time
    metadata = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    extension = ".mcap" if storage == "mcap" else ".db3"
    assert metadata["relative_file_paths"] == [f"rec_{k}{extension}" for k in range(3)]
    assert metadata["ros_distro"] == "jazzy" and metadata["version"] == 9
    assert metadata["duration"]["nanoseconds"] == 2_900_000_000  # the recorded time, first to last message
    topic = metadata["topics_with_message_count"][0]
    assert topic["topic_metadata"]["type_description_hash"] == type_hash(names.TOPIC_TYPES[STATE])
    assert topic["topic_metadata"]["offered_qos_profiles"][0]["durability"] == "transient_local"
    with Reader(bag) as reader:  # rosbags opens the directory as one bag
        assert reader.message_count == 30 and len(reader.connections) == 1
        assert reader.duration == 2_900_000_001  # rosbags counts the last nanosecond in
    stamps = [msg.header.stamp.sec for _, _, msg in read_messages(bag)]
    assert stamps == list(range(30))
    info = bag_info(bag)
    assert info["topics"][STATE]["count"] == 30 and info["storage"] == storage and not info["damage"]


def test_each_mcap_file_is_what_rosbag2_writes_for_an_independent_reader(tmp_path):
    bag = tmp_path / "rec"
    record(bag, 20)
    with (bag / "rec_0.mcap").open("rb") as handle:
        reader = make_reader(handle)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        channel = next(iter(summary.channels.values()))
        schema = summary.schemas[channel.schema_id]
        assert schema.encoding == "ros2msg" and "MSG: freefall_interfaces/GearState" in schema.data.decode()
        assert channel.message_encoding == "cdr"
        assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
        assert yaml.safe_load(channel.metadata["offered_qos_profiles"])[0]["depth"] == 1
        messages = list(reader.iter_messages())
    assert [m.publish_time for _, _, m in messages] == [i + 7 for i in range(20)]  # the publisher's send times


def test_split_by_size(tmp_path):
    bag = tmp_path / "rec"
    recorder = record(bag, 2000, split_size=50_000, flush_interval=0.0)
    assert len(recorder.files) > 2
    with Reader(bag) as reader:
        assert reader.message_count == 2000


def damaged_copy(tmp_path, count: int = 2000):
    """A closed recording of ``count`` states with 4096 random bytes written into the middle of its file."""
    bag = tmp_path / "rec"
    record(bag, count, flush_interval=0.0)  # a chunk per message batch: many chunks
    file = bag / "rec_0.mcap"
    data = bytearray(file.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 4096] = os.urandom(4096)
    file.write_bytes(bytes(data))
    return bag


def test_damage_in_the_middle_of_a_file_is_reported_with_topic_span_and_count(tmp_path):
    bag = damaged_copy(tmp_path)
    info = bag_info(bag)
    assert info["damage"], "the damage must be seen"
    lost = sum(d["count"] or 0 for d in info["damage"])
    assert info["topics"][STATE]["count"] + lost == 2000  # what was read and what is counted lost add up
    assert all(d["start"] is not None for d in info["damage"])  # every loss has its time span
    assert {d["topic"] for d in info["damage"] if d["count"]} == {STATE}


def test_recover_rewrites_a_damaged_file_from_every_readable_chunk(tmp_path):
    bag = damaged_copy(tmp_path)
    readable = bag_info(bag)["topics"][STATE]["count"]
    done = recover(bag)
    assert done["rewritten"] == ["rec_0.mcap"] and done["messages"] == readable
    assert (bag / "rec_0.mcap.damaged").exists()  # the original, kept for forensics
    assert not bag_info(bag)["damage"]
    with Reader(bag) as reader:
        assert reader.message_count == readable
    assert recover(bag)["rewritten"] == []  # idempotent


@pytest.mark.parametrize(
    "damage",
    [b"rosbag2_bagfile_information: [\n", b"\xff\xfe not UTF-8\n", "missing file"],
    ids=["not YAML", "not UTF-8", "a listed file missing"],
)
def test_a_damaged_metadata_file_is_refused_in_one_line_and_recover_rewrites_it(tmp_path, damage):
    """Its readers said 'try: freefall bag recover' (not UTF-8: a traceback), and recover answered 'opens already',
    leaving it as it was: the advice went round in a circle."""
    bag = tmp_path / "rec"
    record(bag, 30, split_duration=1.0)  # three files
    metadata = bag / "metadata.yaml"
    if damage == "missing file":
        metadata.write_text(metadata.read_text().replace("rec_2.mcap", "rec_7.mcap"))
    else:
        metadata.write_bytes(damage)
    with pytest.raises(RecordingError) as refused:
        bag_info(bag)
    assert "\n" not in str(refused.value) and "freefall bag recover" in str(refused.value)
    done = recover(bag)
    assert done["metadata_rewritten"] and done["rewritten"] == [] and done["messages"] == 30
    assert (bag / "metadata.yaml.damaged").exists()  # the original, kept for forensics
    with Reader(bag) as reader:
        assert reader.message_count == 30
    listed = yaml.safe_load(metadata.read_text())["rosbag2_bagfile_information"]["relative_file_paths"]
    assert listed == ["rec_0.mcap", "rec_1.mcap", "rec_2.mcap"]
    assert not recover(bag)["metadata_rewritten"]  # idempotent


def test_a_damaged_message_index_is_reported_though_every_message_is_read(tmp_path):
    bag = tmp_path / "rec"
    record(bag, 200, flush_interval=0.0)
    file = bag / "rec_0.mcap"
    with file.open("rb") as handle:
        index = make_reader(handle).get_summary().chunk_indexes[-1]
    offset = next(iter(index.message_index_offsets.values()))
    data = bytearray(file.read_bytes())
    data[offset + 20 : offset + 28] = os.urandom(8)  # one entry's log time: the record still parses
    file.write_bytes(bytes(data))
    info = bag_info(bag)
    assert info["topics"][STATE]["count"] == 200  # the chunk itself is whole
    assert [d["count"] for d in info["damage"]] == [0] and "message index" in info["damage"][0]["what"]
    assert recover(bag)["rewritten"] == ["rec_0.mcap"]
    assert not bag_info(bag)["damage"]


WRITER = """
import sys, time
from freefall_monitor.recorder import BagRecorder
from test_recorder import state_bytes, STATE, names
recorder = BagRecorder(sys.argv[1], flush_interval=0.2)
recorder.add_topic(STATE, names.TOPIC_TYPES[STATE])
i = 0
while True:
    recorder.write(STATE, (i + 1) * 1_000_000, state_bytes(i))
    print(i, time.monotonic(), flush=True)
    i += 1
    time.sleep(0.01)
"""


def test_a_killed_writer_is_recovered_with_everything_but_the_last_flush(tmp_path):
    script = tmp_path / "writer.py"
    script.write_text(WRITER)
    env = {**os.environ, "PYTHONPATH": f"{os.path.dirname(__file__)}:{os.environ.get('PYTHONPATH', '')}"}
    bag = tmp_path / "rec"
    proc = subprocess.Popen([sys.executable, str(script), str(bag)], stdout=subprocess.PIPE, text=True, env=env)
    lines = []
    try:
        while len(lines) < 150:
            lines.append(proc.stdout.readline().split())
        proc.send_signal(signal.SIGKILL)
        killed_at = time.monotonic()
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    info = bag_info(bag)
    assert info["incomplete_files"] == ["rec_0.mcap"]  # the cut file is seen as such
    done = recover(bag)
    assert done["rewritten"] == ["rec_0.mcap"]
    with Reader(bag) as reader:
        stamps = {m.header.stamp.sec for _, _, m in read_messages(bag)}
        assert reader.message_count == len(stamps)
    old = [int(i) for i, t in lines if float(t) < killed_at - 0.5]
    assert old and set(old) <= stamps  # all but the last flush interval (0.2 s) survived
    assert recover(bag)["rewritten"] == []  # idempotent: it opens now


@pytest.mark.parametrize(
    ("make", "words"),
    [
        (lambda p: p, "no such recording"),
        (lambda p: (p.mkdir(), p)[1], "not a recording"),
        (lambda p: (p.write_text("x"), p)[1], "is a file"),
        (lambda p: (p.mkdir(), (p / "p_0.mcap").write_bytes(b"garbage"), p)[2], "freefall bag recover"),
    ],
    ids=["missing", "empty directory", "a file", "no metadata"],
)
def test_what_is_not_a_recording_is_refused_with_what_to_do(tmp_path, make, words):
    path = make(tmp_path / "p")
    with pytest.raises(RecordingError, match=words):
        bag_info(path)
