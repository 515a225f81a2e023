"""The built-in REPL commands, one :class:`ReplCommand` entry each.

To add a command, write its handler ``(session, args) -> Reply`` (raise a
:class:`~bprog.errors.BprogError` on bad input) and a completer, then add
one entry to ``BUILTINS`` (or ``table.add(...)`` on a table of your own), e.g.::

    ReplCommand("superpose", "A B as C", "superpose programs A and B into C",
                superpose, complete_programs)

``split_as`` reads the ``... as C`` tail; ``session.add(alias, program)``
registers a new program and makes it current.
"""

from __future__ import annotations

import re
import shlex
from typing import TYPE_CHECKING

from .complete import (
    assignment_candidates,
    complete_question,
    path_candidates,
    words_done,
)
from .render import (
    answer_reply,
    best_reply,
    columns,
    draws_reply,
    evidence_text,
    questions_text,
    terms_text,
    variables_text,
)
from .learning import LEARN_USAGE, complete_learn, learn_terms
from .maps import ABSTRACT_USAGE, SUPERPOSE_USAGE, abstract_maps, superpose_maps
from .pictures import PLOT_USAGE, complete_picture, complete_plot, draw_graph, plot
from .table import CommandTable, Reply, ReplCommand, ReplError, prefixed, split_as

if TYPE_CHECKING:
    from .session import Session

_ASSIGNMENT = re.compile(r"^(?P<name>[A-Za-z_][A-Za-z0-9_']*)=(?P<value>[^\s=]+)$")
_SOFT = re.compile(r"(?P<name>[A-Za-z_][A-Za-z0-9_']*)~\{(?P<weights>[^{}]*)\}")


class Quit(Exception):
    """Raised by ``quit``/``exit`` to end the session (not an error)."""


def ask(session: "Session", args: str) -> Reply:
    if not args:
        raise ReplError("expected: ask P(Search | Known), or a question name")
    return answer_reply(session.ask(args), session.options.limit)


def best(session: "Session", args: str) -> Reply:
    if not args:
        raise ReplError("expected: best P(Search | Known)")
    return best_reply(session.best(args))


def draw(session: "Session", args: str) -> Reply:
    count, *question = args.split(None, 1) or [""]
    if not count.isdigit() or int(count) < 1 or not question:
        raise ReplError("expected: draw N P(Search | Known), with N a whole number >= 1")
    q, evidence, drawn = session.draw(int(count), question[0])
    return draws_reply(q, evidence, drawn, session.options.limit)


def given(session: "Session", args: str) -> Reply:
    text = args.strip()
    soft = []
    for match in _SOFT.finditer(text):
        soft.append((match["name"], _weights(match["name"], match["weights"])))
    text = _SOFT.sub(" ", text)
    assignments = []
    for word in re.split(r"[\s,]+", text.strip()) if text.strip() else []:
        assigned = _ASSIGNMENT.match(word)
        if not assigned:
            raise ReplError(f"expected NAME=VALUE or NAME~{{value: weight, ...}}, got {word!r}")
        assignments.append((assigned["name"], assigned["value"]))
    if assignments or soft:
        session.give(assignments, soft)
    return Reply(evidence_text(session.evidence, session.soft))


def _weights(name: str, text: str) -> dict[str, float]:
    """``a: 0.8, b: 0.2`` -> {"a": 0.8, "b": 0.2} (values as written, weights as numbers)."""
    weights: dict[str, float] = {}
    for item in filter(None, (part.strip() for part in text.split(","))):
        value, colon, weight = item.rpartition(":")
        try:
            if not colon or not value.strip():
                raise ValueError
            weights[value.strip()] = float(weight)
        except ValueError:
            raise ReplError(f"{name}~{{...}}: expected value: weight pairs, got {item!r}") from None
    if not weights:
        raise ReplError(f"{name}~{{}}: give at least one value: weight pair")
    return weights


def clear(session: "Session", args: str) -> Reply:
    session.clear(args.split())
    return Reply(evidence_text(session.evidence, session.soft))


def show_vars(session: "Session", args: str) -> Reply:
    _no_arguments("vars", args)
    return Reply(variables_text(session.program, session.evidence))


def show_terms(session: "Session", args: str) -> Reply:
    _no_arguments("terms", args)
    return Reply(terms_text(session.program))


def show_questions(session: "Session", args: str) -> Reply:
    _no_arguments("questions", args)
    return Reply(questions_text(session.program, session.named()))


def explain(session: "Session", args: str) -> Reply:
    if not args:
        raise ReplError("expected: explain P(Search | Known)")
    question = session.question(args)
    return Reply(f"{question.text}\n{question.explain()}")


def load(session: "Session", args: str) -> Reply:
    usage = "load FILE [as NAME]"
    try:
        words = shlex.split(args)
    except ValueError as exc:
        raise ReplError(f"cannot read {args!r}: {exc}") from None
    paths, alias = split_as(words, usage)
    if len(paths) != 1:
        raise ReplError(f"expected: {usage}")
    name = session.load(session.typed_path(paths[0]), alias)
    program = session.program
    return Reply(f"loaded {name}: {len(program.variables)} variables, {len(program.terms)} terms")


def use(session: "Session", args: str) -> Reply:
    words = args.split()
    if len(words) > 1:
        raise ReplError("expected: use [NAME]")
    if words:
        session.use(words[0])
        return Reply(f"current: {session.current}")
    rows = [["*" if alias == session.current else " ", alias, program.source]
            for alias, program in session.programs.items()]
    return Reply(columns(rows) if rows else "no program loaded")


def help_reply(table: CommandTable, args: str) -> Reply:
    if args.strip():
        command = table.get(args.strip())
        aliases = f" (also: {', '.join(command.aliases)})" if command.aliases else ""
        return Reply(f"{command.usage}{aliases}\n  {command.help}")
    rows = [["P(Search | Known)", "answer a question; standing evidence is added"],
            ["NAME", "ask a question named in the spec, or a map's behaviour (see: questions)"]]
    rows += [[", ".join((command.usage, *command.aliases)), command.help] for command in table]
    return Reply(columns(rows))


def quit_session(session: "Session", args: str) -> Reply:
    raise Quit()


def _no_arguments(name: str, args: str) -> None:
    if args.strip():
        raise ReplError(f"{name} takes no arguments")


# -- completers -------------------------------------------------------------
def complete_draw(session: "Session", before: str, text: str) -> list[str]:
    if not before.strip():
        return []
    return complete_question(session, before.partition(" ")[2], text)


def complete_given(session: "Session", before: str, text: str) -> list[str]:
    return assignment_candidates(session, text)


def complete_evidence(session: "Session", before: str, text: str) -> list[str]:
    return words_done(prefixed(text, session.evidence))


def complete_load(session: "Session", before: str, text: str) -> list[str]:
    words = before.split()
    if not words:
        return path_candidates(text)
    return words_done(prefixed(text, ["as"])) if len(words) == 1 else []


def complete_programs(session: "Session", before: str, text: str) -> list[str]:
    return words_done(prefixed(text, session.programs))


def complete_use(session: "Session", before: str, text: str) -> list[str]:
    return complete_programs(session, before, text) if not before.strip() else []


BUILTINS: tuple[ReplCommand, ...] = (
    ReplCommand("ask", "P(Search | Known)", "the same as typing the question alone", ask, complete_question),
    ReplCommand("best", "P(Search | Known)", "the most probable values and their probability", best,
                complete_question),
    ReplCommand("draw", "N P(Search | Known)", "N values drawn at random (seeded: see --seed)", draw,
                complete_draw),
    ReplCommand("given", "[NAME=VALUE ...]",
                "add evidence that stays for later questions (soft: NAME~{VALUE: WEIGHT, ...}); alone: show it",
                given, complete_given),
    ReplCommand("clear", "[NAME ...]", "drop the named evidence, or all of it", clear, complete_evidence),
    ReplCommand("vars", "", "the variables and their values", show_vars),
    ReplCommand("terms", "", "the terms of the decomposition and their forms", show_terms),
    ReplCommand("questions", "", "the questions named in the spec, and a map's named behaviours", show_questions),
    ReplCommand("explain", "P(Search | Known)", "how the question is computed (its plan)", explain,
                complete_question),
    ReplCommand("load", "FILE [as NAME]", "load a program and make it current", load, complete_load),
    ReplCommand("use", "[NAME]", "make a loaded program current; alone: list them", use, complete_use),
    ReplCommand("superpose", SUPERPOSE_USAGE.partition(" ")[2],
                "superpose loaded maps sharing their action into a new map C", superpose_maps, complete_programs),
    ReplCommand("abstract", ABSTRACT_USAGE.partition(" ")[2],
                "the abstraction over loaded maps (places A, B, ...) as a new map C", abstract_maps,
                complete_programs),
    ReplCommand("learn", "[TERM ...] from FILE.csv [OPTION ...]",
                "learn terms of the current program from a CSV file (default: the unlearned ones); options: "
                "rename OLD=NEW ..., missing em, latent VAR ...", learn_terms, complete_learn),
    ReplCommand("draw-graph", "FILE.svg|FILE.png", "write the current program's decomposition as a graph",
                draw_graph, complete_picture),
    ReplCommand("plot", PLOT_USAGE.partition(" ")[2], "write an answer as a bar chart or heat map (PNG or SVG)",
                plot, complete_plot),
    ReplCommand("quit", "", "leave (Ctrl-D does too)", quit_session, aliases=("exit",)),
)


def default_table() -> CommandTable:
    """The built-in commands plus ``help``, which lists the table it belongs to."""
    table = CommandTable(BUILTINS)
    table.add(ReplCommand("help", "[COMMAND]", "this list, or one command's help",
                          lambda session, args: help_reply(table, args),
                          lambda session, before, text: words_done(prefixed(text, table.names())) if not before else []))
    return table
