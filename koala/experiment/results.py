"""What ``koala reproduce`` measures, as frozen values: built from the run, written to results.json, read by the report.

Each class is one part of results.json: its fields are that part's keys, in
the file's order, and :meth:`Part.to_json` gives the part's JSON tree
(tuples become lists; a field marked :data:`OPTIONAL` is left out when it is
``None``). Mappings keyed by data (dt, behaviour name, map kind) stay
mappings; every key the report reads by name is a field.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

OPTIONAL = {"optional": True}  # field metadata: left out of the JSON when None


class Part:
    """A frozen dataclass that writes itself as a JSON object, one key per field."""

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for f in fields(self):  # type: ignore[arg-type]
            value = getattr(self, f.name)
            if value is None and f.metadata.get("optional"):
                continue
            out[f.name] = _json(value)
        return out


def _json(value: Any) -> Any:
    if isinstance(value, Part):
        return value.to_json()
    if isinstance(value, Mapping):
        return {key: _json(v) for key, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json(v) for v in value]
    return value


# -- phases 1 to 4: the paper's experiment ---------------------------------------------------------------------------

@dataclass(frozen=True)
class Localisation(Part):
    """(Dir, Prox) as localised during exploration against the simulator's truth; matrices' rows are the truth."""

    accuracy: float  # Dir and Prox both right
    dir_accuracy: float
    prox_accuracy: float
    dir_within_one: float
    dir_matrix: tuple[tuple[int, ...], ...]  # 12 x 12
    prox_matrix: tuple[tuple[int, ...], ...]  # 3 x 3
    samples: int


@dataclass(frozen=True)
class PredictionSettings(Part):
    """How the prediction term at the main dt was learned, and how many of its records ``trim`` left out."""

    trimmed: int
    records: int
    settings: str  # the learning settings in words
    covariance: str
    trim: Mapping[str, float]
    unseen: str
    pool: tuple[str, ...]


@dataclass(frozen=True, kw_only=True)
class GoalSummary(Part):
    """Turn-to-goal trials: the share of goals reached and held, with its 95% Wilson interval."""

    dt_ms: int | None = field(default=None, metadata=OPTIONAL)  # given where the key is not the dt
    success: float
    goals: int
    ci95: tuple[float, float]
    reached: float
    median_seconds_to_reach: float | None
    success_by_prox: Mapping[str, float]  # by the Prox the robot was placed at
    failures: tuple[tuple[int, int], ...]  # (start Dir, goal Dir) of the first 20 goals not held


@dataclass(frozen=True)
class LocalisationTrack(Part):
    """How the robot's localised (Dir, Prox) followed the truth over the steps of turn-to-goal trials."""

    accuracy: float  # Dir and Prox both right
    dir_accuracy: float
    seam_flip_rate: float  # share of consecutive steps whose localised Dir crosses -5/6 while the true Dir does not
    steps: int
    stuck_at_seam: int = 0  # goals not held whose window ended with the true Dir at -5 or 6, the goal elsewhere


@dataclass(frozen=True)
class BehaviourSummary(Part):
    """One behaviour with translation: collisions, and the share of steps at the location its rule aims at."""

    minutes: float
    collisions: int
    collisions_per_min: float
    at_intended_location: float
    ball_pushed_m: float | None = field(default=None, metadata=OPTIONAL)  # in an arena with a ball


@dataclass(frozen=True)
class CoverageWindow(Part):
    """The share of the 108 (Dir, Prox, Rot) cells visited at least 5 times in a window of ``minutes``: by the
    true (Dir, Prox) and by the localised one (mislocalisation adds cells the robot never was in)."""

    true_cells: float
    localised_cells: float
    minutes: float


@dataclass(frozen=True)
class Coverage(CoverageWindow):
    """Obstacle avoidance's coverage, and the baseline's (one random-exploration phase) in the same window."""

    baseline: CoverageWindow


# -- phase 5: the hierarchy of maps ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class LightLocalisation(Part):
    accuracy: float
    within_one: float
    samples: int


@dataclass(frozen=True)
class LagQuality(Part):
    """The light map's prediction term learned with one lag: its records, and how often it turns towards the light."""

    records: int
    phototaxis_agreement: float | None  # None when the lag leaves no record


@dataclass(frozen=True)
class LightMapSummary(Part):
    samples: int
    runs: int
    minutes: float
    collisions_during_data: int
    light_dir_counts: tuple[int, ...]  # true LightDir -5..6
    localisation: LightLocalisation
    lag: int  # the lag used
    lags: Mapping[str, LagQuality]  # every lag tried
    phototaxis_agreement: float
    answers: Mapping[str, tuple[float, ...]]  # P(Rot | LightDir LightDir') for the cases the report shows


@dataclass(frozen=True)
class LampSummary(Part):
    """Trials of one behaviour from the west of the lamp room until the lamp is within reach (or time is up)."""

    trials: int
    success: float
    ci95: tuple[float, float]
    median_seconds_to_lamp: float | None
    mean_seconds_to_lamp: float | None
    time_limit_s: float
    collisions: int
    collisions_per_min: float
    seconds_to_lamp: tuple[float | None, ...]
    mean_lamp_distance_m: float


@dataclass(frozen=True)
class WallLightSummary(Part):
    """Trials of one behaviour: the share of steps near a wall with the lamp on the robot's left."""

    trials: int
    minutes: float
    near_wall_light_left: float
    near_wall: float
    light_left: float
    collisions: int
    collisions_per_min: float


@dataclass(frozen=True)
class Superposition(Part):
    light_map: LightMapSummary
    saved: Mapping[str, str]  # learned files, relative to the output folder
    reach_lamp: Mapping[str, LampSummary]
    reach_m: float
    wall_light_left: Mapping[str, WallLightSummary]
    variables: tuple[str, ...]
    terms: int


@dataclass(frozen=True)
class PlaceLocalisation(Part):
    accuracy: float
    matrix: tuple[tuple[int, ...], ...]  # rows true, columns localised
    places: tuple[str, ...]
    samples: int


@dataclass(frozen=True)
class AbstractTrials(Part):
    """Trials of the abstract behaviour to the lamp with one way of choosing the sub-map behaviour."""

    trials: int
    success: float
    ci95: tuple[float, float]
    believed: float
    median_abstract_steps: float | None
    collisions: int
    sequences: tuple[str, ...]  # the places localised, for the first ten trials


@dataclass(frozen=True)
class Abstraction(Part):
    places: tuple[str, ...]
    lamp_m: float
    localisation: PlaceLocalisation
    transitions: int
    seconds_per_abstract_step: float
    transition_localisation_agreement: float
    prediction: Mapping[str, Mapping[str, tuple[float, ...]]]  # behaviour -> place -> P(Place')
    choice_for_lamp: Mapping[str, str]  # place -> the behaviour chosen to reach the lamp
    reach_lamp: Mapping[str, AbstractTrials]  # best, uniform


@dataclass(frozen=True)
class Hierarchy(Part):
    superposition: Superposition
    abstraction: Abstraction


# -- the whole run ---------------------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ExperimentResults:
    """Everything one run measured (its settings are the :class:`~koala.experiment.config.ExperimentConfig`)."""

    localisation: Localisation
    fig7: Mapping[str, float]  # dt (ms) -> share of records with Dir' = Dir and Prox' = Prox
    records: Mapping[str, int]  # dt (ms) -> records
    prediction_trimmed: Mapping[str, PredictionSettings]  # plain, circular
    turn_to_goal: Mapping[str, GoalSummary]  # dt (ms) -> trials, Dir as in the paper
    turn_to_goal_circular: Mapping[str, GoalSummary]
    turn_to_goal_literal: Mapping[str, GoalSummary]  # plain, circular: the paper's estimator at the main dt
    behaviours: Mapping[str, BehaviourSummary]
    behaviours_circular: Mapping[str, BehaviourSummary]
    coverage: Coverage
    hierarchy: Hierarchy | None  # None when the config leaves phase 5 out
    seconds: float  # wall-clock time of the run, figures excluded
    figures: Mapping[str, str] = field(default_factory=dict)  # name -> file, relative to the report
    # Turn to goal at the main dt with the location from a Bayes filter (localise: filter), beside the above.
    turn_to_goal_filtered: Mapping[str, GoalSummary] | None = None  # main dt (ms) -> trials, plain Dir
    turn_to_goal_literal_filtered: Mapping[str, GoalSummary] | None = None  # plain, circular: the paper's estimator
    # estimator (specs, literal) -> kind (plain, circular) -> localise (instantaneous, filtered) -> its track
    turn_to_goal_localisation: Mapping[str, Mapping[str, Mapping[str, LocalisationTrack]]] | None = None
    # specs, literal: the mean P(Rot toward the goal) of the main dt's behaviour question at the seam, plain Dir
    turn_to_goal_seam_toward_goal: Mapping[str, float] | None = None
    # specs, literal: the mean P(Rot = 0) and P(Rot away from the goal) there, beside the above
    turn_to_goal_seam_still: Mapping[str, float] | None = None
    turn_to_goal_seam_away: Mapping[str, float] | None = None
    failures: tuple[Any, ...] = ()  # koala.experiment.failures.Failure, in run order
    failure_columns: Mapping[str, Any] = field(default_factory=dict)  # figure name -> the flagged run (not saved)
    fig4_most_probable: Mapping[str, tuple[int, int]] | None = None  # Rot -> most probable (Dir', Prox') from (0, 1)

    def to_json(self, config: Mapping[str, Any]) -> dict[str, Any]:
        """results.json: the config, then every part; the hierarchy's two parts sit at the top level."""
        out: dict[str, Any] = {"config": dict(config), "localisation": self.localisation.to_json(),
                               "localisation_accuracy": self.localisation.accuracy}
        for name in ("fig7", "records", "prediction_trimmed", "turn_to_goal", "turn_to_goal_circular",
                     "turn_to_goal_literal", "behaviours", "behaviours_circular", "coverage"):
            out[name] = _json(getattr(self, name))
        if self.hierarchy is not None:
            out.update(self.hierarchy.to_json())
        for name in ("turn_to_goal_filtered", "turn_to_goal_literal_filtered", "turn_to_goal_localisation",
                     "turn_to_goal_seam_toward_goal", "turn_to_goal_seam_still", "turn_to_goal_seam_away",
                     "fig4_most_probable"):
            if getattr(self, name) is not None:
                out[name] = _json(getattr(self, name))
        out["failures"] = [f.to_json() for f in self.failures]
        out["seconds"] = self.seconds
        out["figures"] = dict(self.figures)
        return out
