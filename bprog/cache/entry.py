"""The file of one cache entry: a checked header, a JSON body and the arrays' bytes.

Layout: ``MAGIC``, the SHA-256 (64 hex digits) of everything after it, the
body's length (8 bytes, little-endian), the body (UTF-8 JSON: the entry's
key, the files the build read, the paths its specs named, the arrays'
dtypes, shapes and offsets, the program's tree) and the arrays' bytes, each at a multiple of 8. The seal (the
SHA-256) tells a damaged file; the key (:func:`entry_key`) tells a stale one:
it is derived from the spec's key, the bytes of every file the build read and
where each path a spec named leads, and a cached load derives it again from
the files as they are now. Reading
checks all of it; anything amiss is :class:`~bprog.cache.codec.BadEntry`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

from ..files import bytes_digest
from .codec import ARRAY_KINDS, BadEntry

MAGIC_PREFIX = b"bprog-cache "  # every version's entries start so (pruning knows them by it)
MAGIC = MAGIC_PREFIX + b"2\n"
FORMAT = 2
MAX_DIMENSIONS = 64  # numpy's own limit: a longer shape is not an array numpy can make
_DIGEST = 64
_LENGTH = 8


@dataclass(frozen=True)
class Dependency:
    """A file the build read: the path the spec named it by (absolute, links kept) and the limit it was read
    under."""

    path: str
    limit: str


@dataclass(frozen=True)
class Entry:
    """One entry: its key, the files its build read, the program's tree and its arrays, and the paths the
    specs named (absolute, links kept: the files are found through them again)."""

    key: str
    files: tuple[Dependency, ...]
    tree: Any
    arrays: list[np.ndarray]
    named: tuple[str, ...] = ()


def entry_key(spec_key: str, files: Iterable[Dependency], digests: Iterable[str],
              named: Iterable[str] = (), reals: Iterable[str] = ()) -> str:
    """The key of an entry for the spec of ``spec_key`` whose build read ``files``, whose bytes have these
    ``digests`` (SHA-256), and whose specs named the paths ``named``, which lead to ``reals``: another byte
    in any file, another file, a name leading elsewhere, and it is another key."""
    read = [[f.path, f.limit, digest] for f, digest in zip(files, digests, strict=True)]
    links = [[path, real] for path, real in zip(named, reals, strict=True)]
    return bytes_digest(json.dumps([spec_key, read, links]).encode("utf-8"))


def pack(entry: Entry) -> bytes:
    """The bytes of an entry's file."""
    layout, chunks, offset = [], [], 0
    for array in entry.arrays:
        data = np.ascontiguousarray(array).tobytes()
        layout.append([array.dtype.str, list(array.shape), offset])
        padded = data + b"\0" * (-len(data) % 8)
        chunks.append(padded)
        offset += len(padded)
    body = json.dumps({"format": FORMAT, "key": entry.key, "files": [[f.path, f.limit] for f in entry.files],
                       "named": list(entry.named), "arrays": layout, "program": entry.tree},
                      separators=(",", ":")).encode("utf-8")
    rest = len(body).to_bytes(_LENGTH, "little") + body + b"".join(chunks)
    return MAGIC + bytes_digest(rest).encode("ascii") + rest


def unpack(data: bytes) -> Entry:
    """The entry in ``data`` if it is whole and of this format; else :class:`BadEntry`. Its key is for the
    caller to check (:func:`entry_key`)."""
    start = len(MAGIC) + _DIGEST
    if not data.startswith(MAGIC) or len(data) < start + _LENGTH:
        raise BadEntry("not a cache entry of this format, or cut short")
    view = memoryview(data)
    if bytes_digest(view[start:]).encode("ascii") != data[len(MAGIC):start]:
        raise BadEntry("its digest does not match its content (cut short or changed)")
    length = int.from_bytes(data[start:start + _LENGTH], "little")
    body_end = start + _LENGTH + length
    try:
        body = json.loads(view[start + _LENGTH:body_end].tobytes())
    except (ValueError, UnicodeDecodeError, RecursionError) as exc:  # RecursionError: nested past Python's stack
        raise BadEntry(f"bad body: {type(exc).__name__}") from None
    if not isinstance(body, dict) or body.get("format") != FORMAT or type(body.get("key")) is not str:
        raise BadEntry("another format, or no key")
    blob = view[body_end:]
    named = body.get("named")
    if type(named) is not list or not all(type(path) is str for path in named):
        raise BadEntry("bad list of named paths")
    return Entry(body["key"], _dependencies(body.get("files")), body.get("program"),
                 _arrays(body.get("arrays"), blob), tuple(named))


def _dependencies(raw: Any) -> tuple[Dependency, ...]:
    if type(raw) is not list:
        raise BadEntry("bad file list")
    out = []
    for item in raw:
        if type(item) is not list or len(item) != 2 or not all(type(x) is str for x in item):
            raise BadEntry("bad file in the list")
        out.append(Dependency(*item))
    return tuple(out)


def _arrays(raw: Any, blob: memoryview) -> list[np.ndarray]:
    if type(raw) is not list:
        raise BadEntry("bad array list")
    return [_array(item, blob) for item in raw]


def _array(item: Any, blob: memoryview) -> np.ndarray:
    """One array, a read-only view of the file's bytes, if its dtype, shape and offset describe one."""
    if type(item) is not list or len(item) != 3:
        raise BadEntry("bad array")
    dtype_text, shape, offset = item
    dtype = _dtype(dtype_text)
    if (type(shape) is not list or len(shape) > MAX_DIMENSIONS or not all(type(n) is int and n >= 0 for n in shape)
            or type(offset) is not int or offset < 0):
        raise BadEntry("bad shape or offset")
    count = math.prod(shape)
    if offset + count * dtype.itemsize > len(blob):
        raise BadEntry("an array runs past the end of the file")
    try:
        return np.frombuffer(blob, dtype=dtype, count=count, offset=offset).reshape(shape)
    except ValueError as exc:  # whatever numpy refuses to make, the entry is not one we wrote
        raise BadEntry(f"bad array: {exc}") from None


def _dtype(text: Any) -> np.dtype:
    """The dtype written as ``text``, if it is one the codec writes: booleans, numbers or fixed-width text,
    in this machine's byte order, of a non-zero size."""
    try:
        dtype = np.dtype(text) if type(text) is str else None
    except (TypeError, ValueError, SyntaxError):
        dtype = None
    if dtype is None or dtype.kind not in ARRAY_KINDS or dtype.hasobject or dtype.itemsize == 0 \
            or not dtype.isnative or dtype.str != text:
        raise BadEntry(f"bad dtype {text!r}"[:80])
    return dtype
