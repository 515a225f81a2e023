"""The ``bprog`` command line: a thin layer over the public API.

Errors from bad input (a :class:`~bprog.errors.BprogError`) print one line to
stderr and exit with status 2; there is never a traceback for a user's
mistake. Any other exception is a bug in bprog: one line asking for a bug
report, status 70, and the traceback only with ``--debug``.

Every command takes the file options: ``--allow-path DIR`` (repeatable) lets
the specs it loads name files in DIR, ``--max NAME=VALUE`` changes one of the
limits of :mod:`bprog.limits` (see docs/security.md).
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import types
from typing import Callable, Mapping, Sequence

from . import commands
from .errors import BprogError, one_line
from .files import FilePolicy
from .limits import DEFAULT_LIMITS, NAMES

__all__ = ["Version", "add_file_options", "file_policy", "installed_version", "main", "run_command"]
BUG_STATUS = 70  # EX_SOFTWARE: an internal error, not the user's
BUG_REPORT = "this is a bug in bprog; please report it with the command that caused it"


COMMAND_NAMES = ("ask", "check", "compare", "convert", "draw", "examples", "learn", "map", "repl",
                 "structure")  # and a branch in command()


def command(name: str) -> commands.Command:
    """The command ``name``, its module imported now: a command imports no other command's module (``check``'s
    imports the composition root, ``draw``'s the plotting, ``repl``'s the REPL)."""
    module: types.ModuleType
    if name == "ask":
        from .commands import ask as module
    elif name == "check":
        from .commands import check as module
    elif name == "compare":
        from .commands import compare as module
    elif name == "convert":
        from .commands import convert as module
    elif name == "draw":
        from .commands import draw as module
    elif name == "examples":
        from .commands import examples as module
    elif name == "learn":
        from .commands import learn as module
    elif name == "map":
        from .commands import map as module
    elif name == "repl":
        from .commands import repl as module
    elif name == "structure":
        from .commands import structure as module
    else:
        raise KeyError(name)
    return module.COMMAND


def discover(names: Sequence[str] = COMMAND_NAMES) -> dict[str, commands.Command]:
    """The commands ``names`` (default: every one), by name, in alphabetical order."""
    return {name: command(name) for name in sorted(names)}


def add_file_options(parser: argparse.ArgumentParser, debug: bool = True) -> None:
    """``--allow-path``, ``--max`` and (unless ``debug=False``) ``--debug``: shared by every command, the REPL
    and the ``koala`` commands that read a user's files."""
    group = parser.add_argument_group("files and limits (docs/security.md)")
    group.add_argument("--allow-path", action="append", default=[], metavar="DIR",
                       help="let the specs loaded name files in DIR too (repeatable); by default a spec names "
                            "files in its own folder and below only")
    group.add_argument("--max", action="append", default=[], metavar="NAME=VALUE",
                       help="change a limit on what is read, e.g. --max spec_bytes=64M (repeatable); limits: "
                            + ", ".join(NAMES))
    group.add_argument("--no-cache", dest="cache", action="store_false",
                       help="read and build the spec even if the program cache holds it (BPROG_CACHE=0 does it "
                            "for every command; docs/loading.md)")
    if debug:
        group.add_argument("--debug", action="store_true", help="show the traceback of an internal error")


def file_policy(args: argparse.Namespace) -> FilePolicy:
    """The file policy the options ask for."""
    return FilePolicy.make(args.allow_path, DEFAULT_LIMITS.changed(args.max))


class Version(argparse.Action):
    """``--version``: prints the program's name and the installed version, then exits (``bprog 0.1.0``); the
    version is looked up only when asked (the lookup reads package metadata). ``koala --version`` uses it too.
    """

    def __init__(self, option_strings: Sequence[str], dest: str, **kwargs: object) -> None:
        super().__init__(option_strings, dest, nargs=0, help="show the version and exit")

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: object,
                 option_string: str | None = None) -> None:
        print(f"{parser.prog.split()[0]} {installed_version()}")
        parser.exit()


def build_parser(found: dict[str, commands.Command], chosen: str | None = None) -> argparse.ArgumentParser:
    """The parser of the commands ``found``; with ``chosen`` (the command about to run), only that one's
    arguments are added (any other keeps its name and help), so a command's options cost nothing to the others."""
    formatter = help_formatter()
    parser = argparse.ArgumentParser(prog="bprog", description="Declarative Bayesian programming.",
                                     formatter_class=formatter)
    parser.add_argument("--version", action=Version)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, command in found.items():
        p = sub.add_parser(name, help=command.help, description=command.help, formatter_class=formatter)
        if chosen is None or name == chosen:
            _add_arguments(p, command)
        p.set_defaults(_run=command.run, _done_at_return=command.done_at_return)
    return parser


def command_parser(command: commands.Command) -> argparse.ArgumentParser:
    """The parser of one command's arguments, ``bprog NAME`` as its prog: what :func:`build_parser` gives that
    command, without building the parser of every command above it."""
    parser = argparse.ArgumentParser(prog=f"bprog {command.name}", description=command.help,
                                     formatter_class=help_formatter())
    _add_arguments(parser, command)
    parser.set_defaults(_run=command.run, _done_at_return=command.done_at_return, command=command.name)
    return parser


def _add_arguments(parser: argparse.ArgumentParser, command: commands.Command) -> None:
    command.configure(parser)
    add_file_options(parser)


def help_formatter(environ: Mapping[str, str] | None = None) -> Callable[..., argparse.HelpFormatter]:
    """argparse's help formatter with the width of the terminal found once: by itself argparse imports shutil
    (and bz2, lzma with it) and asks it for the terminal's size at each argument added. The width is
    shutil.get_terminal_size's: ``$COLUMNS``, else standard output's terminal, else 80; less 2, as argparse."""
    env = os.environ if environ is None else environ
    try:
        columns = int(env.get("COLUMNS", ""))
    except ValueError:
        columns = 0
    if columns <= 0:
        try:
            columns = os.get_terminal_size(sys.__stdout__.fileno()).columns if sys.__stdout__ is not None else 0
        except (AttributeError, ValueError, OSError):
            columns = 0
    return functools.partial(argparse.HelpFormatter, width=(columns or 80) - 2)


def chosen_command(argv: Sequence[str]) -> str | None:
    """The command ``argv`` runs (its first word that is not an option), if it names one."""
    first = next((word for word in argv if not word.startswith("-")), None)
    return first if first in COMMAND_NAMES else None


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``bprog ARGV`` (default: the process's arguments); the exit status."""
    return run_command(sys.argv[1:] if argv is None else list(argv))[0]


def run_command(argv: list[str]) -> tuple[int, bool]:
    """Run ``bprog ARGV``: the exit status, and whether the command is done at return (it leaves nothing to
    finish: the console script, :func:`bprog.console.script`, may then exit without the interpreter's teardown)."""
    chosen = chosen_command(argv)
    # A command given: only its module is imported, and the parser knows only it (``bprog --help``, a wrong or
    # missing command: every command, for the list of choices); given first, its own parser alone.
    if chosen is not None and argv[0] == chosen:
        args = command_parser(command(chosen)).parse_args(argv[1:])
    else:
        args = build_parser(discover() if chosen is None else discover([chosen]), chosen).parse_args(argv)
    try:
        args.files = file_policy(args)
        status = int(args._run(args) or 0)
        return status, args._done_at_return(args)
    except BprogError as exc:
        print(f"bprog: {exc}", file=sys.stderr)
        return 2, False
    except KeyboardInterrupt:
        print("bprog: interrupted", file=sys.stderr)
        return 130, False
    except BrokenPipeError:
        return 0, False
    except Exception as exc:  # noqa: BLE001 - the last resort: a bug, said in one line
        return report_bug(exc, args.debug), False


def report_bug(exc: BaseException, debug: bool) -> int:
    """One line for an internal error (the traceback first under ``--debug``); the exit status."""
    if debug:
        import traceback

        traceback.print_exception(exc, file=sys.stderr)
    detail = one_line(f"{type(exc).__name__}: {exc}", 200)
    hint = "" if debug else " (--debug shows the traceback)"
    print(f"bprog: internal error ({detail}); {BUG_REPORT}{hint}", file=sys.stderr)
    return BUG_STATUS


def installed_version() -> str:
    """The version of the installed distribution ``bprog`` (it carries koala too), from its metadata: the one
    written in pyproject.toml. Returns ``"(not installed)"`` when no distribution is installed (a bare source
    folder on ``sys.path``); raises nothing."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("bprog")
    except PackageNotFoundError:
        return "(not installed)"


if __name__ == "__main__":
    sys.exit(main())
