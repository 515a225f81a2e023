"""The composition root: the one module that assembles bprog.

It registers every form kind (the basic ones, ``learn`` and ``question``), the
spec sections the layers add (``map:``) and the ``compose`` reader, and the
loaders of Bayesian-network files; :func:`load`, :func:`read_spec` and
:func:`load_any` read through that assembly. Every other module imports only
downward (``python -m bprog.tools.layers`` checks it); the package's public
names (``bprog.load``, ``bprog.Program``, ...) are these, resolved on first use.
"""

from __future__ import annotations

import importlib
import os
from pathlib import Path
from typing import Any, Iterable

from .cache.codec import Classes
from .distribution import ConditionalTable, Distribution
from .errors import (BprogError, DataError, EvidenceError, FileError, ImpossibleEvidence, LimitError, QuestionError,
                     SpecError)
from .files import FilePolicy, atomic_write
from .forms import Form, FormRegistry, Scope, Table, basic_registry
from .limits import DEFAULT_LIMITS, Limits
from .loading import load_any as _load_any
from .program import Program
from .question import Question
from .assembly import Assembly
from .variables import Variable

# Names of the layers above the reading floor and of the YAML reader, imported on first use (a spec taken from
# the program cache, as `bprog ask` on a cached spec does, never needs learning, the maps, CSV data or YAML):
# package -> its names here.
LAZY = {
    "learn": ("Comparison", "Lag", "Learning", "NotLearnedError", "Score", "compare", "lagged", "learn", "learning",
              "score", "StructureConfig", "learn_structure", "structure_score"),
    "maps": ("BayesFilter", "BayesianMap", "abstract", "superpose"),
    "data": ("Data", "as_data", "iter_csv", "read_csv"),
    "yamlsrc": ("LMap", "load_yaml"),
}
_LAZY_HOME = {name: package for package, names in LAZY.items() for name in names}


def __getattr__(name: str) -> Any:
    package = _LAZY_HOME.get(name)
    if package is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    # By name: "from . import learn" would find bprog.learn, the function, not the subpackage.
    value = getattr(importlib.import_module(f"{__package__}.{package}"), name)
    globals()[name] = value
    return value


NETWORK_SUFFIXES = (".bif", ".bifxml", ".xmlbif", ".net", ".uai", ".dsl", ".xdsl")


def default_registry() -> FormRegistry:
    """A fresh registry of every form kind a spec may use (``table``, ``gaussian``, ``uniform``,
    ``deterministic``, ``learn``, ``question``); register a kind of your own on it.

    :returns: a new :class:`FormRegistry`, shared with nothing.
    :raises: nothing.
    """
    registry = basic_registry()
    registry.register("learn", _build_learn)
    registry.register("question", _build_question)
    return registry


def asked_text(program: Program, text: str) -> str:
    """What ``text`` asks of ``program``: a map's named behaviour becomes its question (the maps are imported
    only for a program with map roles); any other text is left for the program to read."""
    if "map" not in program.extras:
        return text
    from .maps import named_question

    return named_question(program, text)


# The builders of the higher floors, each imported when a spec first needs it.
def _build_learn(scope: Scope, params: Any, ctx: Any) -> Form:
    from .learn.builder import build_learn

    return build_learn(scope, params, ctx)


def _build_question(scope: Scope, params: Any, ctx: Any) -> Form:
    from .maps.subquestion import build_question

    return build_question(scope, params, ctx)


def _map_section(program: Program, raw: Any, reader: Any, line: int | None) -> Program:
    from .maps.section import read_map_section

    return read_map_section(program, raw, reader, line)


def _compose(reader: Any) -> Program:
    from .maps.compose import read_compose

    return read_compose(reader)


# The classes of the other form families, learned terms and sub-questions a cached program may hold, by name:
# imported only when an entry names one (a cached program of tables, as `bprog ask` on a network reads, imports
# neither learning nor the other families).
LATER_CLASSES = tuple(f"bprog.{name}" for name in (
    "forms.deterministic.Deterministic", "forms.gaussian.Gaussian", "forms.uniform.Uniform",
    "forms.question.Reference", "forms.question.SubQuestion", "forms.question.SubQuestionCases",
    "learn.config.LearnConfig", "learn.forms.LearnedGaussian", "learn.forms.LearnedTable", "learn.forms.Provenance",
    "learn.forms.Unlearned", "learn.lagged.Lag"))


def _later_classes() -> tuple[type, ...]:
    from .forms.deterministic import Deterministic
    from .forms.gaussian import Gaussian
    from .forms.question import Reference, SubQuestion, SubQuestionCases
    from .forms.uniform import Uniform
    from .learn.config import LearnConfig
    from .learn.forms import LearnedGaussian, LearnedTable, Provenance, Unlearned
    from .learn.lagged import Lag

    return (Deterministic, Gaussian, Uniform, Reference, SubQuestion, SubQuestionCases, LearnConfig, LearnedGaussian,
            LearnedTable, Provenance, Unlearned, Lag)


def cacheable() -> Classes:
    """What a cached program may hold (bprog.cache): the forms a spec's own terms build, and the values in them."""
    return Classes((Scope, Table), LATER_CLASSES, _later_classes)


def _network(path: Path, *, files: FilePolicy, referrer: Any = None) -> Program:
    # Network files go through pgmpy's and pyAgrum's readers (extra bprog[interop]), imported only when used.
    from .interop.files import load_network

    return load_network(path, files=files, referrer=referrer)


def _compressed(path: Path, *, files: FilePolicy, referrer: Any = None) -> Program:
    from .interop.files import load_compressed  # NAME.bif.gz, as pgmpy ships its example networks

    return load_compressed(path, files=files, referrer=referrer)


ASSEMBLY = Assembly(default_registry(), {"map": _map_section}, _compose,
                    {**dict.fromkeys(NETWORK_SUFFIXES, _network), ".gz": _compressed}, cacheable)


def load(path: str | Path, *, allow_paths: Iterable[str | os.PathLike[str]] = (), limits: Limits | None = None,
         memory: int | str | None = None, cache: bool = True) -> Program:
    """Load a spec file into a :class:`Program`.

    The files the spec names (``data:``, ``spec:``, compose parts) must be in its folder or below, or in one
    of ``allow_paths`` (docs/security.md).

    :param path: the spec file (YAML).
    :param allow_paths: further folders the spec may name files in.
    :param limits: what may be read (default :data:`DEFAULT_LIMITS`).
    :param memory: its questions' budget: bytes, or ``"512M"``, ``"2G"`` (default 2 GiB).
    :param cache: False reads and builds the spec even if the program cache holds it (docs/loading.md).
    :returns: the program, immutable.
    :raises SpecError: if the spec is wrong (one located line: file, line, what is wrong, the valid choices).
    :raises FileError: if the spec or a file it names cannot be read, or is outside the allowed folders.
    :raises LimitError: if an input is larger than a limit.
    :raises DataError: if data a term learns from on load is unusable.
    """
    from .spec import load as load_spec  # the reader, when the first spec is loaded (not for a cached bprog ask)

    return load_spec(path, ASSEMBLY, allow_paths=allow_paths, limits=limits, memory=memory, cache=cache)


def read_spec(text: str, source: str = "<string>", directory: Path | None = None, *,
              allow_paths: Iterable[str | os.PathLike[str]] = (), limits: Limits | None = None) -> Program:
    """Build a program from spec text.

    :param text: the spec, as YAML text.
    :param source: the name its errors give it.
    :param directory: where the files it names are looked for (default: the working folder); they must be
        inside it or one of ``allow_paths``.
    :param allow_paths: further folders the spec may name files in.
    :param limits: what may be read (default :data:`DEFAULT_LIMITS`).
    :returns: the program.
    :raises SpecError: if the spec is wrong (located in ``source``).
    :raises FileError: if a file it names cannot be read or is outside the allowed folders.
    :raises LimitError: if an input is larger than a limit.
    """
    from .spec import read_spec as read_spec_text

    return read_spec_text(text, source, directory, ASSEMBLY, allow_paths=allow_paths, limits=limits)


def load_any(path: str | Path, files: FilePolicy | None = None, referrer: tuple[str, int | None] | None = None,
             memory: int | str | None = None, cache: bool = True) -> Program:
    """The program in ``path``: a spec, or a network file pgmpy or pyAgrum reads (``.bif``, ``.xmlbif``,
    ``.net``, ``.uai``, ``.xdsl``, or one of them gzip-compressed).

    :param path: the file.
    :param files: the file policy to read it with (default: that of :func:`load`, no further folders).
    :param referrer: the (file, line) of a spec that names this one: errors about opening it are located
        there.
    :param memory: its questions' budget: bytes, or ``"512M"``, ``"2G"``.
    :param cache: False reads and builds a spec even if the program cache holds it.
    :returns: the program.
    :raises SpecError: if a spec is wrong, or the file's kind is not one of those above.
    :raises FileError: if the file cannot be read.
    :raises LimitError: if it is larger than a limit.
    :raises bprog.interop.MissingExtra: for a network file without the ``interop`` extra installed.
    """
    return _load_any(path, files, referrer, memory, ASSEMBLY, cache)


__all__ = [
    "ASSEMBLY", "BayesFilter", "BayesianMap", "BprogError", "Comparison", "ConditionalTable", "DEFAULT_LIMITS", "Data", "DataError",
    "Distribution", "EvidenceError", "FileError", "FilePolicy", "Form", "FormRegistry", "ImpossibleEvidence", "LMap",
    "Lag", "Learning", "LimitError", "Limits", "NotLearnedError", "Program", "Question", "QuestionError", "Scope",
    "Score", "SpecError", "Variable", "abstract", "as_data", "atomic_write", "compare", "default_registry", "iter_csv",
    "lagged", "learn", "learning", "load", "load_any", "load_yaml", "read_csv", "read_spec", "score", "superpose",
]
