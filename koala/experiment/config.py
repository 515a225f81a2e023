"""How long and how often each phase runs: the paper's numbers, and a quick variant for CI."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

from koala.behaviours.spec import SHIPPED_SPECS as SPECS
from koala.sim.profile import SimProfile, profile_named
PAPER_DTS_MS = tuple(range(100, 1001, 100))


@dataclass(frozen=True)
class ExperimentConfig:
    """Every knob of the experiment; defaults follow the paper.

    ``placement_jitter_deg`` and ``placement_jitter_m``: each of the 50
    supervised readings of a (Dir, Prox) cell is taken at a pose drawn
    uniformly this far from the cell's centre, as a person placing the robot
    "at" a location would; 0 reads 50 times at the exact centre.
    """

    seed: int = 0
    map_spec: Path = SPECS / "proximity_map.yaml"
    circular_map_spec: Path = SPECS / "proximity_map_circular.yaml"
    behaviours: Path = SPECS / "behaviours"
    samples_per_placement: int = 50  # Section III-B
    placement_jitter_deg: float = 14.0
    placement_jitter_m: float = 0.04
    exploration_steps: int = 3000  # 5 minutes at 100 ms, one phase per Prox value (Section III-C)
    hold_steps: int = 10  # the random behaviour holds Rot for 1 s
    dts_ms: tuple[int, ...] = PAPER_DTS_MS
    main_dt_ms: int = 900  # Section IV
    goals_per_dt: int = 100  # turn-to-goal: a new random goal every 10 s
    goal_period_steps: int = 100
    behaviour_steps: int = 3000  # 5 simulated minutes for avoidance and wall following
    ball_steps: int = 1200  # 2 minutes for the ball behaviours
    coverage_steps: int = 3000  # the paper's 5-minute obstacle-avoidance phase
    localise: str = "draw"  # the paper draws (Dir, Prox) from P(Dir Prox | Px) at every step
    sim_profile: str = "realistic"  # the simulated robot (koala.sim.profile): realistic, ideal, or ideal+FACTOR
    figures: bool = True
    # Phase 5, the hierarchy (Section V-B; koala.experiment.hierarchy): light map, superposition, abstraction.
    hierarchy: bool = True
    light_spec: Path = SPECS / "light_map.yaml"
    light_runs: int = 6  # obstacle-avoidance runs in the lamp room, one lamp position each
    light_steps: int = 1000  # 100 s per run
    light_lag: int = 5  # samples between LightDir and LightDir' (Rot held over the span)
    lamp_trials: int = 20  # seeded starts for the reach-the-lamp comparison
    lamp_steps: int = 900  # time limit, 90 s
    lamp_reach_m: float = 0.35
    wall_light_trials: int = 5
    wall_light_steps: int = 1200
    place_runs: int = 24  # abstraction: runs of each sub-map behaviour to count place transitions
    place_steps_per_run: int = 6  # abstract steps per exploration run
    place_run_steps: int = 100  # the fixed duration of one abstract step, 10 s
    abstract_trials: int = 20
    abstract_steps: int = 12  # abstract steps allowed to reach the target place

    @property
    def profile(self) -> SimProfile:
        return profile_named(self.sim_profile)

    def lag_of(self, dt_ms: int) -> int:
        return int(round(dt_ms / 100))


def quick(config: ExperimentConfig) -> ExperimentConfig:
    """The same experiment, shortened to run within a minute (CI, ``make demo``).

    The learning data are the paper's (5 minutes of exploration per Prox value,
    about 2 s of simulation); fewer dt values, goals, and minutes of behaviour.
    """
    return replace(
        config,
        dts_ms=(100, 300, 600, 900),
        goals_per_dt=24,
        behaviour_steps=600,
        ball_steps=400,
        coverage_steps=1200,
        light_runs=5,
        light_steps=400,
        lamp_trials=4,
        lamp_steps=450,
        wall_light_trials=2,
        wall_light_steps=300,
        place_runs=6,
        place_steps_per_run=4,
        abstract_trials=4,
        abstract_steps=6,
    )
