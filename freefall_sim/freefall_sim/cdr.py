"""Tick messages encoded without rclpy's conversion: numbers written into CDR bytes serialized once.

rclpy publishes a message object by converting it, field by field, into its C twin and serializing that: for
the nine gear markers 200-370 us a publication on the 2-core machine (their every nested field, textures and
meshes included, though empty), against 22-35 us as bytes from a template. Their layout never changes between
ticks (the same strings, the same sequence lengths), only a few numbers do; a :class:`CdrTemplate` writes those
between the constant bytes of a message rclpy serialized once, in one ``struct`` call, and rclpy publishes the
bytes as they are (``Publisher.publish`` takes bytes).
"""

from __future__ import annotations

import itertools
import operator
import random
import struct
from collections.abc import Callable, Sequence

from rclpy.serialization import deserialize_message, serialize_message

Number = float | int
# struct formats of the numbers a template writes: float64, float32, int32, uint32, and the one-byte uint8 and
# bool (the CDR primitives used)
WIDE_FORMATS = frozenset("dfiI")  # found by a sentinel value's encoding
NARROW_FORMATS = frozenset("B?")  # one byte: found by the byte that changes when the slot's value does
FORMATS = WIDE_FORMATS | NARROW_FORMATS
ENDIANNESS = {b"\x00\x00": ">", b"\x00\x01": "<"}  # CDR encapsulation kind -> struct byte order


def _sentinels(formats: Sequence[str], rng: random.Random, narrow: int = 0) -> list[Number]:
    """Distinct values, one for each format, whose encodings are unlikely to occur anywhere else in a message;
    ``narrow`` for every one-byte slot."""
    values: list[Number] = []
    for fmt in formats:
        if fmt in NARROW_FORMATS:
            values.append(bool(narrow) if fmt == "?" else narrow)
        elif fmt == "d":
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
    sequence lengths) must stay as it is. A wide slot is found by filling distinct sentinel values and finding
    their encodings in the serialized bytes (a number may sit in several places: a header shared by several
    markers), the one-byte slots (uint8, bool) all at once by the bytes that turn from 0 to 1 as they do
    (:func:`_narrow_offsets`). The message is then one struct: the constant bytes between the slots, and a
    number in each. The template encodes a second set of values and refuses to be built unless rclpy decodes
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
        places: list[tuple[int, str, int]] = []  # (offset, format, slot)
        narrow = _narrow_offsets(msg, fill, sentinels, [k for k, fmt in enumerate(formats) if fmt in NARROW_FORMATS])
        for slot, (fmt, value) in enumerate(zip(formats, sentinels)):
            if fmt in NARROW_FORMATS:
                offsets = narrow.get(slot, ())
            else:
                offsets = _find_all(data, struct.pack(order + fmt, value))
            if not offsets:
                raise ValueError(f"slot {slot} ({fmt}): its value is not in the serialized message")
            places += [(offset, fmt, slot) for offset in offsets]
        self._count = len(formats)
        self._struct, self._pick, self._constants = _compiled(order, data, sorted(places), self._count)
        check = _sentinels(formats, rng, narrow=1)
        fill(check)
        decoded = deserialize_message(self.encode(check), type(msg))
        if decoded != deserialize_message(serialize_message(msg), type(msg)):
            raise ValueError("the message's layout depends on its values: a template cannot encode it")

    def encode(self, values: Sequence[Number]) -> bytes:
        """The message's CDR bytes with ``values`` in its slots (as ``formats`` ordered them)."""
        if len(values) != self._count:
            raise ValueError(f"{len(values)} values for a template of {self._count} slots")
        return self._struct.pack(*self._pick((*values, *self._constants)))


def _compiled(
    order: str, data: bytes, places: list[tuple[int, str, int]], count: int
) -> tuple[struct.Struct, Callable[[tuple], tuple], tuple[bytes, ...]]:
    """One struct for the whole message: the bytes of ``data`` between the ``places`` (sorted by offset) as
    constants, a number at each; and what picks, from the slots' ``count`` values followed by the constants,
    the struct's arguments in order."""
    layout, picks, constants, at = [], [], [], 0
    for offset, fmt, slot in places:
        if offset < at:
            raise ValueError(f"slot {slot} ({fmt}): its value is found inside another slot's bytes")
        if offset > at:
            layout.append(f"{offset - at}s")
            picks.append(count + len(constants))
            constants.append(data[at:offset])
        layout.append(fmt)
        picks.append(slot)
        at = offset + struct.calcsize(fmt)
    if at < len(data):
        layout.append(f"{len(data) - at}s")
        picks.append(count + len(constants))
        constants.append(data[at:])
    # the 4-byte encapsulation header is always a constant, so there are at least two picks (a tuple)
    return struct.Struct(order + "".join(layout)), operator.itemgetter(*picks), tuple(constants)


SWITCHES = 2  # times the one-byte slots are switched on and off again to find them


def _codes(count: int) -> list[int]:
    """``count`` distinct bit patterns with the same number of bits set, over as few bits as can hold them: two
    patterns OR-ed together (a byte that two slots set) are none of them."""
    width = 1
    while True:
        patterns = [sum(1 << b for b in bits) for bits in itertools.combinations(range(width), (width + 1) // 2)]
        if len(patterns) >= count:
            return patterns[:count]
        width += 1


def _narrow_offsets(
    msg: object, fill: Callable[[Sequence[Number]], None], sentinels: Sequence[Number], slots: Sequence[int]
) -> dict[int, tuple[int, ...]]:
    """Where each one-byte slot of ``slots`` sits (slot -> offsets), from a few serializations for them all:
    each slot has a code (:func:`_codes`), the n-th serialization has the slots whose code has bit n set at 1
    and the others at 0 (as in ``sentinels``), and a byte that is 0 with every slot at 0 and 1 exactly where a
    code's bits are set is that code's slot. All of it SWITCHES times, the same code each time: rclpy leaves the
    alignment padding as its buffer held it, and a padding byte can turn from 0 to 1 once by chance (a template
    then found a slot for a field its ``fill`` never sets). (A serialization per slot and switch, before: 0.1 s
    of CPU in every start of the sim.)"""
    if not slots:
        return {}
    slot_of = dict(zip(_codes(len(slots)), slots))
    width = max(slot_of).bit_length()
    found: dict[int, int] | None = None  # offset -> code
    for _ in range(SWITCHES):
        fill(sentinels)
        off = serialize_message(msg)
        spelled = dict.fromkeys((i for i, byte in enumerate(off) if byte == 0), 0)  # offset -> the bits set in it
        for bit in range(width):
            values = list(sentinels)
            for code, slot in slot_of.items():
                values[slot] = code >> bit & 1
            fill(values)
            on = serialize_message(msg)
            if len(on) != len(off):
                return {}
            for i in list(spelled):
                if on[i] == 1:
                    spelled[i] |= 1 << bit
                elif on[i] != 0:
                    del spelled[i]
        this = {i: code for i, code in spelled.items() if code in slot_of}
        found = this if found is None else {i: code for i, code in found.items() if this.get(i) == code}
    offsets: dict[int, tuple[int, ...]] = {}
    for i, code in sorted((found or {}).items()):
        offsets[slot_of[code]] = (*offsets.get(slot_of[code], ()), i)
    return offsets


def _find_all(data: bytes, pattern: bytes) -> tuple[int, ...]:
    """Every offset at which ``pattern`` starts in ``data``."""
    found, start = [], data.find(pattern)
    while start >= 0:
        found.append(start)
        start = data.find(pattern, start + 1)
    return tuple(found)
