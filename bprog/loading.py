"""Load a program from any supported file; the single entry point of the CLI and REPL.

``.yaml``/``.yml`` files are bprog specs; other formats are read by the loaders
of the :class:`~bprog.spec.Assembly` (the composition root, :mod:`bprog.api`,
adds the Bayesian-network formats of the interop layer). Every
loader reads through a :class:`~bprog.files.FilePolicy`: the folders the user
allowed and the limits of what is read.
"""

from __future__ import annotations

from pathlib import Path

from .errors import SpecError
from .files import FilePolicy
from .program import Program, with_memory
from .assembly import Assembly


def load_any(path: str | Path, files: FilePolicy | None = None,
             referrer: tuple[str, int | None] | None = None, memory: int | str | None = None, *,
             assembly: Assembly, cache: bool = True) -> Program:
    """The program in ``path`` (a spec or a file of a kind ``assembly`` has a loader for), read through ``files``
    (default: no folder allowed besides the spec's own, default limits). ``referrer``: the (file, line) of a
    spec naming this file. ``memory`` is its questions' budget (see :mod:`bprog.engine.budget`). A spec the user
    named is taken from the program cache (:mod:`bprog.cache`) unless ``cache`` is False.

    The assembly is required: with :data:`~bprog.assembly.BASIC` only specs load (no network file: "unknown file
    type '.gz'"). Users call :func:`bprog.load_any`, which passes the composition root's assembly."""
    program = _load_by_suffix(Path(path), files or FilePolicy(), referrer, assembly, cache)
    return program if memory is None else with_memory(program, memory)


def _load_by_suffix(path: Path, files: FilePolicy, referrer: tuple[str, int | None] | None,
                    assembly: Assembly, cache: bool) -> Program:
    suffix = path.suffix.lower()
    if suffix in ("", ".yaml", ".yml"):
        return _load_spec(path, files, referrer, assembly, cache)
    loader = assembly.loaders.get(suffix)
    if loader is None:
        valid = ", ".join([".yaml", ".yml"] + sorted(assembly.loaders))
        if referrer is not None:  # a spec named it: the spec is wrong there
            raise SpecError(f"{path}: unknown file type {suffix!r}; valid: {valid}", *referrer)
        raise SpecError(f"unknown file type {suffix!r}; valid: {valid}", str(path))
    return loader(path, files=files, referrer=referrer)


def _load_spec(path: Path, files: FilePolicy, referrer: tuple[str, int | None] | None, assembly: Assembly,
               cache: bool) -> Program:
    """A spec file; one the user named (no ``referrer``) through the program cache, whose hit imports neither
    the reader (:mod:`bprog.spec`) nor the YAML parser."""
    store = assembly.cache(cache) if referrer is None else None
    if store is None:
        from .spec import load_file

        return load_file(path, files, assembly, referrer=referrer)
    text = files.read_text(path, "spec_bytes", "spec")
    return store.load(path, text, files, assembly.describe(), lambda policy: _build(path, text, policy, assembly))


def _build(path: Path, text: str, files: FilePolicy, assembly: Assembly) -> Program:
    from .spec import build_program

    return build_program(path, text, files, assembly)
