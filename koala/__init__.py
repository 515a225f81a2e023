"""koala: the Koala robot package, a serial protocol, a simulator, one control loop.

The public surface:

* protocol and links: :mod:`koala.protocol` (pure encode/decode),
  :class:`SerialTransport`, :class:`SimulatedKoala`, :class:`KoalaRobot`
  and the :class:`Robot` protocol;
* the simulator: :mod:`koala.sim` (:class:`~koala.sim.Simulator`,
  :class:`~koala.sim.Arena`, ...);
* the control loop (:mod:`koala.control`): :func:`run_loop` with
  :class:`RealClock` or :class:`SimulatedClock` (from :mod:`koala.sim`), policies returning
  :class:`Action`;
* records (:mod:`koala.recording`): the :class:`Recorder` protocol,
  :class:`CsvRecorder`, :class:`MemoryRecorder`, :class:`TeeRecorder`,
  :func:`read_log`; :class:`ReplayRobot` plays a log back;
* the paper's data-gathering runs: the random behaviour
  (:mod:`koala.random_behaviour`: :class:`RandomRotPolicy`, :func:`explore`)
  and the supervised placements (:mod:`koala.calibration`:
  :func:`record_placement`, :func:`record_placements`);
* motor variables: :func:`wheel_speeds` (Rot, Trans -> left, right);
* errors: :class:`KoalaError` and its subclasses (:mod:`koala.errors`).

Behaviours as specs (:mod:`koala.behaviours`) and the experiment
(:mod:`koala.experiment`) build on bprog; nothing above does.
"""

from koala.control import Action, Clock, LoopResult, Readings, RealClock, run_loop, stop_motors
from koala.errors import (
    ArenaError,
    BehaviourError,
    CommandError,
    CommandLineError,
    CommandRejected,
    KoalaError,
    LogError,
    MalformedReply,
    PartialReply,
    PlacementError,
    ProtocolError,
    ReplyTimeout,
    TransportError,
    WrongReplyLetter,
    WrongValueCount,
)
from koala.calibration import record_placement, record_placements
from koala.firmware import SimulatedKoala
from koala.motion import DEFAULT_ROT_GAIN, SPEED_UNIT_MPS, turn_rate, wheel_speeds
from koala.random_behaviour import RandomRotPolicy, explore
from koala.recording import CsvRecorder, MemoryRecorder, Recorder, TeeRecorder, read_log
from koala.replay import ReplayExhausted, ReplayRobot
from koala.robot import KoalaRobot, Robot
from koala.sim import SimulatedClock, ground_truth_columns
from koala.transport import SerialTransport, Transport

__all__ = [
    "DEFAULT_ROT_GAIN",
    "SPEED_UNIT_MPS",
    "Action",
    "ArenaError",
    "BehaviourError",
    "Clock",
    "CommandError",
    "CommandLineError",
    "CommandRejected",
    "CsvRecorder",
    "KoalaError",
    "KoalaRobot",
    "LoopResult",
    "LogError",
    "MalformedReply",
    "MemoryRecorder",
    "PartialReply",
    "PlacementError",
    "ProtocolError",
    "RandomRotPolicy",
    "Readings",
    "RealClock",
    "Recorder",
    "ReplayExhausted",
    "ReplayRobot",
    "ReplyTimeout",
    "Robot",
    "SerialTransport",
    "SimulatedClock",
    "SimulatedKoala",
    "TeeRecorder",
    "Transport",
    "TransportError",
    "WrongReplyLetter",
    "WrongValueCount",
    "explore",
    "ground_truth_columns",
    "read_log",
    "record_placement",
    "record_placements",
    "run_loop",
    "stop_motors",
    "turn_rate",
    "wheel_speeds",
]
