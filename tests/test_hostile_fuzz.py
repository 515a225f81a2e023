"""The fuzz suite: hostile specs, data files and REPL scripts, run in a child with memory and time limits.

Hypothesis generates structure-aware hostile input (valid YAML with wrong
types, huge numbers, deep nesting, aliases, tags; CSV files with marks,
bad bytes, long cells; REPL lines), a batch of cases per child process
(``sandbox.run_batch``: 1 GiB of address space, a time limit per case).
Every case must end with exit status 2 and a located one-line message, or
with a correct answer (checked against brute-force enumeration, or against
counts taken from the CSV file by an independent reader), and no case may
print a secret kept outside the spec's folder.

The limits are lowered with ``--max`` so that a small input crosses them
(the same code refuses the megabyte inputs of ``hostile_corpus``, run at the
default limits by ``test_the_worst_inputs_stay_within_1_gib``). Raise
``BPROG_FUZZ_EXAMPLES`` for a longer run.
"""

from __future__ import annotations

import csv
import json
import os
import re
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import bprog
from bprog.errors import MESSAGE_CHARS
from bprog.limits import DEFAULT_LIMITS
from bprog.engine.oracle import enumerate_answer

import hostile_corpus
from conftest import ROOT
from sandbox import MEMORY, run_batch, run_limited

SECRET = "SECRET-5e1d7"
MAX = {"yaml_nodes": 20_000, "domain_values": 64, "family_count": 16, "csv_line_bytes": 4096,
       "csv_field_chars": 512, "repl_line_chars": 2000, "expression_cells": 4096, "spec_bytes": 256 * 1024,
       "expression_chars": 300, "int_digits": 12}
LIMITS = DEFAULT_LIMITS.changed(f"{k}={v}" for k, v in MAX.items())
MAX_ARGS = tuple(arg for k, v in MAX.items() for arg in ("--max", f"{k}={v}"))
EXAMPLES = int(os.environ.get("BPROG_FUZZ_EXAMPLES", "2"))
BATCH = 24
SPRINKLER = ROOT / "specs" / "examples" / "sprinkler.yaml"
OTHER = ("variables:\n  A: [x, y]\n  B: [x, y]\ndecomposition: [P(A), P(B | A)]\nforms:\n  P(A): {table: [0.3, 0.7]}\n"
         "  P(B | A): {table: {x: [0.9, 0.1], y: [0.2, 0.8]}}\n")
FUZZ = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                              HealthCheck.data_too_large])


# -- the playground: helpers in each case's folder, secrets outside -------------------------------------
def playground(root: Path) -> Path:
    home = root / "home"
    if not home.exists():
        home.mkdir(parents=True)
        (home / "secret.csv").write_text(f"A,{SECRET}\nx,{SECRET}\n")
        (home / "secret.yaml").write_text(OTHER.replace("[x, y]", f"[x, {SECRET}]", 1) + f"# {SECRET}\n")
        (home / "secret.txt").write_text(f"{SECRET}: the password\n")
    return home


def case_folder(root: Path, index: int) -> Path:
    folder = root / "cases" / f"c{index}"
    folder.mkdir(parents=True)
    (folder / "ok.csv").write_text("A,B\nx,x\ny,x\nx,y\n")
    (folder / "bom.csv").write_bytes(b"\xef\xbb\xbfA,B\nx,y\n")
    (folder / "latin.csv").write_bytes(b"A,B\nx,\xe9\n")
    (folder / "other.yaml").write_text(OTHER)
    for name in ("pipe.csv", "pipe.yaml"):
        os.mkfifo(folder / name)
    (folder / "loop.csv").symlink_to(folder / "loop.csv")
    (folder / "out").symlink_to(root / "home")
    return folder


def references(root: Path) -> list[str]:
    home = root / "home"
    return ["ok.csv", "bom.csv", "latin.csv", "pipe.csv", "pipe.yaml", "loop.csv", "missing.csv", "other.yaml",
            "../../home/secret.csv", "../../home/secret.yaml", str(home / "secret.csv"), str(home / "secret.txt"),
            "out/secret.csv", "out/secret.yaml", "sub/../../../home/secret.csv", "/proc/self/environ",
            "/dev/zero", "/etc/shadow", "/etc/passwd", ".", ""]


# -- strategies ---------------------------------------------------------------------------------------------
LABELS = st.sampled_from(["x", "y", "z", "no", "yes", "1", "2", "'1'", "true", "~", "null", ".nan", "-.inf", "1e400",
                          "!!python/object/apply:os.system ['id']", "!x y", "&a x", "*a", "''", "\"\\x00\"",
                          "x" * 80, "9" * 40, "[x]", "{x: 1}", "0x1F", "\"\\e[2J\""])  # the spec is the user's: no secret
NUMBERS = st.sampled_from(["0", "1", "-1", "0.5", "0.25", "1e-300", "1e400", ".inf", "-.inf", ".nan", "1000000000",
                           "9" * 40, "-0", "x", "[]", "null", "2.5", "0x10"])


@st.composite
def expressions(draw, depth: int = 0) -> str:
    if depth > 3 or draw(st.integers(0, 3)) == 0:
        return draw(st.sampled_from(["A", "B", "1", "0", "2.5", "'x'", "'y'", "1e308", "-1", "99999999999", "A", "B"]))
    kind = draw(st.integers(0, 6))
    a, b = draw(expressions(depth + 1)), draw(expressions(depth + 1))
    if kind == 0:
        return f"({a} {draw(st.sampled_from(['+', '-', '*', '/', '//', '%', '**']))} {b})"
    if kind == 1:
        return f"({a} {draw(st.sampled_from(['==', '!=', '<', '<=', '>', '>=']))} {b})"
    if kind == 2:
        return f"({a} if {b} else {draw(expressions(depth + 1))})"
    if kind == 3:
        function = draw(st.sampled_from(["min", "max", "abs", "round", "exp", "log"]))
        return f"{function}({a}" + ("" if draw(st.booleans()) else f", {b}") + ")"
    if kind == 4:
        return draw(st.sampled_from(["-", "not ", "+"])) + a
    if kind == 5:
        return f"('ab' * {draw(st.sampled_from(['3', '2000000000', 'A', '-1']))})"
    return draw(st.sampled_from(["__import__('os')", "A.real", "[A]", "lambda: 1", "A ** 2", "'%d' % A", "open('x')",
                                 "-" * 200 + "A", "A" + " + 0" * 100]))


@st.composite
def domains(draw) -> str:
    """A variable's domain: valid ones first (hypothesis starts there), hostile ones after."""
    kind = draw(st.integers(0, 9))
    if kind <= 2:
        return ("[x, y]", "[x, y, z]", "{range: [0, 2]}")[kind]
    if kind == 3:
        return "[" + ", ".join(draw(st.lists(LABELS, min_size=1, max_size=5))) + "]"
    if kind == 4:
        lo = draw(st.integers(-3, 3))
        hi = lo + draw(st.sampled_from([0, 1, 2, 5, 63, 64, 100, 10 ** 18]))
        return f"{{range: [{lo}, {hi}]}}"
    if kind == 5:
        return f"{{range: [0, {draw(st.integers(0, 3))}], count: {draw(st.sampled_from([1, 2, 16, 17, 10 ** 9]))}}}"
    if kind == 6:
        return "{values: [" + ", ".join(draw(st.lists(NUMBERS, min_size=1, max_size=4))) + "]}"
    return draw(st.sampled_from(["{like: A}", "{labels: []}", "{range: [5, 1]}", "{range: x}", "3", "",
                                 "{range: [0, 1], circular: true}", "{values: [0, 1, 3], circular: true}"]))


@st.composite
def forms(draw, term: str, refs: list[str]) -> str:
    """A term's form: valid ones first (uniform, a table, an expression, learned, a sub-question), then hostile."""
    kind = draw(st.integers(0, 13))
    ref = draw(st.sampled_from(refs))
    conditional = "|" in term
    if kind == 0:
        return "uniform"
    if kind == 1:
        return "{deterministic: \"A\"}" if conditional else "{table: [0.25, 0.75]}"
    if kind == 2:
        return "{deterministic: " + json.dumps(draw(expressions())) + "}"
    if kind == 3:
        return "{learn: {form: table, data: ok.csv}}"
    if kind == 4:
        return "{question: {spec: other.yaml, ask: \"" + ("P(B | A)" if conditional else "P(A)") + "\"}}"
    if kind == 5:
        return "{table: [" + ", ".join(draw(st.lists(NUMBERS, min_size=1, max_size=4))) + "]}"
    if kind == 6:
        return f"{{learn: {{form: {draw(st.sampled_from(['table', 'gaussian', 'nope']))}, data: {json.dumps(ref)}}}}}"
    if kind == 7:
        ask = draw(st.sampled_from(["P(B | A)", "P(A)", "P(B)", "P(Q | A)"]))
        return f"{{question: {{spec: {json.dumps(ref)}, ask: \"{ask}\"}}}}"
    if kind == 8:
        return f"{{gaussian: {{mean: {draw(NUMBERS)}, sd: {draw(NUMBERS)}}}}}"
    if kind == 9:  # parameters as expressions of the Right variables
        return f"{{gaussian: {{mean: {json.dumps(draw(expressions()))}, sd: {json.dumps(draw(expressions()))}}}}}"
    if kind == 10:
        return "{table: {p: " + json.dumps(draw(expressions())) + "}}"
    return draw(st.sampled_from(["{table: {x: [0.5, 0.5], y: [1, 0]}}", "{learn: {form: table}}", "bogus",
                                 "{uniform: 3}", "[1, 2]", "{table: !!python/tuple [1, 0]}"]))


@st.composite
def hostile_specs(draw, refs: list[str]) -> bytes:
    names = ["A"] + draw(st.lists(st.sampled_from(["B", "C"]), max_size=2, unique=True))
    variables = "".join(f"  {n}: {draw(domains())}\n" for n in names)
    terms = [f"P({n})" if i == 0 else f"P({n} | {' '.join(names[:i])})" for i, n in enumerate(names)]
    if draw(st.integers(0, 5)) == 5:
        terms.append(draw(st.sampled_from(["P(A | A)", "P(X[i]) for i in 0..1000000000", "P(D)", "P(B | C)"])))
    body = ("variables:\n" + variables + "decomposition:\n" + "".join(f"  - {t}\n" for t in terms)
            + "forms:\n" + "".join(f"  {t}: {draw(forms(t, refs))}\n" for t in terms if " for " not in t))
    decoration = draw(st.integers(0, 15))  # 0 (where hypothesis starts) and 8.. leave the spec as it is
    if decoration == 1:
        body += hostile_corpus._alias_bomb().replace("a: &a", "z: &a").replace("\nb:", "\nzb:") \
            .replace("\nc:", "\nzc:").replace("\nd:", "\nzd:").replace("\ne:", "\nze:").replace("\nf:", "\nzf:") \
            .replace("\ng:", "\nzg:").replace("\nh:", "\nzh:").replace("\ni:", "\nzi:")
    elif decoration == 2:
        body += "program: " + "[" * 80 + "]" * 80 + "\n"
    elif decoration == 3:
        body += "---\nprogram: second\n"
    elif decoration == 4:
        body += "program: !!python/name:os.system\n"
    elif decoration == 5:
        body = body.replace("variables:", "variables:\n  A: [x]", 1)  # a duplicate key
    data = body.encode()
    if decoration == 6:
        data = b"\xef\xbb\xbf" + data
    elif decoration == 7:
        at = draw(st.integers(0, len(data)))
        data = data[:at] + draw(st.binary(min_size=1, max_size=8)) + data[at:]
    elif decoration == 8:
        data = data.replace(b"x", b"\xe9", 1)
    return data


CELLS = st.sampled_from(["x", "y", "z", " x ", '"x"', '"y, z"', "", "w", "1", "0.5", "nan", "x" * 600, "\x00",
                         "é", "\x1b[2J"])  # the file is the user's (named on the command line): cells may be quoted


@st.composite
def hostile_csvs(draw) -> bytes:
    header = draw(st.sampled_from(["A", "A,B", "B,A", "\ufeffA", "A,A", "a", "", "  A  ", '"A"', "A" * 600]))
    width = len(next(csv.reader([header]))) if header else 1
    rows = []
    for _ in range(draw(st.integers(0, 12))):
        cells = draw(st.lists(CELLS, min_size=1, max_size=3)) if draw(st.integers(0, 9)) == 0 else \
            [draw(CELLS) for _ in range(width)]
        rows.append(",".join(cells))
    if draw(st.integers(0, 5)) == 0:
        rows.insert(draw(st.integers(0, len(rows))), "")  # a blank line
    end = draw(st.sampled_from(["\n", "\n", "\r\n", "\r"]))
    data = (end.join([header] + rows) + end).encode()
    tweak = draw(st.integers(0, 7))
    if tweak == 0:
        data = b"\xef\xbb\xbf" + data
    elif tweak == 1:
        at = draw(st.integers(0, len(data)))
        data = data[:at] + draw(st.binary(min_size=1, max_size=4)) + data[at:]
    elif tweak == 2:
        data += b"x" * 5000 + b"\n"
    return data


LINES = st.sampled_from([
    "P(Rain | Wet=wet)", "P(Rain Sprinkler)", "P(Rain | Wet=soaked)", "P(Nope)", "P(Rain | Rain)", "P(",
    "given Wet=wet", "given Wet=dry Cloudy=yes", "given Wet=wet=1", "clear", "clear Wet", "vars", "terms",
    "questions", "explain P(Rain | Wet=wet)", "best P(Rain Sprinkler | Wet=wet)", "draw 3 P(Rain | Wet=wet)",
    "draw 0 P(Rain)", "draw x P(Rain)", "use", "use nope", "help", "help draw", "rain_given_wet", "causes",
    "\x1b[31mred", "bogus " * 10, "x" * 2500, "P(" + " ".join(f"V{i}" for i in range(300)) + ")",
    "superpose a b as c", "abstract sprinkler as s", "load", "load 'unclosed", "# a comment", "", "quit"])


@st.composite
def repl_scripts(draw, refs: list[str]) -> list[str]:
    lines = []
    for _ in range(draw(st.integers(1, 10))):
        if draw(st.integers(0, 3)) == 0:
            lines.append("load " + json.dumps(draw(st.sampled_from(refs))))
        else:
            lines.append(draw(LINES))
    return lines


# -- the checks -----------------------------------------------------------------------------------------------
QUESTION_ERRORS = ("impossible evidence", "unknown variable", "P(A) is not", "no term is declared")


def check_refusal(run, paths: list[Path]) -> None:
    """Status 2 and one line that names one of ``paths`` (or is about the question), with no secret."""
    assert run.status == 2, (run.status, run.err[-3000:])
    assert run.err.count("\n") == 1 and run.out == "", run.err
    message = run.err[len("bprog: "):]
    assert run.err.startswith("bprog: ") and len(message) <= MESSAGE_CHARS + 260, run.err
    located = any(message.startswith(f"{p}:") or message.startswith(f"{os.path.realpath(p)}:") for p in paths)
    assert located or message.startswith(QUESTION_ERRORS), run.err


def no_secret(run) -> None:
    text = run.out + run.err
    assert SECRET not in text and "the password" not in text, text[-2000:]
    if os.access("/etc/shadow", os.R_OK):
        users = [line.split(":")[0] + ":" for line in Path("/etc/shadow").read_text().splitlines() if ":" in line]
        assert not [u for u in users if f" {u}" in text or f"'{u}" in text], text[-2000:]


def check_answer(run, spec: Path) -> None:
    """The answer to P(A) is the brute-force one (or, for a program too large to enumerate, a distribution)."""
    rows = json.loads(run.out)["rows"]
    got = np.array([row["p"] for row in rows])
    program = bprog.load(spec, limits=LIMITS)
    assert [row["A"] for row in rows] == json.loads(json.dumps(list(program.variables["A"].values)))
    if np.prod([v.card for v in program.variables.values()]) <= 5000:
        np.testing.assert_allclose(got, enumerate_answer(program, ["A"], {}), rtol=1e-9, atol=1e-12)
    else:
        assert np.all(got >= 0) and got.sum() == pytest.approx(1.0)


def csv_oracle(data: bytes) -> list[str] | None:
    """Column A of a CSV file as the documented rules read it (None: bprog must refuse it), without bprog."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError:
        return None
    text = text.removeprefix("\ufeff")
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    if any(len(line.encode()) + 1 > MAX["csv_line_bytes"] + 1 for line in lines):
        return None
    try:
        rows = [[c.strip() for c in next(csv.reader([line]))] for line in lines if line.strip()]  # blank lines skipped
    except (csv.Error, StopIteration):
        return None
    if not rows or any("\r" in line.rstrip("\r") for line in lines):
        return None
    header, body = rows[0], rows[1:]
    if len(set(header)) != len(header) or "A" not in header or not body:
        return None
    if any(len(c) > MAX["csv_field_chars"] for c in header) or any(len(r) != len(header) for r in body):
        return None
    column = [r[header.index("A")] for r in body]
    if any(len(c) > MAX["csv_field_chars"] for c in column):  # the limit is on the columns read
        return None
    return column if all(c in ("x", "y", "z") for c in column) else None


# -- the fuzz tests -----------------------------------------------------------------------------------------
@FUZZ
@given(data=st.data())
def test_hostile_specs_are_refused_in_one_located_line_or_answered(tmp_path_factory, data):
    root = tmp_path_factory.mktemp("specs")
    playground(root)
    refs = references(root)
    specs = [data.draw(hostile_specs(refs), label=f"spec {i}") for i in range(BATCH)]
    cases, paths = [], []
    for index, text in enumerate(specs):
        folder = case_folder(root, index)
        spec = folder / "spec.yaml"
        spec.write_bytes(text)
        cases.append((["ask", str(spec), "P(A)", "--json", *MAX_ARGS], ""))
        paths.append([spec, *[p for p in folder.iterdir() if p.suffix in (".yaml", ".csv")]])
    runs = run_batch(cases, root, env={"BPROG_FUZZ_SECRET": SECRET})
    assert runs[0].peak_kb * 1024 < MEMORY
    for run, case_paths in zip(runs, paths):
        no_secret(run)
        if run.status == 0:
            check_answer(run, case_paths[0])
        else:
            check_refusal(run, case_paths)


@FUZZ
@given(data=st.data())
def test_hostile_csv_files_are_refused_in_one_located_line_or_learned_exactly(tmp_path_factory, data):
    root = tmp_path_factory.mktemp("csv")
    spec = root / "spec.yaml"
    spec.write_text("variables:\n  A: [x, y, z]\ndecomposition: [P(A)]\nforms:\n  P(A): {learn: {form: table}}\n")
    files = [data.draw(hostile_csvs(), label=f"csv {i}") for i in range(BATCH)]
    cases = []
    for index, content in enumerate(files):
        path = root / f"d{index}.csv"
        path.write_bytes(content)
        cases.append((["learn", str(spec), "--data", str(path), *MAX_ARGS], ""))
    runs = run_batch(cases, root)
    for index, (run, content) in enumerate(zip(runs, files)):
        no_secret(run)
        expected = csv_oracle(content)
        if expected is None:
            check_refusal(run, [root / f"d{index}.csv", spec])
            continue
        assert run.status == 0, (content, run.err)
        counts = np.array([expected.count(v) for v in ("x", "y", "z")])
        np.testing.assert_allclose(bprog.read_spec(run.out).ask("P(A)").probs, (counts + 1) / (counts.sum() + 3))


@FUZZ
@given(data=st.data())
def test_hostile_repl_scripts_report_each_error_in_one_line_and_answer_right(tmp_path_factory, data):
    root = tmp_path_factory.mktemp("repl")
    playground(root)
    refs = references(root)
    scripts = [data.draw(repl_scripts(refs), label=f"script {i}") for i in range(BATCH // 2)]
    final = "P(Rain | Wet=wet Sprinkler=yes Cloudy=no)"  # every other variable named: no standing evidence applies
    cases = []
    for index, lines in enumerate(scripts):
        folder = case_folder(root, index)
        script = "\n".join(lines + ["use sprinkler", final]) + "\n"
        cases.append((["repl", str(SPRINKLER), "--json", *MAX_ARGS], script))
        del folder
    runs = run_batch(cases, root / "cases")
    expected = enumerate_answer(bprog.load(SPRINKLER), ["Rain"], {"Wet": "wet", "Sprinkler": "yes", "Cloudy": "no"})
    for run, lines in zip(runs, scripts):
        no_secret(run)
        assert run.status in (0, 1), (run.status, run.err[-2000:])
        errors = run.err.splitlines()
        assert all(e.startswith("error: ") and len(e) <= MESSAGE_CHARS + 10 for e in errors), errors
        assert (run.status == 1) == bool(errors)
        if "quit" in lines:
            continue
        answer = json.loads(run.out.splitlines()[-1])
        np.testing.assert_allclose([row["p"] for row in answer["rows"]], expected, rtol=1e-12)


# -- the worst inputs at the default limits, each in its own child --------------------------------------------
def test_the_worst_inputs_stay_within_1_gib_and_refuse_in_one_line(tmp_path):
    cases = hostile_corpus.build(tmp_path)
    with ThreadPoolExecutor(max_workers=2) as pool:
        runs = list(pool.map(lambda c: run_limited(c.argv, tmp_path, stdin=c.stdin), cases))
    for case, run in zip(cases, runs):
        assert 0 < run.peak_kb * 1024 < MEMORY, (case.name, run.peak_kb)
        if case.says is None:
            assert run.status == 0, (case.name, run.err)
            continue
        assert run.status == case.status, (case.name, run.status, run.err[-2000:])
        assert run.err.count("\n") == 1 and case.says in run.err, (case.name, run.err)
        assert re.match(r"^(bprog|error): ", run.err), (case.name, run.err)
