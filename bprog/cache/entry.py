"""The file of one cache entry: a checked header, a JSON body and the arrays' bytes.

Layout: ``MAGIC``, the SHA-256 (64 hex digits) of everything after it, the
body's length (8 bytes, little-endian), the body (UTF-8 JSON: the key, the
files the build read with their digests, the arrays' dtypes, shapes and
offsets, the program's tree) and the arrays' bytes, each at a multiple of 8.
Reading checks all of it; anything amiss is :class:`~bprog.cache.codec.BadEntry`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..files import bytes_digest
from .codec import ARRAY_KINDS, BadEntry

MAGIC = b"bprog-cache 1\n"
FORMAT = 1
_DIGEST = 64
_LENGTH = 8


@dataclass(frozen=True)
class Dependency:
    """A file the build read: its real path, the limit it was read under, its size and digest."""

    path: str
    limit: str
    size: int
    digest: str


@dataclass(frozen=True)
class Entry:
    """One entry: its key, the files its build read, the program's tree and its arrays."""

    key: str
    files: tuple[Dependency, ...]
    tree: Any
    arrays: list[np.ndarray]


def pack(entry: Entry) -> bytes:
    """The bytes of an entry's file."""
    layout, chunks, offset = [], [], 0
    for array in entry.arrays:
        data = np.ascontiguousarray(array).tobytes()
        layout.append([array.dtype.str, list(array.shape), offset])
        padded = data + b"\0" * (-len(data) % 8)
        chunks.append(padded)
        offset += len(padded)
    body = json.dumps({"format": FORMAT, "key": entry.key, "files": [list(_fields(f)) for f in entry.files],
                       "arrays": layout, "program": entry.tree}, separators=(",", ":")).encode("utf-8")
    rest = len(body).to_bytes(_LENGTH, "little") + body + b"".join(chunks)
    return MAGIC + bytes_digest(rest).encode("ascii") + rest


def unpack(data: bytes, key: str) -> Entry:
    """The entry in ``data`` if it is whole, unchanged and for ``key``; else :class:`BadEntry`."""
    start = len(MAGIC) + _DIGEST
    if not data.startswith(MAGIC) or len(data) < start + _LENGTH:
        raise BadEntry("not a cache entry, or cut short")
    view = memoryview(data)
    if bytes_digest(view[start:]).encode("ascii") != data[len(MAGIC):start]:
        raise BadEntry("its digest does not match its content (cut short or changed)")
    length = int.from_bytes(data[start:start + _LENGTH], "little")
    body_end = start + _LENGTH + length
    try:
        body = json.loads(view[start + _LENGTH:body_end].tobytes())
    except (ValueError, UnicodeDecodeError) as exc:
        raise BadEntry(f"bad body: {exc}") from None
    if not isinstance(body, dict) or body.get("format") != FORMAT or body.get("key") != key:
        raise BadEntry("another format or key")
    blob = view[body_end:]
    return Entry(key, _dependencies(body.get("files")), body.get("program"), _arrays(body.get("arrays"), blob))


def _fields(dependency: Dependency) -> tuple[str, str, int, str]:
    return dependency.path, dependency.limit, dependency.size, dependency.digest


def _dependencies(raw: Any) -> tuple[Dependency, ...]:
    if type(raw) is not list:
        raise BadEntry("bad file list")
    out = []
    for item in raw:
        if (type(item) is not list or len(item) != 4 or not all(type(x) is str for x in (item[0], item[1], item[3]))
                or type(item[2]) is not int):
            raise BadEntry("bad file in the list")
        out.append(Dependency(*item))
    return tuple(out)


def _arrays(raw: Any, blob: memoryview) -> list[np.ndarray]:
    if type(raw) is not list:
        raise BadEntry("bad array list")
    arrays = []
    for item in raw:
        if type(item) is not list or len(item) != 3:
            raise BadEntry("bad array")
        dtype_text, shape, offset = item
        try:
            dtype = np.dtype(dtype_text) if type(dtype_text) is str else None
        except TypeError:
            dtype = None
        if dtype is None or dtype.kind not in ARRAY_KINDS or dtype.hasobject:
            raise BadEntry(f"bad dtype {dtype_text!r}")
        if (type(shape) is not list or not all(type(n) is int and n >= 0 for n in shape)
                or type(offset) is not int or offset < 0):
            raise BadEntry("bad shape or offset")
        count = math.prod(shape)
        if offset + count * dtype.itemsize > len(blob):
            raise BadEntry("an array runs past the end of the file")
        array = np.frombuffer(blob, dtype=dtype, count=count, offset=offset).reshape(shape)
        arrays.append(array)  # read-only: a view of the file's bytes
    return arrays
