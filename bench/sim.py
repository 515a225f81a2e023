"""Simulator speed: control steps per second, simulator alone and through the whole stack.

    .venv/bin/python bench/sim.py [--steps 3000]

"direct": Simulator.step + read_proximity + ground_truth, rotating at 24 cm
from a wall (the paper's Prox = 2 phase). "stack": the 5-minute random
exploration phase as `koala sim` runs it: simulated firmware, protocol
encode/decode, control loop and CSV recording. "room": driving at
Trans = 20 in a box room, where collisions are checked near the walls.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from koala.motion import wheel_speeds
from koala.random_behaviour import explore
from koala.recording import CsvRecorder
from koala.sim import Arena, Simulator


def bench_direct(steps: int) -> float:
    sim = Simulator(Arena.single_wall(), rng=0)
    sim.place_at_location(0, 2)
    left, right = wheel_speeds(1)
    started = time.perf_counter()
    for _ in range(steps):
        sim.step(left, right)
        sim.read_proximity()
        sim.ground_truth()
    return steps / (time.perf_counter() - started)


def bench_stack(steps: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        with CsvRecorder(Path(tmp) / "log.csv") as recorder:
            explore(steps, rng=0, prox_values=(2,), recorder=recorder)
        return steps / (time.perf_counter() - started)


def bench_room(steps: int) -> tuple[float, int]:
    sim = Simulator(Arena.box_room(), rng=0)
    sim.place(1.0, 1.0, 0.3)
    started = time.perf_counter()
    for k in range(steps):
        sim.step(*wheel_speeds((k // 10) % 3 - 1, 20))
        sim.read_proximity()
        sim.ground_truth()
    return steps / (time.perf_counter() - started), sim.collisions


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    steps = parser.parse_args().steps
    direct = bench_direct(steps)
    stack = bench_stack(steps)
    room, collisions = bench_room(steps)
    print(f"direct: {direct:8.0f} steps/s  ({steps / direct:.2f} s for {steps} steps = {steps / 600:.0f} min simulated)")
    print(f"stack:  {stack:8.0f} steps/s  ({steps / stack:.2f} s; firmware + protocol + loop + CSV)")
    print(f"room:   {room:8.0f} steps/s  ({steps / room:.2f} s; Trans 20 in a box room, {collisions} collisions)")
    print(f"real-time factor (stack): {stack * 0.1:.0f}x")


if __name__ == "__main__":
    main()
