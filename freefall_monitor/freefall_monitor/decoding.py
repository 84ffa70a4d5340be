"""CDR decoding of recorded and live messages into rosbags' own message classes, in fewer Python steps.

rosbags' generated deserializers read each primitive field with a struct call of its own and build each
message with its dataclass ``__init__``: a RigState holds 15 messages and 60 primitives, and decoding it was
the largest part of the monitor's work per tick in fast mode. The decoders here are generated from the same
typestore (the message definitions stay the single source): each run of fixed-size fields, across nested
messages (a ``Time`` inside a ``GearState``), is read by one precompiled struct, chosen by where the run
starts modulo 8 (CDR aligns each primitive to its size, counted from the start of the payload), and each
message is built by setting its ``__dict__`` at once: a RigState decodes 1.6-1.7 times as fast (``freefall
bench monitor`` measures both). The objects are the ones rosbags gives, field for field (the tests compare the
two on random messages of many types, and on damaged data, which both refuse with SerdeError). Big-endian
payloads, which the rig's rmw does not send, go to rosbags.
"""

from __future__ import annotations

import functools
import struct
from collections.abc import Callable
from typing import Any

import numpy
from rosbags.interfaces import Nodetype
from rosbags.serde import SerdeError
from rosbags.serde.utils import ndtype
from rosbags.typesys.store import Typestore

from freefall_common.typestore import rig_typestore

# struct codes of the primitives, little-endian (rosbags' own: ``byte`` is signed, ``char`` unsigned)
CODES = {
    "bool": "?",
    "byte": "b",
    "char": "B",
    "int8": "b",
    "uint8": "B",
    "int16": "h",
    "uint16": "H",
    "int32": "i",
    "uint32": "I",
    "int64": "q",
    "uint64": "Q",
    "float32": "f",
    "float64": "d",
}
WIDTHS = {typ: struct.calcsize("<" + code) for typ, code in CODES.items()}  # bytes, and alignment, of each
HEADER = 4  # bytes of CDR encapsulation before the payload; alignment counts from the payload's start
LITTLE_ENDIAN = b"\x00\x01"  # CDR_LE (rosbags reads CDR_BE too, and nothing else)

Decoder = Callable[[bytes | bytearray | memoryview], Any]


def _primitive(typ: str) -> str:
    """``typ`` if it is a primitive these decoders read (rosbags' own), else SerdeError."""
    if typ not in CODES:
        raise SerdeError(f"{typ}: not a primitive of CDR as rosbags reads it")
    return typ


class _Writer:
    """Source lines of one generated function, with the runs of fixed-size fields still to be read."""

    def __init__(self, namespace: dict[str, Any]) -> None:
        self.lines: list[str] = []
        self.namespace = namespace
        self._run: list[tuple[str, str]] = []  # (variable, primitive type) not yet read
        self._builds: list[str] = []  # lines that build messages from values of the run not yet read
        self._names = 0

    def variable(self) -> str:
        self._names += 1
        return f"v{self._names}"

    def constant(self, value: object) -> str:
        name = f"c{len(self.namespace)}"
        self.namespace[name] = value
        return name

    def emit(self, line: str, indent: int = 1) -> None:
        self.lines.append("    " * indent + line)

    def primitive(self, typ: str) -> str:
        name = self.variable()
        self._run.append((name, _primitive(typ)))
        return name

    def build(self, line: str) -> None:
        """Build a message once the values of the pending run are read."""
        if self._run:
            self._builds.append(line)
        else:
            self.emit(line)

    def flush(self) -> None:
        """Read the pending run: one struct per start alignment (8 of them), chosen at run time; then build the
        messages that waited for it."""
        if not self._run:
            return
        layouts, sizes = [], []
        for start in range(8):
            offset, codes = start, []
            for _, typ in self._run:
                pad = -offset % WIDTHS[typ]
                codes.append("x" * pad + CODES[typ])
                offset += pad + WIDTHS[typ]
            layouts.append(struct.Struct("<" + "".join(codes)).unpack_from)
            sizes.append(offset - start)
        targets = ", ".join(name for name, _ in self._run) + ("," if len(self._run) == 1 else "")
        unpack, size = self.constant(tuple(layouts)), self.constant(tuple(sizes))
        self.emit(f"k = (pos - {HEADER}) & 7")
        self.emit(f"{targets} = {unpack}[k](data, pos)")
        self.emit(f"pos += {size}[k]")
        self._run.clear()
        for line in self._builds:
            self.emit(line)
        self._builds.clear()


def _string(writer: _Writer, indent: int = 1) -> str:
    """Lines that read a CDR string at ``pos`` (4-aligned length with its terminator) into a new variable."""
    writer.flush()
    name = writer.variable()
    for line in (
        "pos = (pos + 3) & -4",
        "n = c_uint32(data, pos)[0]",
        "if n < 1 or pos + 4 + n > len(data) or data[pos + 3 + n] != 0:",
        "    raise SerdeError(f'Invalid string length {n} at offset {pos - 4}.')",
        f"{name} = data[pos + 4:pos + 3 + n].decode()",
        "pos += 4 + n",
    ):
        writer.emit(line, indent)
    return name


def _field(writer: _Writer, desc: tuple, store: Typestore, decoders: dict[str, str]) -> str:
    """Lines that decode one field; the expression (a variable) that holds its value once all is read."""
    kind, detail = desc
    if kind == Nodetype.BASE:
        typ = detail[0]
        if typ == "string":
            return _string(writer)
        return writer.primitive(typ)
    if kind == Nodetype.NAME:
        return _inline(writer, detail, store, decoders)
    subdesc, length = detail
    element = subdesc[1][0] if subdesc[0] == Nodetype.BASE else None  # a primitive or a string, else a message
    if element is not None and element != "string":
        _primitive(element)
    writer.flush()
    name = writer.variable()
    if kind == Nodetype.ARRAY:
        count = str(length)
    else:
        assert kind == Nodetype.SEQUENCE
        writer.emit("pos = (pos + 3) & -4")
        writer.emit("size = c_uint32(data, pos)[0]")
        writer.emit("pos += 4")
        count = "size"  # one past the data fails at once: numpy refuses it, an element takes a byte at least
    if element is not None and element != "string":
        width = WIDTHS[element]
        if width > 1:  # rosbags aligns a primitive sequence only when it has elements
            guard = "if size: " if kind == Nodetype.SEQUENCE else ""
            writer.emit(f"{guard}pos = ((pos - {HEADER} + {width - 1}) & -{width}) + {HEADER}")
        writer.emit(f"{name} = numpy.frombuffer(data, dtype=numpy.{ndtype(element)}, count={count}, offset=pos)")
        writer.emit(f"pos += {count} * {width}")
        return name
    writer.emit(f"{name} = []")
    writer.emit(f"for _ in range({count}):")
    if element == "string":
        item = _string(writer, indent=2)
        writer.emit(f"{name}.append({item})", 2)
        return name
    decode = decoders.get(subdesc[1]) or _compile(subdesc[1], store, writer.namespace, decoders)
    writer.emit(f"item, pos = {decode}(data, pos)", 2)
    writer.emit(f"{name}.append(item)", 2)
    return name


def _inline(writer: _Writer, typename: str, store: Typestore, decoders: dict[str, str]) -> str:
    """Lines that decode a nested message in place (its fixed-size fields join the run around them)."""
    msgdef = store.get_msgdef(typename)
    values = [(fieldname, _field(writer, desc, store, decoders)) for fieldname, desc in msgdef.fields]
    name, cls = writer.variable(), writer.constant(msgdef.cls)
    fields = ", ".join(f"{fieldname!r}: {value}" for fieldname, value in values)
    writer.build(f"{name} = new({cls}); {name}.__dict__ = {{{fields}}}")
    return name


def _compile(typename: str, store: Typestore, namespace: dict[str, Any], decoders: dict[str, str]) -> str:
    """Generate ``decode_N(data, pos) -> (message, pos)`` for ``typename``; its name in ``namespace``."""
    function = f"decode_{len(decoders)}"
    decoders[typename] = function
    writer = _Writer(namespace)
    result = _inline(writer, typename, store, decoders)
    writer.flush()
    source = [f"def {function}(data, pos):", *writer.lines, f"    return {result}, pos"]
    exec("\n".join(source), namespace)
    return function


def compile_decoder(store: Typestore, typename: str) -> Decoder:
    """A function ``(CDR bytes) -> message`` for ``typename`` of ``store``: rosbags' ``deserialize_cdr`` for
    that type, faster. Raises SerdeError as rosbags does for data that is not a message of that type."""
    namespace: dict[str, Any] = {
        "numpy": numpy,
        "SerdeError": SerdeError,
        "c_uint32": struct.Struct("<I").unpack_from,
        "new": object.__new__,
    }
    decode = namespace[_compile(typename, store, namespace, {})]

    def decoder(rawdata: bytes | bytearray | memoryview) -> Any:
        if not isinstance(rawdata, bytes):
            rawdata = bytes(rawdata)  # the generated code slices strings out and decodes them
        if rawdata[:2] != LITTLE_ENDIAN:
            return store.deserialize_cdr(rawdata, typename)  # rosbags says what is wrong with it
        try:
            message, pos = decode(rawdata, HEADER)
        except (struct.error, UnicodeDecodeError, ValueError, IndexError) as err:
            raise SerdeError(f"Could not deserialize {typename!r}: {err}") from err
        if pos + 3 < len(rawdata):
            raise SerdeError(f"CDR message size mismatch for {typename!r}.")
        return message

    return decoder


class Decoders:
    """Decoders of one typestore by type name, compiled on first use."""

    def __init__(self, store: Typestore) -> None:
        self.store = store
        self._decoders: dict[str, Decoder] = {}

    def decode(self, rawdata: bytes | bytearray | memoryview, typename: str) -> Any:
        """The message ``rawdata`` (CDR, with its encapsulation header) holds, of type ``typename``."""
        decoder = self._decoders.get(typename)
        if decoder is None:
            decoder = self._decoders[typename] = compile_decoder(self.store, typename)
        return decoder(rawdata)


@functools.lru_cache(maxsize=1)
def rig_decoders() -> Decoders:
    """The decoders of the rig's typestore (:func:`~freefall_common.typestore.rig_typestore`), one set a process."""
    return Decoders(rig_typestore())
