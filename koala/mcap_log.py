"""MCAP recordings of a run: what Foxglove and the robotics tools open (the ``robotics`` extra: ``mcap``).

Every step is written as JSON messages, one per channel (:mod:`koala.foxglove` has their schemas), all with
the step's log time, the run's clock in nanoseconds (``t`` × 1e9; a run of several phases, whose ``t``
restarts at 0, goes on one control period after its last step):

* ``/koala/proximity`` and ``/koala/light``: the 16 readings as ``readings``; ``/koala/motors``: left, right;
* ``/koala/pose`` (``foxglove.PoseInFrame``, when the record has the simulator's x, y, heading);
* ``/koala/step``: the record's other columns (t, ground truth, estimates, goals), so that a recording holds
  all of its CSV log; the channel's metadata ``columns`` gives the log's column order;
* ``/koala/belief`` and ``/koala/decision``, for a behaviour that asks a map: the location posterior and
  P(action | location, goal) with the action taken;
* ``/koala/arena`` (``foxglove.SceneUpdate``), once, at the first step, when the arena is known.

Crash safety: each step is one chunk, handed to the file in one write and flushed before the next step. A
process killed during a run leaves every step before the one being written, complete; such a file has no
summary (no chunk index), and :func:`read_mcap`, which reads records in order and needs none, reads it back.
"""

from __future__ import annotations

import io
import json
import math
import os
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from typing import IO, Any, BinaryIO, cast

import numpy as np

from koala import foxglove as fx
from koala.errors import KoalaError, LogError
from koala.recording import Run
from koala.sim.arena import Arena

EXTRA = "robotics"
LIBRARY = "koala"
PROXIMITY_COLUMNS = tuple(f"px{i}" for i in range(16))
LIGHT_COLUMNS = tuple(f"amb{i}" for i in range(16))
MOTOR_COLUMNS = ("left", "right")
POSE_COLUMNS = ("x", "y", "heading")
PERIOD_NS = 100_000_000  # a control period: the gap between two phases of a run
MAX_INFLATED = 256 * 2**20  # bytes of compressed chunks a recording may inflate to, in all
Explain = Callable[[], "Mapping[str, Mapping[str, Any]] | None"]


class ExtraMissing(KoalaError):
    """The optional extra a feature needs is not installed."""


def require_mcap() -> Any:
    """The ``mcap`` package, or one line saying which extra brings it."""
    try:
        import mcap.writer  # noqa: F401 - the writer and the stream reader are what koala uses
        import mcap.stream_reader  # noqa: F401
    except ImportError:
        raise ExtraMissing(f"MCAP recordings need the optional extra '{EXTRA}' (the mcap package): "
                           f"pip install -e '.[{EXTRA}]'") from None
    import mcap

    return mcap


def plain(value: object) -> object:
    """A record's value as JSON holds it, as the CSV log writes it: a bool as 0/1, numpy scalars as Python
    numbers, a float that is not finite and anything else as its text."""
    if isinstance(value, (bool, np.bool_)):
        return int(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        return value if math.isfinite(value) else str(value)
    return value if isinstance(value, str) else str(value)


class LogClock:
    """The run's clock in nanoseconds, never going back (a phase restarting ``t`` at 0 goes on one period on)."""

    def __init__(self) -> None:
        self._offset = 0
        self._last: int | None = None

    def at(self, t: object) -> int:
        if isinstance(t, bool) or not isinstance(t, (int, float, np.integer, np.floating)) \
                or not math.isfinite(t) or t < 0:
            raise LogError(f"t must be a time in seconds (a number >= 0), got {t!r}")
        ns = round(float(t) * 1e9) + self._offset
        if self._last is not None and ns <= self._last:
            self._offset += self._last + PERIOD_NS - ns
            ns = self._last + PERIOD_NS
        self._last = ns
        return ns


class Layout:
    """Which channels a run's records fill, from the log's columns (fixed by the first record)."""

    def __init__(self, columns: tuple[str, ...], explained: Mapping[str, Any] | None) -> None:
        missing = [c for c in ("t", *PROXIMITY_COLUMNS) if c not in columns]
        if missing:
            raise LogError(f"a koala run's log has t and px0..px15; this one has no {', '.join(missing)}")
        self.columns = columns
        self.light = all(c in columns for c in LIGHT_COLUMNS)
        self.motors = all(c in columns for c in MOTOR_COLUMNS)
        self.pose = all(c in columns for c in POSE_COLUMNS)
        held = set(PROXIMITY_COLUMNS) | (set(LIGHT_COLUMNS) if self.light else set()) \
            | (set(MOTOR_COLUMNS) if self.motors else set())
        self.step_columns = tuple(c for c in columns if c not in held)
        self.explained = tuple(k for k in ("belief", "decision") if explained and explained.get(k) is not None)

    def topics(self) -> list[str]:
        optional = [(fx.LIGHT, self.light), (fx.MOTORS, self.motors), (fx.POSE, self.pose),
                    (fx.BELIEF, "belief" in self.explained), (fx.DECISION, "decision" in self.explained)]
        return [fx.STEP, fx.PROXIMITY, *(topic for topic, used in optional if used)]

    def messages(self, record: Mapping[str, object], ns: int,
                 explained: Mapping[str, Any] | None) -> Iterator[tuple[str, Any]]:
        """The step's (topic, payload) pairs, in channel order."""
        yield fx.STEP, {c: plain(record[c]) for c in self.step_columns}
        yield fx.PROXIMITY, {"readings": [plain(record[c]) for c in PROXIMITY_COLUMNS]}
        if self.light:
            yield fx.LIGHT, {"readings": [plain(record[c]) for c in LIGHT_COLUMNS]}
        if self.motors:
            yield fx.MOTORS, {"left": plain(record["left"]), "right": plain(record["right"])}
        if self.pose:
            x, y, heading = (float(record[c]) for c in POSE_COLUMNS)  # type: ignore[arg-type]
            yield fx.POSE, fx.pose_in_frame(x, y, heading, ns)
        for kind in self.explained:
            if explained and explained.get(kind) is not None:
                yield (fx.BELIEF if kind == "belief" else fx.DECISION), explained[kind]


def encode(payload: Any) -> bytes:
    return json.dumps(payload, separators=(",", ":"), allow_nan=False).encode("utf-8")


class _StepFile:
    """A file written one step at a time: what the writer hands over waits until :meth:`flush`, which gives
    it to the system in one write (looped only on a short write)."""

    def __init__(self, path: str | Path) -> None:
        self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_CLOEXEC", 0), 0o666)
        self._pending = bytearray()
        self._position = 0

    def write(self, data: bytes) -> int:
        self._pending += data
        self._position += len(data)
        return len(data)

    def tell(self) -> int:
        return self._position

    def flush(self) -> None:
        pending, self._pending = bytes(self._pending), bytearray()
        view = memoryview(pending)
        while view:
            view = view[os.write(self._fd, view):]

    def close(self) -> None:
        if self._fd >= 0:
            self.flush()
            os.close(self._fd)
            self._fd = -1


class McapRecorder:
    """A :class:`~koala.recording.Recorder` writing an MCAP recording, each step flushed as it is written.

    ``arena``: drawn once as ``/koala/arena``. ``explain``: called after each step's decision for the
    behaviour's ``belief`` and ``decision`` payloads (:meth:`koala.behaviours.policy.BehaviourPolicy.explanation`).
    """

    def __init__(self, target: str | Path | BinaryIO, arena: Arena | None = None, explain: Explain | None = None
                 ) -> None:
        require_mcap()
        from mcap.writer import CompressionType, Writer

        self._file: Any = _StepFile(target) if isinstance(target, (str, Path)) else target
        self._owned = isinstance(target, (str, Path))
        self._writer = Writer(cast(IO[Any], self._file), chunk_size=2**62, compression=CompressionType.NONE)
        self._writer.start(profile="", library=LIBRARY)
        self._file.flush()
        self.arena, self.explain = arena, explain
        self._layout: Layout | None = None
        self._channels: dict[str, int] = {}
        self._clock = LogClock()
        self.rows = 0
        self._closed = False

    def write(self, record: Mapping[str, object]) -> None:
        explained = self.explain() if self.explain is not None else None
        layout = self._layout if self._layout is not None else self._begin(tuple(record), explained)
        if set(record) != set(layout.columns):
            raise LogError(f"record columns differ from the recording's: {sorted(set(record) ^ set(layout.columns))}")
        ns = self._clock.at(record["t"])
        if self.rows == 0 and self.arena is not None:
            self._add(fx.ARENA, ns, fx.scene_update(self.arena, ns))
        for topic, payload in layout.messages(record, ns, explained):
            self._add(topic, ns, payload)
        self._writer.flush()  # the step's chunk, in one write
        self.rows += 1

    def _add(self, topic: str, ns: int, payload: Any) -> None:
        self._writer.add_message(self._channels[topic], log_time=ns, data=encode(payload), publish_time=ns,
                                 sequence=self.rows)

    def _begin(self, columns: tuple[str, ...], explained: Mapping[str, Any] | None) -> Layout:
        layout = self._layout = Layout(columns, explained)
        topics = layout.topics() + ([fx.ARENA] if self.arena is not None else [])
        for topic in topics:
            name, schema = fx.SCHEMAS[topic]
            schema_id = self._writer.register_schema(name, "jsonschema", encode({"title": name, **schema}))
            metadata = {"columns": json.dumps(list(columns))} if topic == fx.STEP else {}
            self._channels[topic] = self._writer.register_channel(topic, "json", schema_id, metadata)
        return layout

    def close(self) -> None:
        """Write the summary (chunk index, statistics) and close the file."""
        if self._closed:
            return
        self._closed = True
        self._writer.finish()
        self._file.flush()
        if self._owned:
            self._file.close()

    def __enter__(self) -> McapRecorder:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def mcap_bytes(run: Run, arena: Arena | None = None) -> bytes:
    """``run`` as an MCAP recording (its records, and its beliefs and decisions when it has them)."""
    out = io.BytesIO()
    k = 0

    def explain() -> Mapping[str, Any]:
        return {"belief": run.beliefs[k] if run.beliefs else None,
                "decision": run.decisions[k] if run.decisions else None}

    recorder = McapRecorder(out, arena, explain if run.beliefs or run.decisions else None)
    for k in range(len(run)):  # noqa: B007 - explain() reads the step being written
        recorder.write({c: run.records[k][c] for c in run.columns})
    recorder.close()
    return out.getvalue()


def read_mcap(data: bytes, source: str, partial: bool = False) -> Run:
    """A recording read in order, without its summary (which a killed run's file does not have).

    A file that ends inside a record (cut short) is a LogError, unless ``partial``: then the steps before the
    cut are returned. A file that ends between records (a run that was killed) reads as its complete steps,
    with ``closed`` False.
    """
    from koala.mcap_read import McapContents

    return McapContents(data, source, partial).run()
