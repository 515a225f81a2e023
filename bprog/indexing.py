"""Index arithmetic: the integers of families (``X[i-1]``, ``Y[0..T-1]``, ``for i in 1..T-1``).

An index expression is integer literals, names (a spec's constants, a family's
index), ``+ - *``, unary minus and parentheses. It is parsed here, never passed
to ``eval``, within the limits ``expression_chars`` (its length) and
``expression_depth`` (its nesting of parentheses and minus signs), and every
value it computes is refused past ``int_digits`` digits, so constants built on
constants cannot grow without bound.

A family ``X`` of count N is the variables ``X0 .. X{N-1}``; ``X[e]`` names
``X<e>`` and ``X[a..b]`` the names ``X<a> .. X<b>``; an index outside
0..N-1 is an error that names the index and the valid range.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Collection, Mapping, Union

from .errors import LimitError, QuestionError, excerpt
from .limits import Limits, over
from .syntax import NAME, split_sides

Node = tuple  # ("int", n) | ("name", s) | ("neg", node) | ("sum", ((sign, node), ...)) | ("prod", (node, ...))
Polynomial = tuple[int, ...]  # coefficients of 1, i, i², ... (no trailing zeros)

_TOKEN = re.compile(rf"\s*(?:(?P<int>\d+)|(?P<name>{NAME})|(?P<op>[-+*()]))")
_BRACKET = re.compile(rf"(?P<name>{NAME})\s*\[(?P<index>[^\[\]]*)\](?P<value>\s*=)?")
_FOR = re.compile(rf"^(?P<term>.*\))\s+for\s+(?P<index>{NAME})\s+in\s+(?P<range>.+?)\s*$", re.S)


def parse_index(text: str, limits: Limits) -> Node:
    """The tree of one index expression (``T-1``, ``2*i+1``), or a QuestionError saying what is wrong."""
    if len(text) > limits.expression_chars:
        raise LimitError(over(f"characters of the index {excerpt(repr(text))}", len(text), "expression_chars",
                              limits.expression_chars))
    tokens, pos = [], 0
    while pos < len(text) and text[pos:].strip():
        match = _TOKEN.match(text, pos)
        if not match:
            raise QuestionError(f"cannot read {excerpt(repr(text[pos:].strip()))} in the index {excerpt(repr(text))}"
                                " (an index is integers, constants and the family index with + - * and parentheses)")
        if match["int"]:
            limits.check("int_digits", len(match["int"]), f"digits of an integer in the index {excerpt(repr(text))}")
        tokens.append(match["int"] or match["name"] or match["op"])
        pos = match.end()
    if not tokens:
        raise QuestionError("an empty index []; write an integer, a constant or an expression like i-1")
    parser = _Parser(tokens, text, limits)
    node = parser.sum(0)
    if parser.pos < len(tokens):
        raise QuestionError(f"unexpected {tokens[parser.pos]!r} in the index {excerpt(repr(text))}")
    return node


class _Parser:
    """Recursive descent over the tokens; the depth is the nesting of parentheses and minus signs."""

    def __init__(self, tokens: list[str], text: str, limits: Limits) -> None:
        self.tokens, self.text, self.limits, self.pos = tokens, text, limits, 0

    def peek(self) -> str | None:
        return self.tokens[self.pos] if self.pos < len(self.tokens) else None

    def take(self) -> str:
        token = self.peek()
        if token is None:
            raise QuestionError(f"the index {excerpt(repr(self.text))} ends too early")
        self.pos += 1
        return token

    def sum(self, depth: int) -> Node:
        terms = [(1, self.product(depth))]
        while self.peek() in ("+", "-"):
            sign = 1 if self.take() == "+" else -1
            terms.append((sign, self.product(depth)))
        return terms[0][1] if len(terms) == 1 else ("sum", tuple(terms))

    def product(self, depth: int) -> Node:
        factors = [self.unary(depth)]
        while self.peek() == "*":
            self.take()
            factors.append(self.unary(depth))
        return factors[0] if len(factors) == 1 else ("prod", tuple(factors))

    def unary(self, depth: int) -> Node:
        if depth > self.limits.expression_depth:
            raise LimitError(over(f"nesting of the index {excerpt(repr(self.text))}", depth, "expression_depth",
                                  self.limits.expression_depth))
        token = self.take()
        if token == "-":
            return ("neg", self.unary(depth + 1))
        if token == "(":
            node = self.sum(depth + 1)
            if self.take() != ")":
                raise QuestionError(f"a '(' is not closed in the index {excerpt(repr(self.text))}")
            return node
        if token.isdigit():
            return ("int", int(token))
        if token in "+*)":
            raise QuestionError(f"unexpected {token!r} in the index {excerpt(repr(self.text))}")
        return ("name", token)


def names_in(node: Node) -> set[str]:
    """The names an index expression uses."""
    kind = node[0]
    if kind == "name":
        return {node[1]}
    if kind == "int":
        return set()
    if kind == "neg":
        return names_in(node[1])
    children = [child for _, child in node[1]] if kind == "sum" else list(node[1])
    return set().union(*(names_in(child) for child in children))


def evaluate(node: Node, env: Mapping[str, int], text: str, limits: Limits) -> int:
    """The value of an index expression; every name must be in ``env`` (constants and the index)."""
    poly = polynomial(node, env, None, text)
    value = poly[0] if poly else 0
    if abs(value) >= 10 ** limits.int_digits:
        raise LimitError(over(f"digits of the value of the index {excerpt(repr(text))}", None, "int_digits",
                              limits.int_digits))
    return value


def polynomial(node: Node, env: Mapping[str, int], index: str | None, text: str) -> Polynomial:
    """The expression as a polynomial in ``index`` (the other names from ``env``): how family keys are matched."""
    kind = node[0]
    if kind == "int":
        return _trim((node[1],))
    if kind == "name":
        name = node[1]
        if name == index:
            return (0, 1)
        if name not in env:
            known = ", ".join(sorted(env)) or "none"
            raise QuestionError(f"unknown name {name!r} in {excerpt(repr(text))}; names it may use: {known}")
        return _trim((env[name],))
    if kind == "neg":
        return tuple(-c for c in polynomial(node[1], env, index, text))
    if kind == "sum":
        total: Polynomial = ()
        for sign, child in node[1]:
            part = polynomial(child, env, index, text)
            total = _add(total, part if sign > 0 else tuple(-c for c in part))
        return total
    result: Polynomial = (1,)
    for child in node[1]:
        result = _mul(result, polynomial(child, env, index, text))
    return result


def _trim(poly: tuple[int, ...]) -> Polynomial:
    end = len(poly)
    while end and poly[end - 1] == 0:
        end -= 1
    return poly[:end]


def _add(a: Polynomial, b: Polynomial) -> Polynomial:
    n = max(len(a), len(b))
    return _trim(tuple((a[k] if k < len(a) else 0) + (b[k] if k < len(b) else 0) for k in range(n)))


def _mul(a: Polynomial, b: Polynomial) -> Polynomial:
    if not a or not b:
        return ()
    out = [0] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] += x * y
    return _trim(tuple(out))


class Families:
    """The families among some variable names: ``X`` has count N when ``X0 .. X{N-1}`` are all names."""

    def __init__(self, names: Collection[str]) -> None:
        self._names = names
        self._counts: dict[str, int] = {}

    def count(self, name: str) -> int:
        if name not in self._counts:
            n = 0
            while f"{name}{n}" in self._names:
                n += 1
            self._counts[name] = n
        return self._counts[name]

    def listed(self) -> str:
        found = sorted({n[:-1] for n in self._names if n.endswith("0") and re.match(rf"^{NAME}$", n[:-1])
                        and n[:-1] not in self._names})  # S10 ends in 0, but S1 is a member, not a family
        return ", ".join(found[:20]) + (" ..." if len(found) > 20 else "") if found else "none"


@dataclass(frozen=True)
class Bracket:
    """One ``NAME[index]`` or ``NAME[lo..hi]`` of a term or question text."""

    name: str
    written: str
    lo: Node
    hi: Node | None  # None: a single index
    lo_text: str
    hi_text: str


Piece = Union[str, Bracket]


@dataclass(frozen=True)
class Template:
    """A term or question text with its index expressions parsed once, rendered for each index value."""

    text: str
    pieces: tuple[Piece, ...]

    @property
    def brackets(self) -> tuple[Bracket, ...]:
        return tuple(p for p in self.pieces if isinstance(p, Bracket))

    def names(self) -> set[str]:
        """Every name the index expressions use."""
        out: set[str] = set()
        for b in self.brackets:
            out |= names_in(b.lo) | (names_in(b.hi) if b.hi is not None else set())
        return out

    def render(self, env: Mapping[str, int], families: Families, limits: Limits, at: str = "") -> str:
        """The text with every bracket replaced by the names it stands for; ``at`` says where (``at i = 0``)."""
        out: list[str] = []
        for piece in self.pieces:
            if isinstance(piece, str):
                out.append(piece)
                continue
            lo = self._value(piece, piece.lo, piece.lo_text, env, families, limits, at)
            if piece.hi is None:
                out.append(f"{piece.name}{lo}")
                continue
            hi = self._value(piece, piece.hi, piece.hi_text, env, families, limits, at)
            if hi < lo:
                raise QuestionError(f"{piece.written} is the empty range {piece.name}[{lo}..{hi}]{at}")
            out.append(" ".join(f"{piece.name}{k}" for k in range(lo, hi + 1)))
        return "".join(out)

    @staticmethod
    def _value(piece: Bracket, node: Node, text: str, env: Mapping[str, int], families: Families,
               limits: Limits, at: str) -> int:
        value = evaluate(node, env, text, limits)
        count = families.count(piece.name)
        if count == 0:
            raise QuestionError(f"{piece.written}: {piece.name} is not a family (no variable {piece.name}0); "
                                f"families: {families.listed()}")
        if not 0 <= value < count:
            is_value = "is" if text == str(value) else f"is {piece.name}[{value}]{at},"
            raise QuestionError(f"{piece.written} {is_value} out of range: {piece.name} has the indices "
                                f"0..{count - 1}")
        return value

    def signature(self, constants: Mapping[str, int], index: str | None) -> tuple:
        """What a family term and a form key of it share, whatever their index's name and names' order."""
        left, right = split_sides(self.text)
        marks = iter(self.brackets)
        sides = []
        for side in (left, right or ""):
            atoms: set[tuple[Any, ...]] = set()
            for match in re.finditer(rf"({NAME})(\s*\[[^\[\]]*\])?", side):
                if match.group(2) is None:
                    atoms.add((match.group(1), None))
                    continue
                b = next(marks)
                hi = polynomial(b.hi, constants, index, b.hi_text) if b.hi is not None else None
                atoms.add((b.name, polynomial(b.lo, constants, index, b.lo_text), hi))
            sides.append(frozenset(atoms))
        return tuple(sides)


def template(text: str, limits: Limits, allow_values: bool = False) -> Template:
    """Parse the brackets of ``text``; ``allow_values``: a single index may carry a value (``Y[3]=a``)."""
    pieces: list[Piece] = []
    pos = 0
    for match in _BRACKET.finditer(text):
        if allow_values and _in_value(text, match.start()):
            continue  # a label written as a value (``Level=a[1]``) is matched literally, as before
        pieces.append(text[pos:match.start()])
        inside = match["index"]
        written = f"{match['name']}[{inside.strip()}]"
        parts = inside.split("..")
        if len(parts) > 2:
            raise QuestionError(f"{excerpt(written)}: a range is written lo..hi, with one '..'")
        if match["value"] and (len(parts) == 2 or not allow_values):
            raise QuestionError(f"{excerpt(written)}: " + ("a range of names cannot take a value; give each one "
                                                          "its own (Y0=a Y1=b)" if len(parts) == 2
                                                          else "a term's variable cannot take a value"))
        nodes = [parse_index(part, limits) for part in parts]
        pieces.append(Bracket(match["name"], excerpt(written), nodes[0], nodes[1] if len(nodes) == 2 else None,
                              parts[0].strip(), parts[-1].strip()))
        if match["value"]:
            pieces.append(match["value"])
        pos = match.end()
    pieces.append(text[pos:])
    return Template(text, tuple(p for p in pieces if p != ""))


def _in_value(text: str, start: int) -> bool:
    """Whether the name starting at ``start`` is the value of a Known variable (``K=name``, ``K = name``)."""
    before = text[:start]
    token = re.split(r"[\s,|()]", before)[-1]
    return "=" in token or before.rstrip().endswith("=")


@dataclass(frozen=True)
class Entry:
    """A decomposition entry or a form key: its term, and for a family its index name and range."""

    term: Template
    index: str | None = None
    lo: int = 0
    hi: int = -1

    @property
    def size(self) -> int:
        return self.hi - self.lo + 1 if self.index is not None else 1

    def members(self, constants: Mapping[str, int], families: Families, limits: Limits) -> list[tuple[str, int | None]]:
        """The term text of each member and its index value (None: not a family)."""
        if self.index is None:
            return [(self.term.render(constants, families, limits), None)]
        out: list[tuple[str, int | None]] = []
        for value in range(self.lo, self.hi + 1):
            env = {**constants, self.index: value}
            out.append((self.term.render(env, families, limits, f" at {self.index} = {value}"), value))
        return out


def read_entry(text: str, constants: Mapping[str, int], limits: Limits,
               fixed: tuple[str, int, int] | None = None, free_index: bool = False) -> Entry:
    """Read ``P(X[i] | X[i-1]) for i in 1..T-1`` (or a term whose index is ``fixed``: name, lo, hi).

    ``free_index`` (form keys): a term without a for-clause may use one name that is not a constant
    (``P(X[i] | X[i-1])``): the key of every member of the family term it matches.
    """
    stripped = text.strip()
    match = _FOR.match(stripped)
    if match and fixed is not None:
        raise QuestionError(f"a time term has no for-clause ({fixed[0]} runs over the steps): {excerpt(repr(text))}")
    if match:
        index = match["index"]
        if index in constants:
            raise QuestionError(f"the index {index!r} is also the name of a constant; choose another")
        bounds = match["range"].split("..")
        if len(bounds) != 2:
            raise QuestionError(f"the range of {index!r} is written lo..hi, got {excerpt(repr(match['range']))}")
        lo, hi = (evaluate(parse_index(b, limits), constants, b, limits) for b in bounds)
        limits.check("family_count", hi - lo + 1, f"terms of {excerpt(repr(text))}")
        if hi < lo:
            raise QuestionError(f"empty index range {lo}..{hi} in {excerpt(repr(text))}")
        term = template(match["term"], limits)
        if index not in term.names():
            raise QuestionError(f"the index {index!r} is not used in a [...] of {excerpt(repr(text))}")
        return Entry(term, index, lo, hi)
    term = template(stripped, limits)
    free = sorted(term.names() - set(constants))
    if fixed is not None:
        name, lo, hi = fixed
        if lo > 0 and name not in term.names():
            raise QuestionError(f"a transition term is repeated at every step: it must use {name} "
                                f"(as in X[{name}] and X[{name}-1]): {excerpt(repr(text))}")
        return Entry(term, name, lo, hi)
    if not free:
        return Entry(term)
    if not free_index:
        raise QuestionError(f"indexed names need a 'for {free[0]} in a..b' clause: {excerpt(repr(text))}")
    if len(free) > 1:
        raise QuestionError(f"a family key has one index, {excerpt(repr(text))} uses {', '.join(free)} "
                            f"(constants: {', '.join(sorted(constants)) or 'none'})")
    return Entry(term, free[0])
