"""report.md: each of the paper's figures and numbers beside the reproduced one."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import bprog

from koala.experiment.config import ExperimentConfig


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f}%"


def _estimator_words(trimmed: dict[str, Any], main: str) -> str:
    """The prediction term's estimator, in words, from the settings the specs learned it with."""
    plain = trimmed["plain"]
    words = "each with its own mean, all with one shared (tied) covariance" if plain["covariance"] == "tied" \
        else "each with its own mean and covariance"
    for name, limit in plain["trim"].items():
        words += (f", leaving out the records whose {name.removesuffix('_next')}' is more than {limit:g} from "
                  f"their cell's median ({plain['trimmed']} of {plain['records']} at dt = {main} ms with Dir as in "
                  f"the paper, {trimmed['circular']['trimmed']} with Dir circular)")
    if plain["pool"]:
        words += (f"; a (Dir, Prox, Rot) never seen gets the estimate pooled over the other values of "
                  f"{', '.join(plain['pool'])}.")
    else:
        words += f"; a (Dir, Prox, Rot) never seen gets the {plain['unseen']} estimate."
    return words


def _versus(paper: float, ours: float) -> str:
    return "above" if paper > ours else "below" if paper < ours else "equal to"


def _overlap(a: dict[str, Any], b: dict[str, Any]) -> str:
    """Whether two rates' 95% intervals overlap, in words."""
    if a["ci95"][0] <= b["ci95"][1] and b["ci95"][0] <= a["ci95"][1]:
        return "the two 95% intervals overlap, so this run cannot tell the two apart"
    return "the two 95% intervals do not overlap"


def _ci(summary: dict[str, Any]) -> str:
    return f"{_pct(summary['ci95'][0])}–{_pct(summary['ci95'][1])}"


def write_report(path: Path, results: dict[str, Any], config: ExperimentConfig) -> None:
    bprog.atomic_write(path, "\n".join(report_lines(results, config)) + "\n")


def report_lines(r: dict[str, Any], config: ExperimentConfig) -> list[str]:
    main = str(config.main_dt_ms)
    figs = r.get("figures", {})
    fig = lambda name, alt: f"![{alt}]({figs[name]})" if name in figs else f"*(figure {name}: matplotlib not installed)*"  # noqa: E731
    tg, tgc, lit = r["turn_to_goal"], r["turn_to_goal_circular"], r["turn_to_goal_literal"]
    trimmed = r["prediction_trimmed"]
    loc = r["localisation"]
    lines = [
        "# The Koala experiment, reproduced in simulation",
        "",
        "Simonin, Diard and Bessière, *Learning Bayesian models of sensorimotor interaction: from random",
        "exploration toward the discovery of new behaviors*, IROS 2005 — rerun end to end by `koala reproduce`",
        f"(seed {config.seed}; {r['seconds']:.0f} s). Every number below is measured in this run; the paper's are",
        "beside them. The robot, arena and sensors are simulated (docs/koala.md); the Bayesian map and its",
        "behaviours are the spec files under specs/koala/, learned with bprog.",
        "",
        "## Summary",
        "",
        "| what | paper | this run |",
        "|---|---|---|",
        f"| data with Dir'=Dir, Prox'=Prox at dt = 100 ms (Fig. 7) | about 70% | {_pct(r['fig7'].get('100'))} |",
        f"| turn to a goal at dt = {main} ms | roughly 90% | {_pct(tg[main]['success'])} "
        f"(95% CI {_pct(tg[main]['ci95'][0])}–{_pct(tg[main]['ci95'][1])}, {tg[main]['goals']} goals) |",
        f"| the same with Dir circular (beyond the paper) | — | {_pct(tgc[main]['success'])} "
        f"(95% CI {_pct(tgc[main]['ci95'][0])}–{_pct(tgc[main]['ci95'][1])}) |",
        f"| turn to a goal, the paper's literal estimator (a covariance per cell, nothing trimmed) | roughly 90% | "
        f"{_pct(lit['plain']['success'])} (circular Dir {_pct(lit['circular']['success'])}) |",
        f"| coverage of (Dir, Prox, Rot) by obstacle avoidance | 18.8% in 5 min | "
        f"{_pct(r['coverage']['obstacle_avoidance'])} in {r['coverage']['minutes']:.1f} min |",
        f"| coverage by one random-exploration phase | (not given) | {_pct(r['coverage']['random'])} in "
        f"{config.exploration_steps * 0.1 / 60:.1f} min |",
        f"| localisation accuracy (Dir and Prox) during exploration | \"precise enough\" | {_pct(loc['accuracy'])} |",
    ]
    for name, b in r["behaviours"].items():
        paper = "long runs without collision" if name in ("obstacle_avoidance", "wall_following_right",
                                                           "wall_following_left") else "recognisable"
        extra = f", ball pushed {b['ball_pushed_m']:.2f} m" if "ball_pushed_m" in b else ""
        lines.append(f"| {name.replace('_', ' ')}: collisions per minute | {paper} | "
                     f"{b['collisions_per_min']:.2f} ({b['collisions']} in {b['minutes']:.1f} min{extra}) |")
    lines += [
        "",
        "## 1. Sensor model and localisation (Section III-B)",
        "",
        f"The robot was placed at each of the 36 (Dir, Prox) locations in front of a wall and "
        f"{config.samples_per_placement} readings of its 16 proximity sensors were recorded "
        f"(each at a pose drawn within ±{config.placement_jitter_deg:g}° and ±{100 * config.placement_jitter_m:g} cm "
        "of the location's centre); each P(Px_i | Dir Prox) is a learned Gaussian. Localisation draws (Dir, Prox) "
        "from P(Dir Prox | Px0..Px15) at every step, directly from the readings, as the paper does.",
        "",
        f"Against the simulator's ground truth during exploration ({loc['samples']} samples): Dir and Prox both right "
        f"{_pct(loc['accuracy'])}; Dir {_pct(loc['dir_accuracy'])} (within one sector {_pct(loc['dir_within_one'])}); "
        f"Prox {_pct(loc['prox_accuracy'])}.",
        "",
        fig("localisation_confusion", "confusion matrix"),
        "",
        "## 2. Exploration and the prediction term (Section III-C, Fig. 4)",
        "",
        f"Random behaviour: uniform Rot held 1 s, a sample every 100 ms, zero translation, one "
        f"{config.exploration_steps * 0.1 / 60:.1f}-minute phase per Prox value. The (Dir, Prox) recorded are the "
        "robot's own localisation. For each dt, records (Dir, Prox, Rot, Dir', Prox') are rebuilt from pairs of samples "
        "dt apart with the same Rot over the whole span, and P(Dir' Prox' | Dir Prox Rot) is learned as one 2-D "
        f"Gaussian per (Dir, Prox, Rot): {_estimator_words(trimmed, main)} Section 4 says why, and what the paper's "
        "literal estimator gives.",
        "",
        fig("fig4_prediction", "Fig. 4"),
        "",
        "Paper: from Dir = 0, Prox = 1, turning left (Rot = −1) makes Dir' = 1 most probable (the wall moves to the "
        "robot's right front).",
        "",
        fig("fig5_behaviour", "Fig. 5"),
        "",
        "## 3. Fig. 7: data where the location did not change",
        "",
        "| dt (ms) | records | Dir'=Dir and Prox'=Prox |",
        "|---:|---:|---:|",
    ]
    for dt in sorted(r["fig7"], key=int):
        lines.append(f"| {dt} | {r['records'][dt]} | {_pct(r['fig7'][dt])} |")
    lines += [
        "",
        fig("fig7_unchanged", "Fig. 7"),
        "",
        "The paper reports about 70% at 100 ms, falling with dt. Here the fraction falls with dt in the same way; at "
        "100 ms it is higher than the paper's when the simulated localisation flickers less than the real robot's did "
        "(with the simulator's ground truth instead of localisation it is higher still).",
        "",
        "## 4. Turn to a goal (Section IV-A)",
        "",
        f"Turning in place near a wall, a new random goal Dir' every {config.goal_period_steps * 0.1:g} s (Prox' = Prox). "
        "The goals are shared out over three placements, one at each Prox value, each from a random Dir. "
        "A goal counts as reached and held when the true Dir reaches it within the 10 s, never leaves it by more than "
        "one sector afterwards, and is at the goal when the next goal is given.",
        "",
        "| dt (ms) | Dir as in the paper | 95% CI | Dir circular | 95% CI | goals |",
        "|---:|---:|---|---:|---|---:|",
    ]
    for dt in sorted(tg, key=int):
        a, c = tg[dt], tgc[dt]
        lines.append(f"| {dt} | {_pct(a['success'])} | {_pct(a['ci95'][0])}–{_pct(a['ci95'][1])} | "
                     f"{_pct(c['success'])} | {_pct(c['ci95'][0])}–{_pct(c['ci95'][1])} | {a['goals']} |")
    gain = tgc[main]["success"] - tg[main]["success"]
    by_prox = lambda summary: ", ".join(f"Prox {p}: {_pct(v)}" for p, v in summary.get("success_by_prox", {}).items())  # noqa: E731
    lines += [
        "",
        fig("turn_to_goal", "turn to goal"),
        "",
        f"At dt = {main} ms, declaring Dir circular changes the success rate by {100 * gain:+.1f} points "
        f"(by placement, Dir as in the paper {by_prox(tg[main])}; circular {by_prox(tgc[main])}); "
        f"{_overlap(tg[main], tgc[main])}. Smaller dt work worse, as the paper says, because too many records show "
        "no change.",
        "",
        "**The estimator.** The paper computes each (Dir, Prox, Rot) cell's mean and deviation from that cell's "
        "records alone. Far from their means, Gaussians compare by distance to the goal only if they are equally "
        "wide: a cell a little wider than the others wins the comparison for every distant goal, and a few records "
        "make a cell wide. With Dir as in the paper the commonest such record is a turn across the −5/6 seam (or a "
        "localisation draw on its other side), 11 units from its cell's other records: the cell learns a displaced "
        "mean and a large deviation, wins every distant goal, and the robot oscillates between −5 and 6 at its back. "
        f"This is the failure the paper names (Dir is an angle). The specs learn it as {trimmed['plain']['settings']}. "
        f"Both estimators, on the same records and the same goals at dt = {main} ms:",
        "",
        "| prediction term learned with | Dir as in the paper | 95% CI | Dir circular | 95% CI |",
        "|---|---:|---|---:|---|",
        f"| the specs ({trimmed['plain']['settings']}) | {_pct(tg[main]['success'])} | {_ci(tg[main])} | "
        f"{_pct(tgc[main]['success'])} | {_ci(tgc[main])} |",
        f"| the paper: a covariance per cell, no trim | {_pct(lit['plain']['success'])} | {_ci(lit['plain'])} | "
        f"{_pct(lit['circular']['success'])} | {_ci(lit['circular'])} |",
        "",
        f"With Dir as in the paper, the paper's roughly 90% is {_versus(0.9, lit['plain']['success'])} the literal "
        f"estimator's rate here and {_versus(0.9, tg[main]['success'])} the specs'. How many seam records land in "
        "a cell decides the literal estimator's rate, and our simulated localisation and turning need not match "
        "the real robot's there.",
        "",
        "## 5. Behaviours with translation 20 (Section IV-B)",
        "",
        "Each behaviour runs from the same random start with the map learned at the main dt, with Dir as in the "
        "paper and with Dir circular. *At the intended location*: the fraction of steps where the true (Dir, Prox) "
        "is the goal the behaviour's rule sets for it (for obstacle avoidance, the obstacle behind and far).",
        "",
        "| behaviour | minutes | collisions | per minute | at the intended location | circular Dir: collisions "
        "| at the intended location |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name, b in r["behaviours"].items():
        c = r["behaviours_circular"][name]
        pushed = f" (ball pushed {b['ball_pushed_m']:.2f} m; circular {c['ball_pushed_m']:.2f} m)" if "ball_pushed_m" in b else ""
        lines.append(f"| {name.replace('_', ' ')}{pushed} | {b['minutes']:.1f} | {b['collisions']} | "
                     f"{b['collisions_per_min']:.2f} | {_pct(b['at_intended_location'])} | {c['collisions']} | "
                     f"{_pct(c['at_intended_location'])} |")
    lines += [
        "",
        "Left and right wall following are mirror images, but the Dir domain is not: the −5/6 boundary lies at the "
        "robot's rear left (−165°), so the left-hand behaviours cross it more often; compare their rows.",
        "",
    ]
    for name in r["behaviours"]:
        lines += [fig(f"trajectory_{name}", name), ""]
    if "superposition" in r:
        from koala.experiment.hierarchy.report import hierarchy_lines

        hierarchy = hierarchy_lines(r, fig)
    else:
        hierarchy = []
    lines += [
        "## 6. Coverage of the sensorimotor space (Section V-A)",
        "",
        f"Cells (Dir, Prox, Rot) visited, of 108: random exploration {_pct(r['coverage']['random'])} in one phase "
        f"({_pct(r['coverage']['random_all_phases'])} over the three), obstacle avoidance "
        f"{_pct(r['coverage']['obstacle_avoidance'])} (paper: 18.8% for 5 minutes). Obstacle avoidance keeps the "
        "robot away from obstacles, so it rarely sees Prox 1 or 2: it is a poor initial behaviour for learning.",
        "",
        *hierarchy,
        "## Rerunning",
        "",
        "`koala reproduce --out DIR [--seed S] [--quick]`; the learned maps are in `learned/` "
        "(`bprog ask learned/proximity_map.yaml behaviour`), the recorded data in `data/`.",
    ]
    return lines
