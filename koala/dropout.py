"""Sensor dropouts: each proximity reading missing with probability P, as a real log has gaps.

A dropped reading is recorded as an empty cell (``None`` in a record; the CSV
log writes nothing between its commas). The sensor model is then learned
through the gaps by EM (``bprog.learn(..., missing="em")``) and a missing
reading is simply not evidence when localising
(:func:`koala.experiment.sensor.localise`). The dropouts are drawn from their
own generator, so a run with P = 0 draws exactly what it drew before.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

PROXIMITY = tuple(f"px{i}" for i in range(16))
DROPOUT_STREAM = 0xD809  # mixed into the run's seed for the dropouts' own generator


def check_dropout(p: float) -> float:
    if not 0 <= p < 1:
        raise ValueError(f"--sensor-dropout is a probability in [0, 1), got {p}")
    return float(p)


def dropout_rng(seed: int) -> np.random.Generator:
    return np.random.default_rng([seed, DROPOUT_STREAM])


class DroppingRecorder:
    """Writes each record to ``recorder`` with each of ``columns`` replaced by None with probability ``p``."""

    def __init__(self, recorder, p: float, rng: np.random.Generator, columns: Sequence[str] = PROXIMITY) -> None:
        self.recorder, self.p, self.rng, self.columns = recorder, check_dropout(p), rng, tuple(columns)

    def write(self, record: Mapping[str, object]) -> None:
        dropped = self.rng.random(len(self.columns)) < self.p
        kept = dict(record)
        for name, gone in zip(self.columns, dropped):
            if gone and name in kept:
                kept[name] = None
        self.recorder.write(kept)


def drop_cells(columns: Mapping[str, np.ndarray], names: Sequence[str], p: float, rng: np.random.Generator
               ) -> dict[str, np.ndarray]:
    """The columns with each cell of ``names`` made NaN (missing) with probability ``p`` (those become floats)."""
    out = dict(columns)
    for name in names:
        column = np.asarray(columns[name], dtype=float).copy()
        column[rng.random(len(column)) < check_dropout(p)] = np.nan
        out[name] = column
    return out
