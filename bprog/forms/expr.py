"""A small, whitelisted arithmetic language for deterministic forms and parameter expressions.

Expressions are parsed with :mod:`ast` and evaluated by walking the tree; only
numbers, strings, variable names, + - * / // % **, unary minus, comparisons,
``and``/``or``/``not``, ``a if c else b`` and calls to min, max, abs, round,
exp and log are accepted. Nothing is ever passed to ``eval``.

One parsed expression is evaluated two ways: on one configuration of Python
values (:meth:`Expression.__call__`, the deterministic form's, where strings
are values too), and over many cells at once (:meth:`Expression.over_cells`,
the parameters' way: numpy arrays of floats, labels only to be compared).
Over cells, every number an operation makes must be finite, or the error
names the cell (:class:`CellError`); ``a if c else b`` and ``and``/``or``
evaluate a branch only at the cells that take it, so ``1/X if X else 0`` is
fine at X = 0.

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
import math
import operator
from dataclasses import dataclass
from typing import Any, Callable, Mapping, cast

import numpy as np

from ..errors import excerpt
from ..limits import DEFAULT_LIMITS, Limits, over

_BINARY: dict[type, Callable[[Any, Any], Any]] = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.FloorDiv: operator.floordiv,
    ast.Mod: operator.mod,
    ast.Pow: operator.pow,
}
_COMPARE: dict[type, Callable[[Any, Any], bool]] = {
    ast.Eq: operator.eq,
    ast.NotEq: operator.ne,
    ast.Lt: operator.lt,
    ast.LtE: operator.le,
    ast.Gt: operator.gt,
    ast.GtE: operator.ge,
}
_FUNCTIONS: dict[str, Callable[..., Any]] = {
    "min": min, "max": max, "abs": abs, "round": round, "exp": math.exp, "log": math.log,
}
_ARITY: dict[str, tuple[int, int]] = {  # (fewest, most) arguments of each function
    "min": (2, 1_000), "max": (2, 1_000), "abs": (1, 1), "round": (1, 2), "exp": (1, 1), "log": (1, 1),
}
POWER_BITS = 1024  # a whole number an expression computes may have this many bits (about a float's range)
ROUND_DIGITS = 400  # round(x, n) takes |n| up to this: past a float's 324 decimals (and 1,024 bits) it changes nothing


class ExpressionError(ValueError):
    """The expression uses something outside the whitelist, or fails to evaluate."""


@dataclass(frozen=True)
class Expression:
    """A checked expression: its text, its parsed tree and the names it reads; called on an environment."""

    text: str
    tree: ast.Expression
    names: frozenset[str]
    max_string: int = DEFAULT_LIMITS.expression_string
    operations: int = 1  # its numbers, names, operations and calls: the work of evaluating it at one cell

    def __call__(self, env: Mapping[str, Any]) -> Any:
        try:
            return _eval(self.tree.body, env, self.max_string)
        except ZeroDivisionError:
            raise ExpressionError(f"division by zero in {_quoted(self.text)}") from None
        except (ArithmeticError, ValueError, TypeError) as exc:
            if isinstance(exc, ExpressionError):
                raise
            raise ExpressionError(f"{exc} in {_quoted(self.text)}") from None

    def over_cells(self, env: Mapping[str, np.ndarray], count: int) -> np.ndarray:
        """The expression at each of ``count`` cells, as floats: ``env`` maps each name to an array of
        its ``count`` values (floats, or strings for labels) or to one value for every cell.

        Raises :class:`CellError` naming the first cell where it fails (an operation giving a number
        that is not finite, a division by zero, the log of a number <= 0, a label used as a number).
        """
        arrays = {name: np.asarray(value) for name, value in env.items()}
        with np.errstate(all="ignore"):  # every result is checked for finiteness, so no warning is needed
            value = _cells(self.tree.body, arrays, np.arange(count))
        return np.broadcast_to(_number(value, "the result", np.arange(count)), (count,)).astype(float)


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
    operations = 0
    for node in ast.walk(tree):
        _check_node(node, text)
        operations += isinstance(node, ast.expr)
        if isinstance(node, ast.Name) and node.id not in _FUNCTIONS:
            names.add(node.id)
    return Expression(text, tree, frozenset(names), limits.expression_string, operations)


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
    if isinstance(node, ast.Constant):
        if not isinstance(node.value, (int, float, str)):
            raise ExpressionError(f"constant {excerpt(repr(node.value))} is not allowed in expression {_quoted(text)}")
        if isinstance(node.value, float) and not math.isfinite(node.value):
            raise ExpressionError(f"a number in {_quoted(text)} is too large (it reads as {node.value})")
        if type(node.value) is int and node.value.bit_length() > POWER_BITS:
            raise ExpressionError(f"a whole number in {_quoted(text)} has more than {POWER_BITS} bits")
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in _FUNCTIONS or node.keywords:
            raise ExpressionError(f"only {', '.join(list(_FUNCTIONS)[:-1])} and {list(_FUNCTIONS)[-1]} may be called "
                                  f"in {_quoted(text)}")
        fewest, most = _ARITY[node.func.id]
        if not fewest <= len(node.args) <= most:
            count = f"{fewest}" if fewest == most else f"{fewest} or {most}" if most < 1_000 else f"at least {fewest}"
            raise ExpressionError(f"{node.func.id} takes {count} argument{'s' if most > 1 else ''}, "
                                  f"not {len(node.args)}, in {_quoted(text)}")


def _binary(op: ast.operator, left: Any, right: Any, max_string: int) -> Any:
    """``left op right``; a string result is measured before it is made."""
    if isinstance(left, str) or isinstance(right, str):
        if isinstance(op, ast.Mod):
            raise ExpressionError("% takes numbers, not strings")
        if isinstance(op, ast.Mult) and isinstance(left, (str, int)) and isinstance(right, (str, int)):
            text, times = (left, right) if isinstance(left, str) else (right, left)
            length = len(text) * times if isinstance(text, str) and isinstance(times, int) \
                and not isinstance(times, bool) else 0
        elif isinstance(op, ast.Add) and isinstance(left, str) and isinstance(right, str):
            length = len(left) + len(right)
        else:
            length = 0
        if length > max_string:
            raise ExpressionError(over("characters of a string the expression makes", length,
                                       "expression_string", max_string))
    if isinstance(op, ast.Pow):
        return _power(left, right)
    return _whole(_BINARY[type(op)](left, right))


def _whole(result: Any) -> Any:
    """``result``, refused when it is a whole number of more than POWER_BITS bits (each operation's inputs are
    bounded so, so one operation can make at most twice as many before it is refused)."""
    if type(result) is int and result.bit_length() > POWER_BITS:
        raise ExpressionError(f"the expression makes a whole number of {result.bit_length():,} bits, more than "
                              f"{POWER_BITS}")
    return result


def _call(name: str, args: list[Any]) -> Any:
    """A function of the whitelist on evaluated arguments, each bounded before the call."""
    if name == "round" and len(args) == 2:
        digits = args[1]
        if not isinstance(digits, int) or isinstance(digits, bool):
            raise ExpressionError(f"round(x, n) needs a whole number n, got {excerpt(repr(digits))}")
        if abs(digits) > ROUND_DIGITS:
            raise ExpressionError(f"round(x, n) takes n from -{ROUND_DIGITS} to {ROUND_DIGITS}, got "
                                  f"{excerpt(str(digits))}")
    return _whole(_FUNCTIONS[name](*args))


def _power(base: Any, exponent: Any) -> Any:
    """``base ** exponent`` on Python numbers, a whole power measured before it is computed."""
    if isinstance(base, str) or isinstance(exponent, str):
        raise ExpressionError("** takes numbers, not strings")
    if isinstance(base, int) and isinstance(exponent, int) and exponent > 0 and abs(base) > 1:
        bits = exponent * math.log2(abs(base))
        if bits > POWER_BITS:
            raise ExpressionError(f"** would make a whole number of about {bits:,.0f} bits, "
                                  f"more than {POWER_BITS}")
    result = base ** exponent
    if isinstance(result, complex):
        shown = f"({base:g})" if base < 0 else f"{base:g}"
        raise ExpressionError(f"{shown} ** {exponent:g} is not a real number")
    return result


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
        return _call(cast(ast.Name, node.func).id, [_eval(a, env, max_string) for a in node.args])
    raise ExpressionError(f"cannot evaluate {type(node).__name__}")


class CellError(ExpressionError):
    """An expression evaluated over cells fails at one of them: ``cell`` is its index."""

    def __init__(self, problem: str, cell: int) -> None:
        super().__init__(problem)
        self.problem = problem
        self.cell = cell


_UFUNCS: dict[type, np.ufunc] = {
    ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.true_divide,
    ast.FloorDiv: np.floor_divide, ast.Mod: np.mod, ast.Pow: np.power,
}
_SYMBOLS: dict[type, str] = {
    ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.FloorDiv: "//", ast.Mod: "%", ast.Pow: "**",
}
_CELL_FUNCTIONS: dict[str, Callable[..., np.ndarray]] = {
    "min": lambda *a: np.minimum.reduce(np.broadcast_arrays(*a)),
    "max": lambda *a: np.maximum.reduce(np.broadcast_arrays(*a)),
    "abs": np.abs, "exp": np.exp, "log": np.log,
}


def _at(value: np.ndarray, i: int) -> Any:
    return value[i] if value.ndim else value[()]


def _shown(value: np.ndarray, cells: np.ndarray, i: int) -> str:
    """The number ``value`` has at cell position ``i``, in parentheses when negative (``(-1) ** 0.5``)."""
    number = float(_at(np.broadcast_to(value, cells.shape), i))
    return f"({number:g})" if number < 0 else f"{number:g}"


def _fail(problem: str, cells: np.ndarray, i: int = 0) -> CellError:
    return CellError(problem, int(cells[i]) if cells.size else 0)


def _is_label(value: np.ndarray) -> bool:
    return value.dtype.kind in "USO"


def _number(value: np.ndarray, what: str, cells: np.ndarray) -> np.ndarray:
    """``value`` as floats (a comparison's True is 1); a label is an error."""
    if _is_label(value):
        shown = _at(value, 0) if value.size else ""
        raise _fail(f"{what} needs numbers, got the label {excerpt(repr(str(shown)))}", cells)
    return value.astype(float)


def _finite(result: np.ndarray, cells: np.ndarray, describe: Callable[[int], str]) -> np.ndarray:
    bad = ~np.isfinite(result)
    if bad.any():
        i = int(np.flatnonzero(np.broadcast_to(bad, cells.shape))[0]) if cells.size else 0
        raise _fail(f"{describe(i)} is {_at(np.broadcast_to(result, cells.shape), i)}, not a finite number", cells, i)
    return result


def _truth(value: np.ndarray) -> np.ndarray:
    return value != "" if _is_label(value) else value.astype(bool)


def _subset(env: Mapping[str, np.ndarray], index: np.ndarray) -> dict[str, np.ndarray]:
    return {name: (value[index] if value.ndim else value) for name, value in env.items()}


def _assemble(count: int, parts: list[tuple[np.ndarray, np.ndarray]], cells: np.ndarray) -> np.ndarray:
    """One array of ``count`` cells from (cell positions, values there) parts."""
    labels = {_is_label(value) for _, value in parts}
    if len(labels) > 1:
        raise _fail("the branches of an expression give a label at some cells and a number at others", cells)
    dtype = np.result_type(*(value.dtype for _, value in parts)) if labels == {True} else float
    out = np.empty(count, dtype=dtype)
    for index, value in parts:
        out[index] = value if labels == {True} else value.astype(float)
    return out


def _branches(node: ast.IfExp | ast.BoolOp, env: Mapping[str, np.ndarray], cells: np.ndarray) -> np.ndarray:
    """``a if c else b``, ``and``, ``or``: each operand evaluated only at the cells that reach it."""
    count = cells.size
    if isinstance(node, ast.IfExp):
        test = np.broadcast_to(_truth(_cells(node.test, env, cells)), (count,))
        choices = [(np.flatnonzero(test), node.body), (np.flatnonzero(~test), node.orelse)]
        parts = [(index, _cells(branch, _subset(env, index), cells[index])) for index, branch in choices if index.size]
        return _assemble(count, parts, cells)
    parts, remaining = [], np.arange(count)  # and/or give True or False, as on one configuration
    for value_node in node.values:
        truth = np.broadcast_to(_truth(_cells(value_node, _subset(env, remaining), cells[remaining])),
                                remaining.shape)
        if value_node is node.values[-1]:
            parts.append((remaining, truth))
            break
        decided = truth if isinstance(node.op, ast.Or) else ~truth
        parts.append((remaining[decided], truth[decided]))
        remaining = remaining[~decided]
        if not remaining.size:
            break
    return _assemble(count, [p for p in parts if p[0].size], cells).astype(bool)


def _cells(node: ast.AST, env: Mapping[str, np.ndarray], cells: np.ndarray) -> np.ndarray:
    """``node`` at the cells ``cells`` (env holds the names' values there): an array of that many values, or one."""
    if isinstance(node, ast.Constant):
        return np.asarray(node.value, dtype=None if isinstance(node.value, str) else float)
    if isinstance(node, ast.Name):
        if node.id not in env:
            raise ExpressionError(f"unknown name {node.id!r}; known: {', '.join(sorted(env))}")
        return env[node.id]
    if isinstance(node, (ast.IfExp, ast.BoolOp)):
        return _branches(node, env, cells)
    if isinstance(node, ast.BinOp):
        return _cell_binary(node.op, _cells(node.left, env, cells), _cells(node.right, env, cells), cells)
    if isinstance(node, ast.UnaryOp):
        value = _cells(node.operand, env, cells)
        if isinstance(node.op, ast.Not):
            return ~_truth(value)
        number = _number(value, "unary -" if isinstance(node.op, ast.USub) else "unary +", cells)
        return -number if isinstance(node.op, ast.USub) else number
    if isinstance(node, ast.Compare):
        return _cell_compare(node, env, cells)
    if isinstance(node, ast.Call):
        return _cell_call(node, env, cells)
    raise ExpressionError(f"cannot evaluate {type(node).__name__}")


def _cell_binary(op: ast.operator, left: np.ndarray, right: np.ndarray, cells: np.ndarray) -> np.ndarray:
    symbol = _SYMBOLS[type(op)]
    left, right = _number(left, symbol, cells), _number(right, symbol, cells)
    if isinstance(op, (ast.Div, ast.FloorDiv, ast.Mod)):
        zero = np.broadcast_to(right == 0, cells.shape)
        if zero.any():
            raise _fail("division by zero", cells, int(np.flatnonzero(zero)[0]))
    result = _UFUNCS[type(op)](left, right)
    return _finite(result, cells, lambda i: f"{_shown(left, cells, i)} {symbol} {_shown(right, cells, i)}")


def _cell_compare(node: ast.Compare, env: Mapping[str, np.ndarray], cells: np.ndarray) -> np.ndarray:
    left = _cells(node.left, env, cells)
    result = np.asarray(True)
    for op, right_node in zip(node.ops, node.comparators):
        right = _cells(right_node, env, cells)
        if _is_label(left) != _is_label(right):  # a label is never equal to a number, and not ordered with one
            if not isinstance(op, (ast.Eq, ast.NotEq)):
                raise _fail("a label cannot be ordered with a number", cells)
            step = np.asarray(isinstance(op, ast.NotEq))
        else:
            step = np.asarray(_COMPARE[type(op)](left, right))
        result = result & step
        left = right
    return result


def _round_cells(value: np.ndarray, digits: int) -> np.ndarray:
    """``round(value, digits)`` as Python rounds floats, where numpy's scaling by 10**digits would overflow: past
    308 digits to the left every float rounds to 0, and a float too large to scale has no digit that far right."""
    if digits < -308:
        return value * 0.0
    with np.errstate(all="ignore"):
        rounded = np.round(value, digits)
    return np.where(np.isfinite(rounded), rounded, value) if digits > 0 else rounded


def _cell_call(node: ast.Call, env: Mapping[str, np.ndarray], cells: np.ndarray) -> np.ndarray:
    name = cast(ast.Name, node.func).id  # the checker lets only a function's name be called
    args = [_number(_cells(a, env, cells), name, cells) for a in node.args]
    if name == "round":
        if len(args) == 2 and (args[1].ndim or not float(args[1]).is_integer()):
            raise _fail("round(x, n) needs n to be one whole number at every cell", cells)
        if len(args) == 2 and abs(float(args[1])) > ROUND_DIGITS:
            raise _fail(f"round(x, n) takes n from -{ROUND_DIGITS} to {ROUND_DIGITS}, got {float(args[1]):g}", cells)
        return _round_cells(args[0], int(args[1]) if len(args) == 2 else 0)
    if name == "log":
        bad = np.broadcast_to(args[0] <= 0, cells.shape)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise _fail(f"log({_shown(args[0], cells, i)}) is not defined (log needs a number > 0)", cells, i)
    result = _CELL_FUNCTIONS[name](*args)
    return _finite(result, cells, lambda i: f"{name}({_shown(args[0], cells, i)})")
