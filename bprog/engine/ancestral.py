"""Ancestral sampling: joint draws of every variable of a program, each term after its Right side."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .backward import draw_rows
from .structure import TermShape


def topological(terms: Sequence[TermShape]) -> list[int]:
    """Term indices ordered so that every Right variable is drawn before the terms that need it."""
    owner = {name: i for i, t in enumerate(terms) for name in t.left}
    order: list[int] = []
    state: dict[int, int] = {}  # 1: in progress, 2: done
    for start in range(len(terms)):
        stack = [(start, iter(terms[start].right))]
        if state.get(start):
            continue
        state[start] = 1
        while stack:
            i, parents = stack[-1]
            for name in parents:
                j = owner.get(name)
                if j is not None and not state.get(j):
                    state[j] = 1
                    stack.append((j, iter(terms[j].right)))
                    break
            else:
                stack.pop()
                state[i] = 2
                order.append(i)
    return order


def ancestral_sample(terms: Sequence[TermShape], log_tables: Sequence[np.ndarray], n: int,
                     rng: np.random.Generator) -> dict[str, np.ndarray]:
    """``n`` joint draws (value indices per variable) from the product of the terms."""
    drawn: dict[str, np.ndarray] = {}
    for i in topological(terms):
        term, table = terms[i], log_tables[i]
        k = len(term.left)
        left_shape = table.shape[:k]
        by_parents = np.moveaxis(table, tuple(range(k)), tuple(range(table.ndim - k, table.ndim)))
        log_w = by_parents[tuple(drawn[name] for name in term.right)] if term.right else by_parents[None]
        width = int(np.prod(left_shape))  # not -1: with n = 0 draws, the row count cannot be inferred
        flat = draw_rows(np.broadcast_to(log_w.reshape(log_w.shape[0], width), (n, width)), rng)
        for name, values in zip(term.left, np.unravel_index(flat, left_shape)):
            drawn[name] = values.astype(np.intp)
    return drawn
