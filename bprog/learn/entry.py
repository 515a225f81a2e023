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

    :param program: the program whose terms are learned.
    :param data: a CSV path, a :class:`Data`, a numpy structured array or a mapping of column names to
        arrays (a pandas DataFrame works).
    :param terms: the terms to learn: ``"P(Rot | Dir)"`` or a Left variable's name; which may also be plain
        ``table`` or ``gaussian`` terms (learned with the defaults). None: every term declared ``learn`` that is
        not learned yet, or, if all are learned, every term declared ``learn`` (to learn them again).
    :param missing: ``"error"`` (a missing cell is an error) or ``"em"``: learn through missing cells and
        latent variables by EM (:mod:`bprog.learn.em`).
    :param em_settings: with ``missing="em"``, :class:`~bprog.learn.em.EMSettings`' fields: latent,
        restarts, seed, tol, iterations, symbols, chunk_rows.
    :returns: the learned program.
    :raises BprogError: if no term is chosen, or a term named cannot be learned.
    :raises DataError: if the data lacks a column or holds a value outside a domain (file and row named).
    """
    if missing not in MISSING:
        raise DataError(f"missing must be one of {', '.join(MISSING)}, got {missing!r}")
    if missing == "error":
        if em_settings:
            raise DataError(f"{', '.join(em_settings)} go with missing='em'")
        return learning(program, terms).update(data).finalize()
    return em(program, data, terms, settings_for(program, **em_settings)).program
