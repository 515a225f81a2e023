"""Comparative words that follow the numbers: a difference within a run's noise is "no measurable change".

A report compares one run's measures. Two shares of independent trials (successes of n goals, flips of n steps)
differ measurably when their difference exceeds 1.96 standard errors of a difference of proportions (the normal
approximation of a 95% two-sided test); a count of cells or a distance, which has no such model, differs
measurably when the difference reaches a stated threshold. A share of a run's *steps* (time at a location, steps
localised right) is not a share of independent trials: consecutive steps are alike, so such a share counts one
sample per :data:`STEPS_PER_SAMPLE` steps (2 s, an estimate: about twice the 0.9 s a turn in place takes across
one Dir sector), not one per step. Every sentence built here names the numbers it
compares.
"""

from __future__ import annotations

import math

Z95 = 1.96
STEPS_PER_SAMPLE = 20
CELL_THRESHOLD = 5 / 108  # coverage: fewer than 5 of the 108 cells apart is no measurable change


def step_samples(steps: int) -> int:
    """The independent samples a share of ``steps`` consecutive control steps counts as."""
    return max(1, steps // STEPS_PER_SAMPLE)


def _pct(x: float) -> str:
    return f"{100 * x:.1f}%"


def shares_differ(a: float, n_a: int, b: float, n_b: int) -> bool:
    """Whether shares ``a`` (of ``n_a`` trials) and ``b`` (of ``n_b``) differ beyond their noise (95%)."""
    if n_a <= 0 or n_b <= 0:
        return False
    se = math.sqrt(a * (1 - a) / n_a + b * (1 - b) / n_b)
    return abs(a - b) > Z95 * se if se > 0 else a != b


def versus(a: float, b: float, differ: bool, higher: str = "higher than", lower: str = "lower than",
           same: str = "not measurably different from") -> str:
    """``a`` against ``b`` in words, "not measurably different" unless ``differ``."""
    if not differ or a == b:
        return same
    return higher if a > b else lower


def share_versus(a: float, n_a: int, b: float, n_b: int, higher: str = "higher than", lower: str = "lower than",
                 same: str = "not measurably different from") -> str:
    """Two shares of trials against each other in words, tested against their noise."""
    return versus(a, b, shares_differ(a, n_a, b, n_b), higher, lower, same)


def threshold_versus(a: float, b: float, threshold: float, higher: str = "higher than", lower: str = "lower than",
                     same: str = "not measurably different from") -> str:
    """Two measures in words: a difference under ``threshold`` is no measurable difference."""
    return versus(a, b, abs(a - b) >= threshold, higher, lower, same)


def change(before: float, n_before: int, after: float, n_after: int, noun: str) -> str:
    """How a share moved, in words with its numbers: "raises the X (a → b)", or no measurable change."""
    moved = f"({_pct(before)} → {_pct(after)})"
    if not shares_differ(before, n_before, after, n_after) or before == after:
        return f"makes no measurable change to {noun} {moved}, within this run's noise"
    return f"{'raises' if after > before else 'lowers'} {noun} {moved}"


def points(a: float, n_a: int, b: float, n_b: int) -> str:
    """The change from ``a`` to ``b`` in points, and whether it is measurable."""
    words = f"{100 * (b - a):+.1f} points"
    return words if shares_differ(a, n_a, b, n_b) else f"{words}, no measurable change"
