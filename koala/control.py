"""The control loop shared by the simulator and the real robot.

Every control period (100 ms) the loop reads the proximity sensors (``N``,
and ``O`` when asked), hands the readings to a caller-supplied policy, sends
the wheel speeds it returns (``D,l,r``) and records the step. The clock is
real time on hardware (:class:`RealClock`) and simulated time in the simulator
(:class:`koala.sim.SimulatedClock`).

On any fault (a protocol error, a dead link, an exception in the policy, an
interrupt) the loop sends ``D,0,0`` before raising, so the robot never keeps
driving on its last command.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from koala.errors import KoalaError
from koala.recording import Recorder
from koala.robot import Robot

CONTROL_PERIOD = 0.1


class Clock(Protocol):
    """Where the loop's time comes from."""

    def now(self) -> float:
        """Seconds since the clock started.

        :returns: the time, in seconds.
        """

    def wait_until(self, t: float) -> None:
        """Return once ``now() >= t`` (at once if already past).

        :param t: the time to wait for, in seconds since the clock started.
        """


class RealClock:
    """Wall-clock time (monotonic), for a real robot."""

    def __init__(self) -> None:
        self._start = time.monotonic()

    def now(self) -> float:
        """Seconds since this clock was made (monotonic).

        :returns: the time, in seconds.
        """
        return time.monotonic() - self._start

    def wait_until(self, t: float) -> None:
        """Sleep until ``now() >= t``.

        :param t: the time to wait for, in seconds since the clock was made.
        """
        delay = t - self.now()
        if delay > 0:
            time.sleep(delay)


@dataclass(frozen=True)
class Readings:
    """What the policy sees at one step: time (s), 16 proximity readings, ambient if asked.

    :param t: seconds since the run started.
    :param proximity: the 16 infrared proximity readings.
    :param ambient: the 16 ambient-light readings, if the loop reads them.
    """

    t: float
    proximity: np.ndarray
    ambient: np.ndarray | None = None


@dataclass(frozen=True)
class Action:
    """A policy's decision: wheel speeds, plus anything worth logging (e.g. ``{"rot": -1}``).

    :param left: the left wheel's speed, in speed units (:data:`SPEED_UNIT_MPS`).
    :param right: the right wheel's speed.
    :param info: columns added to the step's record.
    """

    left: int
    right: int
    info: Mapping[str, object] = field(default_factory=dict)


Policy = Callable[[Readings, float], "Action | tuple[int, int]"]
Observer = Callable[[], Mapping[str, object]]


@dataclass(frozen=True)
class LoopResult:
    """Summary of a finished run.

    :param steps: the control periods run.
    :param overruns: the steps that started late (real time only).
    :param last_action: the last action sent, if any.
    """

    steps: int
    overruns: int
    last_action: Action | None


def run_loop(
    robot: Robot,
    policy: Policy,
    clock: Clock,
    *,
    steps: int,
    period: float = CONTROL_PERIOD,
    ambient: bool | None = None,
    recorder: Recorder | None = None,
    observe: Observer | None = None,
    stop_at_end: bool = True,
) -> LoopResult:
    """Run ``steps`` control periods; see the module docstring.

    ``ambient`` says whether to read the 16 ambient-light sensors each step (None: when the policy
    perceives light, :func:`koala.control.needs_ambient`).

    ``observe`` adds columns to each record (in simulation: the ground truth),
    taken at the time of the readings. A step that starts late (real time
    only) counts as an overrun; the schedule does not drift.

    :param robot: what the loop reads and drives (a :class:`Robot`).
    :param policy: ``policy(readings, t)`` gives an :class:`Action` or ``(left, right)`` speeds.
    :param clock: where the loop's time comes from (:class:`RealClock` or :class:`SimulatedClock`).
    :param steps: the control periods to run.
    :param period: the control period, in seconds.
    :param ambient: whether to read the 16 ambient-light sensors each step (None: when the policy perceives
        light).
    :param recorder: where each step's record goes (readings, action, observed columns), if anywhere.
    :param observe: a function giving columns to add to each record.
    :param stop_at_end: whether to wait out the last period and stop the motors.
    :returns: the run's summary.
    :raises ValueError: if ``steps`` is negative or ``period`` is not positive.
    :raises KoalaError: from the robot (a protocol or transport fault); the motors are stopped first, and a
        failure to stop them is noted on the error.
    """
    if steps < 0:
        raise ValueError(f"steps must be non-negative, got {steps}")
    if ambient is None:
        ambient = needs_ambient(policy)
    if period <= 0:
        raise ValueError(f"period must be positive, got {period}")
    start = clock.now()
    overruns = 0
    action: Action | None = None
    try:
        for k in range(steps):
            due = start + k * period
            clock.wait_until(due)
            t = clock.now()
            if t > due + 0.5 * period:
                overruns += 1
            readings = Readings(
                t=round(t - start, 9),
                proximity=robot.read_proximity(),
                ambient=robot.read_ambient() if ambient else None,
            )
            extra = dict(observe()) if observe is not None else {}
            action = _as_action(policy(readings, readings.t))
            robot.set_speeds(action.left, action.right)
            if recorder is not None:
                recorder.write(_record(readings, action, extra))
        if stop_at_end:
            clock.wait_until(start + steps * period)
            robot.set_speeds(0, 0)
    except BaseException as exc:
        stop_motors(robot, exc)
        raise
    return LoopResult(steps, overruns, action)


def needs_ambient(policy: object) -> bool:
    """Whether ``policy`` perceives ambient light, so that the loop must read ``O`` every step; a wrapper (a
    goal schedule, as ``.policy``) answers for what it wraps."""
    inner = getattr(policy, "policy", policy)
    return bool(getattr(inner, "needs_ambient", False))


def stop_motors(robot: Robot, cause: BaseException | None = None, attempts: int = 3) -> bool:
    """Send ``D,0,0``, retrying; report success. A failure is noted on ``cause``.

    :param robot: the robot to stop.
    :param cause: the exception that ended the run, if any: a failure to stop is noted on it.
    :param attempts: how many times to try.
    :returns: whether the motors were stopped.
    :raises: nothing: a robot's :class:`KoalaError` is caught (any other error goes through).
    """
    last: Exception | None = None
    for _ in range(attempts):
        try:
            robot.set_speeds(0, 0)
            return True
        except KoalaError as exc:
            last = exc
    if cause is not None:
        cause.add_note(f"motors may still be running: stop command failed: {last}")
    return False


def _as_action(decision: Action | tuple[int, int]) -> Action:
    if isinstance(decision, Action):
        return decision
    try:
        left, right = decision
    except (TypeError, ValueError):
        raise TypeError(f"policy must return an Action or (left, right), got {decision!r}") from None
    return Action(int(left), int(right))


def _record(readings: Readings, action: Action, extra: Mapping[str, object]) -> dict[str, object]:
    record: dict[str, object] = {"t": readings.t, **action.info, "left": action.left, "right": action.right}
    record.update({f"px{i}": int(v) for i, v in enumerate(readings.proximity)})
    if readings.ambient is not None:
        record.update({f"amb{i}": int(v) for i, v in enumerate(readings.ambient)})
    record.update(extra)
    return record
