"""Parameters written as expressions of a term's Right variables, evaluated over all parent cells at once.

A parameter such as ``gaussian: {mean: "2*Pos + 5", sd: "1 + Pos/10"}`` is one
expression of the expression language (:mod:`bprog.forms.expr`) whose names
are the term's Right variables (their values, as the deterministic form uses
them) and the named integers of the build context (a spec's constants, a
family's index). It is evaluated once, vectorised over the grid of the Right
variables' configurations (the *cells*), and any failure names its cell.
"""

from __future__ import annotations

import ast
import copy
import math
from typing import Any, Mapping

import numpy as np

from ..errors import LimitError, excerpt
from ..limits import CELL_STEPS, VECTORISED_SHARE, over
from .base import BuildContext, Scope
from .expr import CellError, Expression, ExpressionError, parse_expression
from .params import read_number


def is_expression(value: Any) -> bool:
    """True when a parameter is an expression, or a list (of lists) holding one."""
    if isinstance(value, str):
        return True
    return isinstance(value, list) and any(is_expression(item) for item in value)


def written(value: Any, ctx: BuildContext) -> Any:
    """A parameter as ``to_spec`` writes it back: plain lists, mappings, numbers and expressions, each
    expression with the constants of ``ctx`` it uses written as their values, so that it reads the same
    outside the context that defined them (a family's member saved on its own)."""
    if isinstance(value, list):
        return [written(item, ctx) for item in value]
    if isinstance(value, dict):
        return {key: written(item, ctx) for key, item in value.items()}
    if isinstance(value, str):
        return standalone_text(parse_expression(value, ctx.limits), ctx.constants)
    return value


def standalone_text(expression: Expression, constants: Mapping[str, int]) -> str:
    """The expression's text, the constants it uses replaced by their values (``Pos + 2*k`` -> ``Pos + 2 * 3``)."""
    used = expression.names & set(constants)
    if not used:
        return expression.text
    tree = copy.deepcopy(expression.tree)
    for node in ast.walk(tree):
        for field, child in ast.iter_fields(node):
            if isinstance(child, ast.Name) and child.id in used:
                setattr(node, field, ast.Constant(constants[child.id]))
            elif isinstance(child, list):
                child[:] = [ast.Constant(constants[c.id]) if isinstance(c, ast.Name) and c.id in used else c
                            for c in child]
    return ast.unparse(tree)


def cell_text(scope: Scope, cell: int) -> str:
    """``Pos=3`` or ``A=1 B=yes``: the Right configuration at flat index ``cell`` (C order)."""
    if not scope.right:
        return ""
    where = np.unravel_index(cell, tuple(v.card for v in scope.right))
    return " ".join(f"{v.name}={v.values[int(i)]}" for v, i in zip(scope.right, where))


def cell_suffix(scope: Scope, cell: int) -> str:
    """`` at Pos=3``, the place a message about one cell ends with (nothing for a term without Right variables)."""
    return f" at {cell_text(scope, cell)}" if scope.right else ""


def check_cells(scope: Scope, ctx: BuildContext, what: str, expression: Expression, vectorised: bool) -> int:
    """The number of Right configurations ``expression`` is evaluated at, refused over ``expression_cells``,
    and its work charged to the program's ``expression_steps``, before it is evaluated: (operations +
    CELL_STEPS) a cell evaluated in Python, operations / VECTORISED_SHARE a cell evaluated by numpy over all."""
    cells = math.prod(v.card for v in scope.right)
    if cells > ctx.limits.expression_cells:
        names = " ".join(v.name for v in scope.right)
        raise LimitError(over(f"{what}: configurations of {names} to evaluate the expression at",
                              cells, "expression_cells", ctx.limits.expression_cells), ctx.source, ctx.line)
    steps = -(-cells * expression.operations // VECTORISED_SHARE) if vectorised else \
        cells * (expression.operations + CELL_STEPS)
    budget = ctx.options.get("budget")  # a spec's load (a program built in Python has no whole-program budget)
    if budget is None:
        ctx.limits.check("expression_steps", steps, f"{what}: steps of the expression", ctx.source, ctx.line)
    else:
        budget.charge_steps(steps, what, ctx.source, ctx.line)
    return cells


def parse_parameter(text: str, scope: Scope, ctx: BuildContext, what: str, container: Any, key: Any) -> Expression:
    """``text`` parsed, every name it uses a Right variable or a named integer of ``ctx``."""
    try:
        expression = parse_expression(text, ctx.limits)
    except ExpressionError as exc:
        raise ctx.error(f"{what}: {exc}", container, key) from None
    right = {v.name for v in scope.right}
    valid = right | set(ctx.constants)
    unknown = sorted(expression.names - valid)
    if unknown:
        raise ctx.error(f"{what}: unknown name {unknown[0]!r} in {excerpt(repr(expression.text))}; valid names: "
                        f"{', '.join(sorted(valid)) or '(none)'}", container, key)
    both = sorted(expression.names & right & set(ctx.constants))
    if both:
        raise ctx.error(f"{what}: {both[0]!r} in {excerpt(repr(expression.text))} is both a Right variable of "
                        f"{scope.text()} and a constant; rename one of them", container, key)
    return expression


def grid_values(scope: Scope, ctx: BuildContext, names: frozenset[str]) -> dict[str, np.ndarray]:
    """The values of ``names`` at every cell: Right variables as arrays over the cells, constants as numbers."""
    shape = tuple(v.card for v in scope.right)
    positions = np.indices(shape).reshape(len(shape), math.prod(shape))
    env: dict[str, np.ndarray] = {}
    for axis, var in enumerate(scope.right):
        if var.name in names:
            domain = var.points if var.numeric else np.array([str(x) for x in var.values])
            env[var.name] = domain[positions[axis]]
    for name in names - set(env):
        env[name] = np.asarray(float(ctx.constants[name]))
    return env


def evaluate_parameter(value: Any, scope: Scope, ctx: BuildContext, what: str, container: Any,
                       key: Any) -> np.ndarray:
    """A number or an expression at every cell: an array of shape (right cards...)."""
    shape = tuple(v.card for v in scope.right)
    if not isinstance(value, str):
        return np.full(shape, read_number(value, ctx, what, container, key))
    expression = parse_parameter(value, scope, ctx, what, container, key)
    cells, shown = check_cells(scope, ctx, what, expression, True), excerpt(repr(value))
    try:
        result = expression.over_cells(grid_values(scope, ctx, expression.names), cells)
    except CellError as exc:
        raise ctx.error(f"{what} {shown}: {exc.problem}{cell_suffix(scope, exc.cell)}", container, key) from None
    except ExpressionError as exc:
        raise ctx.error(f"{what} {shown}: {exc}{cell_suffix(scope, 0)}", container, key) from None
    return result.reshape(shape)


def read_parameter_grid(value: Any, leaf: tuple[int, ...], scope: Scope, ctx: BuildContext, what: str,
                        container: Any, key: Any) -> np.ndarray:
    """A parameter of shape ``leaf`` (a number, a vector, a matrix) whose entries are numbers or expressions,
    at every cell: an array of shape (right cards...) + leaf."""
    if not leaf:
        return evaluate_parameter(value, scope, ctx, what, container, key)
    if not isinstance(value, list) or len(value) != leaf[0]:
        got = f"{len(value)} entries" if isinstance(value, list) else repr(value)
        raise ctx.error(f"{what}: expected a list of {leaf[0]} numbers or expressions, got {got}", container, key)
    parts = [read_parameter_grid(item, leaf[1:], scope, ctx, what, value, i) for i, item in enumerate(value)]
    return np.stack(parts, axis=len(scope.right))
