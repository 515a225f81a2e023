"""A replay page of a recorded run: one self-contained HTML file (``koala view``, and ``koala reproduce``).

The page shows the arena, the trajectory, the robot at the selected step with its 16 sensor rays (brighter
for a higher reading), the readings, the log's other columns and, when the run recorded them, the belief
over the location as a heat map and P(action) as bars. A slider, play/pause and the URL's ``#step=N`` select
the step (``#step=N&play`` plays from step N, ten steps a second). For tests and scripts: the element showing the selected step has ``data-step="N"``; sensor i's
reading is the text of the element with ``data-sensor="i"``; a belief cell ``data-cell="Dir=d,Prox=p"`` and
an action bar ``data-action="v"`` carry their probability as ``data-p``.
"""

from __future__ import annotations

import html
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from koala import foxglove as fx
from koala.errors import LogError
from koala.mcap_log import LIGHT_COLUMNS, MOTOR_COLUMNS, POSE_COLUMNS, PROXIMITY_COLUMNS, plain
from koala.recording import Run
from koala.sim.arena import Arena
from koala.sim.params import KoalaParams
from koala.view_assets import SCRIPT, STYLE, TEMPLATE

MAX_STEPS = 100_000  # a page holds every step's data: about 3 hours at 10 Hz
MARGIN = 0.3  # metres of floor shown around the arena and the trajectory
WIDE = 4.5  # metres: a wider view is cut to 1 m either side of the trajectory


def page(run: Run, arena: Arena | None = None, params: KoalaParams | None = None, title: str | None = None) -> str:
    """The replay page of ``run``; ``arena``: drawn when the run does not hold its own (a CSV log)."""
    if not len(run):
        raise LogError(f"{run.source}: the recording has no complete step")
    if len(run) > MAX_STEPS:
        raise LogError(f"{run.source}: {len(run)} steps; a page shows at most {MAX_STEPS}")
    data = page_data(run, arena, params or KoalaParams())
    light = data["amb"] is not None
    return TEMPLATE.format(
        title=html.escape(title or f"koala run: {run.source}"), style=STYLE, script=SCRIPT, last=len(run) - 1,
        note=html.escape(_note(run, data)), light_head="<th>light</th>" if light else "",
        sensor_rows="\n".join(_sensor_row(i, params or KoalaParams(), light) for i in range(16)),
        column_rows="\n".join(f'<tr><th>{html.escape(c)}</th><td data-column="{html.escape(c)}"></td></tr>'
                              for c in data["columns"]),
        belief='<h2>belief</h2>\n<svg id="belief" role="img" aria-label="belief"></svg>' if data["belief"] else "",
        decision='<h2>decision</h2>\n<svg id="decision" role="img" aria-label="decision"></svg>'
        if data["decision"] else "",
        data=_json_for_script(data))


def page_data(run: Run, arena: Arena | None, params: KoalaParams) -> dict[str, Any]:
    """What the page's script reads: the steps' readings, poses, columns, belief and decision, the arena."""
    records: Sequence[Mapping[str, Any]] = run.records
    columns = run.columns
    has = lambda names: all(c in columns for c in names)  # noqa: E731
    pose = [[float(r[c]) for c in POSE_COLUMNS] for r in records] if has(POSE_COLUMNS) else None
    shown = [c for c in columns if c not in set(PROXIMITY_COLUMNS) | set(LIGHT_COLUMNS)]
    shapes = fx.arena_shapes(run.arena) if run.arena is not None else \
        fx.arena_shapes(fx.scene_update(arena, 0)) if arena is not None else None
    return {
        "steps": len(run), "t": [plain(r["t"]) for r in records],
        "px": [[int(r[c]) for c in PROXIMITY_COLUMNS] for r in records],
        "amb": [[int(r[c]) for c in LIGHT_COLUMNS] for r in records] if has(LIGHT_COLUMNS) else None,
        "motors": [[plain(r[c]) for c in MOTOR_COLUMNS] for r in records] if has(MOTOR_COLUMNS) else None,
        "columns": shown, "table": {c: [plain(r[c]) for r in records] for c in shown},
        "pose": pose, "pieces": _pieces([r["t"] for r in records]), "arena": shapes,
        "bounds": _bounds(shapes, pose),
        "robot": {"body": params.body_polygon().tolist(), "sensors": [[m.x, m.y, m.angle] for m in params.sensors]},
        "belief": _beliefs(run.beliefs), "decision": _decisions(run.decisions),
    }


def _note(run: Run, data: Mapping[str, Any]) -> str:
    parts = [f"{len(run)} steps"]
    if data["pose"] is None:
        parts.append("no pose recorded (a real robot): the robot is drawn still, at the centre")
    if data["arena"] is None:
        parts.append("no arena recorded")
    elif data["arena"]["ball"]:
        parts.append("the ball is drawn where it started (the log does not follow it)")
    if not run.closed:
        parts.append("the recording was not closed (the run was stopped): its complete steps")
    return "; ".join(parts) + "."


def _sensor_row(i: int, params: KoalaParams, light: bool) -> str:
    facing = round(math.degrees(params.sensors[i].angle))
    light_cell = f'<td data-light="{i}"></td>' if light else ""
    return (f'<tr><th>{i}</th><td>{facing}°</td><td data-sensor="{i}"></td>'
            f'<td><span class="bar" data-sensor-bar="{i}"></span></td>{light_cell}</tr>')


def _pieces(times: Sequence[object]) -> list[list[int]]:
    """[start, end) of each phase: a new one where t does not increase (each phase of koala sim restarts t)."""
    starts = [0] + [k for k in range(1, len(times)) if not times[k] > times[k - 1]]  # type: ignore[operator]
    return [[a, b] for a, b in zip(starts, starts[1:] + [len(times)])]


def _bounds(shapes: Mapping[str, list] | None, pose: list[list[float]] | None) -> list[float]:
    xs: list[float] = []
    ys: list[float] = []
    for wall in (shapes or {}).get("walls", []):
        xs += [wall[0], wall[2]]
        ys += [wall[1], wall[3]]
    for kind in ("ball", "lamps"):
        for x, y, size in (shapes or {}).get(kind, []):
            xs += [x - size / 2, x + size / 2]
            ys += [y - size / 2, y + size / 2]
    if pose:
        xs += [p[0] for p in pose]
        ys += [p[1] for p in pose]
    if not xs:
        xs, ys = [0.0], [0.0]
    low_x, high_x, low_y, high_y = min(xs) - MARGIN, max(xs) + MARGIN, min(ys) - MARGIN, max(ys) + MARGIN
    if pose and high_x - low_x > WIDE:  # a long wall (single_wall is 6 m) is cut to the trajectory's reach
        near_x = (min(p[0] for p in pose) - 1.0, max(p[0] for p in pose) + 1.0)
        low_x, high_x = max(low_x, near_x[0]), min(high_x, near_x[1])
    return [round(v, 4) for v in (low_x, low_y, high_x, high_y)]


def _beliefs(beliefs: Sequence[Mapping[str, Any] | None] | None) -> dict[str, Any] | None:
    """The belief over the first two location variables (summed over any other), per step (None: not recorded)."""
    first = next((b for b in beliefs or () if b is not None), None)
    if first is None:
        return None
    names, values = list(first["variables"][:2]), [list(v) for v in first["values"]]

    def shown(belief: Mapping[str, Any] | None) -> list[float] | None:
        if belief is None:
            return None
        table = np.asarray(belief["probabilities"], dtype=float).reshape([len(v) for v in belief["values"]])
        return table.sum(axis=tuple(range(2, table.ndim))).ravel().tolist() if table.ndim > 2 else table.ravel().tolist()

    return {"variables": names, "values": values[:2], "p": [shown(b) for b in beliefs or ()]}


def _decisions(decisions: Sequence[Mapping[str, Any] | None] | None) -> dict[str, Any] | None:
    first = next((d for d in decisions or () if d is not None), None)
    if first is None or decisions is None:
        return None
    return {"variable": first["variables"][0], "values": first["values"][0],
            "p": [None if d is None else list(d["probabilities"]) for d in decisions],
            "chosen": [None if d is None else d["chosen"] for d in decisions]}


def _json_for_script(data: Mapping[str, Any]) -> str:
    """JSON that cannot end its ``<script>`` element early (no ``<``, ``>`` or ``&`` as themselves)."""
    text = json.dumps(data, separators=(",", ":"), allow_nan=False)
    return text.replace("<", "\\u003c").replace(">", "\\u003e").replace("&", "\\u0026")
