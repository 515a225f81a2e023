"""Reading a koala MCAP recording back, record by record, without its summary (see :mod:`koala.mcap_log`).

Every fault is one located :class:`~koala.errors.LogError`: an empty file, one that is not MCAP, one cut
inside a record, a record that does not parse, a compressed chunk larger than it says or than
:data:`~koala.mcap_log.MAX_INFLATED`, a recording without koala's channels, a message that is not what its
channel's schema says.
"""

from __future__ import annotations

import io
import json
import math
import struct
from collections.abc import Iterator, Mapping
from typing import Any

from koala import foxglove as fx
from koala.errors import LogError
from koala.mcap_log import MAX_INFLATED, Layout, require_mcap
from koala.recording import Run

MAGIC = b"\x89MCAP0\r\n"
_FAULTS = (struct.error, ValueError, UnicodeDecodeError, KeyError, IndexError, OverflowError, TypeError)


class McapContents:
    """The records of one MCAP file: its schemas' channels and messages, in the order they come."""

    def __init__(self, data: bytes, source: str, partial: bool = False) -> None:
        require_mcap()
        self.source, self.partial = source, partial
        self.channels: dict[int, Any] = {}
        self.messages: list[tuple[int, int, bytes]] = []  # (channel id, log time, data)
        self.closed = False
        self._inflated = 0
        if not data:
            raise LogError(f"{source}: empty file: not an MCAP recording")
        if not data.startswith(MAGIC[:len(data)]) or len(data) < len(MAGIC):
            what = "not an MCAP file (it does not start with MCAP's magic bytes)" if not data.startswith(
                MAGIC[:len(data)]) else "truncated: it ends inside MCAP's magic bytes"
            raise LogError(f"{source}: {what}")
        self._read(data)

    def _read(self, data: bytes) -> None:
        from mcap.exceptions import EndOfFile, McapError
        from mcap.records import Header
        from mcap.stream_reader import StreamReader

        buffer = io.BytesIO(data)
        records = StreamReader(buffer, emit_chunks=True, record_size_limit=len(data)).records
        header = False
        while True:
            start = buffer.tell()
            try:
                record = next(records)
            except StopIteration:
                self.closed = True
                return
            except (EndOfFile, McapError, *_FAULTS) as exc:
                if header and start == len(data):
                    return  # a recording stopped between two steps (killed): every record is whole
                if _runs_past_end(data, start):
                    self._cut(start, header)
                    return
                raise LogError(f"{self.source}: bad MCAP record at byte {start}: {_said(exc)}") from None
            header = header or isinstance(record, Header)
            self._take(record, start)

    def _cut(self, start: int, header: bool) -> None:
        if not header:
            raise LogError(f"{self.source}: truncated: the file ends inside its MCAP header")
        if not self.partial:
            steps = len({t for _, t, _ in self.messages})
            raise LogError(f"{self.source}: truncated: the file ends inside the record at byte {start} "
                           f"(after {steps} whole steps); a recording stopped by a crash ends between records")

    def _take(self, record: Any, at: int) -> None:
        from mcap.records import Channel, Chunk, Footer, Message

        if isinstance(record, Channel):
            self.channels[record.id] = record
        elif isinstance(record, Message):
            self.messages.append((record.channel_id, record.log_time, record.data))
        elif isinstance(record, Chunk):
            for inner in self._chunk_records(record, at):
                self._take(inner, at)
        elif isinstance(record, Footer):
            self.closed = True

    def _chunk_records(self, chunk: Any, at: int) -> Iterator[Any]:
        from mcap.exceptions import EndOfFile, McapError
        from mcap.stream_reader import StreamReader

        raw = self._inflate(chunk, at)
        buffer = io.BytesIO(raw)
        records = StreamReader(buffer, skip_magic=True, record_size_limit=len(raw)).records
        while buffer.tell() < len(raw):
            try:
                yield next(records)
            except (EndOfFile, McapError, *_FAULTS) as exc:
                raise LogError(f"{self.source}: bad MCAP chunk at byte {at}: {_said(exc)}") from None

    def _inflate(self, chunk: Any, at: int) -> bytes:
        size = chunk.uncompressed_size
        self._inflated += size
        if self._inflated > MAX_INFLATED:
            raise LogError(f"{self.source}: its chunks inflate to more than {MAX_INFLATED} bytes (the chunk at byte "
                           f"{at} says {size}); a koala recording is written uncompressed")
        if chunk.compression == "":
            raw = chunk.data
        elif chunk.compression == "zstd":
            import zstandard

            raw = zstandard.ZstdDecompressor().decompress(chunk.data, max_output_size=size)
        elif chunk.compression == "lz4":
            import lz4.frame  # type: ignore[import-untyped]

            raw = lz4.frame.LZ4FrameDecompressor().decompress(chunk.data, max_length=size)
        else:
            raise LogError(f"{self.source}: the chunk at byte {at} is compressed with {chunk.compression!r}; "
                           "valid: none, zstd, lz4")
        if len(raw) != size:
            raise LogError(f"{self.source}: the chunk at byte {at} inflates to {len(raw)} bytes, not the {size} it says")
        return raw

    # -- the run -----------------------------------------------------------------------------------
    def run(self) -> Run:
        by_topic = {c.topic: c for c in self.channels.values()}
        for topic in (fx.STEP, fx.PROXIMITY):
            if topic not in by_topic:
                shown = ", ".join(sorted(by_topic)) or "none"
                raise LogError(f"{self.source}: not a koala recording: it has no {topic} channel (its channels: "
                               f"{shown})")
        layout = Layout(self._columns(by_topic[fx.STEP]), None)
        steps, arena = self._steps(layout)
        times = sorted(steps)
        records = tuple(self._record(layout, steps[t], t) for t in times)
        beliefs = tuple(_posterior(steps[t].get(fx.BELIEF), fx.BELIEF, self.source, t) for t in times)
        decisions = tuple(_posterior(steps[t].get(fx.DECISION), fx.DECISION, self.source, t) for t in times)
        return Run(self.source, layout.columns, records, tuple(times),
                   beliefs if any(b is not None for b in beliefs) else None,
                   decisions if any(d is not None for d in decisions) else None, arena, self.closed)

    def _columns(self, channel: Any) -> tuple[str, ...]:
        try:
            columns = json.loads(channel.metadata["columns"])
        except (KeyError, ValueError):
            columns = None
        if not isinstance(columns, list) or not all(isinstance(c, str) for c in columns) \
                or len(set(columns)) != len(columns):
            raise LogError(f"{self.source}: the {fx.STEP} channel's metadata has no 'columns' (a JSON list of the "
                           "log's column names)")
        return tuple(columns)

    def _steps(self, layout: Layout) -> tuple[dict[int, dict[str, Any]], Mapping[str, Any] | None]:
        """Each step's messages by topic, by log time; and the first arena message."""
        koala = {cid: c.topic for cid, c in self.channels.items() if c.topic in fx.SCHEMAS}
        steps: dict[int, dict[str, Any]] = {}
        arena = None
        for number, (cid, t, data) in enumerate(self.messages, start=1):
            topic = koala.get(cid)
            if topic is None:
                continue  # another tool's channel
            if self.channels[cid].message_encoding != "json":
                raise LogError(f"{self.source}: {topic} is encoded as {self.channels[cid].message_encoding!r}, not json")
            try:
                payload = json.loads(data)
            except ValueError as exc:
                raise LogError(f"{self.source}: message {number} on {topic} (log time {t} ns) is not JSON: "
                               f"{exc}") from None
            if topic == fx.ARENA:
                arena = arena if arena is not None else _arena(payload, self.source)
                continue
            step = steps.setdefault(t, {})
            if topic in step:
                raise LogError(f"{self.source}: two {topic} messages at log time {t} ns")
            step[topic] = payload
        return steps, arena

    def _record(self, layout: Layout, step: Mapping[str, Any], t: int) -> dict[str, object]:
        where = f"{self.source}: the step at log time {t} ns"
        needed = [fx.STEP, fx.PROXIMITY] + ([fx.LIGHT] if layout.light else []) + ([fx.MOTORS] if layout.motors else [])
        missing = [topic for topic in needed if topic not in step]
        if missing:
            raise LogError(f"{where} has no {' or '.join(missing)} message")
        values = step[fx.STEP]
        if not isinstance(values, dict) or set(values) != set(layout.step_columns) \
                or not all(_scalar(v) for v in values.values()):
            raise LogError(f"{where}: {fx.STEP} must hold the columns {', '.join(layout.step_columns)}, each a "
                           "number or a text")
        record = dict(values)
        record.update(zip((f"px{i}" for i in range(16)), _readings(step[fx.PROXIMITY], fx.PROXIMITY, where)))
        if layout.light:
            record.update(zip((f"amb{i}" for i in range(16)), _readings(step[fx.LIGHT], fx.LIGHT, where)))
        if layout.motors:
            motors = step[fx.MOTORS]
            if not isinstance(motors, dict) or not all(_integer(motors.get(k)) for k in ("left", "right")):
                raise LogError(f"{where}: {fx.MOTORS} must hold left and right, integers")
            record.update(left=motors["left"], right=motors["right"])
        return {c: record[c] for c in layout.columns}


def _runs_past_end(data: bytes, start: int) -> bool:
    """Whether the record at ``start`` (the header, after the magic bytes, at 0) is longer than what is left."""
    at = len(MAGIC) if start == 0 else start
    if len(data) - at < 9:  # an opcode byte and an 8-byte length
        return True
    (length,) = struct.unpack_from("<Q", data, at + 1)
    return at + 9 + length > len(data)


def _said(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__


def _integer(value: object) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _scalar(value: object) -> bool:
    return _integer(value) or isinstance(value, str) or (isinstance(value, float) and math.isfinite(value))


def _readings(payload: Any, topic: str, where: str) -> list[int]:
    readings = payload.get("readings") if isinstance(payload, dict) else None
    if not isinstance(readings, list) or len(readings) != 16 or \
            not all(_integer(r) and 0 <= r <= 1023 for r in readings):
        raise LogError(f"{where}: {topic} must hold readings, 16 integers 0..1023")
    return readings


def _posterior(payload: Any, topic: str, source: str, t: int) -> Mapping[str, Any] | None:
    """A belief or decision payload, checked: names, values, and probabilities over them that sum to 1."""
    if payload is None:
        return None
    ok = isinstance(payload, dict) and isinstance(payload.get("variables"), list) \
        and isinstance(payload.get("values"), list) and isinstance(payload.get("probabilities"), list) \
        and len(payload["variables"]) == len(payload["values"]) \
        and all(isinstance(v, list) and v for v in payload["values"])
    if ok:
        probabilities = payload["probabilities"]
        ok = len(probabilities) == math.prod(len(v) for v in payload["values"]) and all(
            isinstance(p, (int, float)) and not isinstance(p, bool) and 0 <= p <= 1 for p in probabilities) \
            and abs(sum(probabilities) - 1) < 1e-6
    if not ok:
        raise LogError(f"{source}: the step at log time {t} ns: {topic} must hold variables, their values and "
                       "probabilities over them (row-major, summing to 1)")
    return payload


def _arena(payload: Any, source: str) -> Mapping[str, Any]:
    try:
        shapes = fx.arena_shapes(payload)
        numbers = [v for kind in shapes.values() for shape in kind for v in shape]
        if not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in numbers):
            raise TypeError("a coordinate or size is not a number")
    except (AttributeError, KeyError, TypeError, IndexError) as exc:
        raise LogError(f"{source}: {fx.ARENA} is not a foxglove.SceneUpdate of walls, ball and lamps: "
                       f"{_said(exc)}") from None
    return payload
