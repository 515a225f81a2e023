"""Shared by the save tests: ``assert_same_program`` (the same model, table for table) and ``spec_comments``."""

from __future__ import annotations

import re

import numpy as np


def spec_comments(text: str) -> list[str]:
    """Every comment of a spec without '#' in its strings (the specs tested have none): from '#' to the line's end."""
    return [m.group(1).strip() for m in re.finditer(r"(?:^|\s)(#.*)$", text, re.M)]


def assert_same_program(got, want, rtol: float = 0.0) -> None:
    """Same name, variables (in order), terms (scopes in order, kinds, every log table bit for bit, or to ``rtol``),
    questions, extras.

    A 1-D gaussian is written with its sd, which loads back squared: its log table may then differ from the
    learned one in the last bit (``rtol=1e-15``), as it always has; a saved spec and a spec written afresh load
    to the same tables bit for bit.
    """
    assert got.name == want.name
    assert list(got.variables.items()) == list(want.variables.items())
    assert [t.scope.text() for t in got.terms] == [t.scope.text() for t in want.terms]
    for a, b in zip(got.terms, want.terms):
        assert [v.name for v in a.scope.variables] == [v.name for v in b.scope.variables]
        assert a.kind == b.kind, a.scope.text()
        if a.kind == "learn":  # declared, not learned: no table yet, the same settings
            assert a.config == b.config
        else:
            np.testing.assert_allclose(a.log_table, b.log_table, rtol=rtol, atol=0, err_msg=a.scope.text())
    assert dict(got.questions) == dict(want.questions)
    assert dict(got.extras) == dict(want.extras)
