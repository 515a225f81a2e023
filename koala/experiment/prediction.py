"""Phase 3: learning the prediction term P(Dir' Prox' | Dir Prox Rot) for a chosen dt (Section III-C).

From the recorded series, every pair of samples dt apart with the same Rot
applied over the whole span gives one (Dir, Prox, Rot, Dir', Prox') record;
the prediction term is one 2-D Gaussian per (Dir, Prox, Rot), learned from
them. Fig. 7 of the paper is the fraction of records with Dir' = Dir and
Prox' = Prox.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

import bprog
from bprog import Data, lagged, learn
from bprog.learn import Unlearned, find_term

STATE = ("Dir", "Prox")
ACTION = ("Rot",)


def records_for(series: dict[str, np.ndarray], lag: int) -> Data:
    """(Dir, Prox, Rot, Dir_next, Prox_next) records ``lag`` samples apart, never across phases."""
    return lagged(series, list(STATE), list(ACTION), lag=lag, segment="phase")


def unchanged_fraction(records: Data) -> float:
    """Fig. 7: the fraction of records where Dir' = Dir and Prox' = Prox."""
    c = records.column
    if records.rows == 0:
        return float("nan")
    return float(np.mean((c("Dir") == c("Dir_next")) & (c("Prox") == c("Prox_next"))))


def learn_prediction(program: bprog.Program, records: Data) -> bprog.Program:
    """The map with its prediction term learned from the records."""
    return learn(program, records, terms=["Dir_next"])


def paper_literal(program: bprog.Program) -> bprog.Program:
    """The map with the prediction term declared as the paper learns it: one ML covariance per cell, no trimming.

    The specs tie the covariance across cells and trim records far from their
    cell's median; this undoes both (same floors, same unseen policy) so the
    report can show what they change.
    """
    index = find_term(program, "Dir_next")
    term = program.terms[index]
    config = getattr(term, "config", None) or term.provenance.config
    return program.replace_terms({index: Unlearned(term.scope, replace(config, covariance="full", trim={}))})


def prediction_grid(program: bprog.Program, direction: int, prox: int, rot: int) -> np.ndarray:
    """P(Dir' Prox' | Dir Prox Rot) as a (12, 3) array: the paper's Fig. 4 panels."""
    answer = program.question(["Dir_next", "Prox_next"], ["Dir", "Prox", "Rot"])(Dir=direction, Prox=prox, Rot=rot)
    return answer.probs


def behaviour_answer(program: bprog.Program, direction: int, prox: int, goal_dir: int, goal_prox: int) -> np.ndarray:
    """P(Rot | Dir Prox Dir' Prox'): the paper's Fig. 5 panels."""
    q = program.question(["Rot"], ["Dir", "Prox", "Dir_next", "Prox_next"])
    return q(Dir=direction, Prox=prox, Dir_next=goal_dir, Prox_next=goal_prox).probs


def seam_toward_goal(program: bprog.Program) -> float:
    """The mean P(Rot turns toward the goal | Dir Prox Dir' Prox') at the seam cells (Dir -5 and 6), Prox' = Prox.

    Over every Prox and every goal Dir' off the seam whose shorter turn is not half-way round. Rot = +1 turns the
    robot right, so the obstacle's Dir falls: toward a goal the shorter way up in Dir is Rot = -1, down is Rot = +1.
    """
    return seam_rot_shares(program)["toward"]


def seam_rot_shares(program: bprog.Program) -> dict[str, float]:
    """At the seam cells, as :func:`seam_toward_goal`: the mean P(Rot) toward the goal, still (Rot = 0), away."""
    q = program.question(["Rot"], ["Dir", "Prox", "Dir_next", "Prox_next"])
    rot = program.variables["Rot"]
    shares: dict[str, list[float]] = {"toward": [], "still": [], "away": []}
    for direction in (-5, 6):
        for prox in program.variables["Prox"].values:
            for goal in range(-4, 6):
                move = ((goal - direction + 6) % 12) - 6
                if abs(move) == 6:
                    continue
                answer = q(Dir=direction, Prox=prox, Dir_next=goal, Prox_next=prox)
                toward = -1 if move > 0 else 1
                shares["toward"].append(float(answer.probs[rot.index(toward)]))
                shares["still"].append(float(answer.probs[rot.index(0)]))
                shares["away"].append(float(answer.probs[rot.index(-toward)]))
    return {name: float(np.mean(values)) for name, values in shares.items()}


def most_probable_next(program: bprog.Program, direction: int = 0, prox: int = 1) -> dict[str, tuple[int, int]]:
    """For each Rot, the most probable (Dir', Prox') from (``direction``, ``prox``): Fig. 4's reading."""
    q = program.question(["Dir_next", "Prox_next"], ["Dir", "Prox", "Rot"])
    out = {}
    for rot in program.variables["Rot"].values:
        best = q(Dir=direction, Prox=prox, Rot=rot).best()
        out[str(rot)] = (int(best[0]), int(best[1]))
    return out
