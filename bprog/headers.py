"""What a message may say about a data file's header: never a part of a file that is not a CSV file.

A file named as data may be anything (a token, a passphrase, a key). Its
first line is quoted only when the file parsed as a CSV file whose header fits
the data rules: a data row with as many cells follows it. Even then only the
cells that are names as a variable is named are shown; any other cell shows
as its length.
"""

from __future__ import annotations

import csv
import re
from collections.abc import Callable, Sequence

from .errors import BprogError, shown
from .syntax import NAME

COLUMN_NAME = re.compile(rf"^{NAME}(\[\d+\])*$")  # as a variable (or a family's member) is named
COLUMN_NAME_CHARS = 40


def is_column_name(text: object) -> bool:
    """Whether a header cell is a name as variables are named (and so may be quoted)."""
    return isinstance(text, str) and len(text) <= COLUMN_NAME_CHARS and COLUMN_NAME.match(text) is not None


def column_shown(text: str) -> str:
    """A header cell as a message quotes it: its repr if it is a name, else its length."""
    return shown(text) if is_column_name(text) else f"<{len(text)} characters>"


def columns_text(names: Sequence[str], most: int = 12, fits: bool = True) -> str:
    """Column names as a message lists them: the first few, and only names that are names.

    ``fits``: whether the names are a header that fits the data rules (see :func:`header_fits`); a first line
    that does not (a token file, a passphrase) is not shown at all.
    """
    if not fits:
        return (f"not shown (the first line has {len(names)} cell{'s' if len(names) != 1 else ''} and no data row "
                "of as many follows it: the file may not be a CSV file)")
    shown_names = ", ".join(n if is_column_name(n) else f"<{len(n)} characters>" for n in names[:most])
    return (shown_names + (f" and {len(names) - most} more" if len(names) > most else "")) or "(none)"


def header_fits(header: Sequence[str], next_line: Callable[[], str | None]) -> bool:
    """Whether the next line that is not blank (``next_line()``; None at the end) is a row of as many cells as
    ``header``: only then is the file taken for a CSV file, whose header a message may quote."""
    try:
        while (text := next_line()) is not None:
            if text.strip():
                return len(next(csv.reader([text]))) == len(header)
    except (BprogError, csv.Error):  # a line over its limit, a byte that is not UTF-8: no CSV file
        return False
    return False
