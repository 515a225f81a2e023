"""Load a program from any supported file; the single entry point of the CLI and REPL.

``.yaml``/``.yml`` files are bprog specs. Other formats register a loader
here by suffix (the interop layer adds Bayesian-network formats). Every
loader reads through a :class:`~bprog.files.FilePolicy`: the folders the user
allowed and the limits of what is read.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from .errors import SpecError
from .files import FilePolicy
from .program import Program, with_memory
from .spec import load_file

Loader = Callable[..., Program]  # (path, files: FilePolicy, referrer: (file, line) | None) -> Program
LOADERS: dict[str, str] = {  # suffix -> "module:function", imported only when used
    # Bayesian-network files, read through pgmpy's and pyAgrum's readers (extra bprog[interop]).
    **dict.fromkeys((".bif", ".bifxml", ".xmlbif", ".net", ".uai", ".dsl", ".xdsl"),
                    "bprog.interop.files:load_network"),
    ".gz": "bprog.interop.files:load_compressed",  # NAME.bif.gz, as pgmpy ships its example networks
}


def load_any(path: str | Path, files: FilePolicy | None = None,
             referrer: tuple[str, int | None] | None = None, memory: int | str | None = None) -> Program:
    """The program in ``path`` (a spec or a network file), read through ``files`` (default: no folder allowed
    besides the spec's own, default limits). ``referrer``: the (file, line) of a spec naming this file.
    ``memory`` is its questions' budget (see :mod:`bprog.engine.budget`)."""
    program = _load_by_suffix(Path(path), files or FilePolicy(), referrer)
    return program if memory is None else with_memory(program, memory)


def _load_by_suffix(path: Path, files: FilePolicy, referrer: tuple[str, int | None] | None) -> Program:
    suffix = path.suffix.lower()
    if suffix in ("", ".yaml", ".yml"):
        return load_file(path, files, referrer=referrer)
    target = LOADERS.get(suffix)
    if target is None:
        valid = ", ".join([".yaml", ".yml"] + sorted(LOADERS))
        if referrer is not None:  # a spec named it: the spec is wrong there
            raise SpecError(f"{path}: unknown file type {suffix!r}; valid: {valid}", *referrer)
        raise SpecError(f"unknown file type {suffix!r}; valid: {valid}", str(path))
    module_name, func_name = target.split(":")
    import importlib

    module = importlib.import_module(module_name)
    return getattr(module, func_name)(path, files=files, referrer=referrer)
