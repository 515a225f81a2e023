"""Learning through missing cells and latent variables: expectation-maximisation on the spec's own forms.

::

    learned = bprog.learn(program, "log.csv", missing="em")               # empty cells, NA and ? are missing
    learned = bprog.learn(program, "log.csv", missing="em", latent=["H"], restarts=5, seed=1)

Each iteration's E step (:mod:`.estep`) gives every learned term its expected
sufficient statistics under the current program; the M step is each term's
own ``finalize`` (tables with their prior, gaussians per cell with their
floor and tied covariance). The first E step runs on the program whose
learned terms are uniform (every cell unseen); with latent variables, and on
every restart after the first, its posteriors are reweighted at random
(seeded) so that the latent values can tell themselves apart.

EM climbs the objective: the observed-data log-likelihood, plus, for a table
learned with a Dirichlet pseudo-count alpha, ``alpha * sum log P`` of its
entries (the log-prior its closed form maximises along with the counts).
With ``prior: none`` the objective is the log-likelihood. It stops when the
objective's relative change falls under ``tol``, or after ``iterations``
M steps; with nothing hidden at all the first M step is the closed form.
A restart's result is kept when its objective is the best so far.
"""

from __future__ import annotations

import shutil
import tempfile
import weakref
from concurrent.futures import Executor
from pathlib import Path
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any, Callable, Iterable, Iterator, Sequence

import numpy as np

from ..data import Data, DataLike, Purpose, as_data
from ..errors import DataError
from .config import LearnConfig
from .estep import chunk_statistics
from .etask import ChunkResult, EStepTask, ImpossibleRow
from .fit import learner_for
from .forms import EMSummary
from .missing import MISSING_SYMBOLS, check_not_all_missing, coded
from .program import Learning, learning

if TYPE_CHECKING:
    from ..program import Program

CHUNK_ROWS = 1 << 14
SPILL_CELLS = 1 << 25  # coded cells kept in memory (64 MiB); the later chunks go to a temporary folder
WINDOW = 4  # chunks in flight on an executor


@dataclass(frozen=True)
class EMSettings:
    """``latent``: variables without a column; ``tol``: relative change of the objective at which to stop;
    ``iterations``: most M steps; ``restarts`` runs from ``seed``; ``symbols``: text cells that are missing."""

    latent: tuple[str, ...] = ()
    restarts: int = 1
    seed: int = 0
    tol: float = 1e-6
    iterations: int = 500
    chunk_rows: int = CHUNK_ROWS
    symbols: tuple[str, ...] = MISSING_SYMBOLS

    def __post_init__(self) -> None:
        for name, value, low in (("restarts", self.restarts, 1), ("iterations", self.iterations, 1),
                                 ("chunk_rows", self.chunk_rows, 1)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
                raise DataError(f"EM: {name} must be a whole number >= {low}, got {value!r}")
        if not isinstance(self.tol, (int, float)) or not 0 <= self.tol < 1:
            raise DataError(f"EM: the tolerance is a relative change in [0, 1), got {self.tol!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise DataError(f"EM: the seed is a whole number >= 0, got {self.seed!r}")


def settings_for(program: "Program", **given) -> EMSettings:
    """EM settings from keywords; ``latent`` defaults to the spec's ``learn: {latent: [...]}``."""
    known = set(EMSettings.__dataclass_fields__)
    unknown = sorted(set(given) - known)
    if unknown:
        raise DataError(f"EM: unknown setting {unknown[0]!r}; valid: {', '.join(sorted(known))}")
    latent = given.get("latent") or spec_latent(program)
    given["latent"] = (latent,) if isinstance(latent, str) else tuple(latent)
    if "symbols" in given:
        given["symbols"] = tuple(given["symbols"])
    return EMSettings(**given)


def spec_latent(program: "Program") -> tuple[str, ...]:
    """The latent variables the spec declares (``learn: {latent: [...]}``)."""
    return tuple(program.extras.get("learn", {}).get("latent", ()))


@dataclass(frozen=True)
class EMResult:
    """The learned program, how its run ended, and the trace of every run: (restart, iteration, loglik,
    objective) per iteration."""

    program: "Program"
    summary: EMSummary
    trace: tuple[tuple[int, int, float, float], ...] = field(default=())


@dataclass(frozen=True, eq=False)
class CodedData:
    """The rows as codes (see :mod:`.missing`) in chunks, with the columns' variables and where rows came from."""

    columns: tuple[str, ...]
    chunks: tuple[np.ndarray, ...]
    sources: tuple[str, ...]
    locate: Callable[[int], str]
    spill: object = None  # what keeps spilled chunks on disk while the data lives

    @property
    def missing(self) -> int:
        return int(sum((c < 0).sum() for c in self.chunks))

    def starts(self) -> list[int]:
        return list(np.cumsum([0] + [len(c) for c in self.chunks])[:-1])


def em(program: "Program", data: DataLike | CodedData, terms: Sequence[str] | None = None,
       settings: EMSettings = EMSettings(), executor: Executor | None = None) -> EMResult:
    """The chosen terms of ``program`` learned by EM from ``data`` (a CSV path, Data, arrays or coded chunks)."""
    if not settings.latent:
        settings = replace(settings, latent=spec_latent(program))
    session = learning(program, terms)
    check_learners(session)
    check_latent(program, session, settings.latent)
    columns = data_columns(session, settings.latent)
    coded_data = data if isinstance(data, CodedData) else code_data(
        program, as_data(data, columns, session.purpose()), columns, session.purpose(), settings)
    best: tuple | None = None
    trace: list[tuple[int, int, float, float]] = []
    for restart in range(settings.restarts):
        run = _run(session, coded_data, settings, restart, executor)
        trace += [(restart, k, loglik, objective) for k, loglik, objective in run[3]]
        if best is None or run[2] > best[2]:
            best = run
    if best is None:
        raise DataError("EM: restarts must be a whole number >= 1")  # EMSettings checks it: never reached
    learned, summary = _finished(session, best, coded_data, settings)
    return EMResult(learned, summary, tuple(trace))


def code_data(program: "Program", data: Data, columns: Sequence[str], purpose: Purpose, settings: EMSettings
              ) -> CodedData:
    data.require(list(columns), purpose)
    variables = [program.variable(n) for n in columns]
    codes = coded(data, variables, settings.symbols)
    check_not_all_missing(codes, data.source, columns)
    step = settings.chunk_rows
    chunks = tuple(codes[i:i + step] for i in range(0, len(codes), step))
    return CodedData(tuple(columns), chunks, (data.source,), data.locate)


def code_chunks(program: "Program", parts: Iterable[Data], columns: Sequence[str], symbols: Sequence[str],
                sources: Sequence[str]) -> CodedData:
    """Coded data from chunks read one at a time (only their codes are kept, two bytes a cell; past
    SPILL_CELLS cells, in a temporary folder, mapped back a chunk at a time as the E step reads it)."""
    variables = [program.variable(n) for n in columns]
    chunks, locators, spill, cells, observed = [], [], Spill(), 0, False
    for part in parts:
        codes = coded(part, variables, symbols)
        observed = observed or bool((codes >= 0).any())
        cells += codes.size
        chunks.append(spill.keep(codes) if cells > SPILL_CELLS else codes)
        locators.append((part.locate, part.rows))
    if not observed:
        check_not_all_missing(np.full((1, 1), -1), ", ".join(sources), columns)
    return CodedData(tuple(columns), tuple(chunks), tuple(sources), ChunkLocator(tuple(locators)), spill)


class Spill:
    """A temporary folder of coded chunks, removed with the data that maps them."""

    def __init__(self) -> None:
        self._folder: Path | None = None
        self._count = 0

    def keep(self, codes: np.ndarray) -> np.ndarray:
        if self._folder is None:
            self._folder = Path(tempfile.mkdtemp(prefix="bprog-em-"))
            weakref.finalize(self, shutil.rmtree, self._folder, ignore_errors=True)
        path = self._folder / f"{self._count}.npy"
        self._count += 1
        np.save(path, codes)
        return np.load(path, mmap_mode="r")


@dataclass(frozen=True)
class ChunkLocator:
    """Row r of the concatenated chunks, named by its chunk's own locator."""

    parts: tuple[tuple[Callable[[int], str], int], ...]

    def __call__(self, row: int) -> str:
        for locate, rows in self.parts:
            if row < rows:
                return locate(row)
            row -= rows
        return f"row {row}"


def check_learners(session: Learning) -> None:
    for term in session.terms:
        config = term.learner.config
        if config.lag is not None or config.trim:
            what = "lagged" if config.lag is not None else "trim"
            raise DataError(f"{term.learner.scope.text()}: {what} does not go with EM (missing: em); learn that "
                            "term from complete records (--term chooses the others)")


def data_columns(session: Learning, latent: Sequence[str]) -> list[str]:
    """The variables the learned terms read, but the latent ones: one column each."""
    return [n for n in session.raw_columns() if n not in latent]


def check_latent(program: "Program", session: Learning, latent: Sequence[str]) -> None:
    """Each latent variable is a variable of the program that a learned term reads and the data has no column of."""
    read = set(session.raw_columns())
    for name in latent:
        if name not in program.variables:
            raise DataError(f"latent {name!r} is not a variable of program {program.name!r}; variables: "
                            f"{', '.join(program.variables)}")
        if name not in read:
            raise DataError(f"latent {name!r} is read by none of the terms learned ({session.purpose()}); "
                            "there is nothing to learn about it")
    twice = sorted({n for n in latent if list(latent).count(n) > 1})
    if twice:
        raise DataError(f"latent {twice[0]!r} is named twice")
    if not data_columns(session, latent):
        raise DataError(f"the terms learned ({session.purpose()}) read no column, only latent {' '.join(latent)}; "
                        "learn them with terms that read the data")


def check_latent_columns(latent: Sequence[str], header: Sequence[str], source: str) -> None:
    for name in latent:
        if name in header:
            raise DataError(f"{source}: latent {name!r} has a column in the data; a latent variable is one that "
                            f"is never observed (drop --latent {name}, or learn through its missing cells)")


def _run(session: Learning, data: CodedData, settings: EMSettings, restart: int, executor: Executor | None
         ) -> tuple:
    """One run of EM: (program, forms, objective, trace, iterations, converged, loglik)."""
    program = _uniform_start(session)
    randomised = bool(settings.latent) or restart > 0
    seed = (settings.seed, restart) if randomised else None
    result = e_step(program, session, data, settings.latent, seed, executor)
    hidden = data.missing > 0 or bool(settings.latent)
    trace, previous, k = [], None, 1
    while True:
        forms = m_step(session, result)
        program = session.program.replace_terms(forms)
        result = e_step(program, session, data, settings.latent, None, executor)
        objective = result.loglik + log_prior(session, forms)
        trace.append((k, result.loglik, objective))
        converged = not hidden or (previous is not None and abs(objective - previous) <= settings.tol * abs(previous))
        if converged or k >= settings.iterations:
            return program, forms, objective, tuple(trace), k, converged, result.loglik
        previous, k = objective, k + 1


def _uniform_start(session: Learning) -> "Program":
    """The program with every learned term as it is learned from no data (each cell unseen, so uniform)."""
    forms = {}
    for term in session.terms:
        config: LearnConfig = term.learner.config
        learner: Any = learner_for(term.learner.scope, replace(config, unseen="uniform", pool=()))
        forms[term.index] = learner.finalize(learner.empty())
    return session.program.replace_terms(forms)


def e_step(program: "Program", session: Learning, data: CodedData, latent: Sequence[str],
           seed: tuple[int, ...] | None, executor: Executor | None) -> ChunkResult:
    """Every chunk's statistics and log-likelihood, merged in chunk order (on ``executor`` if given)."""
    task = EStepTask(data.columns, tuple(latent), tuple(t.learner for t in session.terms), seed)
    parts = _chunk_results(program, task, data, executor)
    total = next(parts)
    for part in parts:
        total = total.merge(part)
    return total


def _chunk_results(program: "Program", task: EStepTask, data: CodedData, executor: Executor | None
                   ) -> Iterator[ChunkResult]:
    starts = data.starts()
    try:
        if executor is None:
            for number, (chunk, start) in enumerate(zip(data.chunks, starts)):
                yield chunk_statistics(program, task, chunk, number, start)
            return
        shipped = program.replace_terms({})  # without this process's compiled questions
        pending = []
        for number, (chunk, start) in enumerate(zip(data.chunks, starts)):
            pending.append(executor.submit(chunk_statistics, shipped, task, chunk, number, start))
            if len(pending) >= WINDOW:
                yield pending.pop(0).result()
        for future in pending:
            yield future.result()
    except ImpossibleRow as exc:
        raise DataError(f"{data.locate(exc.row)}: {exc}") from None


def m_step(session: Learning, result: ChunkResult) -> dict:
    sources = tuple(dict.fromkeys(s for t in session.terms for s in t.sources)) or ()
    return {t.index: t.learner.finalize(stats, sources) for t, stats in zip(session.terms, result.stats)}


def log_prior(session: Learning, forms: dict) -> float:
    """The log-prior term of the objective: alpha * sum log P over each table learned with alpha > 0."""
    total = 0.0
    for term in session.terms:
        config = term.learner.config
        if config.family == "table" and config.alpha > 0:
            with np.errstate(divide="ignore"):
                total += config.alpha * float(np.log(forms[term.index].probs).sum())
    return total


def _finished(session: Learning, best: tuple, data: CodedData, settings: EMSettings) -> tuple["Program", EMSummary]:
    _, forms, _, _, iterations, converged, loglik = best
    summary = EMSummary(iterations, loglik, converged, settings.tol, data.missing, tuple(settings.latent),
                        settings.restarts)
    marked = {}
    for index, form in forms.items():
        provenance = replace(form.provenance, sources=data.sources, em=summary)
        marked[index] = replace(form, provenance=provenance)
    return session.program.replace_terms(marked), summary
