"""bprog examples list | copy NAME DIR: the example specs bprog ships, and a copy of one to try and edit.

An example is a spec under the shipped examples folder (:data:`bprog.shipped.EXAMPLES`), named by its path
there without ``.yaml`` (``sprinkler``, ``maps/both``), or ``tour``, the notebook of docs/notebooks. ``copy``
writes the spec and every file it reads when it loads (a learning CSV, the maps a superposition names), found by
loading it, at the same places relative to DIR; the tour brings the example folder along as ``specs/examples/``,
where its cells open it. Nothing is written if any of those files exists already.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..api import load_any
from ..errors import BprogError, FileError
from ..files import FilePolicy, ReadLog, atomic_write
from ..shipped import EXAMPLES, NOTEBOOKS
from . import Command

TOUR = "tour"
TOUR_NOTEBOOK = "tour.ipynb"


def configure(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True)
    sub.add_parser("list", help="the examples' names, each with what it shows")
    copy = sub.add_parser("copy", help="copy an example (and the files it reads) into a folder")
    copy.add_argument("name", help="an example's name, as 'bprog examples list' prints it")
    copy.add_argument("folder", help="where to write it (made if missing)")


def run(args: argparse.Namespace) -> int:
    folder = EXAMPLES.folder()
    if args.action == "list":
        names = example_names(folder)
        width = max(map(len, names))
        for name in names:
            print(f"{name:<{width}}  {_summary(name, folder)}")
        return 0
    for written in copy_example(args.name, Path(args.folder), folder, args.files):
        print(written)
    return 0


def example_names(folder: Path) -> list[str]:
    """The examples in ``folder``: each spec's path there without ``.yaml``, then the tour."""
    specs = sorted(p.relative_to(folder).with_suffix("").as_posix() for p in folder.rglob("*.yaml"))
    return [*specs, TOUR]


def copy_example(name: str, target: Path, folder: Path, files: FilePolicy) -> list[Path]:
    """Copy the example ``name`` of ``folder`` into ``target``; the paths written, in order.

    Raises a :class:`BprogError` for an unknown name and a :class:`FileError` if a file to write exists.
    """
    sources = _sources(name, folder, files)
    taken = [str(target / relative) for relative in sources if (target / relative).exists()]
    if taken:
        raise FileError(f"already exists: {', '.join(taken)}; nothing was copied (remove them, or copy elsewhere)",
                        str(target))
    written = []
    for relative, source in sources.items():
        destination = target / relative
        destination.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(destination, source.read_bytes())
        written.append(destination)
    return written


def _sources(name: str, folder: Path, files: FilePolicy) -> dict[Path, Path]:
    """The files of the example ``name``: where each goes relative to the target folder, and where it is now."""
    if name == TOUR:
        tree = {Path("specs/examples") / p.relative_to(folder): p for p in sorted(folder.rglob("*"))
                if p.is_file() and "__pycache__" not in p.parts}
        return {Path(TOUR_NOTEBOOK): NOTEBOOKS.folder() / TOUR_NOTEBOOK, **tree}
    if name not in example_names(folder):
        raise BprogError(f"no example {name!r}; valid: {', '.join(example_names(folder))}")
    spec = folder / f"{name}.yaml"
    log = ReadLog()
    load_any(spec, files.recording(log), cache=False)  # the files it reads are the files it needs
    base = spec.parent.resolve()
    read = dict.fromkeys(Path(f.path) for f in log.files)
    return {path.relative_to(base): path for path in read}


def _summary(name: str, folder: Path) -> str:
    """The first comment line of the example's spec (every shipped spec opens with one saying what it shows)."""
    if name == TOUR:
        return "a tour of bprog in a notebook (copied with the example specs it opens, as specs/examples/)"
    first = (folder / f"{name}.yaml").read_text(encoding="utf-8").split("\n", 1)[0]
    return first.removeprefix("#").strip()


COMMAND = Command("examples", "list the example specs bprog ships, or copy one into a folder", configure, run)
