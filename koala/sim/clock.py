"""Simulated time for the control loop: a :class:`koala.control.Clock` whose waiting advances the simulator."""

from __future__ import annotations

from koala.sim.simulator import Simulator


class SimulatedClock:
    """Simulated time: waiting advances the simulator, in whole control periods.

    :param simulator: the simulator whose time this is (a :class:`~koala.sim.Simulator`).
    """

    def __init__(self, simulator: Simulator) -> None:
        self.simulator = simulator

    def now(self) -> float:
        """The simulator's time.

        :returns: the time, in seconds.
        """
        return self.simulator.time

    def wait_until(self, t: float) -> None:
        """Advance the simulator by the whole control periods that reach ``t`` (none if already past).

        :param t: the time to reach, in seconds.
        """
        period = self.simulator.params.control_period
        missing = round((t - self.simulator.time) / period)
        if missing > 0:
            self.simulator.advance(missing)
