"""Data input: CSV files, structured arrays, mappings and DataFrames; every bad value located."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import bprog
from bprog.data import as_data, iter_csv, read_csv, to_indices
from bprog.errors import DataError

SPEC = """
variables:
  Dir: {range: [-5, 6], circular: true}
  Rot: {range: [-1, 1]}
  Mode: [walk, turn]
decomposition: [P(Mode), P(Rot | Mode), P(Dir | Rot)]
forms:
  P(Mode): {learn: {form: table}}
  P(Rot | Mode): {learn: {form: table}}
  P(Dir | Rot): {learn: {form: gaussian}}
"""
GOOD = "t,Dir,Rot,Mode,note\n0,1,-1,walk,x\n1,2,-1,walk,y\n2,6,1,turn,\"a, b\"\n3,-5,0, turn ,z\n"


def write(tmp_path: Path, text: str, name: str = "log.csv") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def learned_tables(data) -> list[np.ndarray]:
    prog = bprog.learn(bprog.read_spec(SPEC), data)
    return [prog.terms[0].probs, prog.terms[1].probs, prog.terms[2].mean, prog.terms[2].cov]


def test_csv_reads_the_named_columns_and_ignores_the_others(tmp_path):
    data = read_csv(write(tmp_path, GOOD), ["Dir", "Mode"])
    assert data.names == ("Dir", "Mode")
    assert data.column("Dir").tolist() == [1, 2, 6, -5]
    assert data.column("Mode").tolist() == ["walk", "walk", "turn", "turn"]  # quoted and padded cells are fine


def test_csv_structured_array_mapping_and_dataframe_learn_the_same(tmp_path):
    from_csv = learned_tables(write(tmp_path, GOOD))
    rows = [(1, -1, "walk"), (2, -1, "walk"), (6, 1, "turn"), (-5, 0, "turn")]
    structured = np.array(rows, dtype=[("Dir", int), ("Rot", int), ("Mode", "U4")])
    mapping = {"Dir": [1, 2, 6, -5], "Rot": [-1, -1, 1, 0], "Mode": ["walk", "walk", "turn", "turn"]}
    for other in (learned_tables(structured), learned_tables(mapping)):
        for a, b in zip(from_csv, other):
            np.testing.assert_array_equal(a, b)
    pandas = pytest.importorskip("pandas")
    for a, b in zip(from_csv, learned_tables(pandas.DataFrame(mapping))):
        np.testing.assert_array_equal(a, b)


def test_bprog_does_not_import_pandas(tmp_path):
    code = ("import sys, bprog; p = bprog.read_spec(open(sys.argv[1]).read()); "
            "bprog.learn(p, {'Dir': [1], 'Rot': [0], 'Mode': ['walk']}); print('pandas' in sys.modules)")
    spec = write(tmp_path, SPEC, "spec.yaml")
    out = subprocess.run([sys.executable, "-c", code, str(spec)], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_chunks_are_located_like_the_whole_file(tmp_path):
    lines = ["Dir,Rot"] + [f"{i % 12 - 5},0" for i in range(25)] + ["", "7,0"]  # a blank line, then line 28
    path = write(tmp_path, "\n".join(lines) + "\n")
    whole = read_csv(path)
    chunks = list(iter_csv(path, chunk_lines=4))
    assert sum(c.rows for c in chunks) == whole.rows == 26
    np.testing.assert_array_equal(np.concatenate([c.column("Dir") for c in chunks]), whole.column("Dir"))
    dir_var = bprog.read_spec(SPEC).variable("Dir")
    with pytest.raises(DataError, match=r"log.csv:28: column Dir: 7 is not a value of Dir; valid: -5..6"):
        to_indices(whole, [dir_var])
    with pytest.raises(DataError, match=r"log.csv:28: column Dir"):
        for chunk in chunks:
            to_indices(chunk, [dir_var])


@pytest.mark.parametrize("text, message", [
    ("", r"log.csv: the file is empty \(expected a header line naming the columns\)"),
    ("\n\n", r"log.csv: the file is empty"),
    ("Dir,Rot,Mode\n", r"log.csv:1: the file has a header but no data rows"),
    ("Dir,Mode\n1,walk\n", r"log.csv: missing column 'Rot' \(needed by P\(Rot \| Mode\), P\(Dir \| Rot\); "
                           r"--term learns the other terms without it\); columns: Dir, Mode"),  # not by P(Mode)
    ("Dir,Rot,Mode\n1,0,walk\n9,0,walk\n", r"log.csv:3: column Dir: 9 is not a value of Dir; valid: -5..6"),
    ("Dir,Rot,Mode\n1,0,walk\n1,0,run\n", r"log.csv:3: column Mode: 'run' is not a value of Mode; valid: walk, turn"),
    ("Dir,Rot,Mode\n1,0,walk\n1,x,walk\n", r"log.csv:3: column Rot: 'x' is not a number; Rot takes -1, 0, 1"),
    ("Dir,Rot,Mode\n1,0,walk\n1,,walk\n", r"log.csv:3: column Rot: empty cell; Rot takes -1, 0, 1"),
    ("Dir,Rot,Mode\n1,0,walk\n1,0\n", r"log.csv:3: expected 3 cells as in the header, found 2"),
    ("Dir,Dir,Mode\n1,0,walk\n", r"log.csv:1: column 'Dir' appears twice in the header"),
])
def test_bad_csv_is_a_located_error(tmp_path, text, message):
    with pytest.raises(DataError, match=message):
        bprog.learn(bprog.read_spec(SPEC), write(tmp_path, text))


def test_missing_file_and_bad_objects():
    with pytest.raises(DataError, match=r"nowhere.csv: no such file"):
        read_csv("nowhere.csv")
    with pytest.raises(DataError, match=r"must be structured"):
        as_data(np.zeros(3))
    with pytest.raises(DataError, match=r"cannot read data from a int"):
        as_data(3)
    with pytest.raises(DataError, match=r"columns have different lengths \(Dir: 2, Rot: 1\)"):
        as_data({"Dir": [1, 2], "Rot": [0]})


def test_array_rows_are_located_by_index():
    data = {"Dir": [1, 2, 40], "Rot": [0, 0, 0], "Mode": ["walk"] * 3}
    with pytest.raises(DataError, match=r"<data> row 2: column Dir: 40 is not a value of Dir"):
        bprog.learn(bprog.read_spec(SPEC), data)
    with pytest.raises(DataError, match=r"<data> row 1: column Dir: nan is not a value"):
        bprog.learn(bprog.read_spec(SPEC), {"Dir": [1, np.nan], "Rot": [0, 0], "Mode": ["walk"] * 2})


def test_take_and_split_keep_the_locations(tmp_path):
    data = read_csv(write(tmp_path, "Dir,Rot,Mode\n1,0,walk\n2,0,walk\n99,0,walk\n"))
    train, test = data.split(2)
    assert (train.rows, test.rows) == (2, 1)
    with pytest.raises(DataError, match=r"log.csv:4: column Dir"):
        bprog.learn(bprog.read_spec(SPEC), test)


def test_spec_data_errors_name_the_spec_line_and_the_csv_line(tmp_path):
    write(tmp_path, "Dir,Rot\n1,0\n1,5\n", "bad.csv")
    spec = tmp_path / "s.yaml"
    spec.write_text(SPEC.replace("P(Dir | Rot): {learn: {form: gaussian}}",
                                 "P(Dir | Rot): {learn: {form: gaussian, data: bad.csv}}"))
    with pytest.raises(bprog.SpecError, match=r"s.yaml:10: learn P\(Dir \| Rot\): .*bad.csv:3: column Rot: 5 is not"):
        bprog.load(spec)
