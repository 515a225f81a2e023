"""report.md: each of the paper's figures and numbers beside the reproduced one.

The report is a list of sections, each a small function of the run's
:class:`~koala.experiment.results.ExperimentResults` (and the config it ran
with) returning its lines; sections are separated by a blank line.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any
from pathlib import Path

import bprog

from koala.experiment.config import ExperimentConfig
from koala.experiment.hierarchy.report import hierarchy_sections
from koala.experiment.results import ExperimentResults, GoalSummary, PredictionSettings

Figure = Callable[[str, str], str]  # (figure name, alt text) -> the Markdown line that shows it
PAPER_COLLISION_FREE = ("obstacle_avoidance", "wall_following_right", "wall_following_left")


def write_report(path: Path, results: ExperimentResults, config: ExperimentConfig) -> None:
    bprog.atomic_write(path, "\n".join(report_lines(results, config)) + "\n")


def report_lines(r: ExperimentResults, config: ExperimentConfig) -> list[str]:
    """Every line of report.md."""
    fig = figure_line(r.figures)
    sections = [
        _title(r, config), _summary(r, config), _sensor_model(r, config, fig), _prediction_term(r, config, fig),
        _fig7(r, fig), _turn_to_goal(r, config, fig), _behaviours(r, fig), _coverage(r),
        *(hierarchy_sections(r.hierarchy, fig) if r.hierarchy is not None else []), _rerunning(),
    ]
    return joined(sections)


def joined(sections: list[list[str]]) -> list[str]:
    """The sections' lines, a blank line between two sections."""
    lines: list[str] = []
    for k, section in enumerate(sections):
        lines += ([""] if k else []) + section
    return lines


def figure_line(figures: Mapping[str, str]) -> Figure:
    """``fig(name, alt)``: the Markdown image of a figure drawn in this run, or a note that none was drawn."""

    def fig(name: str, alt: str) -> str:
        return f"![{alt}]({figures[name]})" if name in figures else f"*(figure {name}: matplotlib not installed)*"

    return fig


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f}%"


def _ci(summary: GoalSummary) -> str:
    return f"{_pct(summary.ci95[0])}–{_pct(summary.ci95[1])}"


def _versus(paper: float, ours: float) -> str:
    return "above" if paper > ours else "below" if paper < ours else "equal to"


def _compared(a: float, b: float, higher: str = "higher than", lower: str = "lower than") -> str:
    """``a`` against ``b`` in words: higher than, lower than, or the same as."""
    return higher if a > b else lower if a < b else "the same as"


def falls_with_dt(by_dt: Mapping[str, float]) -> str:
    """How a measure moves as dt grows, counted step by step: 'falls at every step', or where it does not."""
    dts = sorted(by_dt, key=int)
    rises = [f"{a}→{b} ms" for a, b in zip(dts, dts[1:]) if by_dt[b] >= by_dt[a]]
    steps = len(dts) - 1
    if steps < 1:
        return "cannot be followed over dt with one dt"
    if not rises:
        return f"falls at every one of the {steps} steps of dt"
    return f"falls at {steps - len(rises)} of the {steps} steps of dt (not at {', '.join(rises)})"


def crosses_seam(start: int, goal: int) -> bool:
    """Whether the shorter turn from Dir ``start`` to Dir ``goal`` (sectors −5..6) passes the −5/6 seam."""
    s, forward = start + 5, (goal - start) % 12
    return s + forward > 11 if forward <= 6 else s - (12 - forward) < 0


def seam_failures(summary: GoalSummary) -> str:
    """Of the goals not held (as listed), how many asked for a turn across the −5/6 seam, in words."""
    listed = summary.failures
    across = sum(crosses_seam(start, goal) for start, goal in listed)
    return f"{across} of the {len(listed)} listed" if listed else "none, as no goal failed"


def _overlap(a: GoalSummary, b: GoalSummary) -> str:
    """Whether two rates' 95% intervals overlap, in words."""
    if a.ci95[0] <= b.ci95[1] and b.ci95[0] <= a.ci95[1]:
        return "the two 95% intervals overlap, so this run cannot tell the two apart"
    return "the two 95% intervals do not overlap"


def _estimator_words(trimmed: Mapping[str, PredictionSettings], main: str) -> str:
    """The prediction term's estimator, in words, from the settings the specs learned it with."""
    plain = trimmed["plain"]
    words = "each with its own mean, all with one shared (tied) covariance" if plain.covariance == "tied" \
        else "each with its own mean and covariance"
    for name, limit in plain.trim.items():
        words += (f", leaving out the records whose {name.removesuffix('_next')}' is more than {limit:g} from "
                  f"their cell's median ({plain.trimmed} of {plain.records} at dt = {main} ms with Dir as in "
                  f"the paper, {trimmed['circular'].trimmed} with Dir circular)")
    if plain.pool:
        words += (f"; a (Dir, Prox, Rot) never seen gets the estimate pooled over the other values of "
                  f"{', '.join(plain.pool)}.")
    else:
        words += f"; a (Dir, Prox, Rot) never seen gets the {plain.unseen} estimate."
    return words


def _title(r: ExperimentResults, config: ExperimentConfig) -> list[str]:
    return [
        "# The Koala experiment, reproduced in simulation",
        "",
        "Simonin, Diard and Bessière, *Learning Bayesian models of sensorimotor interaction: from random",
        "exploration toward the discovery of new behaviors*, IROS 2005 — rerun end to end by `koala reproduce`",
        f"(seed {config.seed}; {r.seconds:.0f} s). Every number below is measured in this run; the paper's are",
        "beside them. The robot, arena and sensors are simulated (docs/koala.md); the Bayesian map and its",
        "behaviours are the spec files under specs/koala/, learned with bprog.",
    ]


def _summary(r: ExperimentResults, config: ExperimentConfig) -> list[str]:
    main = str(config.main_dt_ms)
    tg, tgc, lit = r.turn_to_goal[main], r.turn_to_goal_circular[main], r.turn_to_goal_literal
    lines = [
        "## Summary",
        "",
        "| what | paper | this run |",
        "|---|---|---|",
        f"| data with Dir'=Dir, Prox'=Prox at dt = 100 ms (Fig. 7) | about 70% | {_pct(r.fig7.get('100'))} |",
        f"| turn to a goal at dt = {main} ms | roughly 90% | {_pct(tg.success)} "
        f"(95% CI {_pct(tg.ci95[0])}–{_pct(tg.ci95[1])}, {tg.goals} goals) |",
        f"| the same with Dir circular (beyond the paper) | — | {_pct(tgc.success)} "
        f"(95% CI {_pct(tgc.ci95[0])}–{_pct(tgc.ci95[1])}) |",
        f"| turn to a goal, the paper's literal estimator (a covariance per cell, nothing trimmed) | roughly 90% | "
        f"{_pct(lit['plain'].success)} (circular Dir {_pct(lit['circular'].success)}) |",
        f"| coverage of (Dir, Prox, Rot) by obstacle avoidance | 18.8% in 5 min | "
        f"{_pct(r.coverage.obstacle_avoidance)} in {r.coverage.minutes:.1f} min |",
        f"| coverage by one random-exploration phase | (not given) | {_pct(r.coverage.random)} in "
        f"{config.exploration_steps * 0.1 / 60:.1f} min |",
        f"| localisation accuracy (Dir and Prox) during exploration | \"precise enough\" | "
        f"{_pct(r.localisation.accuracy)} |",
    ]
    for name, b in r.behaviours.items():
        paper = "long runs without collision" if name in PAPER_COLLISION_FREE else "recognisable"
        extra = f", ball pushed {b.ball_pushed_m:.2f} m" if b.ball_pushed_m is not None else ""
        lines.append(f"| {name.replace('_', ' ')}: collisions per minute | {paper} | "
                     f"{b.collisions_per_min:.2f} ({b.collisions} in {b.minutes:.1f} min{extra}) |")
    return lines


def _sensor_model(r: ExperimentResults, config: ExperimentConfig, fig: Figure) -> list[str]:
    loc = r.localisation
    return [
        "## 1. Sensor model and localisation (Section III-B)",
        "",
        f"The robot was placed at each of the 36 (Dir, Prox) locations in front of a wall and "
        f"{config.samples_per_placement} readings of its 16 proximity sensors were recorded "
        f"(each at a pose drawn within ±{config.placement_jitter_deg:g}° and ±{100 * config.placement_jitter_m:g} cm "
        "of the location's centre); each P(Px_i | Dir Prox) is a learned Gaussian. Localisation draws (Dir, Prox) "
        "from P(Dir Prox | Px0..Px15) at every step, directly from the readings, as the paper does.",
        "",
        f"Against the simulator's ground truth during exploration ({loc.samples} samples): Dir and Prox both right "
        f"{_pct(loc.accuracy)}; Dir {_pct(loc.dir_accuracy)} (within one sector {_pct(loc.dir_within_one)}); "
        f"Prox {_pct(loc.prox_accuracy)}.",
        "",
        fig("localisation_confusion", "confusion matrix"),
    ]


def _prediction_term(r: ExperimentResults, config: ExperimentConfig, fig: Figure) -> list[str]:
    return [
        "## 2. Exploration and the prediction term (Section III-C, Fig. 4)",
        "",
        f"Random behaviour: uniform Rot held 1 s, a sample every 100 ms, zero translation, one "
        f"{config.exploration_steps * 0.1 / 60:.1f}-minute phase per Prox value. The (Dir, Prox) recorded are the "
        "robot's own localisation. For each dt, records (Dir, Prox, Rot, Dir', Prox') are rebuilt from pairs of samples "
        "dt apart with the same Rot over the whole span, and P(Dir' Prox' | Dir Prox Rot) is learned as one 2-D "
        f"Gaussian per (Dir, Prox, Rot): {_estimator_words(r.prediction_trimmed, str(config.main_dt_ms))} Section 4 "
        "says why, and what the paper's literal estimator gives.",
        "",
        fig("fig4_prediction", "Fig. 4"),
        "",
        "Paper: from Dir = 0, Prox = 1, turning left (Rot = −1) makes Dir' = 1 most probable (the wall moves to the "
        "robot's right front).",
        "",
        fig("fig5_behaviour", "Fig. 5"),
    ]


def _fig7(r: ExperimentResults, fig: Figure) -> list[str]:
    rows = [f"| {dt} | {r.records[dt]} | {_pct(r.fig7[dt])} |" for dt in sorted(r.fig7, key=int)]
    return [
        "## 3. Fig. 7: data where the location did not change",
        "",
        "| dt (ms) | records | Dir'=Dir and Prox'=Prox |",
        "|---:|---:|---:|",
        *rows,
        "",
        fig("fig7_unchanged", "Fig. 7"),
        "",
        f"The paper reports about 70% at 100 ms, falling with dt. Here the fraction {falls_with_dt(r.fig7)}; "
        + (f"at 100 ms it is {_pct(r.fig7['100'])}, {_compared(r.fig7['100'], 0.7)} the paper's."
           if "100" in r.fig7 else "this run has no dt = 100 ms to compare with the paper's 70%."),
    ]


def _turn_to_goal(r: ExperimentResults, config: ExperimentConfig, fig: Figure) -> list[str]:
    main = str(config.main_dt_ms)
    tg, tgc = r.turn_to_goal, r.turn_to_goal_circular
    rows = [f"| {dt} | {_pct(tg[dt].success)} | {_ci(tg[dt])} | {_pct(tgc[dt].success)} | {_ci(tgc[dt])} | "
            f"{tg[dt].goals} |" for dt in sorted(tg, key=int)]
    by_prox = lambda s: ", ".join(f"Prox {p}: {_pct(v)}" for p, v in s.success_by_prox.items())  # noqa: E731
    gain = tgc[main].success - tg[main].success
    least = min(tg, key=int)
    return [
        "## 4. Turn to a goal (Section IV-A)",
        "",
        f"Turning in place near a wall, a new random goal Dir' every {config.goal_period_steps * 0.1:g} s "
        "(Prox' = Prox). The goals are shared out over three placements, one at each Prox value, each from a random "
        "Dir. A goal counts as reached and held when the true Dir reaches it within the 10 s, never leaves it by more "
        "than one sector afterwards, and is at the goal when the next goal is given.",
        "",
        "| dt (ms) | Dir as in the paper | 95% CI | Dir circular | 95% CI | goals |",
        "|---:|---:|---|---:|---|---:|",
        *rows,
        "",
        fig("turn_to_goal", "turn to goal"),
        "",
        f"At dt = {main} ms, declaring Dir circular changes the success rate by {100 * gain:+.1f} points "
        f"(by placement, Dir as in the paper {by_prox(tg[main])}; circular {by_prox(tgc[main])}); "
        f"{_overlap(tg[main], tgc[main])}. The paper finds smaller dt work worse, because too many records show no "
        f"change: here the smallest dt, {least} ms, reaches {_pct(tg[least].success)} with Dir as in the paper, "
        f"{_compared(tg[least].success, tg[main].success)} the {_pct(tg[main].success)} at {main} ms (circular: "
        f"{_pct(tgc[least].success)} against {_pct(tgc[main].success)}), and {_pct(r.fig7[least])} of its records "
        "show no change.",
        "",
        *_estimator(r, main),
        *(_filtered(r, main) if r.turn_to_goal_filtered is not None else []),
    ]


def _estimator(r: ExperimentResults, main: str) -> list[str]:
    """Section 4's comparison of the specs' estimator with the paper's literal one."""
    tg, tgc, lit = r.turn_to_goal[main], r.turn_to_goal_circular[main], r.turn_to_goal_literal
    settings = r.prediction_trimmed["plain"].settings
    return [
        "**The estimator.** The paper computes each (Dir, Prox, Rot) cell's mean and deviation from that cell's "
        "records alone. Far from their means, Gaussians compare by distance to the goal only if they are equally "
        "wide: a cell a little wider than the others wins the comparison for every distant goal, and a few records "
        "make a cell wide. With Dir as in the paper a turn across the −5/6 seam (or a localisation draw on its other "
        "side) lies 11 units from its cell's other records: such records give the cell a displaced mean and a large "
        "deviation, and with them the win for every distant goal; the paper names this weakness (Dir is an angle). "
        f"The specs learn it as {settings}. Both estimators, on the same records and the same goals at "
        f"dt = {main} ms:",
        "",
        "| prediction term learned with | Dir as in the paper | 95% CI | Dir circular | 95% CI |",
        "|---|---:|---|---:|---|",
        f"| the specs ({settings}) | {_pct(tg.success)} | {_ci(tg)} | {_pct(tgc.success)} | {_ci(tgc)} |",
        f"| the paper: a covariance per cell, no trim | {_pct(lit['plain'].success)} | {_ci(lit['plain'])} | "
        f"{_pct(lit['circular'].success)} | {_ci(lit['circular'])} |",
        "",
        f"With Dir as in the paper, the paper's roughly 90% is {_versus(0.9, lit['plain'].success)} the literal "
        f"estimator's rate here and {_versus(0.9, tg.success)} the specs'. Of the goals not held with Dir as in the "
        f"paper, the shorter turn from the start to the goal crosses the −5/6 seam in {seam_failures(lit['plain'])} "
        f"for the literal estimator, and in {seam_failures(tg)} for the specs'.",
    ]


def _filtered(r: ExperimentResults, main: str) -> list[str]:
    """Section 4's turn to goal with filtered localisation, beside the instantaneous one, and what it changed."""
    tracks = r.turn_to_goal_localisation or {}
    filtered, literal_filtered = r.turn_to_goal_filtered or {}, r.turn_to_goal_literal_filtered or {}
    rows = [("the specs'", "as in the paper", r.turn_to_goal[main], filtered[main],
             tracks["specs"]["plain"]),
            ("the paper's literal", "as in the paper", r.turn_to_goal_literal["plain"],
             literal_filtered["plain"], tracks["literal"]["plain"]),
            ("the paper's literal", "circular", r.turn_to_goal_literal["circular"],
             literal_filtered["circular"], tracks["literal"]["circular"])]
    table = [f"| {who} | {kind} | {_pct(now.success)} | {_pct(later.success)} ({_ci(later)}) | "
             f"{_pct(t['instantaneous'].accuracy)} → {_pct(t['filtered'].accuracy)} | "
             f"{_pct(t['instantaneous'].seam_flip_rate)} → {_pct(t['filtered'].seam_flip_rate)} | "
             f"{t['instantaneous'].stuck_at_seam} → {t['filtered'].stuck_at_seam} |" for who, kind, now, later, t in rows]
    _, _, lit_now, lit_later, lit_track = rows[1]
    return [
        "",
        "**Filtered localisation.** With `localise: filter` the robot does not localise from the current readings "
        "alone: a Bayes filter (`bprog.BayesFilter`) keeps P(Dir Prox | every reading so far, every Rot applied), "
        "predicting each 100 ms step with the same estimator learned at dt = 100 ms and updating with the 16 "
        f"readings; the location is the belief's best value. The behaviour question is the one at dt = {main} ms "
        "as above; same trial seed (the goals of the first placement are the same, the later ones differ as the "
        "draws do). Localisation: (Dir, Prox) both right, over every step of the trials; seam flips: the share of "
        "steps whose localised Dir crosses the −5/6 seam while the true Dir does not; stuck: goals not held whose "
        "window ended with the true Dir at −5 or 6, the goal elsewhere.",
        "",
        "| estimator | Dir | instantaneous | filtered (95% CI) | localisation | seam flips | stuck at the seam |",
        "|---|---|---:|---:|---:|---:|---:|",
        *table,
        "",
        f"The filter changes the success rate by {100 * (rows[0][3].success - rows[0][2].success):+.1f} points with "
        f"the specs' estimator and by {100 * (lit_later.success - lit_now.success):+.1f} with the literal one (Dir "
        f"as in the paper); with the literal one it {_moves(lit_track, 'accuracy', 'the localisation accuracy')} "
        f"and {_moves(lit_track, 'seam_flip_rate', 'the seam flip rate')}. {_why_flips(lit_track)} "
        f"With Dir as in the paper, the paper's roughly 90% is {_versus(0.9, lit_later.success)} the literal "
        f"estimator's filtered rate. {_why_stuck(lit_later, lit_track, r.turn_to_goal_seam_toward_goal)}",
    ]


def _moves(track: Mapping[str, Any], name: str, noun: str) -> str:
    """How the filter moved one measure of the localisation track, in words."""
    before, after = getattr(track["instantaneous"], name), getattr(track["filtered"], name)
    moved = f"raises {noun}" if after > before else f"lowers {noun}" if after < before else f"leaves {noun} unchanged"
    return f"{moved} ({_pct(before)} → {_pct(after)})"


def _why_flips(track: Mapping[str, Any]) -> str:
    before, after = track["instantaneous"].seam_flip_rate, track["filtered"].seam_flip_rate
    if after < before:
        return ("The belief carries the previous steps' evidence, so one ambiguous reading no longer moves the "
                "location across the seam.")
    if after > before:
        return ("A filter follows the truth a step or more late: when the robot oscillates across the seam, the "
                "belief crosses it after the true Dir has, and each late crossing counts as a flip.")
    return "Seam flips were as rare with the filter as without."


def _why_stuck(filtered: GoalSummary, track: Mapping[str, Any], toward: Mapping[str, float] | None) -> str:
    missed = round((1 - filtered.success) * filtered.goals)
    stuck = track["filtered"].stuck_at_seam
    head = (f"Of its {missed} goals not held, {stuck} ended with the robot at the seam." if missed
            else "No goal was missed with the filter.")
    if toward is None:
        return head
    lit, specs = toward["literal"], toward["specs"]
    return (f"{head} At the seam cells (Dir −5 or 6) the literal estimator's P(Rot | Dir Prox Dir' Prox') gives the "
            f"turn toward a goal off the seam {_pct(lit)} on average (the specs': {_pct(specs)}): the other "
            f"{_pct(1 - lit)} of its draws there turn the robot away from its goal when it is localised right, so a "
            "better location cannot remove them.")


def _behaviours(r: ExperimentResults, fig: Figure) -> list[str]:
    rows = []
    for name, b in r.behaviours.items():
        c = r.behaviours_circular[name]
        pushed = (f" (ball pushed {b.ball_pushed_m:.2f} m; circular {c.ball_pushed_m:.2f} m)"
                  if b.ball_pushed_m is not None else "")
        rows.append(f"| {name.replace('_', ' ')}{pushed} | {b.minutes:.1f} | {b.collisions} | "
                    f"{b.collisions_per_min:.2f} | {_pct(b.at_intended_location)} | {c.collisions} | "
                    f"{_pct(c.at_intended_location)} |")
    return [
        "## 5. Behaviours with translation 20 (Section IV-B)",
        "",
        "Each behaviour runs from the same random start with the map learned at the main dt, with Dir as in the "
        "paper and with Dir circular. *At the intended location*: the fraction of steps where the true (Dir, Prox) "
        "is the goal the behaviour's rule sets for it (for obstacle avoidance, the obstacle behind and far).",
        "",
        "| behaviour | minutes | collisions | per minute | at the intended location | circular Dir: collisions "
        "| at the intended location |",
        "|---|---:|---:|---:|---:|---:|---:|",
        *rows,
        "",
        *_sides(r),
        "",
        "Replay pages (one self-contained HTML file each; `koala view` makes one of any run): "
        + ", ".join(f"[{name.replace('_', ' ')}](replay/{name}.html)" for name in r.behaviours) + ".",
        *(line for name in r.behaviours for line in ("", fig(f"trajectory_{name}", name))),
    ]


def _sides(r: ExperimentResults) -> list[str]:
    """Left against right wall following, measured (the Dir domain's −5/6 seam lies at the robot's rear left)."""
    b = r.behaviours
    if not {"wall_following_left", "wall_following_right"} <= set(b):
        return []
    left, right = b["wall_following_left"], b["wall_following_right"]
    return [
        "Left and right wall following are mirror images, but the Dir domain is not: its −5/6 seam lies at the "
        f"robot's rear left (−165°). Here left wall following is at its intended location {_pct(left.at_intended_location)} "
        f"of the steps, {_compared(left.at_intended_location, right.at_intended_location)} right wall following's "
        f"{_pct(right.at_intended_location)}, with {left.collisions} collisions against {right.collisions}.",
    ]


def _coverage(r: ExperimentResults) -> list[str]:
    c = r.coverage
    return [
        "## 6. Coverage of the sensorimotor space (Section V-A)",
        "",
        f"Cells (Dir, Prox, Rot) visited, of 108: random exploration {_pct(c.random)} in one phase "
        f"({_pct(c.random_all_phases)} over the three), obstacle avoidance "
        f"{_pct(c.obstacle_avoidance)} (paper: 18.8% for 5 minutes). The paper calls obstacle avoidance a poor "
        "initial behaviour for learning because it covers little of the space; here it covers "
        f"{_compared(c.obstacle_avoidance, c.random, 'more than', 'less than')} one random-exploration phase.",
    ]


def _rerunning() -> list[str]:
    return [
        "## Rerunning",
        "",
        "`koala reproduce --out DIR [--seed S] [--quick]`; the learned maps are in `learned/` "
        "(`bprog ask learned/proximity_map.yaml behaviour`), the recorded data in `data/`.",
    ]
