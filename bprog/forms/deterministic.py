"""The deterministic form: Left is a function of Right.

Written either as an expression (``deterministic: "min(A + B, 3)"``) or as
nested mappings keyed by the Right values with a Left value at each leaf.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import EvidenceError
from .base import BuildContext, Form, Scope, check_array
from .expr import ExpressionError
from .exprparams import check_cells, parse_parameter, standalone_text
from .params import read_conditional


@dataclass(frozen=True, eq=False)
class Deterministic(Form):
    """``index`` has shape (right...): the Left value index for each Right configuration."""

    kind = "deterministic"
    scope: Scope
    index: np.ndarray
    expression: str | None = None

    def compute_log_table(self) -> np.ndarray:
        left = self.scope.left[0]
        table = np.full((left.card,) + self.index.shape, -np.inf)
        grids = np.indices(self.index.shape)
        table[(self.index,) + tuple(grids)] = 0.0
        return table

    def verify(self) -> None:
        if len(self.scope.left) != 1:
            raise ValueError(f"deterministic {self.scope.text()}: one Left variable")
        index = check_array(self.index, tuple(v.card for v in self.scope.right), "iu", f"{self.scope.text()}")
        if index.size and not (index.min() >= 0 and index.max() < self.scope.left[0].card):
            raise ValueError(f"deterministic {self.scope.text()}: a value index out of the domain")

    def to_spec(self) -> Any:
        if self.expression is not None:
            return {"deterministic": self.expression}
        from .table import nested_spec

        values = np.array(self.scope.left[0].values, dtype=object)[self.index]
        return {"deterministic": nested_spec(values, self.scope.right)}


def build_deterministic(scope: Scope, params: Any, ctx: BuildContext) -> Deterministic:
    if len(scope.left) != 1:
        raise ctx.error(f"deterministic needs exactly one Left variable, {scope.text()} has {len(scope.left)}")
    left = scope.left[0]
    if isinstance(params, str):
        return _from_expression(scope, params, ctx)

    def read_leaf(value: Any, container: Any, key: Any) -> np.ndarray:
        try:
            return np.array(left.index(value))
        except EvidenceError as exc:
            raise ctx.error(f"deterministic: {exc}", container, key) from None

    index = read_conditional(params, scope.right, 0, read_leaf, ctx, f"deterministic {scope.text()}")
    return Deterministic(scope, index.astype(np.intp))


def _from_expression(scope: Scope, text: str, ctx: BuildContext) -> Deterministic:
    left = scope.left[0]
    what = f"deterministic {scope.text()}"
    expression = parse_parameter(text, scope, ctx, what, None, None)
    check_cells(scope, ctx, what, expression, False)  # each cell is one evaluation in Python: refuse before the first
    constants = {name: ctx.constants[name] for name in expression.names if name in ctx.constants}
    index = np.zeros(tuple(v.card for v in scope.right), dtype=np.intp)
    for combo in itertools.product(*(range(v.card) for v in scope.right)):
        env = {v.name: v.values[i] for v, i in zip(scope.right, combo)}
        try:
            result = expression({**constants, **env})
            index[combo] = left.index(result)
        except (ExpressionError, EvidenceError) as exc:
            shown = " ".join(f"{k}={v}" for k, v in env.items())
            raise ctx.error(f"{what} at {shown}: {exc}") from None
    return Deterministic(scope, index, expression=standalone_text(expression, ctx.constants))
