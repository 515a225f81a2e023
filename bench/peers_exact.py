"""What the MPE and sampling sections share: seeded evidence, bprog's questions over every other variable.

A question over every non-evidence variable is built the documented way
(``Question(program, search, known, tabulate=False)``, default budget): its
``answer`` plan, whose table is the joint of the searched variables, is only
checked when answered, so ``best``/``sample`` run on it. :func:`plan_search_all`
checks the plan they run (``max`` or ``sum`` mode) against the default budget, and
:func:`_refusal` records it if the documented construction were ever refused again
(it was, before the engine checked the answer plan lazily: andes' joint of 4e47
entries, munin's refusal overflowing float formatting).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bench.report_file import big
from bprog.engine.budget import DEFAULT_MEMORY, MemoryBudgetError, check
from bprog.engine.plan import plan
from bprog.engine.semiring import Reduction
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
    """The plan of ``searched`` (MAX or SUM) runs for P(every other variable | evidence), and what the documented path said."""

    search: list[str]
    largest: int
    cost: int
    refusal: str  # what Question(..., tabulate=False) raised at construction with the default budget, or ""


def plan_search_all(program, known: list[str], searched: Reduction) -> Planned:
    search = [n for n in program.variables if n not in known]
    cards = {n: v.card for n, v in program.variables.items()}
    planned = plan(program.model.term_shapes, cards, search, known, (), searched)
    check(f"P(all {len(search)} other variables | {' '.join(known)}) ({searched!r})", planned.largest,
          DEFAULT_MEMORY, "(checked by the bench)")
    return Planned(search, planned.largest, planned.cost, _refusal(program, search, known))


def _refusal(program, search: list[str], known: list[str]) -> str:
    try:
        Question(program, search, known, tabulate=False)
    except MemoryBudgetError as exc:
        entries = str(exc).split("a table of ")[-1].split(" entries")[0].replace(",", "")
        return f"MemoryBudgetError (a table of {big(int(entries))} entries)" if entries.isdigit() else str(exc)[:200]
    except OverflowError as exc:
        return f"OverflowError ({exc}) while formatting the budget refusal"
    return ""


def search_all(program, search: list[str], known: list[str]) -> Question:
    """P(search | known), tabulate=False, the default budget: the documented way."""
    return Question(program, search, known, tabulate=False)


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
