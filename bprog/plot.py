"""Plots of answers, through matplotlib (the optional extra ``figures``), imported only when a plot is asked for.

A 1-D answer is a bar chart; a 2-D answer a heat map, the first variable
along x and the second along y (as the prediction P(Dir' Prox' | ...) of
Fig. 4 of the Koala paper). More searched variables are refused: plot a
marginal of one or two of them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

import numpy as np

from .errors import BprogError
from .html import answer_title

if TYPE_CHECKING:
    from .distribution import Distribution

MAX_TICKS = 24  # value labels on an axis at most (every k-th shown beyond)
BAR_COLOUR = "#4c72b0"


class MissingExtraError(BprogError):
    """An optional extra needed for what was asked is not installed."""


def require_matplotlib(what: str) -> None:
    """Raise one line naming the extra when matplotlib is missing (checked before any work)."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise MissingExtraError(f"{what} needs matplotlib: install the extra bprog[figures] "
                                "(pip install 'bprog[figures]')") from None


def plot_answer(answer: "Distribution", ax: Any = None) -> Any:
    """Draw ``answer`` on ``ax`` (a new pyplot figure's axes when None) and return the Axes."""
    count = len(answer.variables)
    if count not in (1, 2):
        names = ", ".join(answer.names)
        raise BprogError(f"plot draws one or two searched variables, not {count} ({names}); "
                         f"plot a marginal, e.g. answer.marginal({list(answer.names[:2])!r}).plot()")
    require_matplotlib("plot")
    if ax is None:
        import matplotlib.pyplot as plt

        _, ax = plt.subplots(figsize=(6.0, 3.6) if count == 1 else (6.0, 4.2))
    title = answer_title(answer.names, answer.known)
    if count == 1:
        _bars(ax, answer.variables[0].name, answer.variables[0].values, answer.probs)
    else:
        _heat_map(ax, [v.name for v in answer.variables], [v.values for v in answer.variables], answer.probs)
    ax.set_title(title if answer.method == "exact" else f"{title} ({answer.method})", fontsize=10)
    return ax


def _bars(ax: Any, name: str, values: Sequence[Any], probs: np.ndarray) -> None:
    positions = np.arange(len(values))
    ax.bar(positions, probs, color=BAR_COLOUR, width=0.8)
    _ticks(ax.set_xticks, positions, values)
    ax.set_xlabel(name)
    ax.set_ylabel("P")
    ax.set_ylim(0.0, max(1e-12, float(probs.max())) * 1.08)


def _heat_map(ax: Any, names: Sequence[str], values: Sequence[Sequence[Any]], probs: np.ndarray) -> None:
    image = ax.imshow(probs.T, origin="lower", aspect="auto", cmap="viridis", interpolation="nearest")
    _ticks(ax.set_xticks, np.arange(len(values[0])), values[0])
    _ticks(ax.set_yticks, np.arange(len(values[1])), values[1])
    ax.set_xlabel(names[0])
    ax.set_ylabel(names[1])
    ax.figure.colorbar(image, ax=ax, label="P")


def _ticks(set_ticks: Any, positions: np.ndarray, values: Sequence[Any]) -> None:
    step = max(1, -(-len(values) // MAX_TICKS))
    set_ticks(positions[::step], [str(v) for v in values[::step]])

