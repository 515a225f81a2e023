"""bprog: declarative Bayesian programming.

Write a Bayesian program as a YAML spec, then ask it any question
P(Search | Known) exactly::

    import bprog
    prog = bprog.load("specs/examples/sprinkler.yaml")
    prog.ask("P(Rain | Wet=wet)").best()

The public names come from the composition root, :mod:`bprog.api` (which also
binds ``bprog.learn`` to the learning function, the name of its subpackage too),
and the network converters from :mod:`bprog.interop`, loaded on first use (they
need the optional extra ``bprog[interop]``).
"""

from .api import *  # noqa: F401,F403  (the composition root; see __all__)
from .api import learn  # noqa: F401  (the function, not the subpackage bprog.learn)

_INTEROP = ("example_network", "from_pgmpy", "from_pyagrum", "to_pgmpy", "to_pyagrum")

__all__ = [
    "BprogError", "ConditionalTable", "DataError", "Distribution", "EvidenceError", "FileError", "Form", "FormRegistry",
    "DEFAULT_LIMITS", "FilePolicy", "LimitError", "Limits", "atomic_write",
    "ImpossibleEvidence", "Program", "Question", "QuestionError", "Scope", "SpecError", "Variable",
    "default_registry", "load", "load_any", "read_spec",
    "Comparison", "Data", "Lag", "Learning", "NotLearnedError", "Score", "as_data", "compare", "iter_csv", "lagged",
    "learn", "learning", "BayesFilter", "BayesianMap", "abstract", "superpose", "read_csv", "score", "LMap", "load_yaml",
    *_INTEROP,
]


def __getattr__(name: str):
    if name in _INTEROP or name == "interop":
        import bprog.interop as interop  # not "from . import": that asks this hook for the name again

        return interop if name == "interop" else getattr(interop, name)
    raise AttributeError(f"module 'bprog' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)
