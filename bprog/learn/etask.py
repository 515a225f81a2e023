"""What one E step of EM computes on a chunk: its task, its result, and the refusal of an impossible row."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..errors import DataError

if TYPE_CHECKING:
    from .fit import TermLearner


class ImpossibleRow(DataError):
    """A row whose observed values have probability 0 under the current model; ``row`` counts from the start."""

    def __init__(self, row: int, text: str) -> None:
        super().__init__(text)
        self.row, self.text = row, text

    def __reduce__(self):  # raised on a worker process: rebuilt from its two arguments
        return type(self), (self.row, self.text)


@dataclass(frozen=True, eq=False)
class EStepTask:
    """What an E step needs besides the program: the coded columns' variables, the latent ones, the learners
    (in the order of the statistics), and the seed of a randomised first step (None: the exact posterior)."""

    columns: tuple[str, ...]
    latent: tuple[str, ...]
    learners: tuple["TermLearner", ...]
    seed: tuple[int, ...] | None = None


@dataclass(frozen=True, eq=False)
class ChunkResult:
    stats: tuple[Any, ...]
    loglik: float
    rows: int

    def merge(self, other: "ChunkResult") -> "ChunkResult":
        return ChunkResult(tuple(a.merge(b) for a, b in zip(self.stats, other.stats)), self.loglik + other.loglik,
                           self.rows + other.rows)
