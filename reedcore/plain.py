"""Plain data: a stored form of stage results that cannot execute code when it is read.

A *plain tree* holds only ``None``, ``bool``, ``int``, ``float``, ``str``, lists, dicts with
string keys, numpy arrays of numbers or booleans, and ``bytes``. :func:`pack` turns a tree into
the bytes of one ``.npz`` archive (the arrays and bytes as members, everything else as one
JSON member), :func:`unpack` reads it back with ``allow_pickle=False``: neither step can run
code, whatever the file holds. Floats survive exactly (JSON keeps ``repr`` digits; arrays keep
their bits).

The stages turn their result types into trees and back (``geometry.plain``, ``fem.plain``,
``cfd.plain``) with the checkers here, which raise :class:`PlainDataError` naming the field
and what was expected: a reader never trusts a stored shape, type or value.
"""

from __future__ import annotations

import io
import json
import math
import zipfile
from collections.abc import Mapping

import numpy as np

from reedcore.errors import ReedsimError

#: name of the JSON member of a packed archive
META = "__meta__"
_ARRAY, _BYTES = "__array__", "__bytes__"
#: array dtype kinds a tree may hold: bool, signed and unsigned integers, floats
_KINDS = "biuf"
#: a packed archive larger than this is refused unread (no stage result comes near)
MAX_BYTES = 2 << 30


class PlainDataError(ReedsimError, ValueError):
    """Stored plain data does not have the expected layout (the message names the field)."""


# --- pack / unpack ---------------------------------------------------------------------------


def pack(tree) -> bytes:
    """The bytes of an ``.npz`` archive holding ``tree`` (see the module docstring)."""
    arrays: dict[str, np.ndarray] = {}
    meta = json.dumps(_encode(tree, arrays, "value"), allow_nan=True, separators=(",", ":"))
    arrays[META] = np.frombuffer(meta.encode("utf-8"), dtype=np.uint8)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def unpack(blob: bytes):
    """The tree of an archive written by :func:`pack`; :class:`PlainDataError` for anything else
    (never unpickles: arrays are read with ``allow_pickle=False``)."""
    if len(blob) > MAX_BYTES:
        raise PlainDataError(f"archive of {len(blob)} bytes: larger than {MAX_BYTES}")
    try:
        with np.load(io.BytesIO(blob), allow_pickle=False) as archive:
            arrays = {name: archive[name] for name in archive.files}
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise PlainDataError(f"not a plain-data archive ({type(exc).__name__}: {exc})") from None
    if META not in arrays:
        raise PlainDataError(f"not a plain-data archive (no {META} member)")
    for name, member in arrays.items():
        if not isinstance(member, np.ndarray):  # numpy returns other members as raw bytes
            raise PlainDataError(f"member {name!r} is not an array")
    raw = arrays.pop(META)
    if raw.dtype != np.uint8 or raw.ndim != 1:
        raise PlainDataError(f"{META}: expected a byte string")
    try:
        meta = json.loads(raw.tobytes().decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise PlainDataError(f"{META}: not JSON ({exc})") from None
    return _decode(meta, arrays, "value")


def _encode(obj, arrays, where):
    if obj is None or isinstance(obj, bool | str):
        return obj
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, int | np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        return float(obj)
    if isinstance(obj, bytes | bytearray | memoryview):
        name = f"b{len(arrays)}"
        arrays[name] = np.frombuffer(bytes(obj), dtype=np.uint8)
        return {_BYTES: name}
    if isinstance(obj, np.ndarray):
        if obj.dtype.kind not in _KINDS:
            raise PlainDataError(f"{where}: arrays of {obj.dtype} cannot be stored as plain data")
        name = f"a{len(arrays)}"
        arrays[name] = np.ascontiguousarray(obj)
        return {_ARRAY: name}
    if isinstance(obj, list | tuple):
        return [_encode(v, arrays, f"{where}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, Mapping):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str) or k in (_ARRAY, _BYTES):
                raise PlainDataError(f"{where}: key {k!r} cannot be stored as plain data")
            out[k] = _encode(v, arrays, f"{where}.{k}")
        return out
    raise PlainDataError(f"{where}: a {type(obj).__name__} cannot be stored as plain data")


def _decode(obj, arrays, where):
    if isinstance(obj, list):
        return [_decode(v, arrays, f"{where}[{i}]") for i, v in enumerate(obj)]
    if isinstance(obj, dict):
        if len(obj) == 1 and (_ARRAY in obj or _BYTES in obj):
            (tag, name), = obj.items()
            arr = arrays.get(name) if isinstance(name, str) else None
            if arr is None:
                raise PlainDataError(f"{where}: member {name!r} is missing")
            if tag == _BYTES:
                if arr.dtype != np.uint8 or arr.ndim != 1:
                    raise PlainDataError(f"{where}: expected a byte string")
                return arr.tobytes()
            if arr.dtype.kind not in _KINDS:
                raise PlainDataError(f"{where}: array of {arr.dtype}")
            return arr
        return {k: _decode(v, arrays, f"{where}.{k}") for k, v in obj.items()}
    return obj


# --- checkers for readers ------------------------------------------------------------------


def field(tree, name: str, where: str):
    """``tree[name]`` of a dict, or :class:`PlainDataError`."""
    if not isinstance(tree, dict):
        raise PlainDataError(f"{where}: expected a table, got {type(tree).__name__}")
    if name not in tree:
        raise PlainDataError(f"{where}: no field {name!r}")
    return tree[name]


def number(value, where: str, *, finite: bool = True, optional: bool = False) -> float | None:
    """A float (ints accepted); ``None`` only when ``optional``."""
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise PlainDataError(f"{where}: expected a number, got {type(value).__name__}")
    value = float(value)
    if finite and not math.isfinite(value):
        raise PlainDataError(f"{where}: expected a finite number, got {value!r}")
    return value


def integer(value, where: str, *, minimum: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise PlainDataError(f"{where}: expected an integer, got {type(value).__name__}")
    if minimum is not None and value < minimum:
        raise PlainDataError(f"{where}: expected an integer >= {minimum}, got {value}")
    return value


def string(value, where: str, *, optional: bool = False) -> str | None:
    if value is None and optional:
        return None
    if not isinstance(value, str):
        raise PlainDataError(f"{where}: expected a string, got {type(value).__name__}")
    return value


def raw_bytes(value, where: str) -> bytes:
    if not isinstance(value, bytes):
        raise PlainDataError(f"{where}: expected bytes, got {type(value).__name__}")
    return value


def sequence(value, where: str, *, length: int | None = None) -> list:
    if not isinstance(value, list):
        raise PlainDataError(f"{where}: expected a list, got {type(value).__name__}")
    if length is not None and len(value) != length:
        raise PlainDataError(f"{where}: expected {length} items, got {len(value)}")
    return value


def numbers(value, where: str, *, length: int | None = None) -> tuple[float, ...]:
    """A tuple of finite floats."""
    return tuple(number(v, f"{where}[{i}]")
                 for i, v in enumerate(sequence(value, where, length=length)))


def array(value, where: str, *, kind: str = "f", ndim: int | None = None,
          shape: tuple | None = None, optional: bool = False, finite: bool = True):
    """A numpy array of dtype kind ``kind`` (``"f"`` float, ``"i"`` integer: signed or unsigned,
    ``"b"`` bool), ``ndim`` dimensions, ``shape`` (``None`` entries: any length)."""
    if value is None and optional:
        return None
    if not isinstance(value, np.ndarray):
        raise PlainDataError(f"{where}: expected an array, got {type(value).__name__}")
    kinds = "iu" if kind == "i" else kind
    if value.dtype.kind not in kinds:
        raise PlainDataError(f"{where}: expected an array of kind {kind!r}, got {value.dtype}")
    if shape is not None:
        ndim = len(shape)
    if ndim is not None and value.ndim != ndim:
        raise PlainDataError(f"{where}: expected {ndim} dimensions, got shape {value.shape}")
    if shape is not None and any(s is not None and s != n for s, n in zip(shape, value.shape,
                                                                            strict=True)):
        raise PlainDataError(f"{where}: expected shape {shape}, got {value.shape}")
    if finite and kind == "f" and not np.isfinite(value).all():
        raise PlainDataError(f"{where}: expected finite numbers")
    return value


def indices(value, where: str, *, size: int, ndim: int | None = None,
            shape: tuple | None = None):
    """An integer array whose entries index an axis of length ``size``."""
    arr = array(value, where, kind="i", ndim=ndim, shape=shape)
    if arr.size and (arr.min() < 0 or arr.max() >= size):
        raise PlainDataError(f"{where}: indices outside 0..{size - 1}")
    return arr
