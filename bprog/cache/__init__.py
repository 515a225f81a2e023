"""A content-addressed cache of built programs, so a spec loads again without being read and built again.

An entry's file is named by the spec's key, which covers everything the build
depends on but the files it reads: the spec's text, its path (the files it
names are found from there), the file limits, what the assembly may build,
the cache format and bprog's code (the path, size and time of each of its
source files, which also tells one version from another). The entry holds
the files the build read (data files, sub-specs, learned CSVs), each by the
path the spec named it by, and a key derived from the spec's key and those
files' bytes (:func:`~bprog.cache.entry.entry_key`). A cached load resolves
each path again (a link may lead elsewhere now), checks it against the same
:class:`~bprog.files.FilePolicy`, reads it and derives the key again: a file
changed since, a link re-pointed, a file the policy now refuses (an
``--allow-path`` left out, a smaller limit), and the key differs or the
file is refused, and the program is built again from the spec, which then
raises the located error a fresh load would.

Entries are data, never code: a JSON body and raw arrays (:mod:`.entry`,
:mod:`.codec`), checked on reading, and the program they hold is checked as
a build makes one (:mod:`.verify`); a missing, cut short, malformed or stale
entry is rebuilt, never trusted. A program holding what the codec does not
write (a compiled sub-question, a superposition) is simply not cached.

Who may write the folder decides what a cached load answers, so the folder is
used only if nobody but the user can write it (:mod:`.folder`); else bprog
runs without the cache and says so once.

Where: ``$BPROG_CACHE_DIR``, else ``$XDG_CACHE_HOME/bprog``, else the
platform's cache folder (``~/.cache/bprog``, ``~/Library/Caches/bprog``,
``%LOCALAPPDATA%\\bprog\\Cache``). ``BPROG_CACHE=0`` (or ``bprog.load(...,
cache=False)``, ``bprog --no-cache``) turns it off. Entries are written
atomically; after each write the folder is pruned of bprog's own files:
entries unused for :data:`MAX_AGE_DAYS` days go, then the least recently used
until they hold at most :data:`MAX_BYTES` (a hit refreshes its entry's time).
"""

from __future__ import annotations

import functools
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Mapping

from ..errors import BprogError
from ..files import FilePolicy, ReadLog, atomic_write, bytes_digest
from ..program import Program
from .codec import BadEntry, Classes, Codec, Uncacheable
from .entry import FORMAT, Dependency, Entry, entry_key, pack, unpack
from .folder import SUFFIX, make, own_entry, prune, trusted
from .verify import verify_program

MAX_BYTES = 256 * 1024**2
MAX_AGE_DAYS = 30
OFF = ("0", "off", "no", "false")
PACKAGE = Path(__file__).resolve().parent.parent
__all__ = ["MAX_AGE_DAYS", "MAX_BYTES", "SUFFIX", "Classes", "ProgramCache", "code_stamp", "default_folder", "prune"]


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
        ``context`` says what the build may use (the assembly's kinds and sections). A folder someone else
        could write is not used at all (said once, on stderr)."""
        folder = trusted(self.folder)
        if folder is None:
            return build(files)
        spec_key = self.key(path, text, files, context)
        entry_path = folder / f"{spec_key}{SUFFIX}"
        codec = Codec(self.classes)
        found = self._read(entry_path, spec_key, files.rooted(path.parent), codec, text)
        if found is not None:
            return found
        log = ReadLog()
        program = build(files.recording(log))
        self._store(entry_path, spec_key, program, log, codec)
        return program

    def key(self, path: Path, text: str, files: FilePolicy, context: str) -> str:
        """The spec's key: what the build depends on but the files it reads (the entry's file is named by it)."""
        parts = (f"format {FORMAT}", code_stamp(), context, repr(files.limits), str(path),
                 os.path.realpath(path), bytes_digest(text.encode("utf-8")))
        return bytes_digest("\n".join(parts).encode("utf-8"))

    # -- reading -------------------------------------------------------------
    def _read(self, entry_path: Path, spec_key: str, files: FilePolicy, codec: Codec, text: str) -> Program | None:
        data = _read_entry(entry_path, self.max_bytes)
        if data is None:
            return None  # no entry (or none we may read): build
        try:
            entry = unpack(data)
            reals = _all_or_none([_real_now(path, files) for path in entry.named])
            digests = None if reals is None else _all_or_none([_digest_now(dep, files) for dep in entry.files])
            if reals is None or digests is None or \
                    entry.key != entry_key(spec_key, entry.files, digests, entry.named, reals):
                return None  # a file changed, re-pointed, refused or gone: the build says what a fresh load says
            program = verify_program(codec.decode(entry.tree, entry.arrays, text))
        except (BadEntry, RecursionError):
            return None  # cut short, malformed, or written by another version: build it again
        _touch(entry_path)
        return program

    # -- writing -------------------------------------------------------------
    def _store(self, entry_path: Path, spec_key: str, program: Program, log: ReadLog, codec: Codec) -> None:
        if not log.complete():
            return  # a file was not read whole: its digest would not stand for it
        try:
            tree, arrays = codec.encode(program)
        except Uncacheable:
            return
        files = tuple(Dependency(f.path, f.limit) for f in log.files)
        named = tuple(path for path, _ in log.references)
        key = entry_key(spec_key, files, [f.digest or "" for f in log.files], named,
                        [real for _, real in log.references])
        folder = entry_path.parent
        if not make(folder):
            return
        try:
            atomic_write(entry_path, pack(Entry(key, files, tree, arrays, named)), own_file=True)  # never into a FIFO
            os.chmod(entry_path, 0o600)  # the user's alone, whatever the umask (an entry others can write is not read)
        except (OSError, BprogError):
            return  # a cache that cannot be written is no cache, not an error
        prune(folder, self.max_bytes, self.max_age)


def _read_entry(path: Path, max_bytes: int) -> bytes | None:
    """The bytes of an entry's file if it is a regular file of the user's that nobody else may write (never
    waiting on a FIFO put in its place)."""
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError:
        return None
    try:
        if not own_entry(os.fstat(fd)):
            return None
        with os.fdopen(fd, "rb") as handle:
            fd = -1  # closed by the handle
            return handle.read(max_bytes + 1)
    except OSError:
        return None
    finally:
        if fd >= 0:
            os.close(fd)


def _all_or_none(found: list[str | None]) -> list[str] | None:
    """``found`` when none of it is None, else None (a file gone or refused)."""
    return None if None in found else [f for f in found if f is not None]


def _real_now(path: str, files: FilePolicy) -> str | None:
    """Where a path a spec named leads now, if the policy still allows it to the spec (as a fresh load checks
    it), else None."""
    real = os.path.realpath(path)
    return real if files.permits(Path(real)) else None


def _digest_now(dep: Dependency, files: FilePolicy) -> str | None:
    """The digest of a file the build read, read now if the policy still allows it to the spec (where its
    links lead now, within its limit); None if it does not, or it is gone."""
    if _real_now(dep.path, files) is None:
        return None
    try:
        data = files.read_bytes(dep.path, dep.limit)
    except (BprogError, OSError, AttributeError):
        return None  # refused or gone: the build says why, located in the spec
    return bytes_digest(data)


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
