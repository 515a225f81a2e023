"""A small, whitelisted arithmetic language for deterministic forms.

Expressions are parsed with :mod:`ast` and evaluated by walking the tree; only
numbers, strings, variable names, + - * / // %, unary minus, comparisons,
``and``/``or``/``not``, ``a if c else b`` and calls to min, max, abs and round
are accepted. Nothing is ever passed to ``eval``.

An expression is bounded before it runs: its length (``expression_chars``),
its nesting (``expression_depth``, measured without recursion, so evaluating
it cannot overflow the stack) and every string it computes
(``expression_string``, checked before the string is made; ``%`` takes
numbers only, so no format string can widen a value). Any failure while
evaluating (``round(inf)``, a string compared with a number, an overflow) is
an :class:`ExpressionError`.
"""

from __future__ import annotations

import ast
import operator
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from ..errors import excerpt
from ..limits import DEFAULT_LIMITS, Limits, over

_BINARY: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.FloorDiv: operator.floordiv,
    ast.Mod: operator.mod,
}
_COMPARE: dict[type, Callable[[Any, Any], bool]] = {
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
}
_FUNCTIONS: dict[str, Callable[..., Any]] = {"min": min, "max": max, "abs": abs, "round": round}


class ExpressionError(ValueError):
    """The expression uses something outside the whitelist, or fails to evaluate."""


@dataclass(frozen=True)
class Expression:
    text: str
    tree: ast.Expression
    names: frozenset[str]
    max_string: int = DEFAULT_LIMITS.expression_string

    def __call__(self, env: Mapping[str, Any]) -> Any:
        try:
            return _eval(self.tree.body, env, self.max_string)
        except ZeroDivisionError:
            raise ExpressionError(f"division by zero in {_quoted(self.text)}") from None
        except (ArithmeticError, ValueError, TypeError) as exc:
            if isinstance(exc, ExpressionError):
                raise
            raise ExpressionError(f"{exc} in {_quoted(self.text)}") from None


def parse_expression(text: str, limits: Limits = DEFAULT_LIMITS) -> Expression:
    """The expression ``text``, checked against the whitelist and ``limits`` before anything is evaluated."""
    if len(text) > limits.expression_chars:
        raise ExpressionError(over("characters of the expression", len(text), "expression_chars",
                                   limits.expression_chars))
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as exc:
        raise ExpressionError(f"cannot parse expression {_quoted(text)}: {exc.msg}") from None
    except (ValueError, RecursionError, MemoryError) as exc:  # null bytes, a parser stack exhausted
        raise ExpressionError(f"cannot parse expression {_quoted(text)}: {type(exc).__name__}") from None
    depth = _depth(tree)
    if depth > limits.expression_depth:
        raise ExpressionError(over(f"nesting of {_quoted(text)}", depth, "expression_depth", limits.expression_depth))
    names: set[str] = set()
    for node in ast.walk(tree):
        _check_node(node, text)
        if isinstance(node, ast.Name) and node.id not in _FUNCTIONS:
            names.add(node.id)
    return Expression(text, tree, frozenset(names), limits.expression_string)


def _depth(tree: ast.AST) -> int:
    """How deep the tree nests, walked with a stack of its own."""
    deepest, stack = 0, [(tree, 1)]
    while stack:
        node, depth = stack.pop()
        deepest = max(deepest, depth)
        stack.extend((child, depth + 1) for child in ast.iter_child_nodes(node))
    return deepest


def _quoted(text: str) -> str:
    return excerpt(repr(text))


_ALLOWED = (
    ast.Expression, ast.Constant, ast.Name, ast.Load, ast.BinOp, ast.UnaryOp, ast.USub, ast.UAdd,
    ast.Compare, ast.BoolOp, ast.And, ast.Or, ast.Not, ast.IfExp, ast.Call,
    *_BINARY, *_COMPARE,
)


def _check_node(node: ast.AST, text: str) -> None:
    if not isinstance(node, _ALLOWED):
        raise ExpressionError(f"{type(node).__name__} is not allowed in expression {_quoted(text)}")
    if isinstance(node, ast.Constant) and not isinstance(node.value, (int, float, str)):
        raise ExpressionError(f"constant {excerpt(repr(node.value))} is not allowed in expression {_quoted(text)}")
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in _FUNCTIONS or node.keywords:
            raise ExpressionError(f"only min, max, abs and round may be called in {_quoted(text)}")


def _binary(op: ast.operator, left: Any, right: Any, max_string: int) -> Any:
    """``left op right``; a string result is measured before it is made."""
    if isinstance(left, str) or isinstance(right, str):
        if isinstance(op, ast.Mod):
            raise ExpressionError("% takes numbers, not strings")
        if isinstance(op, ast.Mult) and isinstance(left, (str, int)) and isinstance(right, (str, int)):
            text, times = (left, right) if isinstance(left, str) else (right, left)
            length = len(text) * times if isinstance(times, int) and not isinstance(times, bool) else 0
        elif isinstance(op, ast.Add) and isinstance(left, str) and isinstance(right, str):
            length = len(left) + len(right)
        else:
            length = 0
        if length > max_string:
            raise ExpressionError(over("characters of a string the expression makes", length,
                                       "expression_string", max_string))
    return _BINARY[type(op)](left, right)


def _eval(node: ast.AST, env: Mapping[str, Any], max_string: int = DEFAULT_LIMITS.expression_string) -> Any:
    if isinstance(node, ast.Constant):
        return node.value
    if isinstance(node, ast.Name):
        if node.id not in env:
            raise ExpressionError(f"unknown name {node.id!r}; known: {', '.join(sorted(env))}")
        return env[node.id]
    if isinstance(node, ast.BinOp):
        return _binary(node.op, _eval(node.left, env, max_string), _eval(node.right, env, max_string), max_string)
    if isinstance(node, ast.UnaryOp):
        value = _eval(node.operand, env, max_string)
        if isinstance(node.op, ast.Not):
            return not value
        return -value if isinstance(node.op, ast.USub) else +value
    if isinstance(node, ast.Compare):
        left = _eval(node.left, env, max_string)
        for op, right_node in zip(node.ops, node.comparators):
            right = _eval(right_node, env, max_string)
            if not _COMPARE[type(op)](left, right):
                return False
            left = right
        return True
    if isinstance(node, ast.BoolOp):
        values = (_eval(v, env, max_string) for v in node.values)
        return all(values) if isinstance(node.op, ast.And) else any(values)
    if isinstance(node, ast.IfExp):
        return _eval(node.body, env, max_string) if _eval(node.test, env, max_string) \
            else _eval(node.orelse, env, max_string)
    if isinstance(node, ast.Call):
        return _FUNCTIONS[node.func.id](*(_eval(a, env, max_string) for a in node.args))
    raise ExpressionError(f"cannot evaluate {type(node).__name__}")
