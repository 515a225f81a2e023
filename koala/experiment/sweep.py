"""``koala sweep``: one ``koala reproduce`` per seed, on an executor, then the statistics across seeds.

Each seed runs into a temporary folder beside its final one and is renamed to
``OUT/seed-S/`` once report.md and results.json are written, so a folder
``seed-S`` is always a finished seed: a sweep restarted with the same
``--out`` reuses those and reruns the rest (temporary folders left by a killed
sweep are removed). A seed's results depend on its seed only, never on the
worker or the time, so they are the same serially, on local workers or on a
cluster. A task whose worker is lost is submitted again (dask does this by
itself; :class:`bprog.scale.WorkerLost` says so for local workers), so a lost
worker costs only the seeds it was running. ``OUT/sweep.json`` holds the
settings: a restart with other settings is refused rather than mixed in.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any, TextIO

from bprog import BprogError, FilePolicy, atomic_write
from bprog.progress import Progress
from bprog.scale import WorkerLost

from koala.errors import CommandLineError, KoalaError
from koala.experiment.config import ExperimentConfig
from koala.experiment.reproduce import reproduce
from koala.experiment.summary import summarize, summary_lines

RunSeed = Callable[[ExperimentConfig, str], int]
LOST = ("KilledWorker", "CommClosedError")  # dask's words for a lost worker (dask is an optional extra)
PARTIAL = ".partial"


class SweepError(KoalaError):
    """A sweep cannot go on: its folder holds other settings, or a seed failed on every try."""


def parse_seeds(text: str) -> list[int]:
    """``0-19``, ``0,3,7`` or ``0-4,9``: the seeds, in the order given, each once."""
    seeds: list[int] = []
    for part in text.split(","):
        low, dash, high = part.strip().partition("-")
        try:
            first, last = int(low), int(high if dash else low)
        except ValueError:
            raise CommandLineError(f"--seeds {text!r}: expected seeds such as 0-19 or 0,3,7") from None
        if first < 0 or last < first:
            raise CommandLineError(f"--seeds {text!r}: {part.strip()!r} is not a range of seeds >= 0")
        seeds += [s for s in range(first, last + 1) if s not in seeds]
    return seeds


def seed_folder(out: Path, seed: int) -> Path:
    return out / f"seed-{seed}"


def is_finished(out: Path, seed: int) -> bool:
    return (seed_folder(out, seed) / "results.json").is_file()


def run_seed(config: ExperimentConfig, out: str) -> int:
    """One seed's ``koala reproduce`` into ``out/seed-S`` (runs on a worker): written aside, then renamed."""
    folder = Path(out)
    if is_finished(folder, config.seed):
        return config.seed
    work = Path(tempfile.mkdtemp(prefix=f".seed-{config.seed}.", suffix=PARTIAL, dir=folder))
    reproduce(config, work, progress=False)
    try:
        os.rename(work, seed_folder(folder, config.seed))
    except OSError:  # another try of the same seed finished first: its results are the same
        shutil.rmtree(work, ignore_errors=True)
    return config.seed


def sweep(template: ExperimentConfig, seeds: Sequence[int], out: Path, executor: Executor,
          run: RunSeed = run_seed, attempts: int = 3, stream: TextIO | None = None,
          progress: bool | None = None) -> dict[str, Any]:
    """Run every seed not finished yet, then write summary.json, summary.md and the figures; returns the summary.

    ``progress``: a line per finished seed on ``stream`` (stderr); None: only on a terminal, False: never.
    """
    out.mkdir(parents=True, exist_ok=True)
    _claim(out, template)
    _remove_partials(out)
    todo = [s for s in seeds if not is_finished(out, s)]
    reused = len(seeds) - len(todo)
    bar = Progress("koala sweep", len(seeds), unit="seeds done", done=reused, stream=stream, enabled=progress)
    tries = {s: 0 for s in todo}
    running: dict[Future, int] = {}
    waiting = list(todo)

    def collect(timeout: float | None) -> None:
        """Take the finished tasks: a lost worker's seed waits to be submitted again, a failure stops the sweep."""
        finished, _ = wait(running, timeout=timeout, return_when=FIRST_COMPLETED)
        for future in finished:
            seed = running.pop(future)
            if _lost(future):
                if tries[seed] >= attempts:
                    raise SweepError(f"seed {seed}: its worker was lost {attempts} times; rerun the sweep "
                                     f"with the same --out to go on")
                waiting.append(seed)
                continue
            future.result()  # a seed that failed for another reason stops the sweep with its error
            bar.advance(note=f"({reused} reused), {sum(not f.done() for f in running)} running")

    with bar:
        while waiting or running:
            while waiting:  # every seed goes to the executor at once; one that ran already (serially) is taken now
                seed = waiting.pop(0)
                tries[seed] += 1
                running[executor.submit(run, replace(template, seed=seed), str(out.resolve()))] = seed
                collect(timeout=0)
            if running:
                collect(timeout=None)
    return write_summary(out, seeds, template)


def write_summary(out: Path, seeds: Sequence[int], template: ExperimentConfig) -> dict[str, Any]:
    """summary.json, summary.md and the figures across seeds, from the seeds' results.json."""
    results = [json_object(seed_folder(out, s) / "results.json", "a finished seed's results",
                           f"remove {seed_folder(out, s)} to run seed {s} again") for s in seeds]
    summary = {"sim_profile": template.sim_profile, **summarize(seeds, results, template.main_dt_ms)}
    figures: dict[str, str] = {}
    if template.figures:
        from koala.experiment.summary_figures import draw_summary_figures

        figures = draw_summary_figures(out / "figures", summary, template.main_dt_ms)
    atomic_write(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    atomic_write(out / "summary.md", "\n".join(summary_lines(summary, template.main_dt_ms, figures)) + "\n")
    return summary


def _lost(future: Future) -> bool:
    exc = future.exception()
    return exc is not None and (isinstance(exc, WorkerLost) or type(exc).__name__ in LOST)


def _settings(config: ExperimentConfig) -> dict[str, Any]:
    return {k: (str(v) if isinstance(v, Path) else v) for k, v in asdict(config).items() if k != "seed"}


def _claim(out: Path, template: ExperimentConfig) -> None:
    """Write OUT/sweep.json, or check that the sweep already there has the same settings."""
    path = out / "sweep.json"
    settings = json.loads(json.dumps(_settings(template)))  # tuples as lists, as read back
    if path.exists():
        before = json_object(path, "the sweep's settings", "give another --out")
        changed = sorted(k for k in set(before) | set(settings) if before.get(k) != settings.get(k))
        if changed:
            raise SweepError(f"{out} holds a sweep with other settings ({', '.join(changed)}); "
                             "give another --out, or the same settings to go on with it")
        return
    atomic_write(path, json.dumps(settings, indent=2) + "\n")


def json_object(path: Path, what: str, remedy: str) -> dict[str, Any]:
    """The JSON object in ``path`` (a file of the sweep's folder, which may have been edited or cut short);
    anything else is one located SweepError that says what to do (``remedy``)."""
    try:
        text = FilePolicy().read_text(path, "data_bytes", what)  # a regular file, within a size limit
    except BprogError as exc:
        raise SweepError(f"{exc}; {remedy}") from None
    try:
        tree = json.loads(text)
    except json.JSONDecodeError as exc:
        raise SweepError(f"{path}:{exc.lineno}:{exc.colno}: {what} is not JSON ({exc.msg}); {remedy}") from None
    except (ValueError, RecursionError) as exc:  # a number of thousands of digits, nesting deeper than Python's stack
        raise SweepError(f"{path}: {what} is not JSON koala reads ({type(exc).__name__}); {remedy}") from None
    if not isinstance(tree, dict):
        raise SweepError(f"{path}: {what} is not a JSON object (it holds {type(tree).__name__}); {remedy}")
    return tree


def _remove_partials(out: Path) -> None:
    for partial in out.glob(f".seed-*{PARTIAL}"):
        shutil.rmtree(partial, ignore_errors=True)
