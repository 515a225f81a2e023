"""Forms of learnable terms: declared but not yet learned, and learned from data.

A learned term is an ordinary :class:`~bprog.forms.Table` or
:class:`~bprog.forms.Gaussian` (it saves as ``table``/``gaussian`` with numbers)
that also remembers how it was learned: the settings, the data and the number
of samples in each Right configuration. ``comment`` gives that as text, which
:func:`bprog.roundtrip.spec_text` writes above the term in a saved spec.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..errors import BprogError
from ..forms.base import Form, Scope
from ..forms.gaussian import Gaussian
from ..forms.table import Table
from .config import LearnConfig

MAX_COMMENT_ROWS = 60


class NotLearnedError(BprogError):
    """A question needs a term that is declared ``learn`` but has no data yet."""


@dataclass(frozen=True, eq=False)
class Unlearned(Form):
    """A term declared ``learn`` without data: loading works, answering a question that needs it does not."""

    kind = "learn"
    scope: Scope
    config: LearnConfig
    source: str | None = None  # where the term is declared (the spec and line), for the error
    line: int | None = None

    def compute_log_table(self) -> np.ndarray:
        term = self.scope.text()
        raise NotLearnedError(
            f"{term} must be learned before it can be used: give it data in the spec "
            f"(learn: {{form: {self.config.family}, data: FILE.csv}}), run `bprog learn SPEC --data FILE.csv`, "
            f"or call bprog.learn(program, data)", self.source, self.line)

    def to_spec(self) -> Any:
        return {"learn": self.config.to_spec()}


@dataclass(frozen=True)
class Provenance:
    """How a term was learned; ``cell_counts`` has one entry per Right configuration."""

    config: LearnConfig
    sources: tuple[str, ...]
    rows: int
    cell_counts: np.ndarray
    trimmed: int = 0  # samples left out by ``trim`` (gaussians)
    em: "EMSummary | None" = None  # learned by EM (missing cells or latent variables): how it ended


@dataclass(frozen=True)
class EMSummary:
    """How an EM run ended: its M steps, the observed-data log-likelihood of the result, and whether the
    relative change of the objective fell under ``tol`` (else it stopped at its iteration limit)."""

    iterations: int
    loglik: float
    converged: bool
    tol: float
    missing: int = 0  # missing cells in the data
    latent: tuple[str, ...] = ()
    restarts: int = 1

    def text(self) -> str:
        ending = f"converged (relative change < {self.tol:g})" if self.converged else "not converged"
        hidden = [f"{self.missing} missing cells"] if self.missing else []
        hidden += [f"latent {' '.join(self.latent)}"] if self.latent else []
        restarts = f", best of {self.restarts} restarts" if self.restarts > 1 else ""
        return (f"by EM ({', '.join(hidden) or 'nothing hidden'}{restarts}): {self.iterations} iterations, "
                f"final log-likelihood {self.loglik:.6f}, {ending}")


@dataclass(frozen=True, eq=False)
class LearnedTable(Table):
    provenance: Provenance

    @property
    def comment(self) -> str:
        return provenance_comment(self.scope, self.provenance)

    def verify(self) -> None:
        self.verify_all([self])

    @classmethod
    def verify_all(cls, forms: Sequence[Form]) -> None:
        super().verify_all(forms)
        for form in forms:
            verify_provenance(form.scope, getattr(form, "provenance", None))


@dataclass(frozen=True, eq=False)
class LearnedGaussian(Gaussian):
    provenance: Provenance

    @property
    def comment(self) -> str:
        return provenance_comment(self.scope, self.provenance)

    def verify(self) -> None:
        super().verify()
        verify_provenance(self.scope, self.provenance)


LEARNED_FORMS = (LearnedTable, LearnedGaussian)


def verify_provenance(scope: Scope, prov: Any) -> None:
    """ValueError unless ``prov`` is a provenance whose counts are counts, one per Right configuration."""
    counts = getattr(prov, "cell_counts", None)
    if (not isinstance(prov, Provenance) or not isinstance(counts, np.ndarray) or counts.dtype.kind not in "iu"
            or counts.size != math.prod(v.card for v in scope.right) or (counts.size and counts.min() < 0)
            or type(prov.rows) is not int or prov.rows < 0):
        raise ValueError(f"the provenance of {scope.text()} is not one learning writes")


def provenance_comment(scope: Scope, prov: Provenance) -> str:
    """``learned (table, prior laplace, ...) from log.csv: 500 rows`` and the samples per cell."""
    sources = ", ".join(dict.fromkeys(prov.sources)) or "(no data)"
    lines = [f"learned ({prov.config.describe()}) from {sources}: {prov.rows} rows"]
    if prov.em is not None:
        lines.append(prov.em.text())
    if prov.config.trim:
        lines.append(f"trimmed {prov.trimmed} of {int(prov.cell_counts.sum())} samples "
                     f"(farther than trim from their cell's median)")
    lines += cell_count_lines(scope, prov.cell_counts)
    empty = int((prov.cell_counts == 0).sum())
    if empty:
        unseen = f"pooled over {' '.join(prov.config.pool)}" if prov.config.pool else prov.config.unseen
        lines.append(f"{empty} cells without data (unseen: {unseen})")
    return "\n".join(lines)


def cell_count_lines(scope: Scope, counts: np.ndarray) -> list[str]:
    right = scope.right
    if not right:
        return []
    last = right[-1]
    head = f"samples per cell, over {last.name} = {', '.join(map(str, last.values))}:"
    if len(right) == 1:
        return [f"{head} {' '.join(map(_count, counts))}"]
    rows = []
    for combo in itertools.product(*(range(v.card) for v in right[:-1])):
        label = " ".join(f"{v.name}={v.values[i]}" for v, i in zip(right, combo))
        rows.append(f"  {label}: {' '.join(map(_count, counts[combo]))}")
    if len(rows) > MAX_COMMENT_ROWS:
        rows = rows[:MAX_COMMENT_ROWS] + [f"  ... ({len(rows) - MAX_COMMENT_ROWS} more lines)"]
    return [head] + rows


def _count(count: float) -> str:
    """A cell's samples: a whole number, or an expected count (EM) to one decimal."""
    return str(int(count)) if float(count).is_integer() else f"{count:.1f}"
