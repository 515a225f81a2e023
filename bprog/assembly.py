"""What a spec may use, as handed to the reader: the form kinds, the sections and readers the layers above
add, the loaders of other file kinds and the classes a cached program may hold.

Apart from the reader (:mod:`bprog.spec`), so that a program taken from the cache (:mod:`bprog.loading`)
imports neither the reader nor what only reading needs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Callable, Mapping

from .cache import Classes, ProgramCache
from .forms import FormRegistry, basic_registry

if TYPE_CHECKING:
    from .program import Program
    from .spec import SpecReader


@dataclass(frozen=True)
class Assembly:
    """What a spec may use: its form kinds, the sections layers above add (``map:``), the ``compose``
    reader, and the loaders of other file kinds. Assembled once by the composition root (:mod:`bprog.api`);
    this floor sees only what it is handed."""

    registry: FormRegistry
    sections: Mapping[str, Callable[..., Program]] = field(default_factory=dict)  # (program, raw, reader, line)
    compose: Callable[["SpecReader"], Program] | None = None
    loaders: Mapping[str, Callable[..., Program]] = field(default_factory=dict)  # suffix -> (path, files=, referrer=)
    cacheable: Callable[[], Classes] = Classes  # the frozen dataclasses a cached program may hold (bprog.cache)

    def describe(self) -> str:
        """What this assembly builds, as the program cache's key sees it."""
        return (f"kinds {' '.join(self.registry.kinds())}; sections {' '.join(sorted(self.sections))}; "
                f"compose {self.compose is not None}; classes {' '.join(self.cacheable().names())}")

    def cache(self, use: bool) -> "ProgramCache | None":
        """The program cache the environment sets (``BPROG_CACHE_DIR``, ``BPROG_CACHE=0``), if ``use``."""
        return ProgramCache.from_environment(self.cacheable()) if use else None


BASIC = Assembly(basic_registry())  # this floor's own: the basic form kinds, no layers
