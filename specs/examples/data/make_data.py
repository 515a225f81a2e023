"""Generate the small robot data sets next to this script (seeded: the same files every run).

    python specs/examples/data/make_data.py

A Koala-like robot sees one wall at a time, as in the seed paper (Section III):
``Dir`` is the direction of the wall in twelve 30-degree sectors (-5..6,
circular), ``Prox`` its distance class (0 far, 1 medium, 2 near), ``Rot`` the
rotation command (-1 left, 0 none, +1 right), ``Px0..Px3`` four proximity
sensors (0..1023) facing front, left, back and right.

- ``sensor.csv``: supervised readings, 50 per placement (Dir, Prox), as the
  paper's sensor-model learning.
- ``exploration.csv`` and ``exploration_test.csv``: the "random" initial
  behaviour with zero translation speed: a rotation drawn uniformly and held
  for 1 s, samples every 100 ms, one run (``run`` column) per Prox value,
  5 minutes per run (1 minute in the test file). The wall's direction drifts by about 1.3 sectors per second of rotation (turning
  left, Rot = -1, moves the wall to the right, Dir increasing), and the
  distance class is misread 5% of the time.
- ``survey.csv`` (for ``specs/examples/survey.yaml``, learned by EM): four yes/no
  answers Q1..Q4 of 600 people from two groups nobody recorded (35% and 65%),
  each answer left blank with probability 0.1.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
SENSOR_ANGLES = np.array([0.0, 90.0, 180.0, 270.0])  # degrees, counter-clockwise from the front
SECTOR = 30.0
SAMPLES_PER_PLACEMENT = 50
STEP_S = 0.1
HOLD_STEPS = 10
SECTORS_PER_S = 1.3


def sensor_readings(rng: np.random.Generator) -> np.ndarray:
    rows = []
    for prox in range(3):
        for direction in range(-5, 7):
            for _ in range(SAMPLES_PER_PLACEMENT):
                rows.append([direction, prox, *read_sensors(rng, direction * SECTOR, prox)])
    return np.array(rows, dtype=int)


def read_sensors(rng: np.random.Generator, wall_deg: float, prox: int) -> np.ndarray:
    strength = (250.0, 500.0, 900.0)[prox]
    facing = np.cos(np.radians(wall_deg - SENSOR_ANGLES)).clip(0, None) ** 2
    value = 20 + strength * facing + rng.normal(0, 15 + 30 * facing)
    return np.clip(np.rint(value), 0, 1023).astype(int)


def exploration(rng: np.random.Generator, seconds: int) -> np.ndarray:
    rows = []
    steps = int(seconds / STEP_S)
    for run, prox in enumerate(range(3)):
        angle = rng.uniform(-180, 180)
        for t in range(steps):
            if t % HOLD_STEPS == 0:
                rot = int(rng.integers(-1, 2))
            seen_prox = prox if rng.random() > 0.05 else int(np.clip(prox + rng.choice([-1, 1]), 0, 2))
            rows.append([t, run, sector(angle), seen_prox, rot])
            angle += -rot * SECTORS_PER_S * SECTOR * STEP_S + rng.normal(0, 1.5)
    return np.array(rows, dtype=int)


def sector(angle_deg: float) -> int:
    """The sector -5..6 holding an angle (sector d covers (d - 0.5) * 30 .. (d + 0.5) * 30 degrees)."""
    index = int(np.floor(angle_deg / SECTOR + 0.5))
    return (index + 5) % 12 - 5


SURVEY_YES = np.array([[0.9, 0.8, 0.2, 0.7], [0.2, 0.3, 0.8, 0.1]])  # P(Qi = yes | group)


def survey(rng: np.random.Generator, people: int = 600, blank: float = 0.1) -> str:
    group = (rng.random(people) >= 0.35).astype(int)
    answers = np.where(rng.random((people, 4)) < SURVEY_YES[group], "yes", "no")
    answers[rng.random((people, 4)) < blank] = ""
    return "Q1,Q2,Q3,Q4\n" + "".join(",".join(row) + "\n" for row in answers)


def write(path: Path, header: str, rows: np.ndarray) -> None:
    np.savetxt(path, rows, fmt="%d", delimiter=",", header=header, comments="")


def main(folder: Path = HERE) -> None:
    rng = np.random.default_rng(2005)
    write(folder / "sensor.csv", "Dir,Prox,Px0,Px1,Px2,Px3", sensor_readings(rng))
    write(folder / "exploration.csv", "t,run,Dir,Prox,Rot", exploration(rng, seconds=300))
    write(folder / "exploration_test.csv", "t,run,Dir,Prox,Rot", exploration(rng, seconds=60))
    (folder / "survey.csv").write_text(survey(np.random.default_rng(27)))


if __name__ == "__main__":
    main()
