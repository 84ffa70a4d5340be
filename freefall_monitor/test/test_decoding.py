"""The monitor's CDR decoders against rosbags' own deserializers, on random messages of many types (no ROS)."""

from __future__ import annotations

import dataclasses
import random
from typing import Any

import numpy as np
import pytest
from rosbags.interfaces import Nodetype
from rosbags.serde import SerdeError
from rosbags.serde.utils import ndtype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from freefall_common import names
from freefall_common.typestore import rig_typestore
from freefall_monitor.decoding import Decoders

pytestmark = pytest.mark.unit

# What the rig's messages do not have: fixed arrays of primitives, strings and messages; sequences of 2-, 4- and
# 8-byte primitives after 1-byte fields (aligned only when not empty); byte (signed) and char (unsigned);
# float32; bounded strings and sequences; nested messages of fixed size between variable ones.
EVERY_CONSTRUCT = """
uint8 small
float64[3] fixed_doubles
string[2] fixed_strings
builtin_interfaces/Time[2] fixed_times
bool flag
int16[] shorts
byte signed_byte
float64[] doubles
char unsigned_char
uint32[] words
float32 single
int64 big
std_msgs/Header[] headers
string<=8 bounded
uint8[<=4] bounded_bytes
string[] names
int8 last
"""
CONSTRUCT_TYPE = "freefall_test_msgs/msg/EveryConstruct"
STOCK = [  # recorded by users next to the rig's topics, or replayed from their bags
    "geometry_msgs/msg/PoseWithCovarianceStamped",
    "sensor_msgs/msg/NavSatFix",
    "sensor_msgs/msg/PointCloud2",
    "trajectory_msgs/msg/JointTrajectory",
    "std_msgs/msg/ByteMultiArray",
]
RANGES = {
    "byte": (-128, 127),
    "char": (0, 255),
    "int8": (-128, 127),
    "uint8": (0, 255),
    "int16": (-(2**15), 2**15 - 1),
    "uint16": (0, 2**16 - 1),
    "int32": (-(2**31), 2**31 - 1),
    "uint32": (0, 2**32 - 1),
    "int64": (-(2**63), 2**63 - 1),
    "uint64": (0, 2**64 - 1),
}
TEXT = "az_/09 é€𝄞"  # 1- to 4-byte UTF-8


@pytest.fixture(scope="module")
def store() -> Typestore:
    """The stock Jazzy typestore with the rig's types and the test type registered."""
    store = get_typestore(Stores.ROS2_JAZZY)
    rig = rig_typestore()
    store.register({name: rig.fielddefs[name] for name in rig.fielddefs if name.startswith("freefall_interfaces/")})
    store.register(get_types_from_msg(EVERY_CONSTRUCT, CONSTRUCT_TYPE))
    return store


def primitive(typ: str, rng: random.Random) -> Any:
    if typ == "bool":
        return rng.random() < 0.5
    if typ in RANGES:
        return rng.randint(*RANGES[typ])
    value = rng.choice([rng.uniform(-1e9, 1e9), rng.uniform(-1.0, 1.0), 0.0, -0.0, float("inf"), float("nan")])
    return float(np.float32(value)) if typ == "float32" else value


def text(bound: int, rng: random.Random) -> str:
    return "".join(rng.choice(TEXT if not bound else "abc") for _ in range(rng.randint(0, bound or 12)))


def element(store: Typestore, desc: tuple, rng: random.Random) -> Any:
    if desc[0] == Nodetype.NAME:
        return message(store, desc[1], rng)
    typ, bound = desc[1]
    return text(bound, rng) if typ == "string" else primitive(typ, rng)


def value(store: Typestore, desc: tuple, rng: random.Random) -> Any:
    kind = desc[0]
    if kind in (Nodetype.BASE, Nodetype.NAME):
        return element(store, desc, rng)
    subdesc, bound = desc[1]
    count = bound if kind == Nodetype.ARRAY else rng.randint(0, min(bound, 4) if bound else 4)
    items = [element(store, subdesc, rng) for _ in range(count)]
    if subdesc[0] == Nodetype.BASE and subdesc[1][0] != "string":
        return np.array(items, dtype=ndtype(subdesc[1][0]))
    return items


def message(store: Typestore, typename: str, rng: random.Random) -> Any:
    msgdef = store.get_msgdef(typename)
    return msgdef.cls(**{name: value(store, desc, rng) for name, desc in msgdef.fields})


def same(a: Any, b: Any) -> bool:
    """Field for field, of the same types; floats bit for bit (a NaN is the same NaN, -0.0 is not 0.0)."""
    if dataclasses.is_dataclass(a):
        return type(a) is type(b) and all(same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and repr(a) == repr(b)


TYPES = sorted({*names.TOPIC_TYPES.values(), *STOCK, CONSTRUCT_TYPE})


@pytest.mark.parametrize("typename", TYPES)
def test_the_decoders_give_what_rosbags_gives(store: Typestore, typename: str):
    rng = random.Random(typename)
    decoders = Decoders(store)
    lengths = set()
    for _ in range(60):
        data = bytes(store.serialize_cdr(message(store, typename, rng), typename))
        lengths.add(len(data))
        expected = store.deserialize_cdr(data, typename)
        assert same(decoders.decode(data, typename), expected), f"{typename}: {expected}"
    assert len(lengths) > 1 or typename in ("rosgraph_msgs/msg/Clock",), "the random messages all had one layout"


def test_a_fixed_construct_in_every_alignment(store: Typestore):
    """A run of fixed-size fields can start anywhere modulo 8: the test type's strings and sequences move it."""
    rng = random.Random(8)
    decoders = Decoders(store)
    seen = set()
    for _ in range(200):
        msg = message(store, CONSTRUCT_TYPE, rng)
        data = bytes(store.serialize_cdr(msg, CONSTRUCT_TYPE))
        seen.add(len(msg.fixed_strings[0].encode()) % 8)
        assert same(decoders.decode(data, CONSTRUCT_TYPE), store.deserialize_cdr(data, CONSTRUCT_TYPE))
    assert seen == set(range(8))


def refused_alike(store: Typestore, decoders: Decoders, data: bytes, typename: str) -> bool:
    """Whether rosbags refuses ``data`` (then the decoders must too); if not, both give the same message."""
    try:
        expected = store.deserialize_cdr(data, typename)
    except SerdeError:
        with pytest.raises(SerdeError):
            decoders.decode(data, typename)
        return True
    assert same(decoders.decode(data, typename), expected)
    return False


@pytest.mark.parametrize("typename", ["freefall_interfaces/msg/RigState", CONSTRUCT_TYPE])
def test_cut_or_lengthened_data_is_refused_as_rosbags_refuses_it(store: Typestore, typename: str):
    decoders = Decoders(store)
    data = bytes(store.serialize_cdr(message(store, typename, random.Random(1)), typename))
    changed = [data[:cut] for cut in range(len(data))] + [data + bytes(extra) for extra in range(1, 9)]
    refused = sum(refused_alike(store, decoders, d, typename) for d in changed)
    assert refused > len(data) // 2  # most cuts leave no message


@pytest.mark.parametrize("typename", ["freefall_interfaces/msg/RigState", CONSTRUCT_TYPE])
def test_a_damaged_byte_is_refused_as_rosbags_refuses_it(store: Typestore, typename: str):
    """Each byte in turn set to 0xff and to 0 (a length past the end, a string without its terminator, a
    sequence longer than the data): refused where rosbags refuses, else read as rosbags reads it."""
    decoders = Decoders(store)
    data = bytes(store.serialize_cdr(message(store, typename, random.Random(2)), typename))
    refused = 0
    for index in range(4, len(data)):
        for byte in (0xFF, 0):
            refused += refused_alike(store, decoders, data[:index] + bytes([byte]) + data[index + 1 :], typename)
    assert refused > 0


def test_any_buffer_is_decoded(store: Typestore):
    """rosbags takes bytes, bytearrays and memoryviews (a reader's buffer): so do the decoders."""
    decoders = Decoders(store)
    data = bytes(store.serialize_cdr(message(store, CONSTRUCT_TYPE, random.Random(4)), CONSTRUCT_TYPE))
    expected = store.deserialize_cdr(data, CONSTRUCT_TYPE)
    for buffer in (bytearray(data), memoryview(data)):
        assert same(decoders.decode(buffer, CONSTRUCT_TYPE), expected)


def test_big_endian_data_goes_to_rosbags(store: Typestore):
    rng = random.Random(3)
    decoders = Decoders(store)
    for typename in ("freefall_interfaces/msg/RigState", CONSTRUCT_TYPE):
        msg = message(store, typename, rng)
        data = bytes(store.serialize_cdr(msg, typename, little_endian=False))
        assert data[:2] == b"\x00\x00"
        assert same(decoders.decode(data, typename), store.deserialize_cdr(data, typename))
