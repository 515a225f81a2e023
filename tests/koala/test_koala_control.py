"""The control loop: timing, recording, and stopping the motors on faults."""

from __future__ import annotations

import io

import numpy as np
import pytest

from koala.control import Action, Readings, RealClock, run_loop, stop_motors
from koala.errors import PartialReply, ProtocolError, ReplyTimeout
from koala.firmware import SimulatedKoala
from koala.recording import CsvRecorder, read_log
from koala.robot import KoalaRobot
from koala.sim import Arena, SimulatedClock, Simulator


class FailingLink(SimulatedKoala):
    """The simulated firmware, but the link garbles the reply to the ``fail_at``-th N command."""

    def __init__(self, sim: Simulator, fail_at: int, garble: bytes = b"n,12,3") -> None:
        super().__init__(sim)
        self.fail_at = fail_at
        self.garble = garble
        self.n_commands = 0
        self.log: list[bytes] = []

    def write(self, data: bytes) -> None:
        self.log.append(data)
        super().write(data)

    def read_line(self, timeout: float) -> bytes:
        line = super().read_line(timeout)
        if line.startswith(b"n,"):
            self.n_commands += 1
            if self.n_commands == self.fail_at:
                return self.garble
        return line


def setup(fail_at: int = 0, garble: bytes = b"n,12,3"):
    sim = Simulator(Arena.single_wall(), rng=0)
    sim.place_at_location(0, 1)
    link = FailingLink(sim, fail_at, garble)
    return sim, link, KoalaRobot(link), SimulatedClock(sim)


def spin(readings: Readings, t: float) -> tuple[int, int]:
    return (-29, 29)


@pytest.mark.parametrize(("garble", "error"), [(b"n,12,3", PartialReply), (b"", ReplyTimeout)])
def test_a_fault_mid_run_stops_the_motors_before_raising(garble, error):
    sim, link, robot, clock = setup(fail_at=5, garble=garble)
    with pytest.raises(error):
        run_loop(robot, spin, clock, steps=20)
    assert link.log[-1] == b"D,0,0\r"
    assert sim.speeds == (0, 0)
    assert link.log.count(b"D,-29,29\r") == 4  # four good steps before the fault
    heading = sim.pose.heading
    sim.advance(10)
    assert sim.pose.heading == heading  # the robot really stopped


def test_an_exception_in_the_policy_also_stops_the_motors():
    sim, link, robot, clock = setup()

    def flaky(readings: Readings, t: float) -> tuple[int, int]:
        if t >= 0.3:
            raise RuntimeError("policy bug")
        return (20, 20)

    with pytest.raises(RuntimeError, match="policy bug"):
        run_loop(robot, flaky, clock, steps=10)
    assert sim.speeds == (0, 0)


def test_stop_failure_is_noted_on_the_error():
    class DeadRobot:
        def set_speeds(self, left: int, right: int) -> None:
            raise ReplyTimeout("dead", command="D")

    cause = ProtocolError("original")
    assert stop_motors(DeadRobot(), cause) is False
    assert "motors may still be running" in cause.__notes__[0]


def test_loop_timing_records_and_final_stop():
    sim, link, robot, clock = setup()
    buffer = io.StringIO()
    seen_t: list[float] = []

    def policy(readings: Readings, t: float) -> Action:
        seen_t.append(t)
        assert sim.time == pytest.approx(t)  # readings taken at the step's time
        return Action(-29, 29, {"rot": -1})

    result = run_loop(
        robot, policy, clock, steps=12, ambient=True, recorder=CsvRecorder(buffer),
        observe=lambda: {"dir": sim.ground_truth().dir},
    )
    assert result.steps == 12 and result.overruns == 0
    assert seen_t == pytest.approx([0.1 * k for k in range(12)])
    assert sim.time == pytest.approx(1.2)
    assert link.log[-1] == b"D,0,0\r"
    buffer.seek(0)
    log = read_log(buffer)
    assert list(log)[:4] == ["t", "rot", "left", "right"]
    assert {"px0", "px15", "amb0", "amb15", "dir"} <= set(log)
    assert np.all(log["rot"] == -1) and len(log["t"]) == 12
    assert log["dir"][0] == 0 and log["dir"][-1] == 1  # 1.1 s of left turn: 36°, Dir 1


def test_policy_must_return_speeds():
    sim, link, robot, clock = setup()
    with pytest.raises(TypeError, match="policy must return"):
        run_loop(robot, lambda r, t: 5, clock, steps=2)
    assert sim.speeds == (0, 0)


def test_real_clock_paces_the_loop():
    sim, link, robot, _ = setup()
    result = run_loop(robot, spin, RealClock(), steps=3, period=0.02)
    assert result.steps == 3
    assert sim.speeds == (0, 0)


def test_bad_arguments():
    sim, link, robot, clock = setup()
    with pytest.raises(ValueError):
        run_loop(robot, spin, clock, steps=-1)
    with pytest.raises(ValueError):
        run_loop(robot, spin, clock, steps=1, period=0)
