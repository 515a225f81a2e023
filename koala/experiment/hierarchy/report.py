"""The report's section on the hierarchy: light map, superposition, abstraction, with honest comparisons.

Each part is a small function of the phase's :class:`~koala.experiment.results.Hierarchy` returning its
lines; the report puts a blank line between them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from koala.experiment.results import (Abstraction, AbstractTrials, Hierarchy, LampSummary, Superposition,
                                      WallLightSummary)
from koala.experiment.wording import share_versus, step_samples

Figure = Callable[[str, str], str]  # (figure name, alt text) -> the Markdown line that shows it
MAP_OF = {"phototaxis": "light", "photophobia": "light", "obstacle_avoidance": "proximity",
          "phototaxis_avoiding": "superposition"}  # the map each lamp contender runs on


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.1f}%"


def _ci(s: LampSummary | AbstractTrials) -> str:
    return f"{_pct(s.success)} ({_pct(s.ci95[0])}–{_pct(s.ci95[1])})"


def _secs(x: float | None) -> str:
    return "—" if x is None else f"{x:.1f}"


def _probs(p: tuple[float, ...]) -> str:
    return ", ".join(f"{x:.2f}" for x in p)


def hierarchy_sections(h: Hierarchy, fig: Figure) -> list[list[str]]:
    """Section 7 of the report, part by part."""
    sup, ab = h.superposition, h.abstraction
    return [_intro(), _light_map(sup), _reach_lamp(sup, fig), _wall_light(sup, fig), _abstraction(ab, fig)]


def _intro() -> list[str]:
    return [
        "## 7. The hierarchy of maps (Section V-B, beyond the paper)",
        "",
        "The paper ends by announcing this experiment; it reports no numbers for it, so there is nothing to compare "
        "with but the single-map behaviours, run from the same seeded starts.",
    ]


def _light_map(sup: Superposition) -> list[str]:
    lm = sup.light_map
    rows = [f"| {lag}{' (used)' if int(lag) == lm.lag else ''} | {row.records} | {_pct(row.phototaxis_agreement)} |"
            for lag, row in lm.lags.items()]
    ans = lm.answers
    return [
        "### The light map",
        "",
        f"The robot ran the learned obstacle avoidance for {lm.minutes:.1f} simulated minutes ({lm.runs} runs, "
        f"one lamp position each, {lm.collisions_during_data} collisions) in the lamp room with a box, reading its "
        "16 ambient sensors. The sensor terms P(Amb_i | LightDir) are learned **supervised**, from the simulator's "
        "true light direction, as the paper's proximity terms are from placements; LightDir is declared circular "
        "from the start, as Dir is in the circular proximity map. The terms depend on LightDir alone, though the "
        "readings also depend on the lamp's distance. Localisation of LightDir on the same "
        f"data: {_pct(lm.localisation.accuracy)} right, {_pct(lm.localisation.within_one)} within one sector.",
        "",
        "The prediction term P(LightDir' | LightDir Rot) is learned from the *localised* series. Obstacle avoidance "
        "redraws Rot every 100 ms, so a lag of k samples keeps only the pairs with the same Rot over the span. "
        "*Agreement*: the mean over LightDir ≠ 0, 6 of P(Rot = turn towards the light | LightDir, LightDir' = 0).",
        "",
        "| lag (samples) | records | agreement |",
        "|---:|---:|---:|",
        *rows,
        "",
        f"With the lag used: light ahead, goal ahead: P(Rot = −1, 0, +1) = {_probs(ans['ahead_to_ahead'])}; light at "
        f"LightDir 2 (right): {_probs(ans['right_to_ahead'])}; light at −2: {_probs(ans['left_to_ahead'])}. "
        + _best_lag(lm.lag, {int(lag): row.phototaxis_agreement for lag, row in lm.lags.items()}),
    ]


def _best_lag(used: int, agreement: Mapping[int, float | None]) -> str:
    """How the lag used compares with the other lags tried, by agreement."""
    scored = {lag: a for lag, a in agreement.items() if a is not None}
    if used not in scored:
        return f"The lag used, {used}, leaves no record to score."
    better = {lag: a for lag, a in scored.items() if a > scored[used]}
    if not better:
        return f"No lag tried agrees more than the lag used ({used}: {_pct(scored[used])})."
    best = max(better, key=lambda lag: better[lag])
    return (f"Lag {best} agrees more ({_pct(better[best])}) than the lag used ({used}: {_pct(scored[used])}); "
            f"{len(better)} of the {len(scored)} lags scored do.")


def overlaps(a: LampSummary, b: LampSummary) -> bool:
    return a.ci95[0] <= b.ci95[1] and b.ci95[0] <= a.ci95[1]


def _names(names: list[str]) -> str:
    """``a``, ``a and b``, ``a, b and c`` (underscores as spaces)."""
    shown = [n.replace("_", " ") for n in names]
    return shown[0] if len(shown) == 1 else f"{', '.join(shown[:-1])} and {shown[-1]}"


def _lamp_verdict(reach: Mapping[str, LampSummary]) -> str:
    """Which behaviour reaches the lamp most often and which collides least; the superposed one against each."""
    top = max(s.success for s in reach.values())
    least = min(s.collisions_per_min for s in reach.values())
    most = [n for n, s in reach.items() if s.success == top]
    calm = [n for n, s in reach.items() if s.collisions_per_min == least]
    words = (f"Here {_names(most)} {'reach' if len(most) > 1 else 'reaches'} the lamp most often ({_pct(top)}) and "
             f"{_names(calm)} {'collide' if len(calm) > 1 else 'collides'} least ({least:.2f} per minute).")
    superposed = reach.get("phototaxis_avoiding")
    if superposed is None:
        return words
    told = [n for n, s in reach.items() if s is not superposed and not overlaps(s, superposed)]
    untold = [n for n, s in reach.items() if s is not superposed and overlaps(s, superposed)]
    if untold:
        words += (f" Phototaxis avoiding's 95% interval overlaps that of {_names(untold)}: these trials do not "
                  "establish a difference in success between them.")
    if told:
        words += f" It does not overlap that of {_names(told)}."
    return words


def _reach_lamp(sup: Superposition, fig: Figure) -> list[str]:
    rows = [f"| {name.replace('_', ' ')} | {MAP_OF.get(name, '')} | {_ci(s)} | {_secs(s.median_seconds_to_lamp)} | "
            f"{s.collisions_per_min:.2f} | {s.mean_lamp_distance_m:.2f} |" for name, s in sup.reach_lamp.items()]
    first = next(iter(sup.reach_lamp.values()))
    return [
        "### The superposition, and behaviours no single map gives",
        "",
        f"`bprog.superpose(proximity, light)`: {len(sup.variables)} variables, {sup.terms} terms, each a question "
        "to a learned sub-map. *Phototaxis avoiding* uses joint goals (obstacle avoidance's and LightDir' = 0) when "
        "an obstacle is close (Prox 1 or 2) and the light's goal alone (Dir', Prox' free) otherwise. From a random "
        f"pose in the west of the room, the box between robot and lamp, until the lamp is within {sup.reach_m:g} m:",
        "",
        "| behaviour | map | reached (95% CI) | median time to lamp (s) | collisions / min | mean lamp distance (m) |",
        "|---|---|---:|---:|---:|---:|",
        *rows,
        "",
        f"Time limit {first.time_limit_s:.0f} s, {first.trials} trials each. {_lamp_verdict(sup.reach_lamp)}",
        "",
        fig("hierarchy_reach_lamp", "reach the lamp"),
    ]


def _wall_light(sup: Superposition, fig: Figure) -> list[str]:
    wl = sup.wall_light_left
    rows = [f"| {name.replace('_', ' ')} | {_pct(s.near_wall_light_left)} | {_pct(s.near_wall)} | "
            f"{_pct(s.light_left)} | {s.collisions_per_min:.2f} |" for name, s in wl.items()]
    superposed, right = wl["wall_following_light_left"], wl["wall_following_right"]
    return [
        "*Wall following with the light on the left* (superposed: wall-following goals on whichever side the wall "
        "is, and LightDir' = −3), against the proximity map's two wall followers:",
        "",
        "| behaviour | near a wall with the light on the left | near a wall | light on the left | collisions / min |",
        "|---|---:|---:|---:|---:|",
        *rows,
        "",
        "The superposed behaviour weighs two goals at once, the wall's and the light's. Here it is near a wall with "
        f"the light on the left {_pct(superposed.near_wall_light_left)} "
        f"of the time, {_steps_versus(superposed, right)} right-hand wall "
        f"following's {_pct(right.near_wall_light_left)}, which keeps the light on the left "
        f"{_pct(right.light_left)} of the time with no light goal at all.",
        "",
        fig("hierarchy_wall_light", "wall following and light"),
    ]


def _steps_versus(a: WallLightSummary, b: WallLightSummary) -> str:
    """Two wall-and-light shares in words, tested against their noise (steps from minutes, 10 a second)."""
    return share_versus(a.near_wall_light_left, step_samples(round(a.minutes * 600)), b.near_wall_light_left,
                        step_samples(round(b.minutes * 600)), "more than", "less than")


def abstraction_verdict(reach: Mapping[str, AbstractTrials]) -> str:
    """The learned choice against the uniform one, in words, tested against the trials' noise."""
    if not {"best", "uniform"} <= set(reach):
        return ""
    best, uniform = reach["best"], reach["uniform"]
    words = share_versus(best.success, best.trials, uniform.success, uniform.trials, "more often than",
                         "less often than", "not measurably more or less often than")
    return (f"The learned choice reaches the lamp {words} the uniform one ({_pct(best.success)} against "
            f"{_pct(uniform.success)}, {best.trials} trials each).")


def _abstraction(ab: Abstraction, fig: Figure) -> list[str]:
    rows = [f"| {_trial_label(kind)} | {_ci(s)} | {_pct(s.believed)} | {_secs(s.median_abstract_steps)} | "
            f"{s.collisions} |" for kind, s in ab.reach_lamp.items()]
    matrix = [list(row) for row in ab.localisation.matrix]
    return [
        "### The abstraction over places",
        "",
        f"Places: *lamp* (within {ab.lamp_m:g} m of it), *wall* (else Prox 1 or 2), *open*. Each place's sub-map "
        "is the proximity-and-light map learned from that place's data (supervised labels); the abstraction "
        "(`specs/koala/hierarchy/places.yaml`) keeps the sub-maps' location variables latent, so P(Place | 32 readings) "
        "is their Bayesian model recognition, computed exactly by variable elimination (the readings' joint cannot be "
        "tabulated). Place localisation on the light-map data: "
        f"{_pct(ab.localisation.accuracy)} ({ab.localisation.samples} samples; rows true, columns "
        f"localised, {', '.join(ab.places)}: {matrix}).",
        "",
        f"P(Place' | Behaviour Place) is counted from {ab.transitions} abstract-exploration steps (a uniformly "
        f"drawn sub-map behaviour run for {ab.seconds_per_abstract_step:g} s; the place after it as the robot "
        f"localises it, which agrees with the truth {_pct(ab.transition_localisation_agreement)} of the time). "
        "To reach the lamp the abstraction chooses: "
        + ", ".join(f"from {p}, {b.replace('_', ' ')}" for p, b in ab.choice_for_lamp.items()) + ".",
        "",
        "| abstract behaviour to the lamp | success (95% CI) | believed there | median abstract steps | collisions |",
        "|---|---:|---:|---:|---:|",
        *rows,
        "",
        "Success: the robot localises itself at the lamp within the allowed abstract steps *and* the ground truth "
        "agrees. " + abstraction_verdict(ab.reach_lamp) + " Place sequences (best choice): "
        + "; ".join(ab.reach_lamp["best"].sequences[:5]) + ".",
        "",
        fig("hierarchy_abstraction", "abstraction"),
    ]


def _trial_label(kind: str) -> str:
    return "P(Behaviour \\| Place, Place' = lamp), best" if kind == "best" else "uniform choice (baseline)"
