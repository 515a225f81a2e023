"""bprog structure DATA.csv --out SPEC.yaml [--score S] [--method M] [--max-parents K] [--require 'A->B'] ...:
learn a network's structure and tables from data."""

from __future__ import annotations

import argparse

from . import Command

SCORE_CHOICES = ("bic", "bdeu", "aic")  # the log-likelihood alone would pick the complete graph


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("data", metavar="DATA.csv", help="complete discrete data: a CSV file with a header")
    parser.add_argument("--out", required=True, metavar="SPEC.yaml", help="write the learned spec here")
    parser.add_argument("--score", choices=SCORE_CHOICES, default="bic", help="the score searched (default bic)")
    parser.add_argument("--method", choices=("hill", "tabu", "pc"), default="tabu",
                        help="hill climbing, tabu search (which goes on from hill climbing's optimum), or the PC "
                             "algorithm's independence tests (default tabu)")
    parser.add_argument("--max-parents", type=int, metavar="K",
                        help="at most K parents per variable (pc: conditioning sets of at most K variables)")
    parser.add_argument("--require", action="append", default=[], metavar="'A->B'", help="an arc the network must "
                        "have (repeatable)")
    parser.add_argument("--forbid", action="append", default=[], metavar="'A->B'", help="an arc it must not have "
                        "(repeatable)")
    parser.add_argument("--variables", metavar="SPEC.yaml", help="take the variables and their domains from this "
                        "spec (each must be a column; other columns are left out); default: every column, its "
                        "domain its distinct values")
    parser.add_argument("--seed", type=int, default=0, help="the seed of the random order breaking ties (default 0)")
    parser.add_argument("--restarts", type=int, default=7,
                        help="hill, tabu: searches after the first, each breaking ties in its own order; the best "
                             "is kept (default 7)")
    parser.add_argument("--prior", choices=("laplace", "none", "bdeu"),
                        help="the tables' prior (default: bdeu with --score bdeu, else laplace)")
    parser.add_argument("--ess", type=float, default=1.0, help="BDeu's equivalent sample size (default 1)")
    group = parser.add_argument_group("pc and tabu")
    group.add_argument("--alpha", type=float, default=0.05, help="pc: the tests' significance level (default 0.05)")
    group.add_argument("--test", choices=("g", "chi2"), default="g", help="pc: G or Pearson's chi-square (default g)")
    group.add_argument("--tabu-length", type=int, default=10, help="tabu: moves kept tabu (default 10)")
    group.add_argument("--patience", type=int, default=10,
                       help="tabu: moves without a better network before it stops (default 10)")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr (shown on a terminal only)")


def run(args: argparse.Namespace) -> int:
    from ..api import load_any  # when the command runs, not when the parser is built
    from ..data import read_csv
    from ..files import atomic_write
    from ..learn.structure import StructureConfig, learn_structure, parse_arc
    from ..progress import Progress
    from ..roundtrip import spec_text

    config = StructureConfig(
        score=args.score, method=args.method, max_parents=args.max_parents, seed=args.seed, ess=args.ess,
        require=tuple(parse_arc(a, "--require") for a in args.require),
        forbid=tuple(parse_arc(a, "--forbid") for a in args.forbid), prior=args.prior, alpha=args.alpha,
        test=args.test, tabu_length=args.tabu_length, patience=args.patience, restarts=args.restarts)
    variables = load_any(args.variables, args.files, cache=args.cache).variables if args.variables else None
    data = read_csv(args.data, list(variables) if variables else None, "--variables", files=args.files)
    unit = "rounds of tests" if args.method == "pc" else "moves"
    with Progress("bprog structure", unit=unit, enabled=False if args.quiet else None) as bar:
        found = learn_structure(data, config, variables, bar)
    atomic_write(args.out, spec_text(found.program, header=f"learned by `bprog structure` from {args.data}: "
                                                            f"{found.describe()}"))
    print(f"learned {found.describe()}")
    print(f"wrote {args.out}")
    return 0


COMMAND = Command("structure", "learn a network's structure and tables from data (CSV) and write the spec",
                  configure, run)
