"""How a realistic Koala's wheels follow a speed command: latency, an acceleration limit, skid-steer slip.

The ideal robot (:class:`~koala.sim.params.MotorParams` at its defaults) does not come here: its wheels take the
command at once and turn exactly (the simulator's own path, unchanged). For a realistic one, :func:`period_motion`
gives, for each substep of one control period, the forward speed and turn rate the body moves with, and the wheel
speeds at the period's end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from koala.sim.params import KoalaParams


@dataclass(frozen=True)
class PeriodMotion:
    """One control period's motion, substep by substep."""

    forward: np.ndarray  # (substeps,) m/s
    turn: np.ndarray  # (substeps,) rad/s, counter-clockwise
    wheels: np.ndarray  # (substeps, 2) the wheels' speeds (m/s), for the position counters


def period_motion(params: KoalaParams, wheels: np.ndarray, before: np.ndarray, command: np.ndarray,
                  noise: np.ndarray, slip_draw: float) -> PeriodMotion:
    """The motion over one period from wheel speeds ``wheels`` (m/s), the command in force ``before`` and the new
    ``command`` (both m/s, already scaled by this period's wheel ``noise``), and ``slip_draw`` (a standard normal).

    The new command takes effect ``latency`` into the period (rounded to substeps; the old one holds until then);
    each wheel's speed moves toward the command in force by at most ``acceleration * substep`` per substep; the
    turn rate of the wheels loses the slip share (``turn_slip + turn_slip_per_rad * |omega|``, plus
    ``turn_slip_noise * slip_draw``, kept in [0, 1]).
    """
    motor, n, dt = params.motor, params.substeps_per_period, params.substep
    delay = min(n, int(round(motor.latency / dt)))
    step = motor.acceleration * dt
    start = np.asarray(wheels, dtype=float)
    held = _ramp(start, before * noise, delay, step)
    speeds = np.concatenate([held, _ramp(held[-1] if delay else start, command * noise, n - delay, step)])
    forward = 0.5 * (speeds[:, 0] + speeds[:, 1])
    omega = (speeds[:, 1] - speeds[:, 0]) / params.wheel_base
    lost = motor.turn_slip + motor.turn_slip_per_rad * np.abs(omega) + motor.turn_slip_noise * slip_draw
    kept = 1.0 - np.minimum(np.maximum(lost, 0.0), 1.0)  # np.clip costs more on ten values
    return PeriodMotion(forward=forward, turn=omega * kept, wheels=speeds)


def _ramp(start: np.ndarray, target: np.ndarray, count: int, step: float) -> np.ndarray:
    """Wheel speeds over ``count`` substeps moving from ``start`` toward ``target`` by at most ``step`` each:
    after k substeps, ``start + clip(target - start, -k * step, k * step)``, (count, 2)."""
    reach = np.arange(1, count + 1)[:, None] * step
    return start + np.minimum(np.maximum(target - start, -reach), reach)
