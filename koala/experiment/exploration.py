"""Phase 2: the random initial behaviour (Section III-C), and the series the robot learns from.

Uniform Rot held for 1 s, a sample every 100 ms, zero translation, one
5-minute phase per Prox value with the robot rotating in front of a wall. The
robot knows its location only through localisation, so the (Dir, Prox)
recorded for learning are drawn from P(Dir Prox | Px0..Px15) at each sample,
as on the real robot; the simulator's ground truth is kept beside them for
the report.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import numpy as np

import bprog
from bprog.outputs import open_stream

from koala.random_behaviour import explore
from koala.recording import CsvRecorder, MemoryRecorder, TeeRecorder
from koala.experiment.config import ExperimentConfig
from koala.experiment.results import Localisation
from koala.experiment.sensor import SENSORS, confusion, localise


def run_exploration(config: ExperimentConfig, rng: np.random.Generator, log: Path | None = None
                    ) -> dict[str, np.ndarray]:
    """Record the three exploration phases; columns as the exploration log (``px0``.., ``dir``, ``prox``...)."""
    memory = MemoryRecorder()
    if log is not None:
        log.parent.mkdir(parents=True, exist_ok=True)
        with CsvRecorder(log, opener=open_stream) as csv:
            explore(config.exploration_steps, rng=rng, recorder=TeeRecorder(memory, csv),
                    hold_steps=config.hold_steps, profile=config.profile)
    else:
        explore(config.exploration_steps, rng=rng, recorder=memory, hold_steps=config.hold_steps,
                profile=config.profile)
    return memory.columns()


def readings_of(columns: dict[str, np.ndarray]) -> np.ndarray:
    return np.stack([columns[f"px{i}"] for i in range(len(SENSORS))], axis=1)


def learning_series(program: bprog.Program, columns: dict[str, np.ndarray], rng: np.random.Generator,
                    mode: str = "draw") -> tuple[dict[str, np.ndarray], Localisation]:
    """The series (Dir, Prox, Rot, phase) as the robot perceives it, and the localisation confusion."""
    est_dir, est_prox = localise(program, readings_of(columns), rng, mode)
    series = {"Dir": est_dir, "Prox": est_prox, "Rot": columns["rot"].astype(int), "phase": columns["phase"]}
    return series, confusion(columns["dir"], columns["prox"], est_dir, est_prox)


MIN_VISITS = 5  # a cell counts as covered from this many visits (one stray localisation draw is not a visit)


def coverage(dirs: np.ndarray, proxs: np.ndarray, rots: np.ndarray, min_visits: int = 1) -> float:
    """The fraction of the 12 x 3 x 3 (Dir, Prox, Rot) cells visited at least ``min_visits`` times."""
    cells = Counter(zip(np.asarray(dirs).tolist(), np.asarray(proxs).tolist(), np.asarray(rots).tolist()))
    return sum(count >= min_visits for count in cells.values()) / (12 * 3 * 3)
