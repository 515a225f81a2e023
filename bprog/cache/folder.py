"""The cache's folder: used only if nobody but the user can write it; pruned of bprog's own files only.

Whoever can write the cache folder decides what every cached load answers
(an entry is data bprog trusts once its key matches). So the folder is
created 0700, and an existing one is used only if it is a folder owned by the
user, not writable by the group or others, and every folder above it is owned
by the user or root and not writable by others, unless sticky (as ``/tmp``
is: there nobody may rename another's folder). Otherwise bprog runs without
the cache and says so once per process, on stderr. On a system without
owners and modes (Windows), the folder is used as it is.

Pruning removes only files bprog wrote: an entry is a regular file of the
user, named ``KEY.bpc`` (64 hex digits) and starting with the entries'
header; a temporary file is the atomic writer's ``.KEY.bpc.*.tmp`` of such
an entry, left an hour by a write that died. Every other file stays.
"""

from __future__ import annotations

import functools
import os
import re
import stat
import sys
import time
from pathlib import Path

from ..errors import one_line
from .entry import MAGIC_PREFIX

SUFFIX = ".bpc"
ENTRY_NAME = re.compile(r"[0-9a-f]{64}\.bpc")
TEMPORARY_NAME = re.compile(r"\.[0-9a-f]{64}\.bpc\..+\.tmp", re.DOTALL)
TEMPORARY_AGE = 3600.0  # a temporary file older than this was left by a write that died
SILENCE = "BPROG_CACHE=0"
OTHERS_WRITE = stat.S_IWGRP | stat.S_IWOTH


def trusted(folder: Path) -> Path | None:
    """The real path of ``folder`` if the cache may use it (it need not exist yet), else None, said once."""
    real = Path(os.path.realpath(folder))
    why = distrust(real)
    if why is None:
        return real
    _say_once(str(folder), why)
    return None


def distrust(real: Path) -> str | None:
    """Why the folder at the real path ``real`` (and those above it) could be written by someone else, or None."""
    if not hasattr(os, "getuid"):
        return None  # no owners and modes to check
    uid = os.getuid()
    for at in (real, *real.parents):
        try:
            info = os.lstat(at)
        except FileNotFoundError:
            continue  # made by bprog, 0700, when an entry is first written
        except OSError as exc:
            return f"{at} cannot be examined ({exc.strerror or exc})"
        why = _distrust_one(at, info, uid, own=at == real)
        if why is not None:
            return why
    return None


def _distrust_one(at: Path, info: os.stat_result, uid: int, own: bool) -> str | None:
    mode = stat.S_IMODE(info.st_mode)
    what = "it" if own else f"{at}, a folder above it,"
    if not stat.S_ISDIR(info.st_mode):
        return f"{what} is not a folder"
    if info.st_uid != uid and (own or info.st_uid != 0):
        return f"{what} belongs to user {info.st_uid}, not to you (user {uid})"
    if mode & OTHERS_WRITE and (own or not mode & stat.S_ISVTX):
        return f"{what} can be written by other users (mode {mode:04o})"
    return None


def make(real: Path) -> bool:
    """Create the folder at ``real`` and any missing folder above it, each 0700; whether it is trusted then."""
    missing = [at for at in (real, *real.parents) if not at.exists()]
    for at in reversed(missing):
        try:
            os.mkdir(at, 0o700)
            os.chmod(at, 0o700)  # whatever the umask
        except FileExistsError:
            continue  # made meanwhile by another bprog: checked below like any other
        except OSError:
            return False
    return distrust(real) is None


@functools.cache  # once per process for a folder and a reason: a REPL loading many specs says it once
def _say_once(folder: str, why: str) -> None:
    sys.stderr.write(one_line(f"bprog: not using the program cache {folder}: {why}; give one of your own "
                              f"(BPROG_CACHE_DIR), or set {SILENCE} to turn it off and silence this", 1000) + "\n")
    sys.stderr.flush()


def own_entry(info: os.stat_result) -> bool:
    """Whether a file's status is that of an entry only the user could have written."""
    mine = not hasattr(os, "getuid") or info.st_uid == os.getuid()
    return stat.S_ISREG(info.st_mode) and mine and not info.st_mode & OTHERS_WRITE


def prune(folder: Path, max_bytes: int, max_age: float, now: float | None = None) -> list[Path]:
    """Remove bprog's entries unused for ``max_age`` seconds, then the least recently used until they hold at
    most ``max_bytes``; also bprog's temporary files left by a write that died. The paths removed."""
    now = time.time() if now is None else now
    entries, removed = [], []
    for item in os.scandir(folder):
        try:
            info = item.stat(follow_symlinks=False)
        except OSError:
            continue
        age = now - info.st_mtime
        if TEMPORARY_NAME.fullmatch(item.name) and age > TEMPORARY_AGE and _written_by_bprog(item.path, info, True):
            removed.append(Path(item.path))
        elif ENTRY_NAME.fullmatch(item.name) and _written_by_bprog(item.path, info, False):
            if age > max_age:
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


def _written_by_bprog(path: str, info: os.stat_result, temporary: bool) -> bool:
    """Whether the file is the user's regular file and starts with an entry's header (a temporary file's
    write may have died within the header, or before its first byte)."""
    if not own_entry(info):
        return False
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError:
        return False
    try:
        head = os.read(fd, len(MAGIC_PREFIX))
    except OSError:
        return False
    finally:
        os.close(fd)
    return head == MAGIC_PREFIX or (temporary and head == MAGIC_PREFIX[:len(head)])
