"""``assert_same_program``: two programs are the same model, table for table (shared by the save tests)."""

from __future__ import annotations

import numpy as np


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
