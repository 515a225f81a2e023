"""A content-addressed cache of built programs, so a spec loads again without being read and built again.

An entry's key covers everything the build depends on: the spec's text, its
path (the files it names are found from there), the file limits, what the
assembly may build, the cache format and bprog's code (the path, size and
time of each of its source files, which also tells one version from another). The files the build read (data files,
sub-specs, learned CSVs) are noted with their digests in the entry and read
again on every cached load, through the same :class:`~bprog.files.FilePolicy`:
a file changed since, or one the policy now refuses (an ``--allow-path``
left out, a smaller limit), and the program is built again from the spec,
which then raises the located error a fresh load would.

Entries are data, never code: a JSON body and raw arrays (:mod:`.entry`,
:mod:`.codec`), checked on reading; a missing, cut short, changed or stale
entry is rebuilt, never trusted. A program holding what the codec does not
write (a compiled sub-question, a superposition) is simply not cached.

Where: ``$BPROG_CACHE_DIR``, else ``$XDG_CACHE_HOME/bprog``, else the
platform's cache folder (``~/.cache/bprog``, ``~/Library/Caches/bprog``,
``%LOCALAPPDATA%\\bprog\\Cache``). ``BPROG_CACHE=0`` (or ``bprog.load(...,
cache=False)``, ``bprog --no-cache``) turns it off. Entries are written
atomically; after each write the folder is pruned: entries unused for
:data:`MAX_AGE_DAYS` days go, then the least recently used until the folder
holds at most :data:`MAX_BYTES` (a hit refreshes its entry's time).
"""

from __future__ import annotations

import functools
import os
import stat
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping

from ..errors import BprogError
from ..files import FilePolicy, ReadLog, atomic_write, bytes_digest
from ..program import Program
from .codec import BadEntry, Classes, Codec, Uncacheable
from .entry import FORMAT, Dependency, Entry, pack, unpack

MAX_BYTES = 256 * 1024**2
MAX_AGE_DAYS = 30
SUFFIX = ".bpc"
OFF = ("0", "off", "no", "false")
PACKAGE = Path(__file__).resolve().parent.parent


@dataclass(frozen=True)
class ProgramCache:
    """The cache in ``folder``, for programs whose terms are frozen dataclasses of ``classes``."""

    folder: Path
    classes: Classes = field(default_factory=Classes)
    max_bytes: int = MAX_BYTES
    max_age: float = MAX_AGE_DAYS * 86400.0

    @classmethod
    def from_environment(cls, classes: Classes | None = None,
                         environ: Mapping[str, str] | None = None) -> "ProgramCache | None":
        """The cache the environment asks for, or None if ``BPROG_CACHE`` turns it off."""
        env = os.environ if environ is None else environ
        if env.get("BPROG_CACHE", "").strip().lower() in OFF:
            return None
        return cls(default_folder(env), Classes() if classes is None else classes)

    def load(self, path: Path, text: str, files: FilePolicy, context: str,
             build: Callable[[FilePolicy], Program]) -> Program:
        """The program of the spec at ``path`` (whose text is ``text``): from its entry if the entry is whole
        and every file it names is unchanged and allowed by ``files``, else ``build(policy)`` (then stored).
        ``context`` says what the build may use (the assembly's kinds and sections)."""
        key = self.key(path, text, files, context)
        entry_path = self.folder / f"{key}{SUFFIX}"
        codec = Codec(self.classes)
        found = self._read(entry_path, key, files.rooted(path.parent), codec, text)
        if found is not None:
            return found
        log = ReadLog()
        program = build(files.recording(log))
        self._store(entry_path, key, program, log, codec)
        return program

    def key(self, path: Path, text: str, files: FilePolicy, context: str) -> str:
        parts = (f"format {FORMAT}", code_stamp(), context, repr(files.limits), str(path),
                 os.path.realpath(path), bytes_digest(text.encode("utf-8")))
        return bytes_digest("\n".join(parts).encode("utf-8"))

    # -- reading -------------------------------------------------------------
    def _read(self, entry_path: Path, key: str, files: FilePolicy, codec: Codec, text: str) -> Program | None:
        data = _read_entry(entry_path, self.max_bytes)
        if data is None:
            return None  # no entry (or none we may read): build
        try:
            entry = unpack(data, key)
            if not all(_unchanged(dep, files) for dep in entry.files):
                return None
            program = codec.decode(entry.tree, entry.arrays, text)
        except BadEntry:
            return None  # cut short, changed, or written by another version: build it again
        _touch(entry_path)
        return program

    # -- writing -------------------------------------------------------------
    def _store(self, entry_path: Path, key: str, program: Program, log: ReadLog, codec: Codec) -> None:
        if not log.complete():
            return  # a file was not read whole: its digest would not stand for it
        try:
            tree, arrays = codec.encode(program)
        except Uncacheable:
            return
        files = tuple(Dependency(f.path, f.limit, f.size, f.digest or "") for f in log.files)
        try:
            self.folder.mkdir(parents=True, exist_ok=True, mode=0o700)
            atomic_write(entry_path, pack(Entry(key, files, tree, arrays)), own_file=True)  # never into a FIFO
        except (OSError, BprogError):
            return  # a cache that cannot be written is no cache, not an error
        prune(self.folder, self.max_bytes, self.max_age)


def _read_entry(path: Path, max_bytes: int) -> bytes | None:
    """The bytes of an entry's file if it is a regular file (never waiting on a FIFO put in its place)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError:
        return None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None
        with os.fdopen(fd, "rb") as handle:
            fd = -1  # closed by the handle
            return handle.read(max_bytes + 1)
    except OSError:
        return None
    finally:
        if fd >= 0:
            os.close(fd)


def _unchanged(dep: Dependency, files: FilePolicy) -> bool:
    """Whether the file is still allowed to the spec, within its limit, and exactly what the build read."""
    real = Path(dep.path)
    if not files.permits(real):
        return False
    try:
        data = files.read_bytes(real, dep.limit)
    except (BprogError, OSError, AttributeError):
        return False  # refused or gone: the build says why, located in the spec
    return len(data) == dep.size and bytes_digest(data) == dep.digest


def _touch(path: Path) -> None:
    try:
        os.utime(path)
    except OSError:
        pass


def default_folder(environ: Mapping[str, str]) -> Path:
    """``$BPROG_CACHE_DIR``, else ``$XDG_CACHE_HOME/bprog``, else the platform's user cache folder."""
    if environ.get("BPROG_CACHE_DIR"):
        return Path(environ["BPROG_CACHE_DIR"])
    if environ.get("XDG_CACHE_HOME"):
        return Path(environ["XDG_CACHE_HOME"]) / "bprog"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / "bprog"
    if sys.platform == "win32" and environ.get("LOCALAPPDATA"):
        return Path(environ["LOCALAPPDATA"]) / "bprog" / "Cache"
    return Path.home() / ".cache" / "bprog"


@functools.cache  # once per process: the code that runs is the code imported, whatever happens to the files later
def code_stamp() -> str:
    """The path, size and time of each of bprog's source files: an entry built by other code (another release,
    whose files differ, or an edited checkout) is never used. This stands for bprog's version, and is cheaper
    to find than the installed version (importlib.metadata takes longer than a cached load)."""
    stamp = []
    folders = [str(PACKAGE)]
    while folders:
        with os.scandir(folders.pop()) as found:
            for item in found:
                if item.is_dir(follow_symlinks=False) and item.name != "__pycache__":
                    folders.append(item.path)
                elif item.name.endswith(".py"):
                    info = item.stat()
                    stamp.append(f"{item.path} {info.st_size} {info.st_mtime_ns}")
    return bytes_digest("\n".join(sorted(stamp)).encode("utf-8"))


def prune(folder: Path, max_bytes: int, max_age: float, now: float | None = None) -> list[Path]:
    """Remove the entries unused for ``max_age`` seconds, then the least recently used until the folder holds
    at most ``max_bytes``; also temporary files left by a write that died. The paths removed."""
    now = time.time() if now is None else now
    entries, removed = [], []
    for item in os.scandir(folder):
        try:
            info = item.stat()
        except OSError:
            continue
        if item.name.endswith(".tmp") and now - info.st_mtime > 3600:
            removed.append(Path(item.path))
        elif item.name.endswith(SUFFIX):
            if now - info.st_mtime > max_age:
                removed.append(Path(item.path))
            else:
                entries.append((info.st_mtime, info.st_size, Path(item.path)))
    total = sum(size for _, size, _ in entries)
    for _, size, path in sorted(entries):
        if total <= max_bytes:
            break
        removed.append(path)
        total -= size
    for path in removed:
        try:
            path.unlink()
        except OSError:
            pass
    return removed
