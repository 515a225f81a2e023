"""A column of labels becomes domain indices the same way whatever holds the labels.

An object column is matched by identity first (the domain's own label objects, and literals, which are
interned like the labels), then by value: both ways must give the index that ``Variable.index`` gives,
and a value in no domain must be named in the error.
"""

from __future__ import annotations

import numpy as np
import pytest

from bprog.addresses import EMPTY
from bprog.errors import EvidenceError
from bprog.variables import Variable

LABELS = ("low", "mid", "high", "very high", "x-1")


def copies(values):
    """Equal strings that are not the domain's objects (as read from a file)."""
    return [("#" + v)[1:] for v in values]


@pytest.fixture
def var() -> Variable:
    return Variable("V", tuple(copies(LABELS)))


@pytest.fixture
def draws() -> np.ndarray:
    return np.random.default_rng(3).integers(0, len(LABELS), 500)


def expected(var: Variable, column) -> np.ndarray:
    return np.array([var.index(v) for v in column], dtype=np.intp)


def test_the_domains_own_objects_equal_copies_and_literals(var, draws):
    own = np.asarray(var.values, dtype=object)[draws]
    copied = np.asarray(copies(np.asarray(LABELS)[draws].tolist()), dtype=object)
    literal = np.asarray(LABELS, dtype=object)[draws]
    assert own[0] is var.values[draws[0]] and copied[0] is not var.values[draws[0]]
    want = expected(var, own)
    assert np.array_equal(want, draws)
    for column in (own, copied, literal, copied.astype(str), own.tolist()):
        got = var.indices(column)
        assert got.dtype == np.intp and np.array_equal(got, want)


def test_mixed_columns_and_views(var, draws):
    mixed = np.asarray(var.values, dtype=object)[draws]
    mixed[::3] = copies(mixed[::3].tolist())
    assert np.array_equal(var.indices(mixed), draws)
    assert np.array_equal(var.indices(mixed[::-2]), draws[::-2])  # not contiguous
    assert np.array_equal(var.indices(mixed.reshape(50, 10)[:, 3]), draws.reshape(50, 10)[:, 3])
    assert var.indices(np.array([], dtype=object)).shape == (0,)


def test_a_value_in_no_domain_is_named(var, draws):
    column = np.asarray(var.values, dtype=object)[draws]
    column[17] = "medium"
    with pytest.raises(EvidenceError, match="medium"):
        var.indices(column)
    column[17] = None
    with pytest.raises(EvidenceError, match="None"):
        var.indices(column)


def test_non_string_values_are_matched_by_their_text():
    var = Variable("N", ("1", "2", "10"))
    column = np.array([10, 1, "2", 2], dtype=object)
    assert var.indices(column).tolist() == [2, 0, 1, 1]


def test_objects_that_are_not_labels_are_refused_by_value(var):
    column = np.array([object() for _ in range(20)], dtype=object)
    with pytest.raises(EvidenceError, match="object"):
        var.indices(column)


def test_a_pickled_variable_carries_no_addresses(var, draws):
    """Addresses mean nothing in another process (a Distribution sent back by a worker holds Variables):
    the copy looks its own labels up again."""
    import pickle

    var.indices(np.asarray(var.values, dtype=object))  # builds the table of the labels' addresses
    assert "_label_table" in var.__dict__
    copy = pickle.loads(pickle.dumps(var))
    assert "_label_table" not in copy.__dict__ and copy == var
    column = np.asarray(copy.values, dtype=object)[draws]
    assert np.array_equal(copy.indices(column), draws)
    keys = copy._label_table.keys
    assert sorted(keys[keys != EMPTY].tolist()) == sorted(id(v) for v in copy.values)
