"""Sensitivity of the experiment to each realism factor alone: a sweep per simulation profile, and its table.

:func:`run_sensitivity` runs ``koala sweep`` (quick, no hierarchy, no figures) for the ideal robot, the realistic
one and ``ideal+FACTOR`` for every factor of :data:`koala.sim.profile.REALISM_FACTORS`, over the same seeds;
:func:`extract` keeps, per profile, the headline measurements' mean, 95% interval of the mean, and the paired
difference from the ideal robot seed by seed (mean and 95% interval); :func:`table_lines` is the Markdown table
docs/koala-experiment.md quotes (``bench/sensitivity.py`` writes both; a test checks the doc against the JSON).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from concurrent.futures import Executor
from dataclasses import replace
from pathlib import Path
from typing import Any

from koala.experiment.config import ExperimentConfig, quick
from koala.experiment.summary import paired_difference
from koala.experiment.sweep import sweep
from koala.sim.profile import REALISM_FACTORS

HEADLINE = (
    ("localisation", "localisation_accuracy"),
    ("Fig. 7 at 100 ms", "fig7.100"),
    ("turn to goal, 900 ms", "turn_to_goal.900.success"),
    ("turn to goal, 100 ms", "turn_to_goal.100.success"),
    ("turn to goal, circular", "turn_to_goal_circular.900.success"),
    ("turn to goal, literal", "turn_to_goal_literal.plain.success"),
    ("obstacle avoidance at goal", "behaviours.obstacle_avoidance.at_intended_location"),
    ("right wall following at goal", "behaviours.wall_following_right.at_intended_location"),
    ("left wall following at goal", "behaviours.wall_following_left.at_intended_location"),
    ("coverage, localised cells", "coverage.localised_cells"),
)
# Ideal first (the differences are from it), then the factors the experiment is likeliest to feel.
PROFILES = ("ideal", *(f"ideal+{f}" for f in ("ir_noise", "ambient_response", "turn_slip", "hall_light", "materials",
                                               "latency", "acceleration", "gain_spread", "crosstalk")), "realistic")


def config_for(profile: str) -> ExperimentConfig:
    return replace(quick(ExperimentConfig(sim_profile=profile)), hierarchy=False, figures=False)


def run_sensitivity(seeds: Sequence[int], out: Path, executor: Executor, profiles: Sequence[str] = PROFILES
                    ) -> dict[str, dict[str, Any]]:
    """One sweep per profile under ``out/PROFILE``; the summaries' measurements by profile."""
    return {p: sweep(config_for(p), seeds, out / p, executor, progress=False)["measurements"] for p in profiles}


def extract(measured: Mapping[str, Mapping[str, Mapping[str, Any]]], seeds: Sequence[int]) -> dict[str, Any]:
    """The sensitivity JSON: the seeds, and per profile and headline key its mean, ci95 and difference from ideal."""
    ideal = measured["ideal"]
    out: dict[str, Any] = {"seeds": list(seeds), "profiles": {}}
    for profile, m in measured.items():
        rows = {}
        for _, key in HEADLINE:
            if key not in m:
                continue
            found = paired_difference(ideal[key], m[key]) if key in ideal else None
            rows[key] = {"mean": m[key]["mean"], "ci95": m[key]["ci95"],
                         "difference": None if found is None else [found[0], *(found[1] or (None, None))]}
        out["profiles"][profile] = rows
    return out


def _cell(row: Mapping[str, Any] | None, baseline: bool) -> str:
    if row is None or row["mean"] is None:
        return "n/a"
    text = f"{100 * row['mean']:.1f}"
    diff = row["difference"]
    if baseline or diff is None or diff[1] is None:
        return text
    mean, low, high = diff
    mark = "" if low <= 0 <= high else " *"
    return f"{text} ({100 * mean:+.1f} [{100 * low:+.1f}, {100 * high:+.1f}]{mark})"


def table_lines(data: Mapping[str, Any]) -> list[str]:
    """The Markdown table: a row per profile, a column per headline measurement."""
    lines = ["| profile (%) | " + " | ".join(label for label, _ in HEADLINE) + " |",
             "|---|" + "---:|" * len(HEADLINE)]
    for profile, rows in data["profiles"].items():
        cells = [_cell(rows.get(key), profile == "ideal") for _, key in HEADLINE]
        lines.append(f"| `{profile}` | " + " | ".join(cells) + " |")
    return lines
