"""The hierarchy's figures: trajectories of single-map vs superposed behaviours, and the abstract behaviour."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from koala.experiment.hierarchy.light import lamp_arena
from koala.experiment.hierarchy.run import HierarchyRuns
from koala.experiment.results import Hierarchy, Part


def draw(plt, results: Hierarchy, runs: HierarchyRuns, save) -> None:
    """Write the three figures through ``save(fig, name)``."""
    sup = results.superposition
    save(_paths(plt, runs.lamp_paths, sup.reach_lamp, sup.reach_m, 3,
                "reach the lamp: {name} ({success:.0%} of {trials})"), "hierarchy_reach_lamp")
    walls = {k: [v] for k, v in runs.wall_paths.items()}
    save(_paths(plt, walls, sup.wall_light_left, None, 1,
                "{name}: near a wall, light on the left {near_wall_light_left:.0%}"), "hierarchy_wall_light")
    abstract = {"abstract behaviour to the lamp": [t.path for t in runs.abstract_trials["best"][:4]]}
    summary = results.abstraction.reach_lamp["best"]
    save(_paths(plt, abstract, {"abstract behaviour to the lamp": summary}, 0.5, 4,
                "{name}: {success:.0%} of {trials} (4 shown)"), "hierarchy_abstraction")


def _arena(ax, reach: float | None) -> None:
    arena = lamp_arena()
    for start, end in zip(arena.segments.start, arena.segments.end):
        ax.plot([start[0], end[0]], [start[1], end[1]], color="black", lw=2)
    lamp = arena.lights[0].position
    ax.plot(*lamp, marker="*", color="gold", markersize=14, markeredgecolor="black")
    if reach is not None:
        import matplotlib.patches as patches

        ax.add_patch(patches.Circle(lamp, reach, fill=False, ls="--", color="gray"))
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])


def _paths(plt, paths: dict[str, list[np.ndarray]], summary: Mapping[str, Part], reach: float | None, shown: int,
           title: str):
    names = list(paths)
    fig, axes = plt.subplots(1, len(names), figsize=(3.6 * len(names), 2.9), squeeze=False)
    for ax, name in zip(axes[0], names):
        _arena(ax, reach)
        for k, path in enumerate(paths[name][:shown]):
            ax.plot(path[:, 0], path[:, 1], lw=1, color=f"C{k}")
            ax.plot(path[0, 0], path[0, 1], "o", color=f"C{k}", markersize=4)
        fields = {k: v for k, v in summary[name].to_json().items() if isinstance(v, (int, float))}
        ax.set_title(title.format(name=name.replace("_", " "), **fields), fontsize=8)
    return fig
