"""``bprog learn SPEC --data FILE.csv --missing em [--latent H ...]``: learning through missing cells by EM.

The files are read a chunk at a time and kept as integer codes (two bytes a
cell); every E step runs over those chunks, on ``--workers``/``--scheduler``
when given (the same numbers as serially, to the bit). See
:mod:`bprog.learn.em` for the algorithm.
"""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any, Sequence

from ..errors import DataError
from ..files import FilePolicy, atomic_write

if TYPE_CHECKING:
    from ..learn.em import EMResult, EMSettings
    from ..program import Program
    from ..progress import Progress


def add_em_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("missing cells and latent variables (EM)")
    group.add_argument("--missing", choices=("error", "em"), default="error",
                       help="what a missing cell (empty, NA or ?) does: error (the default) or em (learn through "
                            "it by expectation-maximisation)")
    group.add_argument("--missing-symbol", action="append", metavar="TEXT",
                       help="a cell text that is missing (repeatable; default NA and ?; an empty cell always is)")
    group.add_argument("--latent", action="append", metavar="VAR",
                       help="a variable of the learned terms that has no column (repeatable; default: the spec's "
                            "learn: {latent: [...]})")
    group.add_argument("--restarts", type=int, default=1, metavar="N", help="EM runs from random starts; the best "
                       "is kept (default 1)")
    group.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the random starts (default 0)")
    group.add_argument("--em-tol", type=float, default=1e-6, metavar="TOL",
                       help="stop when the objective's relative change is below this (default 1e-6)")
    group.add_argument("--em-iterations", type=int, default=500, metavar="N", help="at most N iterations (default 500)")
    group.add_argument("--trace", metavar="FILE.csv", help="write each iteration's log-likelihood here")


EM_ONLY = ("missing_symbol", "latent", "trace")
EM_DEFAULTS = {"restarts": 1, "seed": 0, "em_tol": 1e-6, "em_iterations": 500}


def refuse_em_options(args: argparse.Namespace) -> None:
    """The EM options without ``--missing em``: a clear refusal, not a silent complete-data learn."""
    given = [name for name in EM_ONLY if getattr(args, name)]
    given += [name for name, default in EM_DEFAULTS.items() if getattr(args, name) != default]
    if given:
        flag = "--" + given[0].replace("_", "-")
        raise DataError(f"{flag} goes with --missing em")


def settings_from(args: argparse.Namespace, program: "Program") -> "EMSettings":
    from ..learn.em import settings_for

    given: dict[str, Any] = dict(restarts=args.restarts, seed=args.seed, tol=args.em_tol,
                                 iterations=args.em_iterations, latent=args.latent)
    if args.missing_symbol:
        given["symbols"] = tuple(args.missing_symbol)
    return settings_for(program, **given)


def learn_em_files(program: "Program", terms: Sequence[str] | None, paths: Sequence[str], files: FilePolicy,
                   settings: "EMSettings", rename: dict[str, str] | None = None, executor: Any = None,
                   progress: "Progress | None" = None) -> "EMResult":
    """EM of the chosen terms from CSV files, each read a chunk at a time."""
    from ..data import iter_csv
    from ..learn import learning
    from ..learn.em import check_latent, check_latent_columns, check_learners, code_chunks, data_columns, em

    session = learning(program, terms)
    check_learners(session)
    check_latent(program, session, settings.latent)  # before any file is read
    columns = data_columns(session, settings.latent)

    def chunks():
        for path in paths:
            header = next(iter_csv(path, chunk_lines=1, files=files, rename=rename)).names
            check_latent_columns(settings.latent, header, path)
            for chunk in iter_csv(path, columns, chunk_lines=settings.chunk_rows, purpose=session.purpose(),
                                  files=files, rename=rename):
                if progress is not None:
                    progress.advance(chunk.rows)
                yield chunk

    data = code_chunks(program, chunks(), columns, settings.symbols, tuple(paths))
    return em(program, data, terms, settings, executor)


def write_trace(path: str, result: "EMResult") -> None:
    lines = ["iteration,loglik,objective,restart"]
    lines += [f"{k},{loglik!r},{objective!r},{restart}" for restart, k, loglik, objective in result.trace]
    atomic_write(path, "\n".join(lines) + "\n")


def em_summary(result: "EMResult") -> list[str]:
    lines = []
    for form in result.program.terms:
        provenance = getattr(form, "provenance", None)
        if provenance is not None and provenance.em is result.summary:
            lines.append(f"learned {form.scope.text()} ({provenance.config.describe()}): {provenance.rows} rows")
    return lines + [f"EM: {result.summary.text().removeprefix('by EM ')}"]
