"""Read, evaluate, print: one line at a time, from a terminal (readline) or a pipe.

On a terminal: prompt, line editing, history, completion; Ctrl-C cancels the
line, Ctrl-D leaves. From a pipe: no prompt, and the exit status is 1 if any
command failed. Either way an error (a :class:`~bprog.errors.BprogError`)
prints one line and the loop goes on; any other exception is a bug and ends
the session (the CLI reports it in one line). A line is at most
``repl_line_chars`` long (longer ones are refused, never read whole) and
whatever is echoed back is cut with an ellipsis. A line that is not text in the input's encoding (invalid
UTF-8 bytes, even in Python's strict UTF-8 mode) is one located error, and the loop goes on.
"""

from __future__ import annotations

import io
import itertools
import json
import os
import re
from dataclasses import dataclass, replace
from pathlib import Path
from typing import IO, Iterable, Iterator, Mapping, Sequence

from ..errors import BprogError, one_line
from ..learn import NotLearnedError
from ..limits import over
from .builtin import Quit
from .complete import DELIMITERS, ReadlineCompleter
from .session import Session
from .table import CommandTable, Reply, ReplCommand, ReplError

PROMPT = "bprog> "
HISTORY_ENV = "BPROG_HISTORY"
HISTORY_LENGTH = 1000
_QUESTION = re.compile(r"^P\s*\(")
_COMMENT = re.compile(r"(^|\s)#.*$")
_UNDECODED = re.compile("[\udc80-\udcff]")  # a byte the input's decoder could not read, kept by surrogateescape


def execute(session: Session, table: CommandTable, line: str) -> Reply | None:
    """Run one line; None for a blank line or a comment. Raises BprogError on bad input."""
    limit = session.files.limits.repl_line_chars
    if len(line.rstrip("\n")) > limit:
        raise ReplError(over(f"characters in the line {one_line(line, 40)}", None, "repl_line_chars", limit))
    line = _COMMENT.sub("", line).strip()
    if not line:
        return None
    command: ReplCommand | None
    if _QUESTION.match(line):
        command, args = table.get("ask"), line
    else:
        head, *rest = line.split(None, 1)
        command, args = table.find(head), "".join(rest)
        if command is None and not args and head in _question_names(session):
            command, args = table.get("ask"), head
        if command is None:
            command = table.get(head)  # raises: unknown command, with close names
    try:
        return command.handler(session, args)
    except NotLearnedError as exc:  # say how to learn it here, not only from the shell or Python
        raise ReplError(f"{exc}; in the REPL: learn TERM from FILE.csv") from None


def _question_names(session: Session) -> Mapping[str, str]:
    return session.named()


@dataclass
class Streams:
    out: IO[str]
    err: IO[str]
    encoding: str = "utf-8"  # the input's, as an error about bytes it cannot decode names it


def decoded(line: str, number: int, encoding: str) -> str:
    """``line`` (the ``number``-th read) if it was text in ``encoding``; else a located ReplError naming the
    first byte that was not (the input is read with ``surrogateescape``: such a byte is a lone surrogate)."""
    bad = _UNDECODED.search(line)
    if bad is None:
        return line
    raise ReplError(f"byte 0x{ord(bad.group()) - 0xDC00:02x} is not {encoding} text; the line is skipped",
                    "<stdin>", number, bad.start() + 1)


def keep_undecodable(stdin: IO[str]) -> None:
    """Make a strict decoder of ``stdin`` keep the bytes it cannot decode (as lone surrogates, which
    :func:`decoded` reports line by line) instead of failing the whole read; input() on a terminal too."""
    if isinstance(stdin, io.TextIOWrapper) and stdin.errors == "strict":
        stdin.reconfigure(errors="surrogateescape")


def show(reply: Reply | None, session: Session, streams: Streams) -> None:
    if reply is None:
        return
    if session.options.json and reply.data is not None:
        print(json.dumps(reply.data), file=streams.out, flush=True)
    elif reply.text:
        print(reply.text, file=streams.out, flush=True)


def error_line(exc: BaseException) -> str:
    """One line for any error; an unexpected one says it is a bug."""
    message = one_line(str(exc)) or type(exc).__name__
    if isinstance(exc, BprogError):
        return f"error: {message}"
    return f"internal error ({type(exc).__name__}): {message}"


def run_lines(session: Session, table: CommandTable, lines: Iterable[str], streams: Streams) -> int:
    """Scripted mode: every line, no prompt; status 1 if any command failed."""
    failed = False
    for number, line in enumerate(lines, 1):
        if session.options.echo:
            print(PROMPT + one_line(line.rstrip("\n")), file=streams.out, flush=True)
        try:
            show(execute(session, table, decoded(line, number, streams.encoding)), session, streams)
        except Quit:
            break
        except BprogError as exc:  # a REPL reports every mistake and goes on
            failed = True
            print(error_line(exc), file=streams.err, flush=True)
    return 1 if failed else 0


def bounded_lines(stream: IO[str], limit: int) -> Iterator[str]:
    """The lines of ``stream``, a line longer than ``limit`` cut just past it (the rest is skipped, never held)."""
    while True:
        line = stream.readline(limit + 1)
        if not line:
            return
        if len(line) > limit and not line.endswith("\n"):
            rest = line
            while rest and not rest.endswith("\n"):
                rest = stream.readline(limit + 1)
        yield line


def history_path() -> Path | None:
    """``$BPROG_HISTORY`` if set (empty: no history), else ``~/.bprog_history``."""
    value = os.environ.get(HISTORY_ENV)
    if value is not None:
        return Path(value) if value else None
    return Path.home() / ".bprog_history"


def run_terminal(session: Session, table: CommandTable, streams: Streams) -> int:
    """Interactive mode on a terminal, with readline."""
    import readline  # only on a terminal: importing it may write escape codes

    path = history_path()
    _setup_readline(readline, ReadlineCompleter(session, table, readline), path)
    try:
        for number in itertools.count(1):
            try:
                if not _one_line(session, table, streams, number):
                    break
            except KeyboardInterrupt:  # a Ctrl-C outside the handled points, e.g. a second one
                continue
    finally:
        _save_history(readline, path, streams)
    return 0


def _one_line(session: Session, table: CommandTable, streams: Streams, number: int) -> bool:
    """Prompt, read and run the ``number``-th line; False when the session ends."""
    try:
        line = input(PROMPT)
    except KeyboardInterrupt:  # Ctrl-C: drop the line, prompt again
        print(file=streams.out, flush=True)
        return True
    except EOFError:  # Ctrl-D
        print(file=streams.out, flush=True)
        return False
    try:
        show(execute(session, table, decoded(line, number, streams.encoding)), session, streams)
    except Quit:
        return False
    except KeyboardInterrupt:
        print("\ninterrupted", file=streams.err, flush=True)
    except BprogError as exc:  # a REPL reports every mistake and goes on
        print(error_line(exc), file=streams.err, flush=True)
    return True


def _setup_readline(readline, completer: ReadlineCompleter, path: Path | None) -> None:
    readline.set_completer(completer)
    readline.set_completer_delims(DELIMITERS)
    if "libedit" in (readline.__doc__ or ""):
        readline.parse_and_bind("bind ^I rl_complete")
    else:
        readline.parse_and_bind("tab: complete")
    readline.set_history_length(HISTORY_LENGTH)
    if path is not None and path.exists():
        try:
            readline.read_history_file(str(path))
        except OSError:
            pass  # an unreadable history only costs the history


def _save_history(readline, path: Path | None, streams: Streams) -> None:
    readline.set_completer(None)
    if path is None:
        return
    try:
        readline.write_history_file(str(path))
    except OSError as exc:
        print(f"warning: history not saved to {path}: {exc.strerror}", file=streams.err, flush=True)


def start(session: Session, specs: Sequence[str], table: CommandTable, stdin: IO[str], streams: Streams) -> int:
    """Load ``specs`` (a failure is reported, not fatal), then run the loop; the exit status.

    The first spec that loads is current. On a terminal the loop is
    interactive; otherwise it reads lines without prompting.
    """
    failed = load_specs(session, specs, streams)
    keep_undecodable(stdin)
    streams = replace(streams, encoding=getattr(stdin, "encoding", None) or streams.encoding)
    if stdin.isatty():
        banner(session, streams)
        return run_terminal(session, table, streams)
    lines = bounded_lines(stdin, session.files.limits.repl_line_chars)
    return max(run_lines(session, table, lines, streams), int(failed))


def load_specs(session: Session, specs: Sequence[str], streams: Streams) -> bool:
    """Load each spec; True if any failed."""
    failed = False
    first = None
    for path in specs:
        try:
            alias = session.load(path)
            first = first or alias
            session.folders += (Path(os.path.realpath(Path(path).parent)),)
        except BprogError as exc:  # reported like any REPL error
            failed = True
            print(error_line(exc), file=streams.err, flush=True)
    if first is not None:
        session.use(first)
    return failed


def banner(session: Session, streams: Streams) -> None:
    loaded = ", ".join(session.programs) or "none (load FILE)"
    print(f"bprog REPL; programs: {loaded}; current: {session.current or '-'}. "
          "Type 'help' for commands, Ctrl-D to leave.", file=streams.out, flush=True)
