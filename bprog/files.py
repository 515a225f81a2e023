"""The one policy for the files bprog reads and writes.

A spec names other files: a ``learn`` term's ``data:``, a ``question`` form's
``spec:``, the maps of a ``compose:`` document, a prediction's ``data:``. Each
such reference is resolved against the folder of the referring spec and must
land, after following every symbolic link, inside the folder of the spec the
user loaded (its *root*) or inside a folder the user allowed
(``--allow-path DIR``, ``bprog.load(path, allow_paths=[DIR])``). ``..``,
absolute paths and links leading elsewhere are refused with a located error,
so a spec from someone else cannot read the user's files into a log.

Every file, named by the user or by a spec, is opened the same way: only a
regular file (never a FIFO, a device, a folder or a file under ``/proc`` or
``/sys``), never read past its size limit, a ``.gz`` inflated as a stream
that stops at its limit. Text must be UTF-8 (a byte-order mark is dropped);
an undecodable byte is reported with its line and column.

Results are written by :mod:`bprog.outputs` (:func:`atomic_write`, re-exported
here): a regular file atomically, a device or a FIFO in place, never replaced.
"""

from __future__ import annotations

import errno
import os
import stat
import zlib
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import BinaryIO, Iterable, cast

from .errors import FileError
from .limits import DEFAULT_LIMITS, Limits, over
from .outputs import atomic_write, atomic_writer  # noqa: F401 - the writers' historical home

try:  # CPython's own SHA-256: importing it costs nothing, where hashlib starts OpenSSL (a few ms at every start)
    from _sha2 import sha256 as _builtin_sha256  # CPython 3.12 and later
except ImportError:
    try:
        from _sha256 import sha256 as _builtin_sha256  # CPython 3.11
    except ImportError:
        _builtin_sha256 = None

# Up to this many bytes the builtin hashes faster than hashlib starts; above, OpenSSL's (several times faster
# per byte) wins. The digests are the same either way.
SMALL_DIGEST = 256 * 1024

PSEUDO_FILESYSTEMS = ("/proc", "/sys")  # their files claim to be regular but are the kernel's state
BOM = b"\xef\xbb\xbf"
SPEC_RULE = ("the spec's folder", "a spec may name files in its folder and below, and in folders allowed with "
             "--allow-path DIR (bprog.load(..., allow_paths=[DIR]))")
REPL_RULE = ("the working folder", "the REPL loads files in it, in the folders of the specs given to it, and in "
             "folders allowed with --allow-path DIR")


@dataclass(frozen=True)
class FilePolicy:
    """Where a spec's file references may lead, and the limits files are read with.

    ``root`` is the folder of the spec the user loaded (None before one is
    loaded: a path the user names is not confined); ``allow`` the folders the
    user allowed besides. Both are kept as real paths (links followed).
    :meth:`make` builds one from what a user gives.

    :param root: the folder a loaded spec's references are confined to (its own), or None.
    :param allow: further folders every spec may name files in.
    :param limits: what may be read (sizes, nodes, digits: :class:`Limits`).
    :param reads: where each file opened is noted (:meth:`recording`), if anywhere.
    """

    root: Path | None = None
    allow: tuple[Path, ...] = ()
    limits: Limits = field(default=DEFAULT_LIMITS)
    reads: "ReadLog | None" = field(default=None, compare=False)  # where the files opened are noted, if anywhere

    def recording(self, log: "ReadLog") -> "FilePolicy":
        """The same policy, noting in ``log`` every file it opens and every reference it allows (what a build
        read, and by which names, for the program cache).

        :param log: where the files opened and the references allowed are noted.
        :returns: the policy.
        """
        return replace(self, reads=log)

    @classmethod
    def make(cls, allow_paths: Iterable[str | os.PathLike[str]] = (), limits: Limits | None = None) -> "FilePolicy":
        """A policy for what the user names, allowing ``allow_paths`` (folders) to every spec it loads.

        :param allow_paths: folders every spec may name files in, besides its own.
        :param limits: what may be read (default :data:`DEFAULT_LIMITS`).
        :returns: the policy, not yet rooted.
        """
        allowed = tuple(Path(os.path.realpath(p)) for p in allow_paths)
        return cls(None, allowed, limits or DEFAULT_LIMITS)

    def rooted(self, folder: str | os.PathLike[str]) -> "FilePolicy":
        """The policy for the references of a spec in ``folder``: the first spec loaded sets the root.

        :param folder: the spec's folder.
        :returns: this policy if it has a root already, else one rooted at ``folder``.
        """
        if self.root is not None:
            return self
        return replace(self, root=Path(os.path.realpath(folder)))

    # -- references a spec makes ---------------------------------------------
    def reference(self, text: str, base: str | os.PathLike[str], source: str | None, line: int | None,
                  what: str = "file", rule: tuple[str, str] = SPEC_RULE) -> Path:
        """The file a spec in ``base`` names as ``text``, if the policy lets the spec read it.

        :param text: the file's name, as the spec writes it.
        :param base: the spec's folder (a relative name is taken from there).
        :param source: the spec, for the error.
        :param line: the line of the reference, for the error.
        :param what: what the file is, for the error.
        :param rule: the place the refusal names and the sentence that says which files may be named.
        :returns: the path (not resolved: links are followed when it is opened).
        :raises FileError: if the name is empty, or leads outside the root and the allowed folders.
        """
        if not text.strip() or "\x00" in text:
            raise FileError(f"{what}: {text!r} is not a file name", source, line)
        path = Path(base) / text  # an absolute text replaces the base
        real = Path(os.path.realpath(path))
        if self.root is not None and not self.permits(real):
            linked = real != Path(os.path.abspath(path))  # a symbolic link on the way: say where it leads
            raise FileError(f"{what}: {text} is outside {rule[0]}" + (f" (it leads to {real})" if linked else "")
                            + f"; {rule[1]}", source, line)
        if self.reads is not None:  # the name and where it leads now: a cached load resolves the name again
            self.reads.named(os.path.join(os.getcwd(), path), str(real))
        return path

    def permits(self, real: Path) -> bool:
        """Whether a real path is inside the root or an allowed folder.

        :param real: the path, links resolved.
        :returns: whether the policy lets a spec read it.
        """
        return any(real == folder or real.is_relative_to(folder) for folder in (self.root, *self.allow)
                   if folder is not None)

    # -- reading -------------------------------------------------------------
    def open(self, path: str | os.PathLike[str], limit: str, what: str = "file",
             source: str | None = None, line: int | None = None) -> BinaryIO:
        """``path`` opened for reading in binary if it is a regular file within the size limit ``limit``.

        Errors name ``source:line`` if given (the spec that refers to the file), else the file itself.

        :param path: the file.
        :param limit: the name of the size limit that applies (a field of :class:`Limits`: ``"spec_bytes"``).
        :param what: what the file is, for messages (``"spec"``, ``"data"``).
        :param source: the spec that names the file, if any: errors are located there.
        :param line: the line in ``source``.
        :returns: a binary file that refuses to read past the limit.
        :raises FileError: if it is not a regular file, cannot be opened, or is in a pseudo-file system.
        :raises LimitError: if it is larger than the limit.
        """
        name = str(path)

        def refuse(message: str) -> FileError:
            if source is not None:  # located at the spec that names the file
                return FileError(f"{what} {name}: {message}", source, line)
            return FileError(message, name)

        real = os.path.realpath(path)
        for top in PSEUDO_FILESYSTEMS:
            if real == top or real.startswith(top + "/"):
                shown_real = "" if real == str(path) else f"{real}, "
                raise refuse(f"not a regular file on disk (it is {shown_real}under {top}: the kernel's state); "
                             "only regular files are read")
        try:
            fd = os.open(real, os.O_RDONLY | os.O_NONBLOCK | os.O_NOCTTY | getattr(os, "O_CLOEXEC", 0))
        except OSError as exc:
            raise refuse(_reason(exc)) from None
        size_limit = getattr(self.limits, limit)
        try:
            info = os.fstat(fd)
            if not stat.S_ISREG(info.st_mode):
                raise refuse(f"not a regular file (a {_kind(info.st_mode)}); only regular files are read")
            if info.st_size > size_limit:
                raise refuse(over("its size in bytes", info.st_size, limit, size_limit))
            os.set_blocking(fd, True)
        except BaseException:
            os.close(fd)
            raise
        noted = None if self.reads is None else self.reads.opened(os.path.join(os.getcwd(), name), limit, info.st_size)
        # it reads as a binary file does (read, readline, close, a context), refusing to read past the limit
        return cast(BinaryIO, _Bounded(os.fdopen(fd, "rb"), size_limit, refuse, limit, noted))

    def read_bytes(self, path: str | os.PathLike[str], limit: str, what: str = "file",
                   source: str | None = None, line: int | None = None) -> bytes:
        """The whole file, read through :meth:`open`.

        :param path: the file.
        :param limit: the name of the size limit that applies (a field of :class:`Limits`: ``"spec_bytes"``).
        :param what: what the file is, for messages (``"spec"``, ``"data"``).
        :param source: the spec that names the file, if any: errors are located there.
        :param line: the line in ``source``.
        :returns: its bytes.
        :raises FileError: if it is not a regular file, cannot be opened, or is in a pseudo-file system.
        :raises LimitError: if it is larger than the limit.
        """
        with self.open(path, limit, what, source, line) as handle:
            return handle.read()

    def read_text(self, path: str | os.PathLike[str], limit: str, what: str = "file",
                  source: str | None = None, line: int | None = None) -> str:
        """The file as text (UTF-8, a byte-order mark dropped); an undecodable byte is located.

        :returns: the text.
        :raises DataError: if a byte is not UTF-8 (its line and column named).
        :raises FileError: as :meth:`read_bytes` does; and :class:`LimitError`.
        :param path: the file.
        :param limit: the size limit's name, as for :meth:`read_bytes`.
        :param what: what it is.
        :param source: the spec naming it.
        :param line: the line there.
        """
        return decode_utf8(self.read_bytes(path, limit, what, source, line), str(path))

    def read_inflated(self, path: str | os.PathLike[str], limit: str, what: str = "file",
                      source: str | None = None, line: int | None = None) -> bytes:
        """A gzip-compressed file, inflated as a stream that stops at the limit ``limit``.

        :param path: the file.
        :param limit: the name of the size limit that applies (a field of :class:`Limits`: ``"spec_bytes"``).
        :param what: what the file is, for messages (``"spec"``, ``"data"``).
        :param source: the spec that names the file, if any: errors are located there.
        :param line: the line in ``source``.
        :returns: the inflated bytes.
        :raises FileError: if it is not a regular file, cannot be opened, or is in a pseudo-file system.
        :raises LimitError: if it is larger than the limit.
        """
        import gzip  # only for compressed files

        size_limit = getattr(self.limits, limit)
        with self.open(path, limit, what, source, line) as handle:
            try:
                with gzip.GzipFile(fileobj=handle, mode="rb") as inflating:
                    data = inflating.read(size_limit + 1)
            except (OSError, EOFError, zlib.error) as exc:
                raise FileError(f"cannot decompress: {exc}", str(path)) from None
        if len(data) > size_limit:
            raise FileError(over("bytes after inflating", None, limit, size_limit), str(path))
        return data


class _Bounded:
    """A binary file that refuses to read past its size limit (a file may grow after it is checked)."""

    def __init__(self, handle: BinaryIO, limit: int, refuse, name: str, noted: "FileRead | None" = None) -> None:
        self._handle, self._left, self._refuse, self._name, self.limit = handle, limit, refuse, name, limit
        self._noted = noted

    def read(self, size: int = -1) -> bytes:
        want = self._left + 1 if size is None or size < 0 else min(size, self._left + 1)
        return self._take(self._handle.read(want))

    def readline(self, size: int = -1) -> bytes:
        want = self._left + 1 if size is None or size < 0 else min(size, self._left + 1)
        return self._take(self._handle.readline(want))

    def _take(self, data: bytes) -> bytes:
        if self._noted is not None:
            self._noted.add(data)
        self._left -= len(data)
        if self._left < 0:
            raise self._refuse(over("bytes read (the file grew while it was read)", None, self._name, self.limit))
        return data

    def readable(self) -> bool:
        return True

    def close(self) -> None:
        if self._noted is not None and not self._handle.closed:
            self._noted.finish(self._handle.read(1) == b"")  # complete only if nothing was left unread
        self._handle.close()

    @property
    def closed(self) -> bool:
        return self._handle.closed

    def __enter__(self) -> "_Bounded":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class FileRead:
    """One file a build opened: the path it was opened by (absolute), the limit it was read under, and the digest
    of what was read."""

    def __init__(self, path: str, limit: str, size: int) -> None:
        self.path, self.limit, self.size = path, limit, size
        self._hash = sha256()
        self.read = 0
        self.complete = False
        self.digest: str | None = None

    def add(self, data: bytes) -> None:
        self._hash.update(data)
        self.read += len(data)

    def finish(self, at_end: bool) -> None:
        self.complete = at_end and self.read == self.size
        self.digest = self._hash.hexdigest()


class ReadLog:
    """The files opened through a recording :class:`FilePolicy`, in order (see :meth:`FilePolicy.recording`),
    and the references it allowed: (the path a spec named, made absolute with its links kept; its real path)."""

    def __init__(self) -> None:
        self.files: list[FileRead] = []
        self.references: list[tuple[str, str]] = []

    def named(self, path: str, real: str) -> None:
        self.references.append((path, real))

    def opened(self, path: str, limit: str, size: int) -> FileRead:
        read = FileRead(path, limit, size)
        self.files.append(read)
        return read

    def complete(self) -> bool:
        """Whether every file opened was read whole and closed (only then do the digests stand for the files)."""
        return all(f.complete and f.digest is not None for f in self.files)


def _kind(mode: int) -> str:
    for test, name in ((stat.S_ISDIR, "folder"), (stat.S_ISFIFO, "FIFO"), (stat.S_ISCHR, "character device"),
                       (stat.S_ISBLK, "block device"), (stat.S_ISSOCK, "socket")):
        if test(mode):
            return name
    return "special file"


def _reason(exc: OSError) -> str:
    if exc.errno == errno.ENOENT:
        return "no such file"
    if exc.errno == errno.ELOOP:
        return "a loop of symbolic links"
    if exc.errno in (errno.EACCES, errno.EPERM):
        return "permission denied"
    return f"cannot open it: {exc.strerror or exc}"


def decode_utf8(data: bytes, source: str, first_line: int = 1) -> str:
    """``data`` as UTF-8 text without its byte-order mark; a bad byte is a FileError naming line and column."""
    if data.startswith(BOM) and first_line == 1:
        data = data[len(BOM):]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        start = data.rfind(b"\n", 0, exc.start) + 1
        line = first_line + data.count(b"\n", 0, exc.start)
        column = len(data[start:exc.start].decode("utf-8", "replace")) + 1
        raise FileError(f"byte 0x{data[exc.start]:02x} is not UTF-8 text (save the file as UTF-8)",
                        source, line, column) from None


def sha256(data: bytes | memoryview = b"", streamed: bool = True):
    """A SHA-256 hash object of ``data``: hashlib's, or for a small input not to be ``streamed`` further
    (``update``), the interpreter's own (which a one-shot command can use without starting OpenSSL)."""
    if not streamed and len(data) <= SMALL_DIGEST and _builtin_sha256 is not None:
        return _builtin_sha256(data)
    import hashlib

    return hashlib.sha256(data)


def bytes_digest(data: bytes | memoryview) -> str:
    """The SHA-256 digest of ``data``, in hex (how the program cache names the files a spec read)."""
    return sha256(data, streamed=False).hexdigest()


def text_digest(text: str) -> str:
    """A digest of a spec's text (as read: decoded, without a byte-order mark)."""
    return bytes_digest(text.encode("utf-8"))
