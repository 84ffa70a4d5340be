"""Tick messages encoded without rclpy's conversion: numbers written into CDR bytes serialized once.

rclpy publishes a message object by converting it, field by field, into its C twin and serializing that: for
the nine gear markers 200-370 us a publication on the 2-core machine (their every nested field, textures and
meshes included, though empty), against 22-35 us as bytes from a template. Their layout never changes between
ticks (the same strings, the same sequence lengths), only a few numbers do; a :class:`CdrTemplate` writes those
into a copy of bytes rclpy serialized once, and rclpy publishes the bytes as they are (``Publisher.publish``
takes bytes).
"""

from __future__ import annotations

import random
import struct
from collections.abc import Callable, Sequence

from rclpy.serialization import deserialize_message, serialize_message

Number = float | int
# struct formats of the numbers a template writes: float64, float32, int32, uint32 (the CDR primitives used)
FORMATS = frozenset("dfiI")
ENDIANNESS = {b"\x00\x00": ">", b"\x00\x01": "<"}  # CDR encapsulation kind -> struct byte order


def _sentinels(formats: Sequence[str], rng: random.Random) -> list[Number]:
    """Distinct values, one for each format, whose encodings are unlikely to occur anywhere else in a message."""
    values: list[Number] = []
    for fmt in formats:
        if fmt == "d":
            values.append(rng.uniform(1e10, 1e11))
        elif fmt == "f":
            values.append(struct.unpack("f", struct.pack("f", rng.uniform(1e6, 1e7)))[0])  # exact in float32
        elif fmt == "i":
            values.append(rng.randrange(1 << 29, 1 << 31))
        else:
            values.append(rng.randrange(1 << 30, 1 << 32))
    return values


class CdrTemplate:
    """The CDR bytes of ``msg`` with a slot for each number ``fill`` writes into it, in the order of
    ``formats`` (struct format characters, see :data:`FORMATS`).

    ``fill(values)`` sets the message's changing fields from ``values``; everything else in ``msg`` (strings,
    sequence lengths) must stay as it is. The slots are found by filling distinct sentinel values and finding
    their encodings in the serialized bytes (a number may sit in several places: a header shared by several
    markers); the template then encodes a second set of values and refuses to be built unless rclpy decodes
    them as it decodes its own serialization of the message filled with them. (Bytes are not compared: rclpy
    leaves the CDR alignment padding as its buffer held it.)"""

    def __init__(self, msg: object, formats: Sequence[str], fill: Callable[[Sequence[Number]], None]) -> None:
        unknown = set(formats) - FORMATS
        if unknown:
            raise ValueError(f"formats {sorted(unknown)}: allowed {''.join(sorted(FORMATS))}")
        rng = random.Random(0)
        sentinels = _sentinels(formats, rng)
        fill(sentinels)
        data = serialize_message(msg)
        order = ENDIANNESS[data[:2]]
        self._data = data
        self._slots: list[tuple[struct.Struct, tuple[int, ...]]] = []
        for fmt, value in zip(formats, sentinels):
            packer = struct.Struct(order + fmt)
            offsets = _find_all(data, packer.pack(value))
            if not offsets:
                raise ValueError(f"slot {len(self._slots)} ({fmt}): its value is not in the serialized message")
            self._slots.append((packer, offsets))
        check = _sentinels(formats, rng)
        fill(check)
        decoded = deserialize_message(self.encode(check), type(msg))
        if decoded != deserialize_message(serialize_message(msg), type(msg)):
            raise ValueError("the message's layout depends on its values: a template cannot encode it")

    def encode(self, values: Sequence[Number]) -> bytes:
        """The message's CDR bytes with ``values`` in its slots (as ``formats`` ordered them)."""
        data = bytearray(self._data)
        for (packer, offsets), value in zip(self._slots, values, strict=True):
            for offset in offsets:
                packer.pack_into(data, offset, value)
        return bytes(data)


def _find_all(data: bytes, pattern: bytes) -> tuple[int, ...]:
    """Every offset at which ``pattern`` starts in ``data``."""
    found, start = [], data.find(pattern)
    while start >= 0:
        found.append(start)
        start = data.find(pattern, start + 1)
    return tuple(found)
