"""The small protocol every parametric form follows, and the registry of kinds."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Callable, ClassVar, Mapping, Sequence

import numpy as np

from ..errors import LimitError, SpecError
from ..files import FilePolicy
from ..limits import TABLE_ENTRIES, Limits, table_too_large
from ..variables import Variable


@dataclass(frozen=True)
class Scope:
    """The variables of a term P(left | right); a form's table axes are left + right.

    :param left: the variables the term gives a distribution over.
    :param right: the variables it is conditioned on (none for a prior).
    """

    left: tuple[Variable, ...]
    right: tuple[Variable, ...] = ()

    @property
    def variables(self) -> tuple[Variable, ...]:
        """Left then right: the table's axes in order."""
        return self.left + self.right

    @property
    def names(self) -> tuple[str, ...]:
        """The names of :attr:`variables`, in order."""
        return tuple(v.name for v in self.variables)

    @property
    def shape(self) -> tuple[int, ...]:
        """The table's shape: each variable's number of values, left then right."""
        return tuple(v.card for v in self.variables)

    def text(self) -> str:
        """The term as a spec writes it: ``P(A B | C)``.

        :returns: the text.
        """
        left = " ".join(v.name for v in self.left)
        if not self.right:
            return f"P({left})"
        return f"P({left} | {' '.join(v.name for v in self.right)})"


class Form(ABC):
    """A parametric form bound to its term.

    A form gives the log-probability table of its term, axes in scope order
    (left variables, then right), normalised over the left variables for each
    configuration of the right ones. Forms are immutable after construction.
    """

    kind: ClassVar[str]
    scope: Scope

    @abstractmethod
    def compute_log_table(self) -> np.ndarray:
        """Compute the full log table (called once, then cached).

        :returns: the log-probabilities, shaped as :attr:`Scope.shape` (left axes, then right).
        """

    @cached_property
    def log_table(self) -> np.ndarray:
        entries = math.prod(self.scope.shape)
        if entries > TABLE_ENTRIES:  # refused before the work: a huge table would exhaust the memory
            raise LimitError(table_too_large(self.scope.text(), entries))
        table = np.asarray(self.compute_log_table(), dtype=float)
        if table.shape != self.scope.shape:
            raise RuntimeError(f"{self.kind} form gave shape {table.shape}, expected {self.scope.shape}")
        table.setflags(write=False)
        return table

    @abstractmethod
    def to_spec(self) -> Any:
        """The form written as a spec value (``{kind: params}`` or a bare kind).

        :returns: the value, ready for YAML.
        """

    def verify(self) -> None:
        """Raise ValueError unless the form's parameters are what its builder makes (the program cache checks
        a form it reads back so, never trusting the entry's word; see bprog.cache.verify). The cache checks the
        scope; a form with parameters checks them, cheaply (never by computing its table).

        :raises ValueError: a parameter is not what the builder makes.
        """

    @classmethod
    def verify_all(cls, forms: Sequence["Form"]) -> None:
        """:meth:`verify` each of ``forms`` (all of this class); a class of many small forms checks them at once.

        :param forms: the forms to check, all of this class.
        :raises ValueError: one of them is not what the builder makes.
        """
        for form in forms:
            form.verify()


def check_array(array: Any, shape: tuple[int, ...], kinds: str, what: str) -> np.ndarray:
    """``array`` if it is an array of ``shape`` whose dtype kind is one of ``kinds``, else ValueError."""
    if not isinstance(array, np.ndarray) or array.dtype.kind not in kinds or array.shape != shape:
        got = f"{array.dtype} {array.shape}" if isinstance(array, np.ndarray) else type(array).__name__
        raise ValueError(f"{what}: expected an array of shape {shape}, got {got}")
    return array


@dataclass
class BuildContext:
    """What a form builder needs to report located errors and find files.

    ``files`` says which files the builder may read (a spec's references go
    through :meth:`file`); the default policy confines nothing, for programs
    built in Python from paths their caller gave.
    """

    source: str = "<spec>"
    line: int | None = None
    directory: Path = field(default_factory=Path.cwd)
    options: dict[str, Any] = field(default_factory=dict)
    files: FilePolicy = field(default_factory=FilePolicy)
    assembly: Any = None  # what the reading spec may use (bprog.spec.Assembly), passed on to the specs it names
    constants: Mapping[str, int] = field(default_factory=dict)  # named integers a parameter expression may use

    @property
    def limits(self) -> Limits:
        return self.files.limits

    def at(self, line: int | None) -> "BuildContext":
        """The same context at another line."""
        return BuildContext(self.source, line, self.directory, self.options, self.files, self.assembly,
                            self.constants)

    def with_constants(self, constants: Mapping[str, int]) -> "BuildContext":
        """The same context with more named integers (a spec's constants, a family's index)."""
        return BuildContext(self.source, self.line, self.directory, self.options, self.files, self.assembly,
                            {**self.constants, **constants})

    def file(self, text: str, what: str) -> Path:
        """The file this spec names as ``text`` (relative to its folder), if the policy lets it read it."""
        return self.files.reference(text, self.directory, self.source, self.line, what)

    def error(self, message: str, container: Any = None, key: Any = None) -> SpecError:
        line = self.line
        if container is not None:
            from ..yamlsrc import line_of  # the YAML nodes' lines: an error while reading (never on a cached load)

            found = line_of(container, key) if key is not None else getattr(container, "line", None)
            line = found if found is not None else line
        return SpecError(message, self.source, line)


FormBuilder = Callable[[Scope, Any, BuildContext], Form]


class FormRegistry:
    """Named form kinds; refuses duplicates and lists the valid kinds on a bad name."""

    def __init__(self) -> None:
        self._builders: dict[str, FormBuilder] = {}

    def register(self, kind: str, builder: FormBuilder) -> None:
        """Add a form kind.

        :param kind: its name, as a spec's ``form:`` writes it.
        :param builder: ``builder(scope, params, ctx)`` makes the form.
        :raises ValueError: if the kind is registered already.
        """
        if kind in self._builders:
            raise ValueError(f"form kind {kind!r} is already registered")
        self._builders[kind] = builder

    def kinds(self) -> tuple[str, ...]:
        """The kinds registered, sorted.

        :returns: their names.
        """
        return tuple(sorted(self._builders))

    def copy(self) -> "FormRegistry":
        """A new registry with the same kinds (adding to it leaves this one unchanged).

        :returns: the copy.
        """
        new = FormRegistry()
        new._builders = dict(self._builders)
        return new

    def build(self, kind: str, scope: Scope, params: Any, ctx: BuildContext) -> Form:
        """The form of kind ``kind`` for a term.

        :param kind: the form's kind.
        :param scope: the term's variables.
        :param params: the form's parameters, as the spec gives them.
        :param ctx: where the term is (file, line) and the files it may read.
        :returns: the form.
        :raises SpecError: if the kind is unknown (the valid kinds are listed) or the parameters are wrong.
        """
        try:
            builder = self._builders[kind]
        except KeyError:
            raise ctx.error(
                f"unknown form kind {kind!r} for {scope.text()}; valid: {', '.join(self.kinds())}"
            ) from None
        return builder(scope, params, ctx)
