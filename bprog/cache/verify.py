"""A program read back from the cache is checked to be one a build makes, before anything uses it.

The seal and the key of an entry say it is whole and for these files; they
do not say that what it holds is a program (an entry of another version, a
bug, an edited file). So a decoded program is checked as the reader checks a
spec: its fields have their types, its variables are domains, each variable
stands on exactly one term's left side, the terms form no cycle and use the
program's variables (the same domains), and each form's parameters are what its builder
makes (``Form.verify``: a table's probabilities of its scope's shape, finite,
non-negative and summing to 1...). Any failure is
:class:`~bprog.cache.codec.BadEntry`: the spec is built again.
"""

from __future__ import annotations

import math
from typing import Any, Mapping

from ..forms.base import Form, Scope
from ..program import Program
from ..variables import Variable
from .codec import BadEntry


def verify_program(program: Program) -> Program:
    """``program`` if it is one a build of its spec could have made, else :class:`BadEntry`."""
    _verify_fields(program)
    for name, var in program.variables.items():
        _verify_variable(name, var)
    parents = _verify_terms(program.terms, program.variables)
    _verify_acyclic(parents)
    by_class: dict[type[Form], list[Form]] = {}
    for term in program.terms:
        by_class.setdefault(type(term), []).append(term)
    try:
        for cls, forms in by_class.items():
            cls.verify_all(forms)
    except (ValueError, TypeError, ArithmeticError, AttributeError) as exc:
        raise BadEntry(f"a bad form: {exc}"[:200]) from None
    return program


def _verify_fields(program: Program) -> None:
    constants, questions = program.constants, program.questions
    if not (type(program.name) is str and type(program.source) is str and _mapping_of(questions, str, str)
            and _mapping_of(constants, str, int) and type(program.extras) is dict
            and (program.memory is None or (type(program.memory) is int and program.memory >= 0))
            and (program.origin is None or type(program.origin) is str)
            and type(program.notes) is tuple and all(type(n) is str for n in program.notes)
            and type(program.terms) is tuple and type(program.variables) is dict):
        raise BadEntry("the program's fields are not of their types")


def _mapping_of(value: Any, keys: type, values: type) -> bool:
    return type(value) is dict and all(type(k) is keys and type(v) is values for k, v in value.items())


def _verify_variable(name: str, var: Any) -> None:
    if not isinstance(var, Variable) or var.name != name or type(name) is not str or not name:
        raise BadEntry("a bad variable")
    values = var.values
    if type(values) is not tuple or len(set(values)) != len(values) or type(var.circular) is not bool:
        raise BadEntry(f"variable {name}: a bad domain")
    for value in values:
        if type(value) is not str and not (type(value) in (int, float) and math.isfinite(value)):
            raise BadEntry(f"variable {name}: a bad value")


def _verify_terms(terms: tuple, variables: Mapping[str, Variable]) -> dict[str, tuple[str, ...]]:
    """The Right variables of each variable's term (by name), once every term is a form over the program's
    own variables, each variable on exactly one left side."""
    parents: dict[str, tuple[str, ...]] = {}
    for term in terms:
        scope = getattr(term, "scope", None)
        if not isinstance(term, Form) or type(scope) is not Scope or type(scope.left) is not tuple \
                or type(scope.right) is not tuple or not scope.left:
            raise BadEntry("a term that is not a form with a scope")
        names: set[str] = set()
        for var in scope.left + scope.right:
            name = getattr(var, "name", None)
            found = variables.get(name) if type(name) is str else None
            if found is None or name is None or (found is not var and found != var) or name in names:
                raise BadEntry("a term over variables that are not the program's")
            names.add(name)
        right = tuple(v.name for v in scope.right)
        for var in scope.left:
            if var.name in parents:
                raise BadEntry(f"{var.name} is on a left side twice")
            parents[var.name] = right
    if len(parents) != len(variables):
        raise BadEntry("a variable on no left side")
    return parents


def _verify_acyclic(parents: Mapping[str, tuple[str, ...]]) -> None:
    """Kahn's order over the variables: every one is reached unless the terms form a cycle."""
    waiting = {name: len(set(right)) for name, right in parents.items()}
    children: dict[str, list[str]] = {name: [] for name in parents}
    for name, right in parents.items():
        for parent in set(right):
            children[parent].append(name)
    ready = [name for name, count in waiting.items() if not count]
    reached = 0
    while ready:
        reached += 1
        for child in children[ready.pop()]:
            waiting[child] -= 1
            if not waiting[child]:
                ready.append(child)
    if reached != len(parents):
        raise BadEntry("the terms form a cycle")
