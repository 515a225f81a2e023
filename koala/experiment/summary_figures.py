"""The sweep's figures: Fig. 7 and turn to goal against dt, the mean over seeds with its 95% interval as a band."""

from __future__ import annotations

import io
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from bprog.outputs import atomic_write


def draw_summary_figures(folder: Path, summary: Mapping[str, Any], main_dt: int) -> dict[str, str]:
    """Write the figures under ``folder``; name -> path relative to summary.md ({} without matplotlib)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return {}
    folder.mkdir(parents=True, exist_ok=True)
    m = summary["measurements"]
    written: dict[str, str] = {}
    curves = {"fig7_over_seeds": ({"Dir'=Dir and Prox'=Prox": "fig7.{dt}"}, "share of records unchanged",
                                  (100, 0.70, "paper: about 70% at 100 ms")),
              "turn_to_goal_over_seeds": ({"Dir as in the paper": "turn_to_goal.{dt}.success",
                                           "Dir circular": "turn_to_goal_circular.{dt}.success"},
                                          "goals reached and held", (main_dt, 0.90, f"paper: about 90% at {main_dt} ms"))}
    n = len(summary["seeds"])
    dts = sorted(int(key.split(".", 1)[1]) for key in m if key.startswith("fig7."))
    for name, (series, ylabel, paper) in curves.items():
        fig, ax = plt.subplots(figsize=(5.5, 3.4))
        for label, pattern in series.items():
            entries = [m[pattern.format(dt=dt)] for dt in dts]
            ax.plot(dts, [e["mean"] for e in entries], "o-", label=f"{label} (mean of {n} seeds)")
            if all(e["ci95"] is not None for e in entries):
                ax.fill_between(dts, [e["ci95"][0] for e in entries], [e["ci95"][1] for e in entries], alpha=0.25)
        ax.plot([paper[0]], [paper[1]], "s", color="tab:red", label=paper[2])
        ax.set_xlabel("dt (ms)")
        ax.set_ylabel(ylabel)
        ax.set_ylim(0, 1.02)
        ax.set_title(f"mean over {n} seeds; band: the 95% interval of the mean", fontsize=9)
        ax.legend(fontsize=8)
        image = io.BytesIO()
        fig.savefig(image, format="png", dpi=90, bbox_inches="tight")
        atomic_write(folder / f"{name}.png", image.getvalue())
        plt.close(fig)
        written[name] = f"figures/{name}.png"
    return written
