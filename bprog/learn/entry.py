"""``learn(program, data)``: a program's terms learned in one call, from complete data or by EM.

Complete records go through one :class:`~bprog.learn.program.Learning`;
``missing="em"`` goes through :func:`bprog.learn.em.em`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Sequence

from ..data import DataLike
from ..errors import DataError
from .em import em, settings_for
from .program import learning

if TYPE_CHECKING:
    from ..program import Program

MISSING = ("error", "em")


def learn(program: "Program", data: DataLike, terms: Sequence[str] | None = None, missing: str = "error",
          **em_settings: Any) -> "Program":
    """A new program with the chosen terms learned from ``data``; ``program`` is unchanged.

    ``data`` is a CSV path, a :class:`~bprog.data.Data`, a numpy structured array
    or a mapping of column names to arrays (a pandas DataFrame works).
    ``missing="em"`` learns through missing cells and latent variables by EM
    (:mod:`bprog.learn.em`; ``em_settings`` are :class:`~bprog.learn.em.EMSettings`' fields: latent,
    restarts, seed, tol, iterations, symbols); by default a missing cell is an error.
    """
    if missing not in MISSING:
        raise DataError(f"missing must be one of {', '.join(MISSING)}, got {missing!r}")
    if missing == "error":
        if em_settings:
            raise DataError(f"{', '.join(em_settings)} go with missing='em'")
        return learning(program, terms).update(data).finalize()
    return em(program, data, terms, settings_for(program, **em_settings)).program
