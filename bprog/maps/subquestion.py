"""Sub-questions: a term of one program computed as a question to another.

This is the floor the operators stand on. :func:`answers_of` compiles a
question on the other program and tabulates its answers for every Known
configuration; :func:`build_question` is the ``question`` form kind's builder
(see :mod:`bprog.forms.question` for the syntax), wired into the default
registry. Programs a spec refers to are loaded once per load (the reader's
shared ``options``), and a chain of specs referring back to itself is refused.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING, Any, Mapping, Sequence, cast

from ..errors import BprogError, SpecError
from ..forms.base import BuildContext, Form, Scope
from ..limits import SUB_QUESTION_ANSWERS
from ..forms.question import IMPOSSIBLE, Answers, Reference, impossible_rows, sub_question, sub_question_cases
from ..program import Program, unknown_name_message
from ..spec import BASIC, load_file
from .roles import question_text
from ..syntax import parse_question
from ..variables import Variable

if TYPE_CHECKING:
    from ..engine.tabulate import AnswerTable

MAX_ANSWERS = SUB_QUESTION_ANSWERS  # Known configurations x searched configurations kept for one sub-question
QUESTION_KEYS = ("spec", "ask", "rename", "impossible")
CASES_KEYS = ("by", "cases", "impossible")


class SubQuestionError(BprogError):
    """A sub-question does not fit its term, or its answers are too large or impossible."""


def answers_of(program: Program, search: Sequence[str], known: Sequence[str],
               rename: Mapping[str, str] | None = None) -> Answers:
    """P(search | known) of ``program`` for every Known configuration, named as ``rename`` says (other -> this)."""
    rename = dict(rename or {})
    size = 1
    for name in tuple(search) + tuple(known):
        size *= program.variable(name).card
    if size > MAX_ANSWERS:  # checked before compiling: a plan with no evidence is folded at compile time
        raise SubQuestionError(f"{question_text(search, known)} of {program.name!r} has {size:.3g} answers to "
                               f"keep (at most {MAX_ANSWERS}); ask about fewer or smaller variables")
    q = program.question(search, known, tabulate=True)
    table = cast("AnswerTable", q.answers)  # tabulate=True: every answer is tabulated
    local = lambda vs: tuple(v.with_name(rename.get(v.name, v.name)) for v in vs)  # noqa: E731
    shape = tuple(v.card for v in q.known + q.search)
    return Answers(local(q.search), local(q.known), table.log_probs.reshape(shape),
                   table.possible.reshape(shape[: len(q.known)]))


def question_form(scope: Scope, other: Program, ask: str, rename: Mapping[str, str] | None = None,
                  spec: str | None = None, impossible: str = "uniform") -> Form:
    """The term ``scope`` as the question ``ask`` (in ``other``'s names) to ``other``."""
    _check_size(scope)
    answers = _answers_for(scope, other, ask, rename, exact=True)
    _check_possible(answers, impossible, ask)
    return sub_question(scope, answers, Reference(ask, spec, _pairs(rename)), impossible)


def cases_form(scope: Scope, by: str, cases: Mapping[Any, tuple[Program, str, Mapping[str, str], str | None] | None],
               impossible: str = "uniform") -> Form:
    """The term ``scope`` as one question per value of ``by``: (program, ask, rename, spec), or None (uniform)."""
    if by not in [v.name for v in scope.right]:
        raise SubQuestionError(f"{scope.text()}: by: {by!r} is not a Right variable of the term")
    _check_size(scope)
    built: dict[Any, tuple[Answers, Reference] | None] = {}
    for value, case in cases.items():
        if case is None:
            built[value] = None
            continue
        other, ask, rename, spec = case
        answers = _answers_for(Scope(scope.left, tuple(v for v in scope.right if v.name != by)), other, ask,
                               rename, exact=False)
        _check_possible(answers, impossible, ask)
        built[value] = (answers, Reference(ask, spec, _pairs(rename)))
    return sub_question_cases(scope, by, built, impossible)


def _check_size(scope: Scope) -> None:
    size = math.prod(scope.shape)
    if size > MAX_ANSWERS:
        raise SubQuestionError(f"the term {scope.text()} would hold {size:.3g} numbers (at most {MAX_ANSWERS})")


def _pairs(rename: Mapping[str, str] | None) -> tuple[tuple[str, str], ...]:
    return tuple((k, v) for k, v in (rename or {}).items() if k != v)


def _answers_for(scope: Scope, other: Program, ask: str, rename: Mapping[str, str] | None, exact: bool) -> Answers:
    rename = dict(rename or {})
    parsed = parse_question(ask)
    valued = [n for n, v in parsed.known if v is not None]
    if valued:
        raise SubQuestionError(f"ask: {ask!r}: a sub-question takes no evidence values ({valued[0]}=...); "
                               "the term's Right variables are its Known variables")
    for name in parsed.search + parsed.known_names:
        if name not in other.variables:
            raise SubQuestionError(f"ask: {ask!r}: " + unknown_name_message(name, list(other.variables))
                                   + f" (in {other.name!r})")
    unknown = sorted(set(rename) - set(other.variables))
    if unknown:
        raise SubQuestionError(f"rename: {unknown[0]!r} is not a variable of {other.name!r}")
    local_search = [rename.get(n, n) for n in parsed.search]
    local_known = [rename.get(n, n) for n in parsed.known_names]
    left, right = [v.name for v in scope.left], [v.name for v in scope.right]
    if exact and (set(local_search) != set(left) or set(local_known) != set(right)):
        raise SubQuestionError(f"ask: {ask!r} asks for P({' '.join(local_search)} | {' '.join(local_known)}) "
                               f"in this program's names, which is not the term {scope.text()}")
    if not exact and (not set(local_search) <= set(left) or not set(local_known) <= set(right)):
        raise SubQuestionError(f"ask: {ask!r}: its searched variables must be Left variables and its Known ones "
                               f"Right variables of {scope.text()}")
    mine = {v.name: v for v in scope.variables}
    for theirs, name in zip(parsed.search + parsed.known_names, local_search + local_known):
        _check_domain(mine[name], other.variables[theirs], other.name)
    return answers_of(other, parsed.search, parsed.known_names, rename)


def _check_domain(mine: Variable, theirs: Variable, other: str) -> None:
    if mine.values != theirs.values:
        raise SubQuestionError(f"{mine.name} ({mine.describe()}) does not have the values of {theirs.name} in "
                               f"{other!r} ({theirs.describe()})")


def _check_possible(answers: Answers, impossible: str, ask: str) -> None:
    if impossible == "error":
        rows = impossible_rows(answers)
        if rows:
            shown = " ".join(f"{k}={v}" for k, v in rows[0].items())
            raise SubQuestionError(f"ask: {ask!r}: {shown} has probability zero in the other program, so it has no "
                                   f"answer ({len(rows)} such configurations; impossible: uniform makes them uniform)")


# -- loading the programs a spec refers to --------------------------------------
def load_other(path_text: str, ctx: BuildContext) -> tuple[Program, str]:
    """The program in ``path_text`` (relative to the spec's folder) and its real path; loaded once per load.

    The file goes through the spec's file policy (:mod:`bprog.files`): it must be
    inside the spec's folder or an allowed one, and a regular file.
    """
    from ..loading import load_any

    real = Path(os.path.realpath(ctx.file(path_text, "spec")))
    programs: dict[Path, Program] = ctx.options.setdefault("programs", {})
    chain: tuple[Path, ...] = ctx.options.get("chain") or (Path(os.path.realpath(ctx.source)),)
    if real in chain:
        names = " -> ".join(p.name for p in chain + (real,))
        raise SpecError(f"{path_text}: the specs refer back to themselves: {names}", ctx.source, ctx.line)
    if real not in programs:
        if real.suffix.lower() in ("", ".yaml", ".yml"):
            programs[real] = _read_nested(real, {"programs": programs, "chain": chain + (real,)}, ctx)
        else:
            programs[real] = load_any(real, ctx.files, referrer=(ctx.source, ctx.line), assembly=ctx.assembly or BASIC)
    return programs[real], str(real)


def _read_nested(path: Path, shared: dict[str, Any], ctx: BuildContext) -> Program:
    return load_file(path, ctx.files, ctx.assembly or BASIC, shared=shared, referrer=(ctx.source, ctx.line))


# -- the ``question`` form kind ---------------------------------------------------
def build_question(scope: Scope, params: Any, ctx: BuildContext) -> Form:
    what = f"question {scope.text()}"
    if not isinstance(params, dict):
        raise ctx.error(f"{what}: expected {{spec: FILE, ask: \"P(X | Y)\"}} or {{by: VARIABLE, cases: {{...}}}}")
    impossible = params.get("impossible", "uniform")
    if impossible not in IMPOSSIBLE:
        raise ctx.error(f"{what}: impossible must be one of {', '.join(IMPOSSIBLE)}, got {impossible!r}",
                        params, "impossible")
    try:
        if "cases" in params or "by" in params:
            _check_keys(params, CASES_KEYS, what, ctx)
            return _build_cases(scope, params, impossible, ctx, what)
        _check_keys(params, QUESTION_KEYS, what, ctx)
        other, spec, ask, rename = _read_reference(params, ctx, what)
        return question_form(scope, other, ask, rename, spec, impossible)
    except SubQuestionError as exc:
        raise ctx.error(f"{what}: {exc}") from None


def _check_keys(params: dict, valid: tuple[str, ...], what: str, ctx: BuildContext) -> None:
    for key in params:
        if key not in valid:
            raise ctx.error(f"{what}: unknown key {key!r}; valid: {', '.join(valid)}", params, key)


def _read_reference(raw: Any, ctx: BuildContext, what: str) -> tuple[Program, str, str, dict[str, str]]:
    if not isinstance(raw, dict):
        raise ctx.error(f"{what}: a case is {{spec: FILE, ask: \"P(X | Y)\"}} or uniform")
    for key in ("spec", "ask"):
        if not isinstance(raw.get(key), str) or not raw[key].strip():
            raise ctx.error(f"{what}: {key} is required (a {'file' if key == 'spec' else 'question'})", raw)
    rename = raw.get("rename") or {}
    if not isinstance(rename, dict) or not all(isinstance(k, str) and isinstance(v, str) for k, v in rename.items()):
        raise ctx.error(f"{what}: rename maps the other program's names to this one's: {{Dir: LightDir}}",
                        raw, "rename")
    ctx_here = ctx.at(_line(raw, "spec", ctx.line))
    other, spec = load_other(raw["spec"], ctx_here)
    return other, spec, raw["ask"], dict(rename)


def _build_cases(scope: Scope, params: dict, impossible: str, ctx: BuildContext, what: str) -> Form:
    by, cases = params.get("by"), params.get("cases")
    right = {v.name: v for v in scope.right}
    if by not in right:
        raise ctx.error(f"{what}: by names the Right variable whose values pick the case; valid: "
                        f"{', '.join(right) or '(none)'}", params, "by")
    if not isinstance(cases, dict):
        raise ctx.error(f"{what}: cases maps each value of {by} to {{spec: FILE, ask: ...}} or uniform",
                        params, "cases")
    var = right[by]
    built: dict[Any, Any] = {}
    for key, raw in cases.items():
        try:
            value = var.values[var.index(key)]
        except BprogError:
            raise ctx.error(f"{what}: {key!r} is not a value of {by}; valid: {var.describe()}", cases, key) from None
        if raw == "uniform":
            built[value] = None
        else:
            sub_ctx = ctx.at(_line(cases, key, ctx.line))
            other, spec, ask, rename = _read_reference(raw, sub_ctx, what)
            built[value] = (other, ask, rename, spec)
    missing = [str(v) for v in var.values if v not in built]
    if missing:
        raise ctx.error(f"{what}: no case for {by} = {', '.join(missing)}", params, "cases")
    return cases_form(scope, by, built, impossible)


def _line(container: Any, key: Any, default: int | None) -> int | None:
    from ..yamlsrc import line_of

    return line_of(container, key, default)


__all__ = ["MAX_ANSWERS", "SubQuestionError", "answers_of", "build_question", "cases_form", "load_other",
           "question_form"]
