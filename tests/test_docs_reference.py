"""The reference manual covers every public name (issue 30): each name ``bprog`` and ``koala`` export has a
docstring that gives its parameters (``:param NAME:``, or an attribute docstring for a dataclass field), what it
returns (``:returns:``) and, for a function, the errors it raises (``:raises ...:``); each public method and
property of an exported class has a docstring with its parameters and return value; each exported constant has an
entry on its reference page. ``make docs`` builds the pages from these docstrings with warnings as errors.
"""

from __future__ import annotations

import dataclasses
import inspect
from typing import Any

import pytest
from sphinx.pycode import ModuleAnalyzer

import bprog
import koala
from conftest import ROOT

PACKAGES = (bprog, koala)
SKIPPED_PARAMETERS = ("self", "cls")


def exported() -> list[tuple[str, str, Any]]:
    return [(package.__name__, name, getattr(package, name)) for package in PACKAGES for name in package.__all__]


def attribute_docs(cls: type) -> set[str]:
    """The attributes of ``cls`` with an attribute docstring (a string under the field, as autodoc reads it)."""
    names: set[str] = set()
    for klass in cls.__mro__:
        if klass.__module__ == "builtins":
            continue
        docs = ModuleAnalyzer.for_module(klass.__module__).find_attr_docs()
        names |= {attribute for (owner, attribute) in docs if owner == klass.__qualname__}
    return names


def parameters(function: Any) -> list[inspect.Parameter]:
    try:
        signature = inspect.signature(function)
    except (TypeError, ValueError):
        return []
    return [p for p in signature.parameters.values() if p.name not in SKIPPED_PARAMETERS
            and p.kind not in (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)]


def returns_something(function: Any) -> bool:
    annotation = inspect.signature(function).return_annotation
    return annotation not in (None, "None", inspect.Signature.empty, "NoReturn")


def faults_of_callable(name: str, function: Any, doc: str, fields: set[str] = frozenset(), *,
                       errors: bool = False, result: bool = True) -> list[str]:
    """What the docstring ``doc`` of ``function`` leaves out."""
    faults = [f"{name}: parameter {p.name} has no ':param {p.name}:'" for p in parameters(function)
              if f":param {p.name}:" not in doc and p.name not in fields]
    if result and returns_something(function) and ":returns:" not in doc:
        faults.append(f"{name}: no ':returns:'")
    if errors and ":raises" not in doc:
        faults.append(f"{name}: no ':raises ...:' (the errors it raises)")
    return faults


def own_constructor(cls: type) -> Any | None:
    """The class's own ``__init__`` (a dataclass's generated one included), or None if it inherits it."""
    return cls.__init__ if "__init__" in vars(cls) else None


def faults_of_class(name: str, cls: type) -> list[str]:
    doc = inspect.getdoc(cls) or ""
    fields = attribute_docs(cls)
    init = own_constructor(cls)
    faults = []
    if init is not None:
        faults += faults_of_callable(name, init, doc + "\n" + (init.__doc__ or ""), fields, result=False)
    for member, value in vars(cls).items():
        if member.startswith("_"):
            continue
        target = value.fget if isinstance(value, property) else getattr(value, "__func__", value)
        if not callable(target):
            continue
        member_doc = inspect.getdoc(target) or ""
        if not member_doc:
            faults.append(f"{name}.{member}: no docstring")
        elif not isinstance(value, property):
            faults += faults_of_callable(f"{name}.{member}", target, member_doc)
    return faults


def faults_of(package: str, name: str, obj: Any) -> list[str]:
    qualified = f"{package}.{name}"
    if not (inspect.isclass(obj) or callable(obj)):
        page = (ROOT / "docs" / "reference" / f"{package}.rst").read_text(encoding="utf-8")
        return [] if f".. py:data:: {name}\n" in page else [f"{qualified}: no '.. py:data:: {name}' entry"]
    doc = inspect.getdoc(obj) or ""
    if not doc or (dataclasses.is_dataclass(obj) and doc.startswith(f"{obj.__name__}(")):  # a dataclass's own
        return [f"{qualified}: no docstring"]
    if inspect.isclass(obj):
        return faults_of_class(qualified, obj)
    return faults_of_callable(qualified, obj, inspect.getdoc(obj) or "", errors=True)


@pytest.mark.parametrize("package,name,obj", exported(), ids=[f"{p}.{n}" for p, n, _ in exported()])
def test_every_public_name_is_documented(package, name, obj):
    assert faults_of(package, name, obj) == []


def test_the_check_finds_what_a_docstring_leaves_out():
    def documented(path: str, limit: int = 3) -> int:
        """A sample.

        :param path: a file.
        :param limit: at most this many.
        :returns: a count.
        :raises ValueError: never.
        """
        return limit

    def half(path: str, limit: int = 3) -> int:
        """A sample.

        :param path: a file.
        """
        return limit

    assert faults_of_callable("documented", documented, inspect.getdoc(documented), errors=True) == []
    assert faults_of_callable("half", half, inspect.getdoc(half), errors=True) == [
        "half: parameter limit has no ':param limit:'", "half: no ':returns:'",
        "half: no ':raises ...:' (the errors it raises)"]

    assert faults_of_class("Sample", Sample) == ["Sample.grown: parameter by has no ':param by:'",
                                                 "Sample.grown: no ':returns:'"]
    assert faults_of_class("Unnamed", Unnamed) == ["Unnamed: parameter name has no ':param name:'"]


@dataclasses.dataclass(frozen=True)
class Sample:
    """A sample record.

    :param size: how many.
    """

    size: int
    name: str
    """What it is called."""

    def grown(self, by: int) -> "Sample":
        """The sample, larger."""
        return dataclasses.replace(self, size=self.size + by)


@dataclasses.dataclass(frozen=True)
class Unnamed:
    """A record whose second field is not documented.

    :param size: how many.
    """

    size: int
    name: str
