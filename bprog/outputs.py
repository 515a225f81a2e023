"""The one writer of bprog's results: it decides by what the target *is*.

* A regular file, or a name that does not exist yet, is written atomically: a
  temporary file in the same folder, written, synced and renamed over the
  target (which keeps its permissions), so a failure at any point leaves the
  old file as it was and no temporary behind. A symbolic link to a regular
  file is followed: the file it leads to is replaced, never the link.
* A character device or a FIFO, or a link to one (``/dev/null``,
  ``/dev/stdout``, ``/proc/self/fd/N``), is opened and written in place: it is
  never replaced by a regular file. So is a regular file reached through a
  process's open-file link (``/dev/stdout`` when the shell redirected it to a
  file): replacing it would cut it from the shell's handle.
* Anything else is refused before any work, in one located line: an empty
  name, a folder, a missing folder, a path under a regular file, any other
  file under ``/proc`` or ``/sys`` (the kernel's state), a block device, a
  socket. A folder that cannot be written, or a full disk, is one located line
  when the write fails, and leaves no temporary file.
* A file of bprog's own (``own_file``: a cache entry) is always replaced by
  rename, whatever is in its place but a folder: a FIFO or a link put there
  is neither written into nor followed.

:func:`output_target` is the decision alone (the commands call it before they
load anything); :func:`open_output` opens the target, :func:`atomic_write`
writes bytes or text at once, :func:`atomic_writer` streams them. Writes go
straight to the file descriptor (nothing is buffered), so a stream that is
flushed as written (a robot's log) loses at most the row being written.
"""

from __future__ import annotations

import errno
import os
import re
import stat
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

from .errors import FileError

KERNEL_FILESYSTEMS = ("/proc", "/sys")  # their files are the kernel's state, never a result
# A process's table of open files: its entries are links to what the process has open.
OPEN_FILE_TABLE = re.compile(r"^/proc/(\d+)(/task/\d+)?/fd$")
DEVICES = "/dev"  # a new regular file right in it is a mistyped device name
MAX_LINKS = 40  # as the kernel's limit on links followed in one path
UNCHANGED = " (the old file, if any, is unchanged)"

__all__ = ["Output", "Target", "atomic_write", "atomic_writer", "open_output", "open_stream", "output_target"]


@dataclass(frozen=True)
class Target:
    """Where a result goes: ``path`` to open (``direct``) or to rename a temporary file over; ``named`` as given.

    ``own_fd``: the target is one of this process's open files (``/dev/stdout``): written through a copy of
    that descriptor, so that it shares its position (what the process printed before stays before).
    """

    named: str
    path: Path
    direct: bool
    own_fd: int | None = None


def output_target(path: str | os.PathLike[str], own_file: bool = False) -> Target:
    """What writing ``path`` means (see the module's rules); a FileError for a target that may not be written.

    ``own_file``: ``path`` is a file of bprog's own (a cache entry), never a user's device: whatever is in its
    place but a folder (a FIFO, a link, even to a file elsewhere) is replaced by the new file, never written into.
    """
    named = os.fspath(path)
    if not isinstance(named, str) or not named.strip() or "\x00" in named:
        raise FileError(f"{named!r} is not a file name; give the name of a file to write")
    if own_file:
        return _own_target(named)
    try:
        info = os.stat(named)  # links followed by the kernel, which also resolves /proc's open-file links
    except FileNotFoundError:
        info = None  # a new file (or a link to one)
    except OSError as exc:
        raise FileError(_unreachable(exc, named), named) from None
    if info is not None and stat.S_ISDIR(info.st_mode):
        raise FileError("is a folder; give the name of a file to write", named)
    if info is not None and (stat.S_ISCHR(info.st_mode) or stat.S_ISFIFO(info.st_mode)):
        return Target(named, Path(named), True, _resolved(named)[1])
    if info is not None and not stat.S_ISREG(info.st_mode):
        raise FileError(f"cannot write: it is a {_kind(info.st_mode)}; give the name of a regular file, "
                        "a character device or a FIFO", named)
    real, open_file = _resolved(named)
    if open_file is not None and info is not None:
        return Target(named, Path(named), True, open_file)
    if str(real.parent) == DEVICES:  # /dev/nul, /dev/sda on a machine without one: never a file among devices
        raise FileError(f"cannot write: {DEVICES} holds devices, and it has no {real.name}", named)
    if _under_kernel(real):
        raise FileError(f"cannot write: it is under {_under_kernel(real)} (the kernel's state); "
                        "give the name of a file on disk", named)
    try:
        folder_info = os.stat(real.parent)
    except OSError as exc:
        raise FileError(_unreachable(exc, named), named) from None
    if not stat.S_ISDIR(folder_info.st_mode):
        raise FileError(f"cannot write: {_shown_folder(named)} is not a folder", named)
    return Target(named, real, False)


def _own_target(named: str) -> Target:
    path = Path(os.path.realpath(os.path.dirname(os.path.abspath(named)))) / os.path.basename(named)
    if path.is_dir() and not path.is_symlink():
        raise FileError("is a folder; give the name of a file to write", named)
    if not path.parent.is_dir():
        raise FileError(f"cannot write: the folder {_shown_folder(named)} does not exist", named)
    return Target(named, path, False)


def _resolved(named: str) -> tuple[Path, int | None]:
    """The path ``named`` leads to (every link followed), and whether a link on the way is a process's
    open-file link (``/proc/PID/fd/N``: what it leads to is not a path one may rename over): -1 for another
    process's, N for this process's own descriptor N."""
    path = os.path.abspath(named)
    for _ in range(MAX_LINKS):
        folder = os.path.realpath(os.path.dirname(path))
        path = os.path.join(folder, os.path.basename(path))
        if not os.path.islink(path):
            return Path(path), None
        if (table := OPEN_FILE_TABLE.match(folder)) is not None:
            own = table.group(1) == str(os.getpid()) and os.path.basename(path).isdigit()
            return Path(path), int(os.path.basename(path)) if own else -1
        path = os.path.join(folder, os.readlink(path))
    raise FileError("cannot write: a loop of symbolic links", named)


def _under_kernel(real: Path) -> str | None:
    text = str(real)
    return next((top for top in KERNEL_FILESYSTEMS if text == top or text.startswith(top + "/")), None)


def _shown_folder(named: str) -> str:
    return os.path.dirname(named.rstrip("/")) or "."


def _unreachable(exc: OSError, named: str) -> str:
    """Why a path cannot be reached (its folder missing, a file where a folder should be, ...)."""
    if exc.errno == errno.ENOENT:
        return f"cannot write: the folder {_shown_folder(named)} does not exist"
    if exc.errno == errno.ENOTDIR:
        return f"cannot write: {_first_non_folder(Path(_shown_folder(named)))} is not a folder"
    if exc.errno == errno.ELOOP:
        return "cannot write: a loop of symbolic links"
    return f"cannot write: {exc.strerror or exc}"


def _first_non_folder(folder: Path) -> Path:
    for parent in reversed((folder, *folder.parents)):
        if parent.exists() and not parent.is_dir():
            return parent
    return folder


def _kind(mode: int) -> str:
    return "block device" if stat.S_ISBLK(mode) else "socket" if stat.S_ISSOCK(mode) else "special file"


class Output:
    """An open output. ``write`` goes straight to the file (nothing is buffered); a failure is a FileError.

    An atomic output becomes the target at :meth:`commit`; :meth:`abandon` removes its temporary file.
    """

    def __init__(self, target: Target, fd: int, temp: Path | None) -> None:
        self.target, self._fd, self._temp = target, fd, temp
        self._failed = UNCHANGED if temp is not None else ""

    def write(self, data: str | bytes) -> int:
        view = memoryview(data.encode("utf-8") if isinstance(data, str) else data)
        try:
            while view:
                view = view[os.write(self._fd, view):]
        except OSError as exc:
            raise self._error(exc) from None
        return len(data)

    def flush(self) -> None:
        """Nothing to do: every write has reached the file already."""

    def fileno(self) -> int:
        return self._fd

    def commit(self) -> None:
        """Make the output the target: a temporary file is synced and renamed over it; a device is closed."""
        fd, self._fd = self._fd, -1
        try:
            try:
                if self._temp is not None:
                    os.fsync(fd)
            finally:
                os.close(fd)
            if self._temp is not None:
                os.replace(self._temp, self.target.path)
        except OSError as exc:
            self.abandon()
            raise self._error(exc) from None
        if self._temp is not None:
            _sync_folder(self.target.path.parent)

    def abandon(self) -> None:
        """Close without committing: a temporary file is removed (the old target is as it was)."""
        if self._fd >= 0:
            fd, self._fd = self._fd, -1
            os.close(fd)
        if self._temp is not None:
            _remove(self._temp)

    def close(self) -> None:
        """The end of a stream: as :meth:`commit` (a stream's rows are kept)."""
        if self._fd >= 0:
            self.commit()

    @property
    def closed(self) -> bool:
        return self._fd < 0

    def _error(self, exc: OSError) -> FileError:
        return FileError(f"cannot write: {exc.strerror or exc}{self._failed}", self.target.named)


def open_output(path: str | os.PathLike[str], in_place: bool = False, own_file: bool = False) -> Output:
    """``path`` opened for writing by the module's rules. ``in_place``: a regular file is truncated and
    written where it is (a stream flushed as written, that a crash must not lose), not atomically.
    ``own_file``: see :func:`output_target`."""
    target = output_target(path, own_file)
    flags = os.O_WRONLY | os.O_NOCTTY | getattr(os, "O_CLOEXEC", 0)
    if target.own_fd is not None and target.own_fd >= 0:
        return Output(target, _copy_of(target), None)
    if target.direct or in_place:
        try:
            fd = os.open(target.path, flags | (0 if target.direct else os.O_CREAT) | _truncating(target), 0o666)
        except OSError as exc:
            raise FileError(f"cannot write: {exc.strerror or exc}", target.named) from None
        return Output(target, fd, None)
    temp, fd = _create_temporary(target)
    try:
        mode = stat.S_IMODE(os.stat(target.path).st_mode)
    except OSError:
        mode = None  # a new file: as the temporary file was created (0666 less the umask)
    try:
        if mode is not None:
            os.fchmod(fd, mode)
    except OSError as exc:
        os.close(fd)
        _remove(temp)
        raise FileError(f"cannot write: {exc.strerror or exc}{UNCHANGED}", target.named) from None
    return Output(target, fd, temp)


def _copy_of(target: Target) -> int:
    """A copy of this process's own descriptor, after what Python holds for it is written (stdout's buffer)."""
    for stream in (sys.stdout, sys.stderr):
        try:
            if stream is not None and stream.fileno() == target.own_fd:
                stream.flush()
        except (OSError, ValueError, AttributeError):  # a stream without a descriptor (captured, closed)
            continue
    if target.own_fd is None:
        raise FileError("cannot write: not one of this process's files", target.named)
    try:
        return os.dup(target.own_fd)
    except OSError as exc:
        raise FileError(f"cannot write: {exc.strerror or exc}", target.named) from None


def open_stream(path: str | os.PathLike[str]) -> Output:
    """A log's output, flushed as written: a regular file is written in place, a device or a FIFO as always."""
    return open_output(path, in_place=True)


def _truncating(target: Target) -> int:
    """O_TRUNC for a regular file written in place; a device or a FIFO is never truncated."""
    if target.direct:
        try:
            return os.O_TRUNC if stat.S_ISREG(os.stat(target.path).st_mode) else 0
        except OSError:
            return 0
    return os.O_TRUNC


def atomic_write(path: str | os.PathLike[str], content: str | bytes, own_file: bool = False) -> None:
    """Write ``content`` to ``path`` by the module's rules: a file all at once or (on any failure) untouched;
    a device or a FIFO in place (unless ``path`` is bprog's ``own_file``: see :func:`bprog.outputs.output_target`).

    :param path: the file to write: a regular file or a new name in an existing folder (written through a
        temporary file, fsynced, renamed), or a device, a FIFO, or a link to one (written in place).
    :param content: the text (written as UTF-8) or bytes.
    :param own_file: ``path`` is a file of bprog's own (the program cache's entries): whatever stands there is
        replaced by the rename, links are not followed.
    :raises FileError: if ``path`` is empty, a folder, in a missing or read-only folder, under ``/proc`` or a
        new name in ``/dev``, or the write fails (the disk is full...): a regular file is then unchanged.
    """
    output = open_output(path, own_file=own_file)
    try:
        output.write(content)
    except BaseException:
        output.abandon()
        raise
    output.commit()


@contextmanager
def atomic_writer(path: str | os.PathLike[str]) -> Iterator[Output]:
    """``with atomic_writer(path) as out: out.write(...)``: ``path`` appears complete, or is left as it was.

    If the block raises, the temporary file is removed; a device or a FIFO has had what was written.
    """
    output = open_output(path)
    try:
        yield output
    except BaseException:
        output.abandon()
        raise
    output.commit()


def _create_temporary(target: Target) -> tuple[Path, int]:
    folder = target.path.parent
    for _ in range(100):
        temp = folder / f".{target.path.name}.{os.urandom(4).hex()}.tmp"  # as secrets.token_hex(4)
        try:
            return temp, os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0), 0o666)
        except FileExistsError:
            continue
        except OSError as exc:
            raise FileError(f"cannot write in {folder}: {exc.strerror or exc}", target.named) from None
    raise FileError(f"cannot create a temporary file in {folder}", target.named)


def _remove(path: Path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def _sync_folder(folder: Path) -> None:
    """Make the rename durable (best effort: some file systems cannot sync a folder)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)
