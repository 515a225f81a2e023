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
from koala.experiment.exploration import MIN_VISITS
from koala.experiment.results import ExperimentResults, GoalSummary, PredictionSettings
from koala.experiment.failures import LOST_SHARE, SPINNING_PATCH_M, SPINNING_SHARE, STUCK_RADIUS_M, STUCK_SECONDS
from koala.experiment.failures import sentence as failure_sentence
from koala.experiment.wording import CELL_THRESHOLD, change, points, share_versus, step_samples, threshold_versus

Figure = Callable[[str, str], str]  # (figure name, alt text) -> the Markdown line that shows it
PAPER_COLLISION_FREE = ("obstacle_avoidance", "wall_following_right", "wall_following_left")


def write_report(path: Path, results: ExperimentResults, config: ExperimentConfig) -> None:
    bprog.atomic_write(path, "\n".join(report_lines(results, config)) + "\n")


def report_lines(r: ExperimentResults, config: ExperimentConfig) -> list[str]:
    """Every line of report.md."""
    fig = figure_line(r.figures)
    sections = [
        _title(r, config), _summary(r, config), _sensor_model(r, config, fig), _prediction_term(r, config, fig),
        _fig7(r, fig), _turn_to_goal(r, config, fig), _behaviours(r, fig), _coverage(r), _failures(r, fig),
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


def _versus(paper: float, ours: GoalSummary) -> str:
    """The paper's single run against ours, in words (the paper's run counted as one of the same size)."""
    return share_versus(paper, ours.goals, ours.success, ours.goals, "above", "below", "within the noise of")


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
        f"beside them. The robot, arena and sensors are simulated, with the {config.sim_profile} profile "
        "(docs/koala.md, Simulation profiles); the Bayesian map and its",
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
        f"| coverage of (Dir, Prox, Rot) by obstacle avoidance, localised cells visited >= 5 times | "
        f"18.8% in 5 min | {_pct(r.coverage.localised_cells)} in {r.coverage.minutes:.1f} min (true cells "
        f"{_pct(r.coverage.true_cells)}) |",
        f"| the same by one random-exploration phase | (not given) | {_pct(r.coverage.baseline.localised_cells)} "
        f"in {r.coverage.baseline.minutes:.1f} min (true cells {_pct(r.coverage.baseline.true_cells)}) |",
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
        _fig4_sentence(r.fig4_most_probable),
        "",
        fig("fig5_behaviour", "Fig. 5"),
    ]


def _fig4_sentence(best: Mapping[str, tuple[int, int]] | None) -> str:
    """The paper's reading of Fig. 4 against this run's learned term."""
    paper = "Paper: from Dir = 0, Prox = 1, turning left (Rot = −1) makes Dir' = 1, Prox' = 1 most probable."
    if not best or "-1" not in best:
        return paper
    d, p = best["-1"]
    agrees = "as in the paper" if (d, p) == (1, 1) else "unlike the paper"
    rest = "; ".join(f"Rot = {rot}: Dir' = {v[0]}, Prox' = {v[1]}" for rot, v in best.items() if rot != "-1")
    return f"{paper} Here the most probable is Dir' = {d}, Prox' = {p}, {agrees} ({rest})."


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
        + (f"at 100 ms it is {_pct(r.fig7['100'])}, "
           f"{share_versus(r.fig7['100'], r.records['100'], 0.7, r.records['100'])} the paper's (its noise counted "
           "as that of as many records as this run's)."
           if "100" in r.fig7 else "this run has no dt = 100 ms to compare with the paper's 70%."),
    ]


def _turn_to_goal(r: ExperimentResults, config: ExperimentConfig, fig: Figure) -> list[str]:
    main = str(config.main_dt_ms)
    tg, tgc = r.turn_to_goal, r.turn_to_goal_circular
    rows = [f"| {dt} | {_pct(tg[dt].success)} | {_ci(tg[dt])} | {_pct(tgc[dt].success)} | {_ci(tgc[dt])} | "
            f"{tg[dt].goals} |" for dt in sorted(tg, key=int)]
    by_prox = lambda s: ", ".join(f"Prox {p}: {_pct(v)}" for p, v in s.success_by_prox.items())  # noqa: E731
    least = min(tg, key=int)
    smaller = share_versus(tg[least].success, tg[least].goals, tg[main].success, tg[main].goals)
    finding = {"lower than": "as the paper finds", "higher than": "the reverse of the paper's finding"}.get(
        smaller, "no measurable difference, where the paper finds one")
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
        f"At dt = {main} ms, declaring Dir circular changes the success rate by "
        f"{points(tg[main].success, tg[main].goals, tgc[main].success, tgc[main].goals)} "
        f"(by placement, Dir as in the paper {by_prox(tg[main])}; circular {by_prox(tgc[main])}); "
        f"{_overlap(tg[main], tgc[main])}. The paper finds smaller dt work worse, because too many records show no "
        f"change: here the smallest dt, {least} ms, reaches {_pct(tg[least].success)} with Dir as in the paper, "
        f"{smaller} the {_pct(tg[main].success)} at {main} ms ({finding}; circular: "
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
        "records alone, and names a weakness of it: Dir is an angle, and a Gaussian along Dir does not know that "
        "−5 and 6 are neighbours (a record across the seam lies 11 units from its cell's others). Far from their "
        "means, Gaussians of unequal width do not compare by distance to the goal alone. "
        f"The specs learn it as {settings}. Both estimators, on the same records and the same goals at "
        f"dt = {main} ms (whether the difference is measurable is in the sentence after the table):",
        "",
        "| prediction term learned with | Dir as in the paper | 95% CI | Dir circular | 95% CI |",
        "|---|---:|---|---:|---|",
        f"| the specs ({settings}) | {_pct(tg.success)} | {_ci(tg)} | {_pct(tgc.success)} | {_ci(tgc)} |",
        f"| the paper: a covariance per cell, no trim | {_pct(lit['plain'].success)} | {_ci(lit['plain'])} | "
        f"{_pct(lit['circular'].success)} | {_ci(lit['circular'])} |",
        "",
        f"With Dir as in the paper, the paper's roughly 90% is {_versus(0.9, lit['plain'])} the literal "
        f"estimator's rate here and {_versus(0.9, tg)} the specs'; the literal estimator's rate is "
        f"{share_versus(lit['plain'].success, lit['plain'].goals, tg.success, tg.goals)} the specs'. "
        "Of the goals not held with Dir as in the "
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
        f"The filter changes the success rate by {_goal_points(rows[0][2], rows[0][3])} with "
        f"the specs' estimator and by {_goal_points(lit_now, lit_later)} with the literal one (Dir "
        f"as in the paper); with the literal one it {_moves(lit_track, 'accuracy', 'the localisation accuracy')} "
        f"and {_moves(lit_track, 'seam_flip_rate', 'the seam flip rate')}. {_why_flips(lit_track)} "
        f"With Dir as in the paper, the paper's roughly 90% is {_versus(0.9, lit_later)} the literal "
        f"estimator's filtered rate. {_why_stuck(lit_later, lit_track, _seam(r))}",
    ]


def _goal_points(before: GoalSummary, after: GoalSummary) -> str:
    return points(before.success, before.goals, after.success, after.goals)


def _seam(r: ExperimentResults) -> Mapping[str, Mapping[str, float | None]] | None:
    """The seam shares by estimator: toward, still, away (None for results without them)."""
    if r.turn_to_goal_seam_toward_goal is None:
        return None
    parts = {"toward": r.turn_to_goal_seam_toward_goal, "still": r.turn_to_goal_seam_still,
             "away": r.turn_to_goal_seam_away}
    return {who: {part: (v or {}).get(who) for part, v in parts.items()} for who in ("literal", "specs")}


def _moves(track: Mapping[str, Any], name: str, noun: str) -> str:
    """How the filter moved one measure of the localisation track, in words (within the noise: no change)."""
    before, after = track["instantaneous"], track["filtered"]
    return change(getattr(before, name), step_samples(before.steps), getattr(after, name), step_samples(after.steps),
                  noun)


def _why_flips(track: Mapping[str, Any]) -> str:
    now, later = track["instantaneous"], track["filtered"]
    before, after = now.seam_flip_rate, later.seam_flip_rate
    if "no measurable" in change(before, step_samples(now.steps), after, step_samples(later.steps), ""):
        return ("The seam flip rate is within this run's noise of what it was, so this run cannot say the filter "
                "changed it.")
    if after < before:
        return ("The belief carries the previous steps' evidence, so one ambiguous reading no longer moves the "
                "location across the seam.")
    if after > before:
        return ("A filter follows the truth a step or more late: when the robot oscillates across the seam, the "
                "belief crosses it after the true Dir has, and each late crossing counts as a flip.")
    return "Seam flips were as rare with the filter as without."


def _why_stuck(filtered: GoalSummary, track: Mapping[str, Any], seam: Mapping[str, Mapping[str, float | None]] | None
               ) -> str:
    missed = round((1 - filtered.success) * filtered.goals)
    stuck = track["filtered"].stuck_at_seam
    head = (f"Of its {missed} goals not held, {stuck} ended with the robot at the seam." if missed
            else "No goal was missed with the filter.")
    if seam is None:
        return head
    lit, specs = seam["literal"], seam["specs"]
    if lit["away"] is None:  # results from before the still/away shares were kept
        return (f"{head} At the seam cells (Dir −5 or 6) the literal estimator's P(Rot | Dir Prox Dir' Prox') gives "
                f"the turn toward a goal off the seam {_pct(lit['toward'])} on average (the specs': "
                f"{_pct(specs['toward'])}).")
    return (f"{head} At the seam cells (Dir −5 or 6) the literal estimator's P(Rot | Dir Prox Dir' Prox') gives the "
            f"turn toward a goal off the seam {_pct(lit['toward'])} on average, Rot = 0 {_pct(lit['still'])} and the "
            f"turn away {_pct(lit['away'])} (the specs': {_pct(specs['toward'])}, {_pct(specs['still'])}, "
            f"{_pct(specs['away'])}): those draws do not turn the robot toward its goal even when it is localised "
            "right, so a better location cannot remove them.")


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
        f"of the steps, {_steps_versus(left, right)} right wall following's "
        f"{_pct(right.at_intended_location)}, with {left.collisions} collisions against {right.collisions}.",
    ]


def _steps_versus(a: Any, b: Any) -> str:
    """Two behaviours' shares of steps at the intended location in words (steps from minutes, 10 a second)."""
    return share_versus(a.at_intended_location, step_samples(round(a.minutes * 600)), b.at_intended_location,
                        step_samples(round(b.minutes * 600)))


def _failures(r: ExperimentResults, fig: Figure) -> list[str]:
    """Each flagged failure: a sentence with its numbers, and the run's trace."""
    lines = [
        "## Failures",
        "",
        f"A run is flagged *stuck* when its centre stays within {100 * STUCK_RADIUS_M:.0f} cm for "
        f"{STUCK_SECONDS:.0f} s, *spinning* when it turns the same way on {100 * SPINNING_SHARE:.0f}% of its steps or "
        f"more inside a {SPINNING_PATCH_M:g} m square, *collisions* when obstacle avoidance or wall following (which "
        f"the paper ran without collision) collides, and *lost* when a behaviour that holds a location (wall "
        f"following, ball pushing and orbiting) is at its intended location under {100 * LOST_SHARE:.0f}% of the "
        "time (docs/koala-experiment.md, Failures).",
    ]
    if not r.failures:
        return [*lines, "", "No behaviour run of this report was flagged."]
    for figure in dict.fromkeys(f.figure for f in r.failures):
        flagged = [f for f in r.failures if f.figure == figure]
        run = r.failure_columns.get(figure)
        columns = None if run is None else run.columns
        said = " ".join(failure_sentence(f, columns) for f in flagged) if columns is not None else \
            " ".join(f"{f.behaviour} ({f.map}): {f.kind} ({f.value:g} against {f.threshold:g})." for f in flagged)
        lines += ["", said, "", fig(figure, f"failure: {flagged[0].behaviour}")]
    return lines


def _coverage(r: ExperimentResults) -> list[str]:
    c, base = r.coverage, r.coverage.baseline
    words = lambda a, b: threshold_versus(a, b, CELL_THRESHOLD, "more than", "less than",  # noqa: E731
                                          "no measurably different share from")
    return [
        "## 6. Coverage of the sensorimotor space (Section V-A)",
        "",
        f"Cells (Dir, Prox, Rot) of 108 visited at least {MIN_VISITS} times in the same {c.minutes:.1f}-minute "
        f"window (the paper's is 5 minutes{'' if abs(c.minutes - 5) < 1e-9 else '; this run is shorter'}), by the "
        "true location and by the robot's localised one (a mislocalised step adds a cell the robot never was in):",
        "",
        "| behaviour | true cells | localised cells |",
        "|---|---:|---:|",
        f"| obstacle avoidance | {_pct(c.true_cells)} | {_pct(c.localised_cells)} (paper: 18.8%) |",
        f"| one random-exploration phase | {_pct(base.true_cells)} | {_pct(base.localised_cells)} |",
        "",
        "The paper calls obstacle avoidance a poor initial behaviour for learning because it covers little of the "
        f"space. Here, by true cells, it covers {words(c.true_cells, base.true_cells)} one random-exploration phase; "
        f"by localised cells, {words(c.localised_cells, base.localised_cells)} it (a difference under "
        f"{round(CELL_THRESHOLD * 108)} cells is no measurable difference).",
    ]


def _rerunning() -> list[str]:
    return [
        "## Rerunning",
        "",
        "`koala reproduce --out DIR [--seed S] [--quick]`; the learned maps are in `learned/` "
        "(`bprog ask learned/proximity_map.yaml behaviour`), the recorded data in `data/`.",
    ]
