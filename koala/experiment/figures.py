"""The report's figures (PNG, matplotlib from the ``figures`` extra)."""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path

import numpy as np

import bprog

from koala.sim import DIR_VALUES
from koala.experiment.config import ExperimentConfig
from koala.experiment.hierarchy.run import HierarchyRuns
from koala.experiment.prediction import behaviour_answer, prediction_grid
from koala.experiment.results import ExperimentResults, GoalSummary, Localisation
from koala.experiment.trials import BehaviourRun, arena_named


def _pyplot():
    """matplotlib's pyplot on the file-only Agg backend, or None without the ``figures`` extra."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return None
    return plt


def _saver(plt, folder: Path, written: dict[str, str]):
    """``save(fig, name)``: write ``folder/name.png``, close it, note its path relative to the report."""

    def save(fig, name: str) -> None:
        image = io.BytesIO()
        fig.savefig(image, format="png", dpi=90, bbox_inches="tight")
        plt.close(fig)
        bprog.atomic_write(folder / f"{name}.png", image.getvalue())
        written[name] = f"figures/{name}.png"

    return save


def draw_figures(folder: Path, maps: dict[str, bprog.Program], results: ExperimentResults,
                 runs: dict[str, BehaviourRun], hierarchy_runs: HierarchyRuns | None,
                 config: ExperimentConfig, failure_runs: dict[str, BehaviourRun] | None = None) -> dict[str, str]:
    """Write every figure (the hierarchy's too, given its runs); returns {name: file relative to the report}.

    Empty without matplotlib.
    """
    plt = _pyplot()
    if plt is None:
        return {}
    written: dict[str, str] = {}
    save = _saver(plt, folder, written)

    save(_fig4(plt, maps["plain"], config), "fig4_prediction")
    save(_fig5(plt, maps["plain"], config), "fig5_behaviour")
    save(_fig7(plt, results.fig7), "fig7_unchanged")
    save(_turn(plt, {"Dir as in the paper": results.turn_to_goal, "Dir circular": results.turn_to_goal_circular}),
         "turn_to_goal")
    save(_confusion(plt, results.localisation), "localisation_confusion")
    for name, run in runs.items():
        save(_trajectory(plt, name, run), f"trajectory_{name}")
    for figure, run in (failure_runs or {}).items():
        kind, name = figure.removeprefix("failure_").split("_", 1)
        kinds = ", ".join(f.kind for f in results.failures if f.figure == figure)
        save(_trajectory(plt, name, run, f"{name.replace('_', ' ')}, Dir {kind}: {kinds}"), figure)
    if hierarchy_runs is not None and results.hierarchy is not None:
        from koala.experiment.hierarchy.figures import draw

        draw(plt, results.hierarchy, hierarchy_runs, save)
    return written


def _fig4(plt, program: bprog.Program, config: ExperimentConfig):
    fig, axes = plt.subplots(1, 3, figsize=(11, 3.2), sharey=True)
    for ax, rot in zip(axes, (-1, 0, 1)):
        grid = prediction_grid(program, 0, 1, rot)  # (12 Dir_next, 3 Prox_next)
        ax.imshow(grid.T, origin="lower", aspect="auto", cmap="viridis",
                  extent=(DIR_VALUES[0] - 0.5, DIR_VALUES[-1] + 0.5, -0.5, 2.5))
        ax.set_title(f"P(Dir' Prox' | Dir=0 Prox=1 Rot={rot:+d})", fontsize=9)
        ax.set_xlabel("Dir'")
        for goal in (-5, 0, 2):
            ax.axvline(goal, color="white", lw=0.6, ls=":")
    axes[0].set_ylabel("Prox'")
    fig.suptitle(f"Learned prediction term, dt = {config.main_dt_ms} ms (paper Fig. 4); dotted: the Fig. 5 goals",
                 fontsize=10)
    return fig


def _fig5(plt, program: bprog.Program, config: ExperimentConfig):
    fig, axes = plt.subplots(1, 3, figsize=(9, 2.8), sharey=True)
    for ax, goal in zip(axes, (-5, 0, 2)):
        probs = behaviour_answer(program, 0, 1, goal, 1)
        ax.bar(["-1", "0", "+1"], probs, color="tab:blue")
        ax.set_title(f"P(Rot | Dir=0 Prox=1 Dir'={goal} Prox'=1)", fontsize=9)
        ax.set_ylim(0, 1)
        ax.set_xlabel("Rot")
    fig.suptitle("Behaviour answers (paper Fig. 5)", fontsize=10)
    return fig


def _fig7(plt, fig7: Mapping[str, float]):
    dts = sorted(int(k) for k in fig7)
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot([d / 100 for d in dts], [fig7[str(d)] for d in dts], "o-", label="this simulation")
    ax.plot([1], [0.70], "s", color="tab:red", label="paper: about 70% at 100 ms")
    ax.set_xlabel("dt (x 100 ms)")
    ax.set_ylabel("fraction with Dir'=Dir, Prox'=Prox")
    ax.set_ylim(0, 1)
    ax.legend(fontsize=8)
    ax.set_title("Paper Fig. 7", fontsize=10)
    return fig


def _turn(plt, curves: Mapping[str, Mapping[str, GoalSummary]]):
    """One curve of success against dt per label."""
    fig, ax = plt.subplots(figsize=(5.5, 3.4))
    for label, by_dt in curves.items():
        dts = sorted(int(k) for k in by_dt)
        rates = np.array([by_dt[str(d)].success for d in dts])
        ci = np.array([by_dt[str(d)].ci95 for d in dts])
        ax.errorbar(dts, rates, yerr=[rates - ci[:, 0], ci[:, 1] - rates], fmt="o-", capsize=3, label=label)
    ax.plot([900], [0.90], "s", color="tab:red", label="paper: about 90% at 900 ms")
    ax.set_xlabel("dt of the learned prediction term (ms)")
    ax.set_ylabel("goals reached and held")
    ax.set_ylim(0, 1.02)
    ax.legend(fontsize=8)
    ax.set_title("Turn to a goal (95% intervals)", fontsize=10)
    return fig


def _confusion(plt, confusion: Localisation):
    matrix = np.array(confusion.dir_matrix, dtype=float)
    matrix /= np.maximum(matrix.sum(axis=1, keepdims=True), 1)
    fig, ax = plt.subplots(figsize=(4.2, 3.6))
    ax.imshow(matrix, cmap="Blues", vmin=0, vmax=1)
    ax.set_xticks(range(12), DIR_VALUES, fontsize=7)
    ax.set_yticks(range(12), DIR_VALUES, fontsize=7)
    ax.set_xlabel("localised Dir")
    ax.set_ylabel("true Dir")
    ax.set_title(f"Localisation during exploration (accuracy {confusion.accuracy:.0%})", fontsize=9)
    return fig


def _trajectory(plt, name: str, run: BehaviourRun, title: str | None = None):
    behaviour_arena = arena_named("ball_room" if name.startswith("ball") else "box_room")
    fig, ax = plt.subplots(figsize=(5, 3.6))
    segments = behaviour_arena.segments
    for start, end in zip(segments.start, segments.end):
        ax.plot([start[0], end[0]], [start[1], end[1]], color="black", lw=2)
    path = run.trajectory
    ax.scatter(path[:, 0], path[:, 1], c=np.arange(len(path)), cmap="plasma", s=2)
    ax.plot(path[0, 0], path[0, 1], "go", label="start")
    if run.ball_start is not None:
        ax.add_patch(plt.Circle(run.ball_start, 0.1, fill=False, ls="--", color="gray"))
        ax.add_patch(plt.Circle(run.ball_end, 0.1, color="tab:orange", alpha=0.7))
    ax.set_aspect("equal")
    ax.set_title(f"{title or name.replace('_', ' ')}: {run.minutes:.1f} min, {run.collisions} collisions", fontsize=9)
    ax.legend(fontsize=7, loc="upper left")
    return fig
