"""A built program as data: a JSON tree and a list of arrays, and back, with nothing executed on the way.

The tree holds plain values (``None``, booleans, numbers, strings) and tagged
objects: ``{"t": [...]}`` a tuple, ``{"l": [...]}`` a list, ``{"d": [[k, v], ...]}``
a mapping, ``{"a": i}`` the i-th array, ``{"v": name}`` the program's variable
of that name, and ``{"c": name, "f": {...}}`` a frozen dataclass of one of the
classes the codec was given (by module and name; any other name is refused, so
reading an entry never runs code a file chose). A program holding anything
else (a compiled question, a callable, an object array) cannot be encoded:
:class:`Uncacheable`, and the cache leaves it out.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Callable, Iterable, Mapping

import numpy as np

from ..program import Program
from ..variables import Variable

# every field a program is built with, but its variables and terms (written apart) and its layout (its source
# text, which the loader has already: only each term's forms key is written): a field added to Program is cached
# with it, never silently dropped
APART = ("variables", "terms", "layout")
PROGRAM_FIELDS = tuple(f.name for f in dataclasses.fields(Program) if f.init and f.name not in APART)
ARRAY_KINDS = frozenset("biufU")  # booleans, integers, floats, fixed-width text: never objects


class Uncacheable(Exception):
    """The program holds something the codec does not write (the cache then skips it)."""


class BadEntry(Exception):
    """What was read is not a program this codec wrote (the cache then builds the program again)."""


class Classes:
    """The frozen dataclasses a cached program may hold, by name (``module.qualname``): the ``eager`` classes,
    and the ``later`` names, whose classes ``load`` imports and returns when an entry first names one of them
    (so a cached program of plain tables imports neither learning nor sub-questions)."""

    def __init__(self, eager: Iterable[type] = (), later: Iterable[str] = (),
                 load: Callable[[], Iterable[type]] = tuple) -> None:
        self._known = {_class_name(cls): cls for cls in (Variable, *eager)}
        self._later = frozenset(later) - set(self._known)
        self._load = load

    def names(self) -> list[str]:
        """Every name, without importing anything (the cache's key holds them)."""
        return sorted({*self._known, *self._later})

    def get(self, name: str) -> type | None:
        """The class of that name, if it is one of these (a later one is imported now)."""
        if name in self._later:
            loaded = {_class_name(cls): cls for cls in self._load()}
            self._known.update((later, loaded[later]) for later in self._later if later in loaded)
            self._later = frozenset()
        return self._known.get(name)


class Codec:
    """Encodes and decodes programs whose terms are frozen dataclasses of ``classes``."""

    def __init__(self, classes: Classes) -> None:
        self.classes = classes

    # -- writing ---------------------------------------------------------------
    def encode(self, program: Program) -> tuple[dict[str, Any], list[np.ndarray]]:
        """The program's tree and arrays; :class:`Uncacheable` if a part of it has no encoding."""
        arrays: list[np.ndarray] = []
        writer = _Writer(self.classes, program.variables, arrays)
        tree = {
            "variables": [writer.value(var, by_name=False) for var in program.variables.values()],
            "terms": [writer.value(form) for form in program.terms],
            "layout": None if program.layout is None else list(program.layout.keys),
            **{name: writer.value(getattr(program, name)) for name in PROGRAM_FIELDS},
        }
        return tree, arrays

    # -- reading ---------------------------------------------------------------
    def decode(self, tree: Any, arrays: list[np.ndarray], text: str | None = None) -> Program:
        """The program of a tree :meth:`encode` wrote; :class:`BadEntry` for anything else. ``text`` is the
        spec's text: the program read from it remembers it (its layout), as a fresh load does."""
        if not isinstance(tree, dict) or set(tree) != {*APART, *PROGRAM_FIELDS}:
            raise BadEntry("not a program's tree")
        reader = _Reader(self.classes, arrays)
        variables: dict[str, Variable] = {}
        for raw in _list(tree["variables"]):
            var = reader.value(raw)
            if not isinstance(var, Variable) or var.name in variables:
                raise BadEntry("bad variable")
            variables[var.name] = var
        reader.variables = variables
        terms = tuple(reader.value(raw) for raw in _list(tree["terms"]))
        fields = {name: reader.value(tree[name]) for name in PROGRAM_FIELDS}
        if not isinstance(fields["name"], str) or not isinstance(fields["source"], str):
            raise BadEntry("bad program fields")
        keys = tree["layout"]
        if keys is not None and (type(keys) is not list or not all(type(k) is str for k in keys)):
            raise BadEntry("bad layout")
        try:
            program = Program(variables=variables, terms=terms, **fields)
        except (TypeError, ValueError) as exc:
            raise BadEntry(f"cannot rebuild the program: {exc}") from None
        if keys is None or text is None:
            return program
        from ..layout import with_layout  # (PyYAML) only for a program that has a layout to keep

        return with_layout(program, text, keys)


class _Writer:
    def __init__(self, classes: Classes, variables: Mapping[str, Variable], arrays: list[np.ndarray]):
        self.classes, self.variables, self.arrays = classes, variables, arrays

    def value(self, value: Any, by_name: bool = True) -> Any:
        if value is None or type(value) in (bool, int, float, str):
            return value
        if isinstance(value, (np.integer, np.floating, np.bool_)):
            raise Uncacheable(f"a numpy scalar {value!r}")  # would come back as a Python number: not the same value
        if type(value) is tuple:
            return {"t": [self.value(v) for v in value]}
        if type(value) is list:
            return {"l": [self.value(v) for v in value]}
        if type(value) is dict:
            return {"d": [[self.value(k), self.value(v)] for k, v in value.items()]}
        if isinstance(value, np.ndarray):
            if value.dtype.kind not in ARRAY_KINDS:
                raise Uncacheable(f"an array of {value.dtype}")
            self.arrays.append(value)
            return {"a": len(self.arrays) - 1}
        if by_name and isinstance(value, Variable) and self.variables.get(value.name) is value:
            return {"v": value.name}
        return self.dataclass(value)

    def dataclass(self, value: Any) -> Any:
        name = _class_name(type(value))
        if self.classes.get(name) is not type(value) or not dataclasses.is_dataclass(value):
            raise Uncacheable(f"a {name}")
        fields = {f.name: self.value(getattr(value, f.name)) for f in dataclasses.fields(value) if f.init}
        return {"c": name, "f": fields}


class _Reader:
    def __init__(self, classes: Classes, arrays: list[np.ndarray]) -> None:
        self.classes, self.arrays = classes, arrays
        self.variables: dict[str, Variable] = {}

    def value(self, raw: Any) -> Any:
        if raw is None or type(raw) in (bool, int, float, str):
            return raw
        if type(raw) is not dict or len(raw) not in (1, 2):
            raise BadEntry("bad value")
        tag = next(iter(raw))
        body = raw[tag]
        if tag == "t":
            return tuple(self.value(v) for v in _list(body))
        if tag == "l":
            return [self.value(v) for v in _list(body)]
        if tag == "d":
            return dict(self.pair(item) for item in _list(body))
        if tag == "a" and type(body) is int and 0 <= body < len(self.arrays):
            return self.arrays[body]
        if tag == "v" and type(body) is str and body in self.variables:
            return self.variables[body]
        if tag == "c" and len(raw) == 2 and type(raw.get("f")) is dict:
            return self.instance(body, raw["f"])
        raise BadEntry(f"bad value tagged {tag!r}")

    def pair(self, item: Any) -> tuple[Any, Any]:
        item = _list(item)
        if len(item) != 2:
            raise BadEntry("bad mapping item")
        key = self.value(item[0])
        try:
            hash(key)
        except TypeError:
            raise BadEntry("unhashable mapping key") from None
        return key, self.value(item[1])

    def instance(self, name: Any, raw: dict) -> Any:
        cls = self.classes.get(name) if type(name) is str else None
        if cls is None:
            raise BadEntry(f"class {name!r} is not one the codec writes")
        fields = {str(k): self.value(v) for k, v in raw.items()}
        try:
            return cls(**fields)
        except Exception as exc:  # noqa: BLE001 - whatever a constructor refuses, the entry is not one we wrote
            raise BadEntry(f"cannot rebuild a {name}: {exc}") from None


def _list(raw: Any) -> list:
    if type(raw) is not list:
        raise BadEntry("expected a list")
    return raw


def _class_name(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"
