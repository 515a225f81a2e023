"""A sweep's statistics across seeds: every measurement of results.json, its spread and a 95% interval.

:func:`measurements` flattens each seed's results.json into numeric leaves
(``turn_to_goal.900.success``; list items by position, ``localisation.dir_matrix[0][3]``), leaving out the config and the wall-clock time. :func:`summarize`
gives, for each leaf, the per-seed values (``None`` where a seed has none),
their mean, min and max, the 95% confidence interval of the mean
(Student's t with n - 1 degrees of freedom; ``None`` below two values), the
95% prediction interval of one new seed's value (``prediction95``: mean ±
t(0.975, n - 1) · sd · sqrt(1 + 1/n)) and the ``range`` [min, max] (both
``None`` below two values), beside the paper's value where the paper gives
one. A claim about the mean uses the interval of the mean; the paper's single
run is compared with the prediction interval. :func:`summary_lines` is
summary.md; every sentence in it that says something about the runs is
computed from these numbers.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from scipy import stats

from bprog.errors import printable

FLOAT_MAX = 2 ** 1023  # an integer of a results file beyond it has no float (an edited file): no value
NOT_MEASURED = ("config", "seconds", "figures")  # the settings, and the run's wall-clock time
# Measurements that are shares of something (a success rate, the share of cells covered, of data unchanged,
# of steps at a location): their mean lies in [0, 1], so the interval of the mean is cut at 0 and 1.
SHARES = re.compile(r"(^|\.)(success|reached|accuracy|dir_accuracy|prox_accuracy|within_one|dir_within_one|"
                    r"at_intended_location|phototaxis_agreement|transition_localisation_agreement|near_wall|"
                    r"light_left|near_wall_light_left|localisation_accuracy)$|^coverage\.(?!(baseline\.)?minutes$)|^fig7\.|"
                    r"\.success_by_prox\.")


# Measurements that cannot be negative (counts, rates of events, durations, distances): the interval of their
# mean is cut at 0.
NON_NEGATIVE = re.compile(r"(^|\.)(collisions|collisions_per_min|goals|records|trimmed|trials|samples|transitions|"
                          r"minutes|median_seconds_to_reach|mean_seconds_to_lamp|median_seconds_to_lamp|"
                          r"seconds_to_lamp\[\d+\]|ball_pushed_m|mean_lamp_distance_m|median_abstract_steps)$")


def is_non_negative(key: str) -> bool:
    """Whether the measurement ``key`` cannot be negative (its interval is cut at 0)."""
    return bool(NON_NEGATIVE.search(key))


def is_share(key: str) -> bool:
    """Whether the measurement ``key`` is a share in [0, 1] (its interval is cut at 0% and 100%)."""
    return bool(SHARES.search(key))


def paper_values(main_dt: int) -> dict[str, float]:
    """The paper's numbers, by measurement (Simonin, Diard and Bessière 2005, Sections III-IV, V-A)."""
    return {
        "fig7.100": 0.70,  # about 70% of the data unchanged at 100 ms (Fig. 7)
        f"turn_to_goal.{main_dt}.success": 0.90,  # "roughly 90%" at 900 ms
        "turn_to_goal_literal.plain.success": 0.90,
        "turn_to_goal_literal_filtered.plain.success": 0.90,  # the same test; the paper's location is drawn
        "coverage.localised_cells": 0.188,  # 18.8% in 5 minutes, of the robot's own (localised) cells
    }


@dataclass(frozen=True)
class Measurement:
    values: tuple[float | None, ...]  # one per seed, in the sweep's seed order
    paper: float | None = None
    share: bool = False  # a share in [0, 1]: the interval is cut at 0 and 1
    non_negative: bool = False  # a count, rate or duration: the interval is cut at 0

    @property
    def present(self) -> list[float]:
        return [v for v in self.values if v is not None]

    @property
    def mean(self) -> float | None:
        xs = self.present
        return math.fsum(xs) / len(xs) if xs else None

    @property
    def ci95(self) -> tuple[float, float] | None:
        return self._bounded(mean_interval(self.present))

    @property
    def prediction95(self) -> tuple[float, float] | None:
        """Where one new seed's value falls with 95% probability (cut as :attr:`ci95` is)."""
        return self._bounded(prediction_interval(self.present))

    def _bounded(self, found: tuple[float, float] | None) -> tuple[float, float] | None:
        if found is None or not (self.share or self.non_negative):
            return found
        return max(0.0, found[0]), (min(1.0, found[1]) if self.share else found[1])

    def to_json(self) -> dict[str, Any]:
        xs = self.present
        ci, pi = self.ci95, self.prediction95
        return {"values": list(self.values), "mean": self.mean, "min": min(xs) if xs else None,
                "max": max(xs) if xs else None, "ci95": list(ci) if ci else None,
                "prediction95": list(pi) if pi else None, "range": [min(xs), max(xs)] if len(xs) >= 2 else None,
                "paper": self.paper}


def mean_interval(xs: Sequence[float], level: float = 0.95) -> tuple[float, float] | None:
    """The t interval of the mean of ``xs`` (None for fewer than two values)."""
    return _t_interval(xs, level, lambda n: 1 / math.sqrt(n))


def prediction_interval(xs: Sequence[float], level: float = 0.95) -> tuple[float, float] | None:
    """The t prediction interval of one more draw like ``xs``: mean ± t · sd · sqrt(1 + 1/n) (None below two)."""
    return _t_interval(xs, level, lambda n: math.sqrt(1 + 1 / n))


def _t_interval(xs: Sequence[float], level: float, scale) -> tuple[float, float] | None:
    n = len(xs)
    if n < 2:
        return None
    mean = math.fsum(xs) / n
    sd = math.sqrt(math.fsum((x - mean) ** 2 for x in xs) / (n - 1))
    half = float(stats.t.ppf(0.5 + level / 2, n - 1)) * sd * scale(n)
    return mean - half, mean + half


def leaves(tree: Any, prefix: str = "") -> Iterator[tuple[str, float | None]]:
    """The numeric leaves of a JSON tree as (dotted key, value); None leaves too (a measure with no value)."""
    if isinstance(tree, Mapping):
        for key, value in tree.items():
            yield from leaves(value, f"{prefix}.{key}" if prefix else str(key))
    elif isinstance(tree, list):
        for k, value in enumerate(tree):
            yield from leaves(value, f"{prefix}[{k}]")
    elif tree is None or (isinstance(tree, (int, float)) and not isinstance(tree, bool)):
        yield prefix, None if isinstance(tree, int) and abs(tree) > FLOAT_MAX else tree  # no float holds it


def measurements(results: Mapping[str, Any]) -> dict[str, float | None]:
    """One seed's measurements: every numeric leaf of its results.json but the config and wall-clock time."""
    return dict(leaves({k: v for k, v in results.items() if k not in NOT_MEASURED}))


def summarize(seeds: Sequence[int], results: Sequence[Mapping[str, Any]], main_dt: int) -> dict[str, Any]:
    """summary.json: the seeds, and per measurement its values across seeds with their statistics."""
    per_seed = [measurements(r) for r in results]
    keys = list(dict.fromkeys(key for m in per_seed for key in m))  # first-seen order: results.json's order
    paper = paper_values(main_dt)
    table = {key: Measurement(tuple(m.get(key) for m in per_seed), paper.get(key), is_share(key),
                              is_non_negative(key)) for key in keys}
    return {"seeds": list(seeds), "measurements": {key: m.to_json() for key, m in table.items()}}


# -- summary.md ------------------------------------------------------------------------------------------------------

_PLAIN_KEY = re.compile(r"^[A-Za-z0-9_.\[\]'-]{1,200}$")  # what koala reproduce writes as keys
_MARKDOWN_SIGNS = re.compile(r"([\\`*_{}\[\]()#+!|~])")


def markdown_text(text: object) -> str:
    """Text read from a results file, for a cell of a Markdown table: control characters and line ends shown as
    escapes (:func:`bprog.errors.printable`: no line can end the table or start a heading), ``& < >`` as entities
    (no HTML), and every sign Markdown reads (`` ` * _ # | [ ] ... ``) backslash-escaped."""
    text = printable(str(text)).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
    return _MARKDOWN_SIGNS.sub(r"\\\1", text)


def markdown_key(key: str) -> str:
    """A measurement's key: as code when it is a key koala writes, else as escaped text."""
    return f"`{key}`" if _PLAIN_KEY.match(key) else markdown_text(key)


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f}%"


def _num(x: float | None) -> str:
    return "n/a" if x is None else f"{x:.2f}"


def _interval(entry: Mapping[str, Any], fmt=_pct, key: str = "ci95") -> str:
    ci = entry.get(key)
    return "n/a (one seed)" if ci is None else f"{fmt(ci[0])}–{fmt(ci[1])}"


def against_paper(entry: Mapping[str, Any], fmt=_pct, counted: str | None = None) -> str:
    """Where the paper's value (one run) lies against the 95% prediction interval of one seed, in words; or, for
    a claim without a number about a count (``counted``: collisions), in how many seeds there were any."""
    paper, ci = entry["paper"], entry.get("prediction95")
    if paper is None and counted is not None:
        present = [v for v in entry["values"] if v is not None]
        some = sum(1 for v in present if v > 0)
        return f"no {counted} in any of the {len(present)} seeds" if some == 0 else \
            f"{counted} in {some} of {len(present)} seeds"
    if paper is None:
        return "the paper gives no number"
    if ci is None:
        return f"one seed cannot place the paper's {fmt(paper)}"
    if paper < ci[0]:
        return f"the paper's {fmt(paper)} is below the prediction interval"
    if paper > ci[1]:
        return f"the paper's {fmt(paper)} is above the prediction interval"
    return f"the paper's {fmt(paper)} is inside the prediction interval: an ordinary single run here"


def paired_difference(a: Mapping[str, Any], b: Mapping[str, Any]) -> tuple[float, tuple[float, float] | None] | None:
    """Mean and 95% interval of b - a over the seeds that have both (None if none has)."""
    diffs = [y - x for x, y in zip(a["values"], b["values"]) if x is not None and y is not None]
    if not diffs:
        return None
    return math.fsum(diffs) / len(diffs), mean_interval(diffs)


def difference_sentence(what: str, a: Mapping[str, Any], b: Mapping[str, Any]) -> str:
    found = paired_difference(a, b)
    if found is None:
        return f"{what}: no seed has both."
    mean, ci = found
    if ci is None:
        return f"{what}: {100 * mean:+.1f} points (one seed: no interval)."
    verdict = ("the interval excludes 0, so the seeds show a difference" if ci[0] > 0 or ci[1] < 0
               else "the interval includes 0: no measurable change over these seeds")
    return f"{what}: {100 * mean:+.1f} points on average (95% interval {100 * ci[0]:+.1f} to {100 * ci[1]:+.1f}); {verdict}."


def headline_rows(m: Mapping[str, Mapping[str, Any]], main_dt: int) -> list[tuple[str, str, str, bool]]:
    """(label, key, the paper's words, as a percentage?) of the measurements the summary leads with."""
    rows = [
        (f"turn to a goal at {main_dt} ms, Dir as in the paper", f"turn_to_goal.{main_dt}.success", "roughly 90%", True),
        (f"turn to a goal at {main_dt} ms, Dir circular", f"turn_to_goal_circular.{main_dt}.success", "—", True),
        (f"turn to a goal at {main_dt} ms, the paper's literal estimator", "turn_to_goal_literal.plain.success",
         "roughly 90%", True),
        ("the same, literal estimator, Dir circular", "turn_to_goal_literal.circular.success", "—", True),
        (f"turn to a goal at {main_dt} ms, filtered localisation", f"turn_to_goal_filtered.{main_dt}.success", "—",
         True),
        ("the same, literal estimator", "turn_to_goal_literal_filtered.plain.success", "roughly 90%", True),
        ("Fig. 7: data unchanged at dt = 100 ms", "fig7.100", "about 70%", True),
        (f"coverage by obstacle avoidance, localised cells (>= 5 visits, {_minutes(m)})", "coverage.localised_cells",
         "18.8% in 5 min", True),
        (f"the same, true cells ({_minutes(m)})", "coverage.true_cells", "—", True),
        (f"coverage by one random-exploration phase, localised cells ({_minutes(m)})",
         "coverage.baseline.localised_cells", "(not given)", True),
        (f"the same, true cells ({_minutes(m)})", "coverage.baseline.true_cells", "(not given)", True),
    ]
    for key in m:
        if key.startswith("behaviours.") and key.endswith(".collisions_per_min"):
            name = key.split(".")[1]
            words = "long runs without collision" if name.startswith(("obstacle", "wall")) else "(not given)"
            rows.append((f"{markdown_text(name.replace('_', ' '))}: collisions per minute", key, words, False))
    return [row for row in rows if row[1] in m]


def _minutes(m: Mapping[str, Mapping[str, Any]]) -> str:
    """The coverage window, in minutes, as the seeds ran it."""
    entry = m.get("coverage.minutes")
    return "window n/a" if entry is None or entry["mean"] is None else f"in {entry['mean']:.1f} min"


def summary_lines(summary: Mapping[str, Any], main_dt: int, figures: Mapping[str, str]) -> list[str]:
    """Every line of summary.md."""
    m = summary["measurements"]
    seeds = summary["seeds"]
    lines = [
        "# The Koala experiment over seeds",
        "",
        f"`koala sweep` ran `koala reproduce` for {len(seeds)} seeds ({_seed_list(seeds)})"
        + (f", simulation profile {summary['sim_profile']}" if "sim_profile" in summary else "")
        + "; each seed's report is in "
        "`seed-S/`. Each row: the mean over the seeds, the 95% confidence interval of that mean (Student's t), the "
        "95% prediction interval of one new seed (mean ± t·sd·√(1 + 1/n): where a single run falls), the lowest and "
        "highest seed, and the paper's value (intervals of shares are cut at 0% and 100%, of counts and rates at 0). "
        "The paper reports single runs, so its numbers are set against the prediction interval, not the interval of "
        "the mean; the interval of the mean is for claims about means. Every number of results.json is in "
        "summary.json.",
        "",
        *headline_table(m, main_dt),
    ]
    lines += ["", *_comparisons(m, main_dt), *_figure_lines(figures), "", *_all_measurements(m)]
    return lines


def headline_table(m: Mapping[str, Mapping[str, Any]], main_dt: int) -> list[str]:
    """The table summary.md leads with (docs/koala-experiment.md quotes it too): a row per headline measurement."""
    lines = ["| measurement | paper | mean | 95% interval of the mean | 95% prediction interval | min | max | "
             "the paper against the prediction interval |",
             "|---|---|---:|---|---|---:|---:|---|"]
    for label, key, words, pct in headline_rows(m, main_dt):
        fmt = _pct if pct else _num
        e = m[key]
        counted = "collisions" if key.endswith(".collisions_per_min") else None
        lines.append(f"| {label} | {words} | {fmt(e['mean'])} | {_interval(e, fmt)} | "
                     f"{_interval(e, fmt, 'prediction95')} | {fmt(e['min'])} | {fmt(e['max'])} | "
                     f"{against_paper(e, fmt, counted)} |")
    return lines


def _comparisons(m: Mapping[str, Mapping[str, Any]], main_dt: int) -> list[str]:
    found = difference_lines(m, main_dt)
    return ["## Differences, seed by seed", "", *found] if found else []


def difference_lines(m: Mapping[str, Mapping[str, Any]], main_dt: int) -> list[str]:
    """Paired differences across seeds (the same seed's goals and starts for both sides), one bullet each."""
    pairs = [
        ("Dir circular minus Dir as in the paper, turn to goal", f"turn_to_goal.{main_dt}.success",
         f"turn_to_goal_circular.{main_dt}.success"),
        ("the paper's literal estimator minus the specs', Dir as in the paper", f"turn_to_goal.{main_dt}.success",
         "turn_to_goal_literal.plain.success"),
        ("filtered minus instantaneous localisation, the paper's literal estimator, Dir as in the paper",
         "turn_to_goal_literal.plain.success", "turn_to_goal_literal_filtered.plain.success"),
        ("left minus right wall following, share of steps at the intended location",
         "behaviours.wall_following_right.at_intended_location", "behaviours.wall_following_left.at_intended_location"),
    ]
    return [f"- {difference_sentence(what, m[a], m[b])}" for what, a, b in pairs if a in m and b in m]


def _figure_lines(figures: Mapping[str, str]) -> list[str]:
    shown = {"fig7_over_seeds": "Fig. 7 over seeds", "turn_to_goal_over_seeds": "turn to goal vs dt over seeds"}
    return [line for name, alt in shown.items() if name in figures for line in ("", f"![{alt}]({figures[name]})")]


def _all_measurements(m: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """The measurements outside lists (lists: matrices, per-trial records, are in summary.json)."""
    rows = [f"| {markdown_key(key)} | {_num(e['mean'])} | {_interval(e, _num)} | {_num(e['min'])} | {_num(e['max'])} |"
            for key, e in m.items() if "[" not in key]
    return ["## Every measurement", "", "| measurement | mean | 95% interval | min | max |", "|---|---:|---|---:|---:|",
            *rows]


def _seed_list(seeds: Sequence[int]) -> str:
    ordered = sorted(seeds)
    if ordered == list(range(ordered[0], ordered[-1] + 1)) and len(ordered) > 2:
        return f"{ordered[0]}–{ordered[-1]}"
    return ", ".join(map(str, seeds))
