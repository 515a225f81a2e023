"""``bprog ask SPEC QUESTION --batch EVIDENCE.csv --out ANSWERS.csv``: every row of an evidence file, answered.

The evidence file has a header and one column per Known variable (other
columns are ignored). It is read a chunk of rows at a time; each chunk is
answered by ``Question.batch`` on an executor (this process, local workers or a
dask cluster) and comes back as the text of its output rows, which are written
in input order. At most ``window`` chunks are in flight, and a chunk holds at
most :data:`CHUNK_VALUES` answer values, so memory does not grow with the
file's length. Answers are written exactly (the shortest text that reads back
as the same float). The output goes to a temporary file renamed over
``ANSWERS.csv`` at the end: a bad row leaves no partial output (a device or a
FIFO, such as ``/dev/null``, is written in place: see :mod:`bprog.outputs`).
"""

from __future__ import annotations

import csv
import io
import itertools
from collections import deque
from collections.abc import Iterator, Sequence
from concurrent.futures import Executor, Future
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..data import Data, iter_csv, to_indices
from ..errors import BprogError, DataError, EvidenceError, ImpossibleEvidence, QuestionError
from ..api import load_any
from ..outputs import atomic_writer
from ..progress import Progress

CHUNK_VALUES = 1 << 21  # answer values per chunk at most (16 MiB of float64)
MAX_CHUNK_ROWS = 1 << 16


@dataclass(frozen=True)
class BatchTask:
    """What a worker needs to answer a chunk: where the spec is, and the question's names."""

    spec: str  # an absolute path: workers may run in another folder
    search: tuple[str, ...]
    known: tuple[str, ...]
    memory: int | None = None
    keep_columns: bool = False


def batch_task(program, spec: str | Path, text: str, memory: int | None = None,
               keep_columns: bool = False) -> BatchTask:
    """The task of a question text on ``program`` (loaded from ``spec``), checked here before any work."""
    parsed = program.parse(text)
    valued = [name for name, value in parsed.known if value is not None]
    if valued:
        raise QuestionError(f"--batch takes the Known values from the evidence file: write the question without "
                            f"values (e.g. P({' '.join(parsed.search)} | {' '.join(parsed.known_names)})); "
                            f"given a value: {' '.join(valued)}")
    if not parsed.known:
        raise QuestionError("--batch needs Known variables, one column each in the evidence file")
    program.question(parsed.search, parsed.known_names, tabulate=False)  # a bad question fails here, not on workers
    return BatchTask(str(Path(spec).resolve()), tuple(parsed.search), parsed.known_names, memory, keep_columns)


def answer_columns(program, task: BatchTask) -> list[str]:
    """The output header: the Known columns (with ``keep_columns``), then ``A=a B=b`` per Search configuration."""
    search = [program.variable(n) for n in task.search]
    configs = [" ".join(f"{v.name}={value}" for v, value in zip(search, combo))
               for combo in itertools.product(*(v.values for v in search))]
    return (list(task.known) if task.keep_columns else []) + configs


def chunk_rows_for(program, task: BatchTask) -> int:
    configs = int(np.prod([program.variable(n).card for n in task.search]))
    return max(1, min(MAX_CHUNK_ROWS, CHUNK_VALUES // configs))


def answer_file(program, task: BatchTask, evidence: str | Path, out: str | Path, executor: Executor,
                window: int = 4, chunk_rows: int | None = None, progress: Progress | None = None) -> int:
    """Answer every row of ``evidence`` into ``out``; returns the number of rows (``progress`` counts them)."""
    chunks = iter_csv(evidence, task.known, chunk_lines=chunk_rows or chunk_rows_for(program, task),
                      purpose=f"the Known variables of P({' '.join(task.search)} | {' '.join(task.known)})")
    rows = 0
    with atomic_writer(out) as handle:
        csv.writer(handle, lineterminator="\n").writerow(answer_columns(program, task))
        for text, count in in_order(executor, task, chunks, window):
            handle.write(text)
            rows += count
            if progress is not None:
                progress.advance(count)
    return rows


def in_order(executor: Executor, task: BatchTask, chunks: Iterator[Data], window: int
             ) -> Iterator[tuple[str, int]]:
    """The answered chunks in input order, with at most ``window`` submitted and not yet taken."""
    pending: deque[Future] = deque()
    try:
        for chunk in chunks:
            pending.append(executor.submit(answer_chunk, task, chunk))
            if len(pending) >= window:
                yield pending.popleft().result()
        while pending:
            yield pending.popleft().result()
    finally:
        for future in pending:
            future.cancel()


def answer_chunk(task: BatchTask, chunk: Data) -> tuple[str, int]:
    """The CSV text of one chunk's answers (runs on a worker), and its row count."""
    try:
        program = load_any(task.spec, memory=task.memory)
        question = program.question(task.search, task.known, tabulate=False)
        variables = [program.variable(n) for n in task.known]
        values = evidence_values(chunk, variables)
        try:
            probs = question.batch(values)
        except ImpossibleEvidence as exc:
            row = exc.row or 0
            shown = " ".join(f"{v.name}={values[v.name][row]}" for v in variables)
            raise EvidenceError(f"{chunk.locate(row)}: impossible evidence: P({shown}) = 0 under this program"
                                ) from None
        return rows_text(probs, [values[v.name] for v in variables] if task.keep_columns else []), chunk.rows
    except BprogError as exc:  # re-raised as a plain message, which crosses process boundaries intact
        kind = type(exc) if type(exc) in (DataError, EvidenceError, QuestionError) else BprogError
        raise kind(str(exc)) from None


def evidence_values(chunk: Data, variables: Sequence) -> dict[str, np.ndarray]:
    """Each Known column as its variable's values; a value outside a domain names file, line and column."""
    indices = to_indices(chunk, variables)
    return {v.name: np.asarray(v.values, dtype=float if v.numeric else object)[indices[v.name]] for v in variables}


def rows_text(probs: np.ndarray, echoed: Sequence[np.ndarray]) -> str:
    """CSV lines: the echoed columns, then the answers as Python's shortest round-tripping float text."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    answers = probs.tolist()
    if echoed:
        writer.writerows([*map(_cell, cells), *row] for cells, row in zip(zip(*echoed), answers))
    else:
        writer.writerows(answers)
    return buffer.getvalue()


def _cell(value) -> object:
    """An echoed evidence value as written in a spec: 2.0 as 2."""
    return int(value) if isinstance(value, float) and value.is_integer() else value
