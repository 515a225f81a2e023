"""The byte-level column cutter against Python's csv module, on random unquoted text cells."""

from __future__ import annotations

import csv

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

import bprog
from bprog.csvcells import KEY_BYTES, split_columns

CELL = st.text(alphabet=st.sampled_from(list("ab yZ09._-é\u00e0") + ["\u4e2d"]), max_size=12)


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 4).flatmap(lambda width: st.lists(st.lists(CELL, min_size=width, max_size=width),
                                                        min_size=1, max_size=30)))
def test_cut_columns_are_the_csv_modules_cells_stripped(rows):
    width = len(rows[0])
    lines = [",".join(r) for r in rows]
    cut = split_columns(lines, width, list(range(width)))
    parsed = [next(csv.reader([line])) or [""] for line in lines]  # an empty line is one empty cell here
    if any(len(cell.encode()) > KEY_BYTES for r in rows for cell in r):
        assert cut is None
        return
    for position, (texts, inverse) in enumerate(cut):
        assert [texts[i] for i in inverse] == [p[position].strip() for p in parsed]
        assert len(set(texts)) <= len(texts)


def test_a_file_of_labels_reads_as_the_slow_reader_reads_it(tmp_path):
    rng = np.random.default_rng(0)
    labels = np.array(["TRUE", "FALSE", "NORMAL", "ONESIDED", " HIGH ", "a_long_label_of_20ch", ""])
    table = labels[rng.integers(0, len(labels), (2000, 3))]
    table[1500, 0] = "late"  # not among the first rows' cells: the whole column is factorised again
    path = tmp_path / "d.csv"
    path.write_text("A,B,C\n" + "".join(",".join(r) + "\n" for r in table) + '"q,x",1,2\n')
    chunks = list(bprog.iter_csv(path, chunk_lines=2000))
    assert len(chunks) == 2  # the last line has a quote: the csv module reads that chunk
    for name, j in zip("ABC", range(3)):
        assert chunks[0].column(name).tolist() == [cell.strip() for cell in table[:, j]]
    assert chunks[1].column("A").tolist() == ["q,x"]
