"""bprog: declarative Bayesian programming.

Write a Bayesian program as a YAML spec, then ask it any question
P(Search | Known) exactly::

    import bprog
    prog = bprog.load("specs/examples/sprinkler.yaml")
    prog.ask("P(Rain | Wet=wet)").best()

The public names come from the composition root, :mod:`bprog.api`, and the
network converters from :mod:`bprog.interop` (they need the optional extra
``bprog[interop]``), each loaded on first use: ``import bprog`` itself
imports nothing, so a command that needs little (``bprog ask`` on a cached
spec) loads little. ``bprog.learn`` is the learning function, though a
subpackage has that name too (see ``_Package``).
"""

import sys
import types

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (type checkers take it as true)
if TYPE_CHECKING:  # what a type checker sees: the names as __getattr__ gives them (never imported at run time)
    from .api import (DEFAULT_LIMITS, BayesFilter, BayesianMap, BprogError, Comparison, ConditionalTable, Data,
                      DataError, Distribution, EvidenceError, FileError, FilePolicy, Form, FormRegistry,
                      ImpossibleEvidence, Lag, Learning, LimitError, Limits, LMap, NotLearnedError, Program,
                      Question, QuestionError, Scope, Score, SpecError, Variable, abstract, as_data, atomic_write,
                      compare, default_registry, iter_csv, lagged, learn, learning, load, load_any, load_yaml,
                      read_csv, read_spec, score, superpose)
    from .api import StructureConfig, learn_structure, structure_score
    from .interop import example_network, from_pgmpy, from_pyagrum, to_pgmpy, to_pyagrum

_INTEROP = ("example_network", "from_pgmpy", "from_pyagrum", "to_pgmpy", "to_pyagrum")

__all__ = [
    "BprogError", "ConditionalTable", "DataError", "Distribution", "EvidenceError", "FileError", "Form", "FormRegistry",
    "DEFAULT_LIMITS", "FilePolicy", "LimitError", "Limits", "atomic_write",
    "ImpossibleEvidence", "Program", "Question", "QuestionError", "Scope", "SpecError", "Variable",
    "default_registry", "load", "load_any", "read_spec",
    "Comparison", "Data", "Lag", "Learning", "NotLearnedError", "Score", "as_data", "compare", "iter_csv", "lagged",
    "learn", "learning", "BayesFilter", "BayesianMap", "abstract", "superpose", "read_csv", "score", "LMap", "load_yaml",
    "StructureConfig", "learn_structure", "structure_score",
    *_INTEROP,
]
_API = frozenset(__all__) - set(_INTEROP) - {"learn"}


def __getattr__(name: str):
    if name in _API:
        from . import api

        value = getattr(api, name)
        globals()[name] = value  # found once; later lookups do not come here
        return value
    if name in _INTEROP or name == "interop":
        import bprog.interop as interop  # not "from . import": that asks this hook for the name again

        return interop if name == "interop" else getattr(interop, name)
    raise AttributeError(f"module 'bprog' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(__all__)


class _Package(types.ModuleType):
    """The module ``bprog``, whose ``learn`` is always the learning function.

    When the subpackage ``bprog.learn`` is first imported, the import system
    sets the attribute ``learn`` of ``bprog`` to it; that assignment is set
    aside here, so ``bprog.learn(program, data)`` works whichever of the two
    was loaded first (``from bprog.learn import ...`` still finds the subpackage
    in ``sys.modules``). Any other assignment (a test's monkeypatch) holds.
    """

    @property
    def learn(self):
        chosen = self.__dict__.get("_learn")
        if chosen is not None:
            return chosen
        from .api import learn

        return learn

    @learn.setter
    def learn(self, value) -> None:
        if isinstance(value, types.ModuleType) and value.__name__ == f"{__name__}.learn":
            return  # the subpackage, recorded by the import system: bprog.learn stays the function
        self.__dict__["_learn"] = value


sys.modules[__name__].__class__ = _Package
