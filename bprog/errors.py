"""One exception hierarchy for every error bprog reports to its users.

Every error is located the same way: :class:`BprogError` takes the message and,
optionally, the file, line and column it is about, and its text is
``file:line:column: message`` on one line. The message is sanitised there, once
for all errors: line breaks and control characters become visible escapes and a
message longer than :data:`MESSAGE_CHARS` is cut with an ellipsis, so no error
can pour a file, a serial flood or a pasted megabyte onto the terminal.
Values quoted from a file go through :func:`shown`, which keeps them short.
"""

from __future__ import annotations

import re

__all__ = ["MESSAGE_CHARS", "SHOWN_CHARS", "SOURCE_CHARS", "BprogError", "DataError", "EvidenceError", "FileError",
           "ImpossibleEvidence", "LimitError", "QuestionError", "SpecError", "excerpt", "located", "one_line",
           "printable", "printable_lines", "redacted", "shown", "shown_name"]

MESSAGE_CHARS = 500  # an error message is cut here (with "...")
SHOWN_CHARS = 60  # a value quoted in a message is cut here
SOURCE_CHARS = 200  # the file named in front of a message is cut here


class BprogError(Exception):
    """Base class of every error bprog raises on bad input; ``str()`` is one located line,
    ``source:line:column: message``, with the parts that are known.

    :param message: what is wrong, one line (line breaks and control characters are escaped, a long message is cut).
    :param source: the file (or other source) it is about, if any.
    :param line: the line in ``source``, if known.
    :param column: the column in that line, if known.
    """

    def __init__(self, message: str = "", source: str | None = None, line: int | None = None,
                 column: int | None = None) -> None:
        self.message = one_line(message)
        self.source = source
        self.line = line
        self.column = column
        where = one_line(source, SOURCE_CHARS) if source is not None else None
        super().__init__(located(self.message, where, line, column))


class SpecError(BprogError):
    """A spec is wrong: carries the file and line where it is wrong.

    :param message: what is wrong, one line (line breaks and control characters are escaped, a long message is cut).
    :param source: the spec file (``<spec>`` for spec text without a file).
    :param line: the line in ``source``, if known.
    :param column: the column in that line, if known.
    """

    def __init__(self, message: str, source: str = "<spec>", line: int | None = None,
                 column: int | None = None) -> None:
        super().__init__(message, source, line, column)


class QuestionError(BprogError):
    """A question is malformed or names something the program does not have."""


class EvidenceError(BprogError):
    """An evidence value is not in its variable's domain, or evidence is missing."""


class ImpossibleEvidence(BprogError):
    """The evidence has probability zero under the program.

    :param evidence: the Known values, by variable name (kept as ``evidence``).
    :param row: for a batch, the first impossible row (kept as ``row``); None for one question.
    """

    def __init__(self, evidence: dict[str, object], row: int | None = None) -> None:
        self.evidence = dict(evidence)
        self.row = row
        shown_evidence = " ".join(f"{k}={v}" for k, v in evidence.items()) or "(none)"
        where = f" (row {row})" if row is not None else ""
        super().__init__(f"impossible evidence{where}: P({shown_evidence}) = 0 under this program")


class DataError(BprogError):
    """Data given for learning is unusable: names the file, row and column."""


class FileError(SpecError, DataError):
    """A file may not be read or written: outside the allowed folders, not a regular file, too big, unwritable.

    It is both a SpecError and a DataError: whoever handles a bad spec or bad data handles it.

    :param message: what is wrong, one line (line breaks and control characters are escaped, a long message is cut).
    :param source: the file refused, or the spec that names it.
    :param line: the line in ``source``, if known.
    :param column: the column in that line, if known.
    """

    def __init__(self, message: str, source: str | None = None, line: int | None = None,
                 column: int | None = None) -> None:
        BprogError.__init__(self, message, source, line, column)


class LimitError(SpecError, DataError):
    """An input is larger than a limit of :mod:`bprog.limits` (checked before the work it would cause).

    :param message: what is wrong, one line (line breaks and control characters are escaped, a long message is cut).
    :param source: the file whose input is too large.
    :param line: the line in ``source``, if known.
    :param column: the column in that line, if known.
    """

    def __init__(self, message: str, source: str | None = None, line: int | None = None,
                 column: int | None = None) -> None:
        BprogError.__init__(self, message, source, line, column)


def located(message: str, source: str | None, line: int | None = None, column: int | None = None) -> str:
    """``source:line:column: message`` with the parts that are known."""
    if source is None:
        return message
    where = source + (f":{line}" if line is not None else "") + (f":{column}" if line is not None and column else "")
    return f"{where}: {message}"


def one_line(text: str, limit: int = MESSAGE_CHARS) -> str:
    """``text`` on one line, control characters escaped, cut at ``limit`` characters with an ellipsis."""
    if len(text) > 4 * limit:
        text = text[: 4 * limit]  # escaping can only lengthen it: never work on more than is shown
    if not text.isprintable():
        text = printable(text.translate(_BREAKS_AS_SPACES))
    return text if len(text) <= limit else text[: limit - 3] + "..."


_BREAKS_AS_SPACES = str.maketrans("\n\r\t", "   ")
_NAMED_ESCAPES = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def printable(text: str) -> str:
    """``text`` with every character that is not printable shown as an escape (``\\x1b``, ``\\n``, ``\\u200b``).

    The one escaper of text that reaches a terminal or a document: labels and names in tables, errors,
    drawings. A label's ESC cannot recolour the terminal, its CR or newline cannot forge a row.
    """
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else _escape(c) for c in text)


def printable_lines(text: str) -> str:
    """``text`` as :func:`printable`, but its line ends kept (a block of lines shown as lines: a tooltip, a plan)."""
    return "\n".join(printable(line) for line in text.split("\n"))


def _escape(char: str) -> str:
    if char in _NAMED_ESCAPES:
        return _NAMED_ESCAPES[char]
    code = ord(char)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"


def excerpt(text: str, limit: int = SHOWN_CHARS) -> str:
    """``text`` cut at ``limit`` characters with an ellipsis: a short excerpt of something read from a file."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


def shown(value: object, limit: int = SHOWN_CHARS) -> str:
    """A value as quoted in a message (its ``repr``), at most about ``limit`` characters."""
    cut = isinstance(value, (str, bytes)) and len(value) > limit
    text = repr(value[:limit] if cut and isinstance(value, (str, bytes)) else value)
    if cut or len(text) > limit:
        return text[: limit - 3] + "..."
    return text


_WORD = re.compile(r"[^\s\"'`<>()\[\]{},;:=]{3,}")


def redacted(text: str, content: bytes) -> str:
    """``text`` (a library's complaint about a file it could not parse) without the words it quotes from the
    file's ``content``: each word of three characters or more found in the file is shown as ``<...>``.

    A file that did not parse is not known to be what it was named as (a key, a token): nothing of it is shown.
    """
    return _WORD.sub(lambda word: "<...>" if word.group().encode("utf-8", "replace") in content else word.group(),
                     text)


_NAME_LIKE = re.compile(r"^[\w .'()\[\]|-]{1,40}$")


def shown_name(value: object, quoted: bool = True) -> str:
    """A key or a column name as quoted in a message: itself if it looks like a name, else only its length.

    A file that is not a spec or a CSV file (a password file, an environment)
    has first lines that are no names: they are never echoed.
    """
    text = str(value)
    if isinstance(value, (str, int, float, bool)) and _NAME_LIKE.match(text):
        return repr(value) if quoted else text
    return f"<{len(text)} characters>"

