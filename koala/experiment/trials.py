"""Phase 4: running behaviours in the simulator and measuring them (Section IV).

Every run goes through the same stack as a real robot: the behaviour policy
(localise, pick the goal, ask P(Rot | ...), draw) inside the control loop
(:mod:`koala.control`), speaking the Koala protocol to the simulated firmware.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

import bprog

from koala.control import Action, Readings, run_loop
from koala.behaviours.policy import BehaviourPolicy
from koala.behaviours.spec import Behaviour
from koala.errors import ArenaError, PlacementError
from koala.firmware import SimulatedKoala
from koala.recording import MemoryRecorder, Recorder, TeeRecorder
from koala.robot import KoalaRobot
from koala.sim import DIR_VALUES, PROX_VALUES, Arena, SimulatedClock, Simulator, ground_truth_columns
from koala.sim.profile import IDEAL, SimProfile
from koala.experiment.results import BehaviourSummary, GoalSummary, LocalisationTrack

ARENAS: dict[str, Callable[[], Arena]] = {
    "single_wall": Arena.single_wall,
    "box_room": Arena.box_room,
    "ball_room": Arena.ball_room,
    "lamp_room": Arena.lamp_room,
}


def arena_named(name: str) -> Arena:
    try:
        return ARENAS[name]()
    except KeyError:
        raise ArenaError(f"unknown arena {name!r}; valid: {', '.join(ARENAS)}") from None


def run_policy(sim: Simulator, policy: Callable[[Readings, float], Action], steps: int,
               recorder: Recorder | None = None, observe: Callable[[Simulator], dict] | None = None
               ) -> dict[str, np.ndarray]:
    """Run ``policy`` for ``steps`` control periods through firmware, protocol and loop; the records as columns.

    Each record holds the ground truth; ``observe(sim)`` adds more columns (e.g. the light's direction).
    """
    memory = MemoryRecorder()
    sink = TeeRecorder(memory, recorder)
    run_loop(KoalaRobot(SimulatedKoala(sim)), policy, SimulatedClock(sim), steps=steps, recorder=sink,
             observe=lambda: {**ground_truth_columns(sim), **(observe(sim) if observe else {})})
    return memory.columns()


# -- turn to a goal ----------------------------------------------------------

class GoalSchedule:
    """Wraps a behaviour policy whose parameter ``goal`` changes every ``period`` steps."""

    def __init__(self, policy: BehaviourPolicy, goals: list[int], period: int, name: str = "goal") -> None:
        self.policy, self.goals, self.period, self.name = policy, goals, period, name
        self.step = 0

    def __call__(self, readings: Readings, t: float) -> Action:
        self.policy.params[self.name] = self.goals[min(self.step // self.period, len(self.goals) - 1)]
        self.step += 1
        return self.policy(readings, t)


@dataclass(frozen=True)
class GoalOutcome:
    goal: int
    start: int
    reached: bool
    held: bool  # reached, then never more than one sector away, and at the goal at the end
    steps_to_reach: int | None
    prox: int | None = None  # the Prox the robot was placed at, when known


def judge_window(dirs: np.ndarray, goal: int) -> GoalOutcome:
    """Success criterion of the turn-to-goal test, on the true Dir of one 10 s window."""
    hits = np.flatnonzero(dirs == goal)
    if hits.size == 0:
        return GoalOutcome(goal, int(dirs[0]), False, False, None)
    after = dirs[hits[0]:]
    off = np.abs(((after - goal + 6) % 12) - 6)
    held = bool(np.all(off <= 1) and after[-1] == goal)
    return GoalOutcome(goal, int(dirs[0]), True, held, int(hits[0]))


def turn_to_goal(program: bprog.Program, behaviour: Behaviour, goals: int, period: int,
                 rng: np.random.Generator, filter_map: bprog.Program | None = None,
                 profile: SimProfile = IDEAL) -> list[GoalOutcome]:
    """Random goals every ``period`` steps for a robot turning in place in front of a wall.

    The goals are shared out over three placements, one at each Prox value
    (the robot turns in place, so Prox stays what it was placed at), each
    starting at a random Dir; the outcomes come in placement order.
    ``filter_map``: the map a ``localise: filter`` behaviour predicts with; ``profile``: the simulated robot.
    """
    return turn_to_goal_tracked(program, behaviour, goals, period, rng, filter_map, profile)[0]


def turn_to_goal_tracked(program: bprog.Program, behaviour: Behaviour, goals: int, period: int,
                         rng: np.random.Generator, filter_map: bprog.Program | None = None,
                         profile: SimProfile = IDEAL) -> tuple[list[GoalOutcome], LocalisationTrack]:
    """:func:`turn_to_goal`, and how well the robot localised itself over the same steps."""
    outcomes: list[GoalOutcome] = []
    runs: list[dict[str, np.ndarray]] = []
    stuck = 0
    for prox, count in enumerate(np.diff(np.linspace(0, goals, len(PROX_VALUES) + 1).round().astype(int))):
        if count:
            found, columns = _goals_at(program, behaviour, int(prox), int(count), period, rng, filter_map, profile)
            outcomes += found
            runs.append(columns)
            stuck += stuck_at_seam(found, columns["dir"].astype(int), period)
    return outcomes, replace(localisation_track(runs), stuck_at_seam=stuck)


def stuck_at_seam(outcomes: list[GoalOutcome], dirs: np.ndarray, period: int) -> int:
    """Goals not held whose window ends with the true Dir at -5 or 6 while the goal is elsewhere."""
    ends = [int(dirs[(k + 1) * period - 1]) for k in range(len(outcomes))]
    return sum(not o.held and end in (-5, 6) and o.goal not in (-5, 6) for o, end in zip(outcomes, ends))


def _goals_at(program: bprog.Program, behaviour: Behaviour, prox: int, goals: int, period: int,
              rng: np.random.Generator, filter_map: bprog.Program | None, profile: SimProfile
              ) -> tuple[list[GoalOutcome], dict[str, np.ndarray]]:
    sim = profile.simulator(Arena.single_wall(), rng=rng.spawn(1)[0])
    sim.place_at_location(int(rng.choice(DIR_VALUES)), prox)
    schedule = [int(g) for g in rng.choice(DIR_VALUES, size=goals)]
    policy = GoalSchedule(BehaviourPolicy(behaviour, program, rng, {"goal": schedule[0]}, filter_map=filter_map),
                          schedule, period)
    columns = run_policy(sim, policy, goals * period)
    dirs = columns["dir"].astype(int)
    return ([replace(judge_window(dirs[k * period:(k + 1) * period], schedule[k]), prox=prox) for k in range(goals)],
            columns)


def localisation_track(runs: list[dict[str, np.ndarray]]) -> LocalisationTrack:
    """How the localised (Dir, Prox) followed the truth over runs' records; seam flips counted within each run.

    A seam flip is a step whose localised Dir crosses the -5/6 seam (its shortest way round passes between 6
    and -5) while the true Dir does not.
    """
    est_dir, est_prox, true_dir, true_prox, flips, pairs = [], [], [], [], 0, 0
    for columns in runs:
        est, truth = columns["est_dir"].astype(int), columns["dir"].astype(int)
        flips += int(np.sum(seam_crossings(est) & ~seam_crossings(truth)))
        pairs += max(len(est) - 1, 0)
        est_dir.append(est)
        true_dir.append(truth)
        est_prox.append(columns["est_prox"].astype(int))
        true_prox.append(columns["prox"].astype(int))
    d_hit = np.concatenate(est_dir) == np.concatenate(true_dir) if runs else np.zeros(0, bool)
    p_hit = np.concatenate(est_prox) == np.concatenate(true_prox) if runs else np.zeros(0, bool)
    steps = int(d_hit.size)
    return LocalisationTrack(accuracy=float(np.mean(d_hit & p_hit)) if steps else 0.0,
                             dir_accuracy=float(np.mean(d_hit)) if steps else 0.0,
                             seam_flip_rate=flips / pairs if pairs else 0.0, steps=steps)


def seam_crossings(dirs: np.ndarray) -> np.ndarray:
    """For each pair of consecutive Dir values (-5..6), whether the shortest way between them crosses the seam
    (a jump of 6 sectors, half-way round, has no shortest way and crosses nothing)."""
    step = ((np.diff(dirs) + 6) % 12) - 6  # the signed shortest move, -6..5
    landed = dirs[:-1] + step
    return (np.abs(step) < 6) & ((landed > 6) | (landed < -5))


def goal_summary(outcomes: list[GoalOutcome], dt_ms: int | None = None) -> GoalSummary:
    """The share of goals reached and held (95% Wilson interval), by placement, and the first failures."""
    n = len(outcomes)
    held = sum(o.held for o in outcomes)
    reached = sum(o.reached for o in outcomes)
    low, high = wilson(held, n)
    times = [o.steps_to_reach for o in outcomes if o.reached and o.steps_to_reach is not None]
    by_prox = {str(p): [o.held for o in outcomes if o.prox == p] for p in sorted({o.prox for o in outcomes
                                                                                   if o.prox is not None})}
    return GoalSummary(dt_ms=dt_ms, success=held / n if n else 0.0, goals=n, ci95=(low, high),
                       reached=reached / n if n else 0.0,
                       median_seconds_to_reach=float(np.median(times)) * 0.1 if times else None,
                       success_by_prox={p: sum(h) / len(h) for p, h in by_prox.items()},
                       failures=tuple((o.start, o.goal) for o in outcomes if not o.held)[:20])


def wilson(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """The Wilson score interval of a success rate (95% by default)."""
    if n == 0:
        return (0.0, 1.0)
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    # the bounds contain p exactly (at p = 0 or 1 rounding could put a bound a hair inside)
    return (max(0.0, min(p, centre - half)), min(1.0, max(p, centre + half)))


# -- behaviours with translation ----------------------------------------------

def random_start(sim: Simulator, rng: np.random.Generator, margin: float = 0.45, tries: int = 200) -> None:
    """Put the robot at a random free pose, at least ``margin`` from every obstacle."""
    starts, ends = sim.arena.segments.start, sim.arena.segments.end
    lo = np.minimum(starts, ends).min(axis=0) + margin
    hi = np.maximum(starts, ends).max(axis=0) - margin
    for _ in range(tries):
        x, y = rng.uniform(lo, hi)
        try:
            sim.place(x, y, rng.uniform(-math.pi, math.pi))
        except PlacementError:
            continue
        if sim.ground_truth().distance >= margin:
            return
    raise PlacementError(f"no free start pose in the arena after {tries} tries")


def start_near_ball(sim: Simulator, rng: np.random.Generator, distance: float = 0.45, spread_deg: float = 60.0,
                    tries: int = 200) -> None:
    """Put the robot ``distance`` from the ball's centre, the ball within ``spread_deg`` of straight ahead."""
    if sim.ball is None:
        raise ArenaError("start_near_ball: this arena has no ball")
    bx, by = sim.ball
    for _ in range(tries):
        angle = rng.uniform(-math.pi, math.pi)
        x, y = bx + distance * math.cos(angle), by + distance * math.sin(angle)
        heading = math.atan2(by - y, bx - x) + math.radians(rng.uniform(-spread_deg, spread_deg))
        try:
            sim.place(x, y, heading)
        except PlacementError:
            continue
        return
    raise PlacementError(f"could not place the robot near the ball in {tries} tries")


def default_start(sim: Simulator, rng: np.random.Generator) -> None:
    """Where a behaviour run starts: near the ball if the arena has one, else a random free pose."""
    if sim.ball is not None:
        start_near_ball(sim, rng)
    else:
        random_start(sim, rng)


@dataclass(frozen=True)
class BehaviourRun:
    """One measured run of a behaviour: its records, trajectory and, in an arena with a ball, where the ball went."""

    minutes: float
    collisions: int
    collisions_per_min: float
    at_intended_location: float
    columns: dict[str, np.ndarray]
    ball_start: tuple[float, float] | None = None
    ball_end: tuple[float, float] | None = None

    @property
    def trajectory(self) -> np.ndarray:
        """The true (x, y) at every step, (steps, 2)."""
        return np.stack([self.columns["x"], self.columns["y"]], axis=1)

    @property
    def ball_pushed_m(self) -> float | None:
        if self.ball_start is None or self.ball_end is None:
            return None
        return float(math.dist(self.ball_start, self.ball_end))

    def summary(self) -> BehaviourSummary:
        return BehaviourSummary(self.minutes, self.collisions, self.collisions_per_min, self.at_intended_location,
                                self.ball_pushed_m)


def run_behaviour(program: bprog.Program, behaviour: Behaviour, steps: int, rng: np.random.Generator,
                  arena: Arena | None = None, start: Callable[[Simulator], None] | None = None,
                  recorder: Recorder | None = None, profile: SimProfile = IDEAL) -> BehaviourRun:
    """Run a behaviour and measure it: collisions per minute, time at the intended location, trajectory."""
    sim = profile.simulator(arena or arena_named(behaviour.arena), rng=rng.spawn(1)[0])
    (start or (lambda s: default_start(s, rng)))(sim)
    ball_start = sim.ball
    columns = run_policy(sim, BehaviourPolicy(behaviour, program, rng), steps, recorder)
    minutes = steps * 0.1 / 60
    return BehaviourRun(minutes=minutes, collisions=int(sim.collisions),
                        collisions_per_min=sim.collisions / minutes if minutes else 0.0,
                        at_intended_location=intended_fraction(behaviour, columns), columns=columns,
                        ball_start=ball_start, ball_end=sim.ball if ball_start is not None else None)


def intended_fraction(behaviour: Behaviour, columns: dict[str, np.ndarray]) -> float:
    """The fraction of steps at which the true (Dir, Prox) is the goal the rule sets for it."""
    hits = 0
    for d, p in zip(columns["dir"].astype(int), columns["prox"].astype(int)):
        goal = behaviour.goal({"Dir": int(d), "Prox": int(p)}, {"goal": int(d)})
        hits += goal.get("Dir_next") == d and goal.get("Prox_next") == p
    return hits / max(len(columns["dir"]), 1)
