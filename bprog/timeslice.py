"""Time templates: the ``time:`` section of a spec, unrolled on load into an ordinary program.

A dynamic model is written as one slice and how it starts (a two-slice template):

    time:
      steps: T                   # t = 0 .. T-1
      variables:                 # one copy a step: X0 .. X{T-1}, Y0 .. Y{T-1}
        X: [rain, dry]
        Y: [umbrella, none]
      initial:                   # the terms of step 0 (t = 0)
        - P(X[t])
        - P(Y[t] | X[t])
      transition:                # the terms of every later step, t = 1 .. T-1
        - P(X[t] | X[t-1])
        - P(Y[t] | X[t])

Each time variable is a family of ``steps`` variables, each time term a family
term whose index ``t`` runs over its steps, so the unrolled program is the one
the same spec would give written with ``count: T`` and ``for t in 1..T-1``:
every question, learner and operator works on it unchanged. Its forms are keyed
as family terms (``P(X[t] | X[t-1])``): one key gives the form of every step,
and a key that names one step (``P(Y[0] | X[0])``) overrides it there. Terms
of ``decomposition:`` and variables of ``variables:`` (a map, a goal) may sit
beside the slice and name its variables at fixed steps (``P(Goal | X[T-1])``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Mapping

from .errors import shown_name
from .variables import Variable
from .yamlsrc import is_mapping, is_sequence

if TYPE_CHECKING:
    from .spec import SpecReader

TIME_KEYS = ("steps", "variables", "initial", "transition")
INDEX = "t"  # the name of the step in time terms


@dataclass(frozen=True)
class TimeSection:
    """A ``time:`` section read: its variables (each a family of ``steps``) and its terms as decomposition entries."""

    steps: int
    names: tuple[str, ...]  # the time variables as written (X, not X0 ..)
    variables: dict[str, Variable]
    entries: list[tuple[str, Any, int, tuple[str, int, int] | None]]  # as SpecReader.decomposition_entries gives
    initial: int
    transition: int

    def note(self, variables: int, terms: int) -> str:
        return (f"time: {self.steps} steps of {', '.join(self.names)}, {self.initial} initial and {self.transition} "
                f"transition terms, unrolled to {variables} variables and {terms} terms")


def read_time(reader: "SpecReader", raw: Any, line: int, known: Mapping[str, Variable],
              constants: Mapping[str, int]) -> TimeSection:
    """Read a ``time:`` section: steps, variables, initial and transition terms (see the module's doc)."""
    if not is_mapping(raw):
        raise reader.fail("time: expected a mapping with the keys " + ", ".join(TIME_KEYS), line)
    for key in raw:
        if key not in TIME_KEYS:
            raise reader.fail(f"time: unknown key {shown_name(key)}; valid: {', '.join(TIME_KEYS)}", raw.line_of(key))
    for key in ("steps", "variables", "initial"):
        if key not in raw:
            raise reader.fail(f"time: missing key {key!r} (a time section has {', '.join(TIME_KEYS)})", raw.line)
    if INDEX in constants:
        raise reader.fail(f"constants: {INDEX!r} is the step of time terms; give the constant another name",
                          reader.doc["constants"].line_of(INDEX))
    at = raw.line_of("steps")
    steps = reader.integer(raw["steps"], "time: steps", at, constants)
    if steps < 1:
        raise reader.fail(f"time: steps must be a positive integer, got {steps}", at)
    reader.check_limit("family_count", steps, "time: steps", at)
    variables = reader.read_variables(raw["variables"], raw.line_of("variables"), constants, where="time: variables",
                                      count=steps, known=known)
    entries: list[tuple[str, Any, int, tuple[str, int, int] | None]] = []
    for key, lo, hi in (("initial", 0, 0), ("transition", 1, steps - 1)):
        terms = raw.get(key, [])
        if not is_sequence(terms) or (key == "initial" and not terms):
            raise reader.fail(f"time: {key}: expected a list of terms like 'P(X[t] | X[t-1])'", raw.line_of(key))
        entries += [(f"time: {key}[{i}]", entry, terms.line_of(i), (INDEX, lo, hi)) for i, entry in enumerate(terms)]
    names = tuple(str(n) for n in raw["variables"])
    initial, transition = len(raw["initial"]), len(raw.get("transition", []))
    return TimeSection(steps, names, variables, entries, initial, transition)
