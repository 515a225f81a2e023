"""Text and JSON for the REPL's replies; answers reuse :mod:`bprog.format`."""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from ..distribution import ConditionalTable, Distribution, MostProbable
from ..format import columns, render, render_rows
from ..program import Program
from ..question import Question
from ..variables import Value
from .table import Reply, ReplError


def plain(value: Value) -> Any:
    return value.item() if hasattr(value, "item") else value


def answer_reply(answer: Distribution | ConditionalTable, limit: int | None) -> Reply:
    return Reply(render(answer, limit), answer.to_json())


def single(answer: Distribution | ConditionalTable, command: str) -> Distribution:
    """The answer as one distribution; a conditional table has unbound Known variables."""
    if isinstance(answer, ConditionalTable):
        names = " ".join(v.name for v in answer.given)
        raise ReplError(f"{command} needs a value for every Known variable; no value for: {names}")
    return answer


def best_reply(best: MostProbable) -> Reply:
    names = [v.name for v in best.variables]
    values = [best.values[n] for n in names]
    data = best.to_json()
    data = {"search": data["search"], "known": data["known"], "best": {**data["best"], "p": best.p}}
    return Reply(render_rows(names, [(values, best.p)]), data)


def draws_reply(question: Question, evidence: Mapping[str, Value], drawn: Mapping[str, Any],
                limit: int | None) -> Reply:
    names = [v.name for v in question.search]
    rows = [list(row) for row in zip(*(drawn[n] for n in names))]
    shown = rows if limit is None else rows[:limit]
    text = columns(shown, names)
    if len(shown) < len(rows):
        text += f"\n... {len(rows) - len(shown)} more draws not shown"
    data = {"search": names, "known": {k: plain(v) for k, v in evidence.items()},
            "draws": [_named(names, row) for row in rows]}
    return Reply(text, data)


def variables_text(program: Program, evidence: Mapping[str, Value]) -> str:
    rows = []
    for name, var in program.variables.items():
        row = [name, var.describe()]
        if name in evidence:
            row.append(f"given {evidence[name]}")
        rows.append(row)
    return columns(rows)


def terms_text(program: Program) -> str:
    return columns([[form.scope.text(), form.kind] for form in program.terms])


def questions_text(program: Program, named: Mapping[str, str] | None = None) -> str:
    """The questions askable by name (``named``: the program's own by default)."""
    named = program.questions if named is None else named
    if not named:
        return f"{program.name} has no named questions"
    return columns([[name, text] for name, text in named.items()])


def evidence_text(evidence: Mapping[str, Value], soft: Mapping[str, Mapping[Value, float]] | None = None) -> str:
    words = [f"{k}={v}" for k, v in evidence.items()]
    words += [f"{k}~{{{', '.join(f'{v}: {w:g}' for v, w in weights.items())}}}" for k, weights in (soft or {}).items()]
    return "evidence: " + (" ".join(words) or "(none)")


def _named(names: Sequence[str], values: Sequence[Value]) -> dict[str, Any]:
    return {n: plain(v) for n, v in zip(names, values)}
