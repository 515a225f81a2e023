"""Write a file all at once or not at all: a temporary file in the same folder, flushed, fsynced, renamed."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TextIO


@contextmanager
def atomic_writer(path: str | Path, newline: str | None = "") -> Iterator[TextIO]:
    """``with atomic_writer(path) as out: out.write(...)``: ``path`` appears complete, or is left as it was.

    The text goes to a temporary file beside ``path`` (so the rename stays on one
    file system); on leaving the block it is flushed, fsynced and renamed over
    ``path``. If the block raises, the temporary file is removed.
    """
    target = Path(path)
    handle = tempfile.NamedTemporaryFile("w", dir=target.parent, prefix=f".{target.name}.", suffix=".tmp",
                                         delete=False, newline=newline, encoding="utf-8")
    try:
        os.chmod(handle.name, 0o666 & ~_umask())  # as open() would create it, not the temporary file's 0600
        with handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(handle.name, target)
    except BaseException:
        Path(handle.name).unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def write_text_atomically(path: str | Path, text: str) -> None:
    with atomic_writer(path, newline=None) as out:
        out.write(text)
