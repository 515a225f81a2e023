"""bprog: declarative Bayesian programming.

Write a Bayesian program as a YAML spec, then ask it any question
P(Search | Known) exactly::

    import bprog
    prog = bprog.load("specs/examples/sprinkler.yaml")
    prog.ask("P(Rain | Wet=wet)").best()
"""

from .distribution import ConditionalTable, Distribution
from .errors import (BprogError, DataError, EvidenceError, FileError, ImpossibleEvidence, LimitError, QuestionError,
                     SpecError)
from .files import FilePolicy, atomic_write
from .limits import DEFAULT_LIMITS, Limits
from .forms import Form, FormRegistry, Scope, default_registry
from .program import Program
from .question import Question
from .spec import load, read_spec
from .variables import Variable
from .data import Data, as_data, iter_csv, read_csv
from .learn import Comparison, Lag, Learning, NotLearnedError, Score, compare, lagged, learn, learning, score
from .maps import BayesianMap, abstract, superpose
from .yamlsrc import LMap, load_yaml

_INTEROP = ("example_network", "from_pgmpy", "from_pyagrum", "to_pgmpy", "to_pyagrum")


def __getattr__(name: str):
    # The interop converters load on first use (they need the optional extra bprog[interop]).
    if name in _INTEROP or name == "interop":
        import importlib

        interop = importlib.import_module(".interop", __name__)
        return interop if name == "interop" else getattr(interop, name)
    raise AttributeError(f"module 'bprog' has no attribute {name!r}")

__all__ = [
    "BprogError", "ConditionalTable", "DataError", "Distribution", "EvidenceError", "FileError", "Form", "FormRegistry",
    "DEFAULT_LIMITS", "FilePolicy", "LimitError", "Limits", "atomic_write",
    "ImpossibleEvidence", "Program", "Question", "QuestionError", "Scope", "SpecError", "Variable",
    "default_registry", "load", "read_spec",
    "Comparison", "Data", "Lag", "Learning", "NotLearnedError", "Score", "as_data", "compare", "iter_csv", "lagged",
    "learn", "learning", "BayesianMap", "abstract", "superpose", "read_csv", "score", "LMap", "load_yaml",
    *_INTEROP,
]
