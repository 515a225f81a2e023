"""Reading parameters that vary with the right-hand variables of a term.

A conditional parameter is either one leaf for every configuration of the
right variables, or nested mappings (or lists) keyed by the right variables'
values, in the order the term names them, with a leaf at the bottom.
"""

from __future__ import annotations

from typing import Any, Callable, Sequence

import numpy as np

from ..variables import Variable, is_number
from .base import BuildContext

LeafReader = Callable[[Any, Any, Any], np.ndarray]  # (value, container, key) -> array


def nesting_depth(value: Any) -> int:
    """How deep lists/mappings nest (0 for a scalar); follows the first item."""
    depth = 0
    while isinstance(value, (list, dict)):
        if not value:
            return depth + 1
        value = next(iter(value.values())) if isinstance(value, dict) else value[0]
        depth += 1
    return depth


def read_conditional(
    value: Any,
    right: Sequence[Variable],
    leaf_depth: int,
    read_leaf: LeafReader,
    ctx: BuildContext,
    what: str,
    container: Any = None,
    key: Any = None,
) -> np.ndarray:
    """An array of shape (right cards..., leaf shape...) from a spec value."""
    depth = nesting_depth(value)
    if not right or depth == leaf_depth:
        leaf = read_leaf(value, container, key)
        shape = tuple(v.card for v in right) + leaf.shape
        return np.broadcast_to(leaf, shape).copy()
    return _read_level(value, list(right), read_leaf, ctx, what, container, key, ())


def _read_level(
    value: Any,
    right: list[Variable],
    read_leaf: LeafReader,
    ctx: BuildContext,
    what: str,
    container: Any,
    key: Any,
    path: tuple[str, ...],
) -> np.ndarray:
    if not right:
        return read_leaf(value, container, key)
    var = right[0]
    where = f"{what}" + (f" at {', '.join(path)}" if path else "")
    if isinstance(value, dict):
        items = mapping_items(value, var, ctx, where)
    elif isinstance(value, list):
        if len(value) != var.card:
            raise ctx.error(
                f"{where}: expected {var.card} entries for the values of {var.name} "
                f"({var.describe()}), got {len(value)}",
                container,
                key,
            )
        items = [(i, i) for i in range(var.card)]
    else:
        raise ctx.error(
            f"{where}: expected a mapping keyed by the values of {var.name} ({var.describe()})",
            container,
            key,
        )
    parts: list[Any] = [None] * var.card  # each filled: the items cover the domain
    for index, item_key in items:
        label = f"{var.name}={var.values[index]}"
        parts[index] = _read_level(
            value[item_key], right[1:], read_leaf, ctx, what, value, item_key, path + (label,)
        )
    shapes = {p.shape for p in parts}
    if len(shapes) != 1:
        raise ctx.error(f"{where}: entries have different shapes {sorted(shapes)}", container, key)
    return np.stack(parts)


def mapping_items(value: dict, var: Variable, ctx: BuildContext, where: str) -> list[tuple[int, Any]]:
    items: list[tuple[int, Any]] = []
    seen: dict[int, Any] = {}
    for item_key in value:
        index = _key_index(item_key, var)
        if index is None:
            raise ctx.error(
                f"{where}: {item_key!r} is not a value of {var.name}; valid: {var.describe()}",
                value,
                item_key,
            )
        if index in seen:
            raise ctx.error(f"{where}: value {var.values[index]!r} of {var.name} given twice", value, item_key)
        seen[index] = item_key
        items.append((index, item_key))
    missing = [str(var.values[i]) for i in range(var.card) if i not in seen]
    if missing:
        raise ctx.error(f"{where}: missing values of {var.name}: {', '.join(missing)}", value)
    return items


def _key_index(key: Any, var: Variable) -> int | None:
    if var.numeric:
        if is_number(key):
            number = key
        elif isinstance(key, str):
            try:
                number = float(key)
            except ValueError:
                return None
        else:
            return None
        if float(number).is_integer():
            number = int(number)
        return var._index.get(number)
    if isinstance(key, bool):
        return None
    return var._index.get(str(key)) if key is not None else None


def read_number(value: Any, ctx: BuildContext, what: str, container: Any, key: Any) -> float:
    if not is_number(value):
        raise ctx.error(f"{what}: expected a number, got {value!r}", container, key)
    number = float(value)
    if not np.isfinite(number):
        raise ctx.error(f"{what}: expected a finite number, got {value!r}", container, key)
    return number
