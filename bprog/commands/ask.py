"""bprog ask SPEC QUESTION [--best | --draw N | --explain | --method M] [--likelihood ...] [--json] [--memory SIZE]:
answer one question."""

from __future__ import annotations

import argparse
import json

from ..engine.budget import parse_memory
from ..errors import QuestionError
from ..scale.commands import add_batch_arguments, ask_batch
from . import Command
from .likelihood import add_likelihood_argument, read_likelihoods

# The engine, the composition root and numpy are imported when a command runs, not when the parser is built:
# `bprog ask` on a cached spec then loads no more of bprog than answering needs (docs/loading.md).

METHODS = ("exact", "lbp", "gibbs", "importance")


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("spec", help="a spec file (YAML), or a network file pgmpy/pyAgrum read (.bif, .xmlbif, .net, .uai, .xdsl)")
    parser.add_argument("question", help="e.g. 'P(Rain | Wet=wet)', a name from the spec's questions, or a map's "
                                         "named behaviour (P(A | L goal), see bprog map)")
    parser.add_argument("--json", action="store_true", help="print one JSON object")
    parser.add_argument("--limit", type=int, default=40, help="rows shown at most in the table (default 40; 0: all)")
    parser.add_argument("--best", action="store_true",
                        help="the most probable values of the searched variables and their probability "
                             "(max-product: never builds their joint)")
    parser.add_argument("--draw", type=int, default=None, metavar="N",
                        help="N configurations drawn exactly from the answer (seeded by --seed), one per line")
    parser.add_argument("--explain", action="store_true", help="how the question is computed (its plan), not the answer")
    parser.add_argument("--memory", default=None, metavar="SIZE",
                        help="memory budget of the question, e.g. 512M or 4G (default 2G); a question over it is refused")
    parser.add_argument("--method", choices=METHODS, default="exact",
                        help="exact (default), or an approximate method: lbp, gibbs, importance")
    parser.add_argument("--samples", type=int, default=None, help="samples for gibbs and importance")
    parser.add_argument("--seed", type=int, default=0, help="seed of the random generator (default 0)")
    add_likelihood_argument(parser)
    add_batch_arguments(parser)


def run(args: argparse.Namespace) -> int:
    if (batched := ask_batch(args)) is not None:
        return batched
    if args.limit < 0:
        raise QuestionError(f"--limit must be 0 (all rows) or more, got {args.limit}")
    chosen = [flag for flag, on in (("--best", args.best), ("--draw", args.draw is not None),
                                    ("--explain", args.explain), ("--method", args.method != "exact")) if on]
    if len(chosen) > 1:
        raise QuestionError(f"give one of {', '.join(chosen)}, not several")
    memory = parse_memory(args.memory) if args.memory is not None else None  # checked before loading
    from ..api import asked_text, load_any

    program = load_any(args.spec, args.files, memory=memory, cache=args.cache)
    args.question = asked_text(program, args.question)  # a named question, or a map's named behaviour
    likelihood = read_likelihoods(program, args.likelihood)
    if args.best:
        return _print_best(best_of(program, args.question, likelihood), args.json)
    if args.draw is not None:
        return _print_draws(program, args, likelihood)
    if args.explain:
        if likelihood:
            raise QuestionError("--explain shows the plan of the question without soft evidence: "
                                "give no --likelihood")
        question, _ = bound_question(program, args.question, "--explain", need_values=False)
        print(f"{question.text}\n{question.explain()}")
        return 0
    import numpy as np

    from ..format import render

    rng = np.random.default_rng(args.seed) if args.method in ("gibbs", "importance") else None
    answer = program.ask(args.question, likelihood=likelihood, method=args.method, samples=args.samples, rng=rng)
    if args.json:
        print(json.dumps(answer.to_json()))
    else:
        print(render(answer, args.limit or None))
    return 0


def _print_best(best, as_json: bool) -> int:
    from ..format import render_rows

    if as_json:
        print(json.dumps(best.to_json()))
    else:
        names = [v.name for v in best.variables]
        print(render_rows(names, [([best.values[n] for n in names], best.p)]))
    return 0


def _print_draws(program, args: argparse.Namespace, likelihood=None) -> int:
    """``--draw N``: exact joint draws (forward filtering, backward sampling), the same for the same seed."""
    import numpy as np

    from ..format import columns

    question, evidence = bound_question(program, args.question, "--draw")
    drawn = question.sample(args.draw, np.random.default_rng(args.seed), likelihood, **evidence)
    names = [v.name for v in question.search]
    rows = [[_plain(drawn[n][i]) for n in names] for i in range(args.draw)]
    if args.json:
        print(json.dumps([dict(zip(names, row)) for row in rows]))
    else:
        print(columns([list(map(str, row)) for row in rows], names))
    return 0


def _plain(value):
    return value.item() if hasattr(value, "item") else value


def bound_question(program, text: str, flag: str, need_values: bool = True):
    """The compiled (untabulated) question of a text, and its evidence (every Known value, if ``need_values``)."""
    parsed = program.parse(text)
    missing = [name for name, value in parsed.known if value is None]
    if missing and need_values:
        raise QuestionError(f"{flag} needs a value for every Known variable; no value for: {' '.join(missing)}")
    evidence = {name: program.variable(name).parse(value) for name, value in parsed.known if value is not None}
    return program.question(parsed.search, parsed.known_names, tabulate=False), evidence


def best_of(program, text: str, likelihood=None):
    """The most probable configuration for a question text whose Known variables all have values."""
    question, evidence = bound_question(program, text, "--best")
    return question.best(likelihood, **evidence)


def done_at_return(args: argparse.Namespace) -> bool:
    """A plain ask (no --batch: no workers, no answers file) has printed its answer and holds nothing open."""
    return args.batch is None


COMMAND = Command("ask", "answer a question P(Search | Known)", configure, run, done_at_return)
