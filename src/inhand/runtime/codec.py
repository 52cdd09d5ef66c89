"""Bytes on the wire: a self-describing frame of a JSON header and raw little-endian arrays.

A frame is ``b"INHD"``, the header's length (uint32, little-endian), the header (UTF-8 JSON) and
then the array buffers back to back. The header holds the schema version (``v``), the sender's
id (``from``: a node or client name, ``""`` when unnamed) and the message (``body``) as a tree:
plain JSON for numbers, strings, booleans and None; ``{"$nd": [i, dtype, shape]}`` for the i-th
array buffer; ``{"$tu": [...]}`` for a tuple; ``{"$map": [[key, value], ...]}`` for a mapping;
``{"$dc": name, "$f": {...}}`` for a message or reading dataclass. Arrays travel bit-exact with
their dtype and shape; floats in the header use Python's shortest round-trip repr, so they come
back exactly too.

Decoding trusts nothing: a wrong magic or version, an unknown type name, a missing or extra
field, a value of the wrong type or an array whose buffer does not fit raises
:class:`DecodeError` naming what was wrong. Only the message and reading types listed here can
be built, so a payload cannot make the decoder construct anything else. The sender id is what
the sender claims: it is trustworthy only on a link that authenticates its peer (TLS with mutual
authentication, or zenoh's user/password authentication), see ``docs/runtime.md``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import struct
import types
from collections.abc import Mapping
from functools import cache
from typing import Any, Literal, Union, get_args, get_origin, get_type_hints

import numpy as np

from inhand.errors import TransportError
from inhand.runtime.messages import MESSAGE_TYPES, SCHEMA_VERSION, Message
from inhand.sensors import readings as _readings

__all__ = ["DecodeError", "DecodeErrorKind", "Frame", "decode", "decode_frame", "encode"]

MAGIC = b"INHD"
_HEAD = struct.Struct("<4sI")

DecodeErrorKind = Literal["malformed", "version", "unknown_type"]

_READING_TYPES: tuple[type, ...] = (
    _readings.Reading,
    _readings.JointState,
    _readings.JointEffort,
    _readings.Force3,
    _readings.Wrench,
    _readings.TactileImage,
    _readings.PoseMeasurement,
    _readings.OpticalDomeReading,
)
_TYPES: dict[str, type] = {t.__name__: t for t in (*MESSAGE_TYPES, *_READING_TYPES)}
_TOP_LEVEL = frozenset(t.__name__ for t in MESSAGE_TYPES)
_ARRAY_KINDS = frozenset("fiub")
SENDER_PATTERN = re.compile(r"^[A-Za-z0-9_.\-]{0,64}$")
"""A sender id: up to 64 letters, digits, ``_``, ``.`` or ``-`` (empty: unnamed)."""


@dataclasses.dataclass(frozen=True)
class Frame:
    """A decoded frame: who sent it and what.

    Attributes:
        sender: the sender's id as it claims it (``""`` when unnamed).
        message: the message.
    """

    sender: str
    message: Message


class DecodeError(TransportError):
    """A payload that is not a valid message of this schema.

    Attributes:
        kind: ``version`` (another schema version), ``unknown_type`` (a type name this build
            does not know) or ``malformed`` (anything else).
    """

    def __init__(self, kind: DecodeErrorKind, message: str) -> None:
        super().__init__(message)
        self.kind = kind


# -- encoding -------------------------------------------------------------------------------
def encode(message: Message, sender: str = "") -> bytes:
    """The frame carrying ``message`` (one of :data:`~inhand.runtime.messages.MESSAGE_TYPES`)
    from ``sender`` (see :data:`SENDER_PATTERN`)."""
    if type(message).__name__ not in _TOP_LEVEL:
        raise TransportError(f"cannot send a {type(message).__name__}: not a message type")
    if not isinstance(sender, str) or not SENDER_PATTERN.match(sender):
        raise TransportError(f"sender id {sender!r} is not up to 64 of [A-Za-z0-9_.-]")
    buffers: list[bytes] = []
    body = _encode_value(message, buffers)
    head = {"v": SCHEMA_VERSION, "from": sender, "body": body}
    header = json.dumps(head, separators=(",", ":")).encode()
    return b"".join((_HEAD.pack(MAGIC, len(header)), header, *buffers))


def _encode_value(value: Any, buffers: list[bytes]) -> Any:
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return _encode_array(value, buffers)
    if isinstance(value, tuple):
        return {"$tu": [_encode_value(v, buffers) for v in value]}
    if isinstance(value, Mapping):
        return {"$map": [[str(k), _encode_value(v, buffers)] for k, v in value.items()]}
    name = type(value).__name__
    if dataclasses.is_dataclass(value) and _TYPES.get(name) is type(value):
        fields = {f.name: _encode_value(getattr(value, f.name), buffers) for f in _fields(name)}
        return {"$dc": name, "$f": fields}
    raise TransportError(f"cannot encode a value of type {type(value).__name__}: {value!r}")


def _encode_array(a: np.ndarray, buffers: list[bytes]) -> dict[str, Any]:
    if a.dtype.kind not in _ARRAY_KINDS:
        raise TransportError(f"cannot encode an array of dtype {a.dtype}")
    dtype = a.dtype.newbyteorder("<") if a.dtype.byteorder not in ("|", "<") else a.dtype
    buffers.append(np.ascontiguousarray(a, dtype=dtype).tobytes())
    return {"$nd": [len(buffers) - 1, dtype.str, list(a.shape)]}


# -- decoding -------------------------------------------------------------------------------
def decode(payload: bytes) -> Message:
    """The message in ``payload``; :class:`DecodeError` naming what is wrong otherwise."""
    return decode_frame(payload).message


def decode_frame(payload: bytes) -> Frame:
    """The sender and message in ``payload``; :class:`DecodeError` naming what is wrong
    otherwise."""
    if len(payload) < _HEAD.size:
        raise DecodeError("malformed", f"a {len(payload)}-byte payload is shorter than a header")
    magic, n_header = _HEAD.unpack_from(payload)
    if magic != MAGIC:
        raise DecodeError("malformed", f"bad magic {magic!r}, expected {MAGIC!r}")
    end = _HEAD.size + n_header
    if end > len(payload):
        raise DecodeError("malformed", f"header of {n_header} bytes overruns the payload")
    try:
        header = json.loads(payload[_HEAD.size : end])
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise DecodeError("malformed", f"the header is not JSON: {exc}") from None
    if isinstance(header, dict) and "v" in header and header["v"] != SCHEMA_VERSION:
        raise DecodeError(
            "version", f"schema version {header['v']!r}, this build speaks {SCHEMA_VERSION}"
        )
    if not isinstance(header, dict) or header.keys() != {"v", "from", "body"}:
        raise DecodeError(
            "malformed", f"the header must hold 'v', 'from' and 'body', got {header!r}"
        )
    sender = header["from"]
    if not isinstance(sender, str) or not SENDER_PATTERN.match(sender):
        raise DecodeError("malformed", f"sender id {sender!r} is not up to 64 of [A-Za-z0-9_.-]")
    body = header["body"]
    if not (isinstance(body, dict) and body.get("$dc") in _TOP_LEVEL):
        name = body.get("$dc") if isinstance(body, dict) else body
        if isinstance(name, str) and name not in _TYPES:
            raise DecodeError("unknown_type", f"unknown message type {name!r}")
        raise DecodeError("malformed", f"the body is not a message: {name!r}")
    reader = _Buffers(memoryview(payload)[end:])
    message = _decode_value(body, reader, "body")
    reader.check_consumed()
    return Frame(sender=sender, message=message)


class _Buffers:
    """The array buffers after the header, handed out in order."""

    def __init__(self, data: memoryview) -> None:
        self._data = data
        self._offset = 0
        self._next = 0

    def take(self, index: Any, dtype_str: Any, shape: Any, where: str) -> np.ndarray:
        if index != self._next:
            raise DecodeError(
                "malformed", f"{where}: array buffer {index!r}, expected {self._next}"
            )
        if not (isinstance(dtype_str, str) and isinstance(shape, list)):
            raise DecodeError("malformed", f"{where}: bad array spec {dtype_str!r} {shape!r}")
        if not all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in shape):
            raise DecodeError("malformed", f"{where}: bad array shape {shape!r}")
        try:
            dtype = np.dtype(dtype_str)
        except TypeError:
            raise DecodeError("malformed", f"{where}: unknown dtype {dtype_str!r}") from None
        if dtype.kind not in _ARRAY_KINDS or dtype.byteorder == ">":
            raise DecodeError("malformed", f"{where}: dtype {dtype_str!r} is not allowed")
        n = math.prod(shape) * dtype.itemsize
        if self._offset + n > len(self._data):
            raise DecodeError("malformed", f"{where}: array of {n} bytes overruns the payload")
        chunk = self._data[self._offset : self._offset + n]
        self._offset += n
        self._next += 1
        return np.frombuffer(chunk, dtype=dtype).reshape(shape).copy()

    def check_consumed(self) -> None:
        if self._offset != len(self._data):
            extra = len(self._data) - self._offset
            raise DecodeError("malformed", f"{extra} bytes after the last array buffer")


def _decode_value(value: Any, buffers: _Buffers, where: str) -> Any:
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if isinstance(value, list):
        raise DecodeError("malformed", f"{where}: a bare list is not a value")
    if not isinstance(value, dict) or len(value) not in (1, 2):
        raise DecodeError("malformed", f"{where}: not a value: {value!r}")
    if "$nd" in value and len(value) == 1 and isinstance(value["$nd"], list):
        spec = value["$nd"]
        if len(spec) != 3:
            raise DecodeError("malformed", f"{where}: bad array spec {spec!r}")
        return buffers.take(spec[0], spec[1], spec[2], where)
    if "$tu" in value and len(value) == 1 and isinstance(value["$tu"], list):
        return tuple(_decode_value(v, buffers, f"{where}[{i}]") for i, v in enumerate(value["$tu"]))
    if "$map" in value and len(value) == 1 and isinstance(value["$map"], list):
        return _decode_map(value["$map"], buffers, where)
    if value.keys() == {"$dc", "$f"} and isinstance(value["$f"], dict):
        return _decode_dataclass(value["$dc"], value["$f"], buffers, where)
    raise DecodeError("malformed", f"{where}: not a value: {value!r}")


def _decode_map(items: list[Any], buffers: _Buffers, where: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        if not (isinstance(item, list) and len(item) == 2 and isinstance(item[0], str)):
            raise DecodeError("malformed", f"{where}: bad mapping item {item!r}")
        if item[0] in out:
            raise DecodeError("malformed", f"{where}: duplicate key {item[0]!r}")
        out[item[0]] = _decode_value(item[1], buffers, f"{where}[{item[0]!r}]")
    return out


def _decode_dataclass(name: Any, raw: dict[str, Any], buffers: _Buffers, where: str) -> Any:
    cls = _TYPES.get(name) if isinstance(name, str) else None
    if cls is None:
        raise DecodeError("unknown_type", f"{where}: unknown type {name!r}")
    order = [f.name for f in _fields(name)]
    fields = set(order)
    if raw.keys() != fields:
        missing, extra = sorted(fields - raw.keys()), sorted(raw.keys() - fields)
        raise DecodeError("malformed", f"{where}: {name} missing {missing}, unknown {extra}")
    hints = _hints(name)
    kwargs: dict[str, Any] = {}
    for key in order:  # the encoder's order: array buffers follow it
        at = f"{where}.{key}"
        value = _decode_value(raw[key], buffers, at) if key != "version" else raw[key]
        if key == "version" and value != SCHEMA_VERSION:
            raise DecodeError(
                "version", f"{at}: schema version {value!r}, this build speaks {SCHEMA_VERSION}"
            )
        if not _matches(value, hints[key]):
            raise DecodeError("malformed", f"{at}: {value!r} is not a {hints[key]}")
        kwargs[key] = value
    try:
        return cls(**kwargs)
    except (TransportError, TypeError, ValueError) as exc:
        raise DecodeError("malformed", f"{where}: {name} refused its fields: {exc}") from None


def _fields(name: str) -> tuple[dataclasses.Field[Any], ...]:
    return tuple(f for f in dataclasses.fields(_TYPES[name]) if f.init)


@cache
def _hints(name: str) -> dict[str, Any]:
    return get_type_hints(_TYPES[name])


def _matches(value: Any, hint: Any) -> bool:
    """Whether a decoded ``value`` fits the field annotation ``hint`` (the few forms the
    message and reading types use)."""
    origin = get_origin(hint)
    if hint is Any:
        return True
    if origin is Union or origin is types.UnionType:
        return any(_matches(value, h) for h in get_args(hint))
    if origin is Literal:
        return value in get_args(hint)
    if hint is type(None):
        return value is None
    if hint is bool:
        return isinstance(value, bool)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if hint is float:
        return isinstance(value, float | int) and not isinstance(value, bool)
    if hint is str:
        return isinstance(value, str)
    if origin is np.ndarray:
        return isinstance(value, np.ndarray)
    if origin is tuple:
        args = get_args(hint)
        return isinstance(value, tuple) and all(_matches(v, args[0]) for v in value)
    if origin is Mapping or origin is dict:
        _, v_hint = get_args(hint)
        return isinstance(value, dict) and all(_matches(v, v_hint) for v in value.values())
    if isinstance(hint, type):
        return isinstance(value, hint)
    return False
