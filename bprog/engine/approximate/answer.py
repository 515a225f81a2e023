"""The answer an approximate method gives: probabilities and how far to trust them."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ApproximateAnswer:
    """P(Search | evidence) approximated, axes the searched variables (row-major over their domains).

    ``stderr`` (sampling methods): a standard error per probability, same shape
    as ``probs``. ``converged`` and ``change`` (lbp): whether the largest change of a
    message in the last iteration (after damping) fell below the tolerance, and that change.
    ``samples``: the samples the estimate averages (after burn-in for Gibbs).
    ``effective_samples``: Kish's effective sample size (importance), or the
    number of independent draws that would give Gibbs' standard errors.
    """

    probs: np.ndarray
    method: str
    stderr: np.ndarray | None = None
    converged: bool | None = None
    change: float | None = None
    samples: int | None = None
    effective_samples: float | None = None
