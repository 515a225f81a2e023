"""The small protocol every parametric form follows, and the registry of kinds."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, Callable, ClassVar, Mapping

import numpy as np

from ..errors import LimitError, SpecError
from ..files import FilePolicy
from ..limits import TABLE_ENTRIES, Limits, table_too_large
from ..variables import Variable


@dataclass(frozen=True)
class Scope:
    """The variables of a term P(left | right); a form's table axes are left + right."""

    left: tuple[Variable, ...]
    right: tuple[Variable, ...] = ()

    @property
    def variables(self) -> tuple[Variable, ...]:
        return self.left + self.right

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(v.name for v in self.variables)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(v.card for v in self.variables)

    def text(self) -> str:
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
        """Compute the full log table (called once, then cached)."""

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
        """The form written as a spec value (``{kind: params}`` or a bare kind)."""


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
        if kind in self._builders:
            raise ValueError(f"form kind {kind!r} is already registered")
        self._builders[kind] = builder

    def kinds(self) -> tuple[str, ...]:
        return tuple(sorted(self._builders))

    def copy(self) -> "FormRegistry":
        new = FormRegistry()
        new._builders = dict(self._builders)
        return new

    def build(self, kind: str, scope: Scope, params: Any, ctx: BuildContext) -> Form:
        try:
            builder = self._builders[kind]
        except KeyError:
            raise ctx.error(
                f"unknown form kind {kind!r} for {scope.text()}; valid: {', '.join(self.kinds())}"
            ) from None
        return builder(scope, params, ctx)
