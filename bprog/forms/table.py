"""The table form: probabilities written out over the Left values, or given by expressions.

``table: {p: EXPR}`` (one Left variable of two values) gives P(Left = its second
value) at every Right configuration, the first value getting 1 - p;
``table: {p: {VALUE: EXPR, ...}}`` gives every Left value its probability, which
must sum to 1 (within 1e-6) at every configuration. Expressions are those of
:mod:`bprog.forms.exprparams`; the form writes them back as written.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from ..variables import Variable
from .base import BuildContext, Form, Scope, check_array

# The readers of a table's parameters (.params, and .exprparams with the expression language) are imported by
# the functions that read a spec: a table taken from the program cache needs neither.

TOLERANCE = 1e-6


@dataclass(frozen=True, eq=False)
class Table(Form):
    """``probs`` has axes right..., left... (the order the spec writes them); ``expression`` is the ``p:``
    it was given by, as written (None for a table of numbers)."""

    kind = "table"
    scope: Scope
    probs: np.ndarray
    expression: Any = field(default=None, kw_only=True)

    def compute_log_table(self) -> np.ndarray:
        n_right = len(self.scope.right)
        order = tuple(range(n_right, self.probs.ndim)) + tuple(range(n_right))
        with np.errstate(divide="ignore"):
            return np.log(np.transpose(self.probs, order))

    def to_spec(self) -> Any:
        if self.expression is not None:
            return {"table": {"p": self.expression}}
        return {"table": nested_spec(self.probs, self.scope.right)}

    def verify(self) -> None:
        verify_tables([self])

    @classmethod
    def verify_all(cls, forms: Sequence[Form]) -> None:
        verify_tables(forms)


def verify_tables(tables: Sequence[Any]) -> None:
    """ValueError unless each table's ``probs`` are probabilities of its scope's shape, finite, non-negative and
    summing to 1 over its Left values (within TOLERANCE), as a table's builder makes them. Tables of as many
    Left configurations are checked as one array: a network's hundred tables cost a few numpy calls."""
    rows: dict[int, list[np.ndarray]] = {}
    for table in tables:
        right, left = table.scope.right, table.scope.left
        probs = check_array(table.probs, tuple(v.card for v in right + left), "f", "a table's probabilities")
        width = math.prod(v.card for v in left)
        rows.setdefault(width, []).append(probs.reshape(-1, width))
    for parts in rows.values():
        flat = parts[0] if len(parts) == 1 else np.concatenate(parts)
        if not (flat.min() >= 0 and np.abs(flat.sum(axis=1) - 1.0).max() <= TOLERANCE):  # NaN fails both
            raise ValueError("a table whose entries are not probabilities summing to 1")


def nested_spec(array: np.ndarray, right: tuple[Variable, ...]) -> Any:
    """Write an array (right axes first) as nested mappings with list leaves."""
    if not right:
        return array.tolist()
    var = right[0]
    return {var.values[i]: nested_spec(array[i], right[1:]) for i in range(var.card)}


def build_table(scope: Scope, params: Any, ctx: BuildContext) -> Table:
    from .params import read_conditional

    if isinstance(params, dict) and list(map(str, params)) == ["p"] and not isinstance(params["p"], list):
        return _from_expressions(scope, params, ctx)
    left = scope.left

    def read_leaf(value: Any, container: Any, key: Any) -> np.ndarray:
        leaf = _read_left_table(value, list(left), ctx, container, key)
        total = leaf.sum()
        if abs(total - 1.0) > TOLERANCE:
            raise ctx.error(
                f"table of {scope.text()}: probabilities sum to {total:.9g}, not 1 (within {TOLERANCE:g})",
                container,
                key,
            )
        return leaf

    probs = read_conditional(params, scope.right, len(left), read_leaf, ctx, f"table of {scope.text()}")
    probs.setflags(write=False)
    return Table(scope, probs)


def _read_left_table(value: Any, left: list[Variable], ctx: BuildContext, container: Any, key: Any) -> np.ndarray:
    var = left[0]
    if not isinstance(value, list) or len(value) != var.card:
        got = f"{len(value)} entries" if isinstance(value, list) else repr(value)
        raise ctx.error(
            f"table: expected a list of {var.card} probabilities for {var.name} ({var.describe()}), got {got}",
            container,
            key,
        )
    if len(left) == 1:
        from .params import read_number

        numbers = [read_number(v, ctx, "table", value, i) for i, v in enumerate(value)]
        for i, p in enumerate(numbers):
            if p < 0:
                raise ctx.error(f"table: negative probability {p}", value, i)
        return np.asarray(numbers)
    return np.stack([_read_left_table(v, left[1:], ctx, value, i) for i, v in enumerate(value)])


def _from_expressions(scope: Scope, params: dict, ctx: BuildContext) -> Table:
    """``{p: EXPR}`` for a Left of two values, or ``{p: {VALUE: EXPR, ...}}``; checked at every cell."""
    from .exprparams import cell_suffix, evaluate_parameter, written
    from .params import mapping_items

    what, value = f"table of {scope.text()}", params["p"]
    if len(scope.left) != 1:
        raise ctx.error(f"{what}: p: needs one Left variable, {scope.text()} has {len(scope.left)}; "
                        "write the probabilities out instead", params, "p")
    var = scope.left[0]
    if isinstance(value, dict):
        where = f"{what} p"
        columns: list[Any] = [None] * var.card  # each filled: the items cover the domain
        for index, key in mapping_items(value, var, ctx, where):
            columns[index] = evaluate_parameter(value[key], scope, ctx, f"{where} of {var.values[index]}", value, key)
        probs = np.stack(columns, axis=-1)
    elif isinstance(value, str) and _reads_left(value, scope, ctx, f"{what} p", params):
        widened = Scope((), scope.right + scope.left)  # the cells of Right then Left: the table's (right..., left)
        probs = evaluate_parameter(value, widened, ctx, f"{what} p", params, "p")
    elif var.card == 2:
        second = evaluate_parameter(value, scope, ctx, f"{what} p", params, "p")
        _check_range(second[..., None], 1.0, f"{what}: p", scope, ctx, params)
        probs = np.stack([1 - second, second], axis=-1)
    else:
        choices = ", ".join(f"{v}: ..." for v in var.values[:4]) + (", ..." if var.card > 4 else "")
        raise ctx.error(f"{what}: p: one expression gives P({var.name}={var.values[-1]}) only when {var.name} has "
                        f"two values; it has {var.card} ({var.describe()}): give one per value, p: {{{choices}}}, "
                        f"or one expression that names {var.name} and gives the probability of each of its values",
                        params, "p")
    _check_range(probs, np.inf, f"{what}: p", scope, ctx, params)
    flat = probs.reshape(-1, var.card)
    total = flat.sum(axis=1)
    bad = np.flatnonzero(np.abs(total - 1.0) > TOLERANCE)
    if bad.size:
        raise ctx.error(f"{what}: p sums to {total[bad[0]]:.9g}, not 1 (within {TOLERANCE:g})"
                        f"{cell_suffix(scope, int(bad[0]))}", params, "p")
    probs.setflags(write=False)
    return Table(scope, probs, expression=written(value, ctx))


def _reads_left(text: str, scope: Scope, ctx: BuildContext, what: str, params: dict) -> bool:
    """True when the expression ``text`` names the Left variable (``S[i]`` of ``P(S[i] | S[i-1])``): it then gives
    the probability of each Left value at each Right configuration."""
    from .expr import ExpressionError
    from .exprparams import parsed

    try:
        expression = parsed(text, ctx)
    except ExpressionError as exc:
        raise ctx.error(f"{what}: {exc}", params, "p") from None
    left = scope.left[0].name
    return left in expression.names or any(f"{n.base}{n.at(ctx.constants)}" == left for n in expression.neighbours)


def _check_range(probs: np.ndarray, high: float, what: str, scope: Scope, ctx: BuildContext, params: dict) -> None:
    """Every probability in [0, high] (high 1 for one p; unbounded before a sum is checked), else name the first
    cell and Left value out of it."""
    from .exprparams import cell_suffix

    flat = probs.reshape(math.prod(v.card for v in scope.right), -1)
    bad = np.argwhere((flat < 0) | (flat > high))
    if bad.size:
        cell, column = (int(i) for i in bad[0])
        of = f" of {scope.left[0].values[column]}" if flat.shape[1] == scope.left[0].card else ""
        bounds = "in [0, 1]" if high == 1 else ">= 0"
        raise ctx.error(f"{what}{of} is {flat[cell, column]:g} (must be {bounds}){cell_suffix(scope, cell)}",
                        params, "p")
