"""The spec's ``learn:`` section: settings of learning that belong to the program, not to one term.

::

    learn: {latent: [H]}     # H is never observed: EM (bprog learn --missing em) learns it from the others

``latent`` names variables of the program; ``bprog learn --missing em`` (and
``bprog.learn(..., missing="em")``) takes them as its default ``--latent``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..errors import SpecError
from ..program import Program
from ..yamlsrc import line_of

if TYPE_CHECKING:
    from ..spec import SpecReader

KEYS = ("latent",)


def read_learn_section(program: Program, raw: Any, reader: "SpecReader", line: int | None) -> Program:
    """``program`` with the checked section in ``extras['learn']``."""
    if not isinstance(raw, dict):
        raise SpecError("learn: expected a mapping like {latent: [H]}", reader.source, line)
    for key in raw:
        if key not in KEYS:
            raise SpecError(f"learn: unknown key {key!r}; valid: {', '.join(KEYS)}", reader.source,
                            line_of(raw, key, line))
    latent = raw.get("latent", [])
    latent = [latent] if isinstance(latent, str) else latent
    where = line_of(raw, "latent", line)
    if not isinstance(latent, list) or not all(isinstance(n, str) for n in latent):
        raise SpecError("learn: latent is a list of variable names, e.g. [H]", reader.source, where)
    for name in latent:
        if name not in program.variables:
            raise SpecError(f"learn: latent {name!r} is not a variable; variables: {', '.join(program.variables)}",
                            reader.source, where)
    return program.replace_terms({}, extras={**program.extras, "learn": {"latent": list(latent)}})
