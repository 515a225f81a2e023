"""Sensor geometry of the simulator, worked by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from koala.sim import Arena, Ball, DIR_VALUES, KoalaParams, Light, Simulator, Wall, pose_facing_wall
from koala.sim.sensors import ir_response

QUIET = KoalaParams().noiseless()


def face_wall_with_sensor(sim: Simulator, index: int, distance: float) -> None:
    """Turn the robot so that sensor ``index`` looks straight at the wall y = 0 from ``distance``."""
    mount = sim.params.sensors[index]
    heading = -math.pi / 2 - mount.angle  # sensor facing = heading + mount angle = straight down
    c, s = math.cos(heading), math.sin(heading)
    sensor_y_offset = s * mount.x + c * mount.y
    sim.place(0.0, distance - sensor_y_offset, heading)


def echo_by_hand(distance: float, ir) -> float:
    """A wall perpendicular to the sensor: ray k at offset a_k meets it at d / cos(a_k), incidence a_k."""
    offsets = np.linspace(-ir.half_aperture, ir.half_aperture, ir.n_rays)
    weights = np.exp(-0.5 * (offsets / ir.ray_sigma) ** 2)
    weights /= weights.sum()
    total = 0.0
    for a, w in zip(offsets, weights):
        r = distance / math.cos(a)
        total += w * math.cos(a) / (1.0 + (r / ir.half_distance) ** ir.exponent)
    return total


@pytest.mark.parametrize("index", [0, 3, 4, 7, 10, 15])
@pytest.mark.parametrize("distance", [0.05, 0.12, 0.25])
def test_sensor_facing_a_wall_reads_the_model_formula(index, distance):
    sim = Simulator(Arena.single_wall(), rng=0, params=QUIET)
    face_wall_with_sensor(sim, index, distance)
    ir = sim.params.ir
    expected_echo = echo_by_hand(distance, ir)
    assert sim.proximity_echo()[index] == pytest.approx(expected_echo, rel=1e-9)
    expected = round(ir.offset + 1023 * ir.gains[index] * expected_echo)
    assert sim.read_proximity()[index] == expected


def test_a_numbered_example_of_the_formula():
    # Centre ray only, perpendicular wall at h = 12 cm: echo 1 / (1 + 1) = 0.5.
    ir = KoalaParams().ir
    assert ir_response(0.12, 1.0, ir) == pytest.approx(0.5)
    assert ir_response(0.24, 1.0, ir) == pytest.approx(1 / (1 + 8))
    assert ir_response(0.24, 0.5, ir) == pytest.approx(0.5 / 9)
    assert ir_response(ir.max_range + 0.01, 1.0, ir) == 0.0


def test_readings_rise_monotonically_as_the_robot_approaches():
    sim = Simulator(Arena.single_wall(), rng=0, params=QUIET)
    front = [0, 1, 2, 8, 9, 10]
    previous = None
    for distance in np.arange(0.60, 0.17, -0.01):
        sim.place(0.0, float(distance), -math.pi / 2)
        readings = sim.read_proximity()[front]
        if previous is not None:
            assert np.all(readings >= previous)
        previous = readings
    assert previous.min() > 700  # 3 cm from the nose: nearly saturated


def test_readings_rise_when_driving_at_the_wall_with_noise():
    sim = Simulator(Arena.single_wall(), rng=4)
    sim.place_at_location(0, 0)
    front_means = []
    for _ in range(6):
        front_means.append(np.mean([sim.read_proximity()[[0, 1, 2, 8, 9, 10]].mean() for _ in range(10)]))
        for _ in range(10):
            sim.step(20, 20)  # 6 cm/s for 1 s
    assert all(b > a for a, b in zip(front_means, front_means[1:]))


def test_prox_distances_give_clearly_different_front_readings():
    sim = Simulator(Arena.single_wall(), rng=1)
    means = []
    for prox in (0, 1, 2):
        sim.place_at_location(0, prox)
        means.append(np.mean([sim.read_proximity()[:3] for _ in range(50)]))
    assert means[0] + 60 < means[1] and means[1] + 300 < means[2]


@pytest.mark.parametrize("direction", DIR_VALUES)
def test_the_sensors_on_the_obstacle_side_read_highest(direction):
    sim = Simulator(Arena.single_wall(), rng=0, params=QUIET)
    sim.place_at_location(direction, 2)
    readings = sim.read_proximity()
    best = int(np.argmax(readings))
    facing = math.degrees(-sim.params.sensors[best].angle)  # clockwise, like Dir
    gap = (facing - 30 * direction + 180) % 360 - 180
    assert abs(gap) <= 45


def test_wall_reflectivity_scales_the_echo():
    def echo(refl: float) -> float:
        sim = Simulator(Arena(walls=(Wall((-3, 0), (3, 0), refl),)), rng=0, params=QUIET)
        face_wall_with_sensor(sim, 0, 0.1)
        return float(sim.proximity_echo()[0])

    assert echo(0.5) == pytest.approx(0.5 * echo(1.0))


def test_the_ball_reflects_ir():
    arena = Arena(ball=Ball((0.0, 0.0), radius=0.1))
    sim = Simulator(arena, rng=0, params=QUIET)
    sim.place(0.35, 0.0, math.pi)  # facing the ball, nose 10 cm from its surface
    readings = sim.read_proximity()
    assert readings[0] > 200 and readings[8] > 200
    assert readings[7] == round(sim.params.ir.offset)  # the rear sees nothing


def test_noise_is_seeded_and_moderate():
    def run(seed: int) -> np.ndarray:
        sim = Simulator(Arena.single_wall(), rng=seed)
        sim.place_at_location(0, 1)
        return np.array([sim.read_proximity() for _ in range(50)])

    a, b, c = run(7), run(7), run(8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    spread = a[:, 0].std()
    assert 3 < spread < 20  # a few % of ~170 plus ~5 units


def test_ambient_falls_towards_a_lamp_and_walls_hide_it():
    lamp = Light((1.0, 0.0), intensity=1.0)
    sim = Simulator(Arena(lights=(lamp,)), rng=0, params=QUIET)
    sim.place(0.0, 0.0, 0.0)  # facing the lamp
    facing = sim.read_ambient()
    assert facing[0] < facing[7] == 500  # rear sensor: lamp behind it, dark reading
    sim.place(0.5, 0.0, 0.0)
    assert sim.read_ambient()[0] < facing[0]
    screened = Simulator(Arena(walls=(Wall((0.75, -1), (0.75, 1)),), lights=(lamp,)), rng=0, params=QUIET)
    screened.place(0.4, 0.0, 0.0)
    assert screened.read_ambient()[0] == 500


def test_ambient_reading_follows_inverse_square():
    lamp = Light((1.0, 0.0), intensity=1.0)
    sim = Simulator(Arena(lights=(lamp,)), rng=0, params=QUIET)
    amb = sim.params.ambient
    sim.place(0.0, 0.0, 0.0)
    sensor = sim.params.sensors[0]
    # sensor 0 sits at (0.15, 0.02) facing 6° left; the lamp is at (1, 0)
    vx, vy = 1.0 - sensor.x, -sensor.y
    d = math.hypot(vx, vy)
    cos_inc = (vx * math.cos(sensor.angle) + vy * math.sin(sensor.angle)) / d
    assert sim.read_ambient()[0] == round(amb.dark - amb.scale * cos_inc / d**2)


def test_pose_facing_wall_puts_the_wall_at_the_requested_bearing():
    wall = Wall((0.0, 0.0), (0.0, 2.0))  # a north-going wall; side +1 is its west
    x, y, heading = pose_facing_wall(wall, math.radians(90), 0.3, along=0.25)
    assert (x, y) == pytest.approx((-0.3, 0.5))
    assert heading == pytest.approx(math.pi / 2)  # facing north, the wall on the right


def test_the_front_readings_docs_koala_md_gives_are_what_the_simulator_reads():
    import re
    from pathlib import Path

    text = " ".join((Path(__file__).resolve().parents[2] / "docs" / "koala.md").read_text().split())
    shown = re.search(r"reads about (\d+) at Prox = 2 .*?, (\d+) at Prox = 1 .*? and (\d+) at Prox = 0", text)
    assert shown, "docs/koala.md no longer gives the front readings"
    for prox, figure in zip((2, 1, 0), map(int, shown.groups())):
        sim = Simulator(Arena.single_wall(), rng=0)
        sim.place_at_location(0, prox)
        front = np.mean([sim.read_proximity()[[0, 8]] for _ in range(200)])
        assert front == pytest.approx(figure, rel=0.10), prox
