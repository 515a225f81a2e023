"""Model comparison: score learned programs on data, by log-likelihood and BIC.

``score(program, data, question)`` is the log-likelihood of the records under
the program -- ``sum_rows log P(search = row | known = row)`` for a question
``P(search | known)``, or ``sum_rows log P(all variables = row)`` without one --
with natural logarithms. Its BIC score is ``loglik - params * ln(N) / 2`` for
N records (higher is better; -2 times it is the textbook BIC), where
``params`` counts the free parameters of the program's forms: (K - 1) per cell
of a table with K Left configurations; for a k-dimensional gaussian, k per
cell for the means and k(k+1)/2 per cell for the covariances, either counted
once when it is the same in every cell (a tied covariance, or one written once
in the spec); none for uniform and deterministic forms.

Score held-out data (not the data the programs learned from) to compare
generalisation; BIC is meant for the training data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np

from ..data import Data, DataLike, as_data, to_indices
from ..errors import DataError, ImpossibleEvidence, QuestionError
from ..forms.base import Form
from ..forms.deterministic import Deterministic
from ..forms.gaussian import Gaussian
from ..forms.table import Table
from ..forms.uniform import Uniform
from ..variables import product_size

if TYPE_CHECKING:
    from ..program import Program

BATCH_ROWS = 1 << 15


@dataclass(frozen=True)
class Score:
    """How well one program explains some records: its log-likelihood (natural logs) and BIC score.

    :param name: the candidate's name.
    :param question: the question scored, as text (``P(Rot | Dir Prox)``), or the joint.
    :param records: how many records were scored.
    :param loglik: the sum of their log-likelihoods.
    :param params: the program's free parameters (see the module's doc).
    :param notes: what the count had to assume (a term whose parameters are not counted).
    """

    name: str
    question: str
    records: int
    loglik: float
    params: int
    notes: tuple[str, ...] = ()

    @property
    def mean_loglik(self) -> float:
        """The log-likelihood per record (NaN for no records)."""
        return self.loglik / self.records if self.records else float("nan")

    @property
    def bic(self) -> float:
        """``loglik - params * ln(records) / 2``: higher is better."""
        return self.loglik - self.params * math.log(max(self.records, 1)) / 2

    def to_json(self) -> dict[str, Any]:
        """The score as a JSON object (what ``bprog compare --json`` prints for it).

        :returns: its fields, and ``mean_loglik`` and ``bic``.
        """
        return {"name": self.name, "question": self.question, "records": self.records, "loglik": self.loglik,
                "mean_loglik": self.mean_loglik, "params": self.params, "bic": self.bic, "notes": list(self.notes)}


@dataclass(frozen=True)
class Comparison:
    """Programs scored on the same records (:func:`compare`), and the best of them by each measure.

    :param scores: one :class:`Score` per candidate, in the order given.
    :param columns: the headings of :meth:`table`.
    :raises DataError: if there are no scores.
    """

    scores: tuple[Score, ...]
    columns: tuple[str, ...] = field(default=("candidate", "records", "log-lik", "per record", "params", "BIC score"))

    def __post_init__(self) -> None:
        if not self.scores:
            raise DataError("nothing to compare: give at least one program")

    @property
    def best_loglik(self) -> Score:
        """The highest log-likelihood per record (the highest total when the records are the same)."""
        return max(self.scores, key=lambda s: s.mean_loglik)

    @property
    def best_bic(self) -> Score:
        """The highest BIC score."""
        return max(self.scores, key=lambda s: s.bic)

    def table(self) -> str:
        """The comparison as ``bprog compare`` prints it: a row per candidate, then the best of each measure.

        :returns: the lines of the table, joined.
        """
        rows = [[s.name, str(s.records), f"{s.loglik:.3f}", f"{s.mean_loglik:.4f}", str(s.params), f"{s.bic:.3f}"]
                for s in self.scores]
        lines = aligned([list(self.columns), *rows])
        lines.append(f"best by log-likelihood per record: {self.best_loglik.name}")
        lines.append(f"best by BIC: {self.best_bic.name}")
        lines += [f"note ({s.name}): {n}" for s in self.scores for n in s.notes]
        return "\n".join(lines)

    def to_json(self) -> dict[str, Any]:
        """The comparison as a JSON object: the scores and the best candidates' names.

        :returns: ``{"scores": [...], "best_loglik": name, "best_bic": name}``.
        """
        return {"scores": [s.to_json() for s in self.scores], "best_loglik": self.best_loglik.name,
                "best_bic": self.best_bic.name}


def aligned(rows: Sequence[Sequence[str]]) -> list[str]:
    """Rows of cells as lines of a table: the first column left-aligned, the others right-aligned."""
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    return ["  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(row, widths)))
            for row in rows]


def compare(programs: Mapping[str, Program], data: DataLike, question: str | None = None) -> Comparison:
    """Score every program on the same data; see :class:`Comparison` for the winners.

    :param programs: the candidates, by name.
    :param data: the records: a :class:`Data`, a mapping of columns, or a CSV file's path.
    :param question: the question to score (``"P(Rot | Dir Prox)"``, or the name of one of the programs'
        questions); None scores the joint distribution of every variable.
    :returns: one score per candidate.
    :raises DataError: if no program is given, or the records lack a column or hold a value outside a domain.
    :raises QuestionError: if the question is malformed or names a variable a program does not have.
    """
    records = as_data(data)
    return Comparison(tuple(score(p, records, question, name) for name, p in programs.items()))


def score(program: Program, data: DataLike, question: str | None = None, name: str | None = None) -> Score:
    """The log-likelihood of ``data`` under ``program`` (for ``question``, or the joint), with its BIC.

    :param program: the program scored.
    :param data: the records: a :class:`Data`, a mapping of columns, or a CSV file's path.
    :param question: the question to score; None scores the joint distribution of every variable.
    :param name: the name the score carries (default: the program's).
    :returns: the score.
    :raises DataError: if the records lack a column or hold a value outside a domain.
    :raises QuestionError: if the question is malformed or names a variable the program does not have.
    :raises ImpossibleEvidence: if a record has probability zero under the program.
    """
    records = as_data(data)
    params, notes = parameter_count(program)
    if question is None:
        loglik = joint_loglik(program, records)
        text = "P(" + " ".join(program.variables) + ")"
    else:
        search, known = _question_names(program, question)
        loglik = conditional_loglik(program, records, search, known)
        text = f"P({' '.join(search)} | {' '.join(known)})" if known else f"P({' '.join(search)})"
    return Score(name or program.name, text, records.rows, loglik, params, notes)


def joint_loglik(program: "Program", records: Data) -> float:
    variables = list(program.variables.values())
    records.require([v.name for v in variables], "the joint log-likelihood (or give a question)")
    idx = to_indices(records, variables)
    total = 0.0
    for form in program.terms:
        total += float(form.log_table[tuple(idx[n] for n in form.scope.names)].sum())
    return total


def conditional_loglik(program: "Program", records: Data, search: Sequence[str], known: Sequence[str]) -> float:
    records.require(list(search) + list(known), f"P({' '.join(search)} | {' '.join(known)})")
    s_vars = [program.variable(n) for n in search]
    k_vars = [program.variable(n) for n in known]
    idx = to_indices(records, s_vars + k_vars)
    question = program.question(search, known)
    flat = np.ravel_multi_index([idx[v.name] for v in s_vars], tuple(v.card for v in s_vars))
    total = 0.0
    for start in range(0, records.rows, BATCH_ROWS):
        rows = slice(start, start + BATCH_ROWS)
        values = {v.name: np.asarray(v.values)[idx[v.name][rows]] for v in k_vars}
        try:
            probs = question.batch(values)
        except ImpossibleEvidence as exc:
            where = records.locate(start + (exc.row or 0))
            raise DataError(f"{where}: the known values have probability 0 under the program ({exc})") from None
        picked = probs[np.arange(len(flat[rows])) if k_vars else 0, flat[rows]]
        with np.errstate(divide="ignore"):
            total += float(np.log(picked).sum())
    return total


def _question_names(program: "Program", question: str) -> tuple[tuple[str, ...], tuple[str, ...]]:
    parsed = program.parse(question)
    valued = [n for n, v in parsed.known if v is not None]
    if valued:
        raise QuestionError(f"{question!r}: a scoring question names variables only (the data gives the values); "
                            f"remove the value of {valued[0]}")
    for n in parsed.search + parsed.known_names:
        program.variable(n)
    return parsed.search, parsed.known_names


def parameter_count(program: "Program") -> tuple[int, tuple[str, ...]]:
    """The number of free parameters of the program's forms, and notes on forms it cannot count."""
    total, notes = 0, []
    for form in program.terms:
        count = form_parameters(form)
        if count is None:
            notes.append(f"{form.scope.text()}: cannot count the parameters of a {form.kind} form; counted as 0")
            count = 0
        total += count
    return total, tuple(notes)


def form_parameters(form: Form) -> int | None:
    cells = product_size(form.scope.right)
    if isinstance(form, Table):
        return (product_size(form.scope.left) - 1) * cells
    if isinstance(form, Gaussian):
        k = len(form.scope.left)
        means = 1 if form.shared_mean else cells
        covariances = 1 if form.shared_covariance else cells  # a tied covariance counts once
        return k * means + k * (k + 1) // 2 * covariances
    if isinstance(form, (Uniform, Deterministic)):
        return 0
    counted = getattr(form, "parameter_count", None)
    return int(counted) if counted is not None else None
