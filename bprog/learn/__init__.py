"""Identification: learning a spec's parametric forms from data.

One learner family per module (:mod:`.table`, :mod:`.gaussian`), each as
``accumulate`` (sufficient statistics of a batch) and ``finalize`` (a new
immutable form); :mod:`.program` learns the terms of a program;
:mod:`.lagged` builds (L_t, A, L_{t+lag}) records from a time series;
:mod:`.compare` scores learned programs on held-out data; :mod:`.structure` learns a network's structure.
"""

import types

# Two modules share their name with a function of theirs: imported now, so bprog.learn.compare and
# bprog.learn.lagged are the functions whichever module is imported first (as when this file imported all).
from .compare import Comparison, Score, compare, parameter_count, score
from .lagged import Lag, lagged

# The other names from their modules, on first use: the program cache reads a learned term's classes
# (.forms, .config) without loading the learners.
_HOMES = {
    "config": ("LearnConfig",),
    "forms": ("LearnedGaussian", "LearnedTable", "NotLearnedError", "Provenance", "Unlearned"),
    "gaussian": ("GaussianLearner", "GaussianStats"),
    "program": ("Learning", "choose_terms", "find_term", "learn", "learning"),
    "structure": ("Structure", "StructureConfig", "learn_structure", "structure_score"),
    "table": ("TableLearner", "TableStats"),
}
_HOME = {name: module for module, names in _HOMES.items() for name in names}


def __getattr__(name: str):
    module = _HOME.get(name)
    if module is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    found: types.ModuleType
    if module == "config":
        from . import config as found
    elif module == "forms":
        from . import forms as found
    elif module == "gaussian":
        from . import gaussian as found
    elif module == "program":
        from . import program as found
    elif module == "structure":
        from . import structure as found
    else:
        from . import table as found
    value = getattr(found, name)
    globals()[name] = value
    return value


__all__ = [
    "Comparison", "Score", "compare", "parameter_count", "score", "GaussianLearner", "GaussianStats", "Lag", "LearnConfig", "LearnedGaussian", "LearnedTable", "Learning",
    "NotLearnedError", "Provenance", "TableLearner", "TableStats", "Unlearned", "choose_terms", "find_term",
    "lagged", "learn", "learning", "Structure", "StructureConfig", "learn_structure", "structure_score",
]


def __dir__() -> list[str]:
    return sorted(__all__)
