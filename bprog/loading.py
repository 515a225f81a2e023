"""Load a program from any supported file; the single entry point of the CLI and REPL.

``.yaml``/``.yml`` files are bprog specs. Other formats register a loader
here by suffix (the interop layer adds Bayesian-network formats).
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable

from .errors import SpecError
from .program import Program, with_memory
from .spec import load as load_spec

Loader = Callable[[Path], Program]
LOADERS: dict[str, str] = {  # suffix -> "module:function", imported only when used
    # Bayesian-network files, read through pgmpy's and pyAgrum's readers (extra bprog[interop]).
    **dict.fromkeys((".bif", ".bifxml", ".xmlbif", ".net", ".uai", ".dsl", ".xdsl"),
                    "bprog.interop.files:load_network"),
    ".gz": "bprog.interop.files:load_compressed",  # NAME.bif.gz, as pgmpy ships its example networks
}


def load_any(path: str | Path, memory: int | str | None = None) -> Program:
    """The program in ``path``; ``memory`` is its questions' budget (see :mod:`bprog.engine.budget`)."""
    program = _load_by_suffix(Path(path))
    return program if memory is None else with_memory(program, memory)


def _load_by_suffix(path: Path) -> Program:
    suffix = path.suffix.lower()
    if suffix in ("", ".yaml", ".yml"):
        return load_spec(path)
    target = LOADERS.get(suffix)
    if target is None:
        valid = ", ".join([".yaml", ".yml"] + sorted(LOADERS))
        raise SpecError(f"unknown file type {suffix!r}; valid: {valid}", str(path))
    module_name, func_name = target.split(":")
    import importlib

    module = importlib.import_module(module_name)
    return getattr(module, func_name)(path)
