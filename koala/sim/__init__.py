"""The Koala simulator: arena, robot model, sensors and ground truth (numpy, seeded)."""

from koala.sim.arena import Arena, Ball, Box, Light, Wall
from koala.sim.clock import SimulatedClock
from koala.sim.location import (
    DIR_VALUES,
    PROX_VALUES,
    Location,
    LocationBins,
    bearing_of_dir,
    dir_of_bearing,
    pose_facing_wall,
)
from koala.sim.params import AmbientParams, IRParams, KoalaParams, SensorMount
from koala.sim.simulator import Pose, Simulator, ground_truth_columns

__all__ = [
    "DIR_VALUES",
    "PROX_VALUES",
    "AmbientParams",
    "Arena",
    "Ball",
    "Box",
    "IRParams",
    "KoalaParams",
    "Light",
    "Location",
    "LocationBins",
    "Pose",
    "SensorMount",
    "SimulatedClock",
    "Simulator",
    "Wall",
    "bearing_of_dir",
    "dir_of_bearing",
    "ground_truth_columns",
    "pose_facing_wall",
]
