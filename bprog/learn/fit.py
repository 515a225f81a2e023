"""One term: its learner, and learning it from one set of records."""

from __future__ import annotations

from typing import Any

from ..data import Data, to_indices
from ..forms.base import Form, Scope
from ..forms.gaussian import Gaussian
from ..forms.table import Table
from .config import LearnConfig, default_config
from .forms import LEARNED_FORMS, Unlearned
from .gaussian import GaussianLearner
from .table import TableLearner

TermLearner = TableLearner | GaussianLearner
EMPTY_HINT = " (to learn through missing cells: bprog learn --missing em, or bprog.learn(..., missing='em'))"


def learner_for(scope: Scope, config: LearnConfig) -> TermLearner:
    if config.family == "table":
        return TableLearner(scope, config)
    return GaussianLearner(scope, config)


def config_of(form: Form) -> LearnConfig | None:
    """How a term would be learned: its ``learn`` settings, or the defaults of a plain table/gaussian."""
    if isinstance(form, Unlearned):
        return form.config
    if isinstance(form, LEARNED_FORMS):
        return form.provenance.config
    if isinstance(form, Table):
        return default_config("table")
    if isinstance(form, Gaussian) and all(v.numeric for v in form.scope.left):
        return default_config("gaussian")
    return None


def accumulate(learner: TermLearner, stats: Any, records: Data) -> Any:
    """Add the records' rows to the statistics (checking columns and domains)."""
    variables = learner.scope.variables
    records.require([v.name for v in variables], learner.scope.text())
    return learner.accumulate(stats, to_indices(records, variables, EMPTY_HINT))


def fit(learner: TermLearner, records: Data) -> Form:
    """The term learned from these records alone."""
    return learner.finalize(accumulate(learner, learner.empty(), records), (records.source,))
