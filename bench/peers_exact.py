"""What the MPE and sampling sections share: seeded evidence, bprog's questions over every other variable.

A question over every non-evidence variable cannot be built the documented way
on a large network: :class:`bprog.question.Question` plans its ``answer`` mode at
construction, whose table is the joint of the searched variables, and the memory
budget refuses it (andes: 4e47 entries), or formats the refusal with a float
overflow (munin: ``OverflowError``, not a ``BprogError``). :func:`search_all`
records that refusal, checks the plan ``best``/``sample`` will really run (``max``
or ``sum`` mode) against the default budget itself, and builds the question
with a budget just large enough for the never-executed ``answer`` plan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from bench.report_file import big
from bprog.engine.budget import DEFAULT_MEMORY, MemoryBudgetError, check, table_bytes
from bprog.engine.plan import Mode, plan
from bprog.interop.queries import sample_rows
from bprog.question import Question
from bprog.variables import Value


def evidence_sets(program, count: int, seed: int, size: int = 5) -> list[dict[str, Value]]:
    """``count`` evidence sets of ``size`` variables, values drawn from the network (so never impossible)."""
    rng = np.random.default_rng(seed)
    names = list(program.variables)
    draws = sample_rows(program, count, rng)
    sets = []
    for row in range(count):
        chosen = sorted(rng.choice(len(names), size=min(size, len(names)), replace=False))
        sets.append({names[i]: program.variables[names[i]].values[draws[names[i]][row]] for i in chosen})
    return sets


def indices(program, values: dict[str, Value]) -> dict[str, int]:
    return {n: program.variables[n].index(v) for n, v in values.items()}


@dataclass(frozen=True)
class Planned:
    """The plan ``mode`` runs for P(every other variable | evidence), and what the documented path said."""

    search: list[str]
    largest: int
    cost: int
    refusal: str  # what Question(..., tabulate=False) raised at construction with the default budget, or ""


def plan_search_all(program, known: list[str], mode: Mode) -> Planned:
    search = [n for n in program.variables if n not in known]
    cards = {n: v.card for n, v in program.variables.items()}
    planned = plan(program.term_shapes, cards, search, known, (), mode)
    check(f"P(all {len(search)} other variables | {' '.join(known)}) ({mode} mode)", planned.largest,
          DEFAULT_MEMORY, "(checked by the bench)")
    return Planned(search, planned.largest, planned.cost, _refusal(program, search, known))


def _refusal(program, search: list[str], known: list[str]) -> str:
    try:
        Question(program, search, known, tabulate=False)
    except MemoryBudgetError as exc:
        entries = str(exc).split(" needs a table of ")[-1].split(" entries")[0].replace(",", "")
        return f"MemoryBudgetError (a table of {big(int(entries))} entries)" if entries.isdigit() else str(exc)[:200]
    except OverflowError as exc:
        return f"OverflowError ({exc}) while formatting the budget refusal"
    return ""


def search_all(program, search: list[str], known: list[str]) -> Question:
    """P(search | known), tabulate=False, with a budget that admits the unexecuted ``answer`` plan.

    Call after :func:`plan_search_all` has checked the plan that will run.
    """
    joint = math.prod(program.variables[n].card for n in search)
    return Question(program, search, known, tabulate=False, memory=max(DEFAULT_MEMORY, table_bytes(joint) + 1))


def refusal_note(refusals: list[tuple[str, str]]) -> str:
    """One report line: on which networks the documented construction was refused, and how (first refusal each)."""
    first: dict[str, str] = {}
    for network, refusal in refusals:
        if refusal:
            first.setdefault(network, refusal)
    if not first:
        return ""
    networks = len({network for network, _ in refusals})
    return (f"- `Question(program, every other variable, known, tabulate=False)` with the default budget raises at "
            f"construction on {len(first)} of {networks} networks, since it plans the `answer` mode, whose table is "
            "the joint of the searched variables: " + "; ".join(f"{n}: {r}" for n, r in first.items())
            + ". The bench checks the plan that runs (max or sum mode) against the default budget itself and builds "
            "the question with a budget that admits the unexecuted answer plan (bench/peers_exact.py).")
