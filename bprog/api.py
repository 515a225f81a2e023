"""The composition root: the one module that assembles bprog.

It registers every form kind (the basic ones, ``learn`` and ``question``), the
spec sections the layers add (``map:``) and the ``compose`` reader, and the
loaders of Bayesian-network files; :func:`load`, :func:`read_spec` and
:func:`load_any` read through that assembly. Every other module imports only
downward (``python -m bprog.tools.layers`` checks it); the package's public
names (``bprog.load``, ``bprog.Program``, ...) are these, resolved on first use.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Iterable

from .data import Data, as_data, iter_csv, read_csv
from .distribution import ConditionalTable, Distribution
from .errors import (BprogError, DataError, EvidenceError, FileError, ImpossibleEvidence, LimitError, QuestionError,
                     SpecError)
from .files import FilePolicy, atomic_write
from .forms import Form, FormRegistry, Scope, basic_registry
from .learn import Comparison, Lag, Learning, NotLearnedError, Score, compare, lagged, learn, learning, score
from .learn.builder import build_learn
from .limits import DEFAULT_LIMITS, Limits
from .loading import load_any as _load_any
from .maps import BayesFilter, BayesianMap, abstract, superpose
from .maps.compose import read_compose
from .maps.section import read_map_section
from .maps.subquestion import build_question
from .program import Program
from .question import Question
from .spec import Assembly
from .spec import load as _load
from .spec import read_spec as _read_spec
from .variables import Variable
from .yamlsrc import LMap, load_yaml

NETWORK_SUFFIXES = (".bif", ".bifxml", ".xmlbif", ".net", ".uai", ".dsl", ".xdsl")


def default_registry() -> FormRegistry:
    """A fresh registry of every form kind a spec may use."""
    registry = basic_registry()
    registry.register("learn", build_learn)
    registry.register("question", build_question)
    return registry


def _network(path: Path, *, files: FilePolicy, referrer: Any = None) -> Program:
    # Network files go through pgmpy's and pyAgrum's readers (extra bprog[interop]), imported only when used.
    from .interop.files import load_network

    return load_network(path, files=files, referrer=referrer)


def _compressed(path: Path, *, files: FilePolicy, referrer: Any = None) -> Program:
    from .interop.files import load_compressed  # NAME.bif.gz, as pgmpy ships its example networks

    return load_compressed(path, files=files, referrer=referrer)


ASSEMBLY = Assembly(default_registry(), {"map": read_map_section}, read_compose,
                    {**dict.fromkeys(NETWORK_SUFFIXES, _network), ".gz": _compressed})


def load(path: str | Path, *, allow_paths: Iterable[str | os.PathLike[str]] = (), limits: Limits | None = None,
         memory: int | str | None = None) -> Program:
    """Load a spec file into a :class:`Program` (see :func:`bprog.spec.load` for the options)."""
    return _load(path, ASSEMBLY, allow_paths=allow_paths, limits=limits, memory=memory)


def read_spec(text: str, source: str = "<string>", directory: Path | None = None, *,
              allow_paths: Iterable[str | os.PathLike[str]] = (), limits: Limits | None = None) -> Program:
    """Build a program from spec text (see :func:`bprog.spec.read_spec`)."""
    return _read_spec(text, source, directory, ASSEMBLY, allow_paths=allow_paths, limits=limits)


def load_any(path: str | Path, files: FilePolicy | None = None, referrer: tuple[str, int | None] | None = None,
             memory: int | str | None = None) -> Program:
    """The program in ``path``: a spec, or a network file pgmpy or pyAgrum reads."""
    return _load_any(path, files, referrer, memory, ASSEMBLY)


__all__ = [
    "ASSEMBLY", "BayesFilter", "BayesianMap", "BprogError", "Comparison", "ConditionalTable", "DEFAULT_LIMITS", "Data", "DataError",
    "Distribution", "EvidenceError", "FileError", "FilePolicy", "Form", "FormRegistry", "ImpossibleEvidence", "LMap",
    "Lag", "Learning", "LimitError", "Limits", "NotLearnedError", "Program", "Question", "QuestionError", "Scope",
    "Score", "SpecError", "Variable", "abstract", "as_data", "atomic_write", "compare", "default_registry", "iter_csv",
    "lagged", "learn", "learning", "load", "load_any", "load_yaml", "read_csv", "read_spec", "score", "superpose",
]
