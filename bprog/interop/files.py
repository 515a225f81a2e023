"""Reading Bayesian-network files through pgmpy's and pyAgrum's own readers.

No format is parsed here. Each suffix has a chain of readers, tried in turn;
the exact ones come first. pgmpy's readers keep every probability as the
float64 the file writes. pyAgrum's are much faster, but only its XMLBIF
reader is both exact and right: its BIF, NET, DSL and UAI readers round
every number to single precision (0.01 becomes 0.009999999776482582), and
its XDSL reader takes the parents of a node with two or more in the wrong
order (its DSL reader and writer reverse them, its XDSL ones do not). So
pyAgrum serves, with a :class:`LossyReadWarning`, only for files no exact
reader takes: NET and BIF dialects pgmpy rejects, every DSL file, and every
UAI file (pgmpy's UAI reader transposes the tables of standard files and
does not read back what its own writer wrote: it is not used).
``NAME.bif.gz`` and the like are decompressed first: pgmpy ships its
example networks that way.
"""

from __future__ import annotations

import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

from ..errors import SpecError, excerpt, redacted
from ..files import FilePolicy
from ..program import Program
from . import libraries
from .libraries import MissingExtra
from .networks import Node, program_from_nodes
from .pgmpy_bridge import pgmpy_nodes
from .pyagrum_bridge import pyagrum_nodes


class LossyReadWarning(UserWarning):
    """A network file was read by a reader that rounds its probabilities."""


@dataclass(frozen=True)
class Reader:
    name: str
    read: Callable[[Path], list[Node]]
    exact: bool = True


def _pyagrum(path: Path) -> list[Node]:
    gum = libraries.pyagrum(f"reading {path.suffix} files")
    try:
        bn = gum.loadBN(str(path))
    except gum.GumException as exc:
        raise ValueError(str(exc).strip()) from None
    return pyagrum_nodes(bn)


def _pyagrum_uai(path: Path) -> list[Node]:
    """UAI files carry no names: pyAgrum calls variables 0, 1, ...; name them as pgmpy does (var_0, states 0..k-1)."""
    nodes = _pyagrum(path)
    rename = {node.name: f"var_{node.name}" for node in nodes}
    return [Node(rename[n.name], tuple(range(len(n.states))), tuple(rename[p] for p in n.parents), n.probs)
            for n in nodes]


def _pgmpy(reader_class: str) -> Reader:
    def read(path: Path) -> list[Node]:
        readers = libraries.pgmpy_readers(f"reading {path.suffix} files")
        return pgmpy_nodes(getattr(readers, reader_class)(str(path)).get_model())

    return Reader(f"pgmpy {reader_class}", read)


PYAGRUM = Reader("pyAgrum loadBN", _pyagrum)
PYAGRUM_SINGLE = Reader("pyAgrum loadBN (single precision)", _pyagrum, exact=False)

READERS: dict[str, tuple[Reader, ...]] = {
    ".bif": (_pgmpy("BIFReader"), PYAGRUM_SINGLE),
    ".bifxml": (PYAGRUM, _pgmpy("XMLBIFReader")),
    ".xmlbif": (_pgmpy("XMLBIFReader"),),
    ".net": (_pgmpy("NETReader"), PYAGRUM_SINGLE),
    ".uai": (Reader("pyAgrum loadBN (single precision)", _pyagrum_uai, exact=False),),
    ".dsl": (PYAGRUM_SINGLE,),
    ".xdsl": (_pgmpy("XDSLReader"),),
}


def load_network(path: str | Path, name: str | None = None, source: str | None = None, *,
                 files: FilePolicy | None = None, referrer: tuple[str, int | None] | None = None) -> Program:
    """A program from a network file (.bif, .bifxml/.xmlbif, .net, .uai, .dsl, .xdsl).

    ``name`` defaults to the file's stem; ``source`` (for messages) to its path.
    The file is read through ``files`` (a regular file, at most ``network_bytes``);
    the readers get a private copy of exactly the bytes that were checked.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in READERS:
        raise SpecError(f"not a network file; network suffixes: {', '.join(sorted(READERS))}", source or str(path))
    files = files or FilePolicy()
    data = files.read_bytes(path, "network_bytes", "network", *(referrer or (None, None)))
    return _from_bytes(data, path.name, name or path.stem, source or str(path))


def _from_bytes(data: bytes, file_name: str, name: str, source: str) -> Program:
    with tempfile.TemporaryDirectory(prefix="bprog-") as folder:
        plain = Path(folder) / file_name
        plain.write_bytes(data)  # pyAgrum's readers take a file name, not text
        nodes = _read(plain, READERS[plain.suffix.lower()], source, data)
    return program_from_nodes(name, nodes, source)


def _read(path: Path, readers: tuple[Reader, ...], source: str, content: bytes) -> list[Node]:
    reasons: list[str] = []
    missing: list[MissingExtra] = []
    for reader in readers:
        try:
            nodes = reader.read(path)
        except MissingExtra as exc:
            missing.append(exc)
            reasons.append(f"{exc.library} is not installed ({libraries.INSTALL_HINT})")
            continue
        except Exception as exc:  # noqa: BLE001 - each library fails in its own way on a file it rejects
            reasons.append(f"{reader.name}: {_one_line(exc, content).replace(str(path), source)}")
            continue
        if not reader.exact:
            warnings.warn(f"{source}: read by {reader.name}, which rounds probabilities to about 7 digits"
                          + (f" ({'; '.join(reasons)})" if reasons else ""), LossyReadWarning, stacklevel=4)
        return nodes
    if len(missing) == len(readers):
        raise missing[0]
    raise SpecError("cannot read the network: " + "; ".join(reasons), source)


def load_compressed(path: str | Path, *, files: FilePolicy | None = None,
                    referrer: tuple[str, int | None] | None = None) -> Program:
    """A program from a gzip-compressed network file, e.g. ``alarm.bif.gz``, inflated within ``network_bytes``."""
    path = Path(path)
    inner = Path(path.stem)  # alarm.bif.gz -> alarm.bif
    if inner.suffix.lower() not in READERS:
        raise SpecError(f"a compressed file must be a network file NAME.SUFFIX.gz; "
                        f"network suffixes: {', '.join(sorted(READERS))}", str(path))
    files = files or FilePolicy()
    data = files.read_inflated(path, "network_bytes", "network", *(referrer or (None, None)))
    return _from_bytes(data, inner.name, inner.stem, str(path))


def _one_line(exc: Any, content: bytes) -> str:
    """A reader's complaint, short, without what it quotes of the file (which did not parse)."""
    return excerpt(" ".join(redacted(str(exc), content).split()), 200) or type(exc).__name__
