"""A short, fixed trace of the simulated Koala, for checking that the ideal profile is the world it replaced.

``trace(make)`` drives simulators built by ``make(arena, seed)`` through fixed commands in four arenas (turns,
translation into walls and a box, pushing the ball, the lamp's ambient readings) and the random exploration, and
returns every pose, reading and count. Run as a script against a checkout without simulation profiles, it writes
the reference: ``PYTHONPATH=CHECKOUT python tests/koala/ideal_trace.py OUT.json`` (tests/koala/data/
ideal_trace.json was written so from main at 419cbc4, before the profiles existed).
"""

from __future__ import annotations

import json
import sys
from typing import Any, Callable

from koala.random_behaviour import explore
from koala.recording import MemoryRecorder
from koala.sim import Arena, Light, Simulator

COMMANDS = ((-29, 29), (29, -29), (0, 0), (20, 20), (300, 300), (20, 49), (49, -9), (-20, -20))


def _drive(sim: Simulator, steps_each: int) -> list[list[Any]]:
    rows = []
    for left, right in COMMANDS:
        for _ in range(steps_each):
            sim.step(left, right)
            rows.append([*sim.pose, *map(int, sim.read_proximity()), *map(int, sim.read_ambient()), sim.collisions,
                         *sim.counters, *(sim.ball or ())])
    return rows


def trace(make: Callable[[Arena, int], Simulator], steps_each: int = 12) -> dict[str, Any]:
    arenas = {"single_wall": (Arena.single_wall(), (0.0, 0.3, 1.2)),
              "box_room": (Arena.box_room(), (1.0, 1.0, 0.3)),
              "ball_room": (Arena.ball_room(), (1.5, 1.0, 0.0)),
              "lamp_room": (Arena.lamp_room().with_light(Light((0.5, 1.5), 0.5)), (1.2, 0.8, 2.0))}
    out: dict[str, Any] = {}
    for seed, (name, (arena, pose)) in enumerate(arenas.items()):
        sim = make(arena, seed)
        sim.place(*pose)
        out[name] = _drive(sim, steps_each)
    memory = MemoryRecorder()
    explore(40, rng=7, recorder=memory)
    out["explore"] = {k: v.tolist() for k, v in memory.columns().items() if k != "t"}
    return out


if __name__ == "__main__":
    reference = trace(lambda arena, seed: Simulator(arena, rng=seed))
    with open(sys.argv[1], "w") as f:
        json.dump(reference, f)
