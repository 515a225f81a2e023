"""The example networks pgmpy ships in its package data (the bnlearn repository).

pgmpy 1.1 and 1.2 keep them, gzip-compressed, in ``pgmpy/utils/example_models``
(``asia.bif.gz``, ``alarm.bif.gz``, ...); its newer ``example_models`` module
downloads from a model hub instead, which this helper never does. The
package is located without importing it (pgmpy takes seconds to import).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from ..errors import BprogError
from .libraries import MissingExtra

SUFFIXES = (".bif.gz", ".bif")


def _folder() -> Path:
    spec = importlib.util.find_spec("pgmpy")
    if spec is None or not spec.submodule_search_locations:
        raise MissingExtra("pgmpy", "the example networks")
    folder = Path(list(spec.submodule_search_locations)[0]) / "utils" / "example_models"
    if not folder.is_dir():
        raise BprogError(f"this pgmpy ships no example networks in {folder} (bprog expects pgmpy 1.1 or 1.2)")
    return folder


def example_networks() -> tuple[str, ...]:
    """Names of the discrete networks pgmpy ships, e.g. ``('alarm', 'andes', 'asia', ...)``."""
    names = set()
    for path in _folder().iterdir():
        for suffix in SUFFIXES:
            if path.name.endswith(suffix):
                names.add(path.name[: -len(suffix)])
    return tuple(sorted(names))


def example_network(name: str) -> Path:
    """The path of a network file shipped with pgmpy (a ``.bif.gz``, which :func:`bprog.load_any` reads).

    :param name: the network's name (``"asia"``, ``"alarm"``, ...).
    :returns: the file's path, inside pgmpy's package.
    :raises bprog.interop.MissingExtra: without pgmpy (the ``interop`` extra).
    :raises BprogError: if pgmpy ships no network of that name (the message lists those it has).
    """
    folder = _folder()
    for suffix in SUFFIXES:
        path = folder / f"{name}{suffix}"
        if path.is_file():
            return path
    raise BprogError(f"no example network {name!r}; available: {', '.join(example_networks())}")
