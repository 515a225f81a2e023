"""Hostile text (issue 24, items 4 and 6): no file's content is echoed unless it parsed as what bprog expected,
and text that reaches a terminal or a document is escaped (tables, the REPL, SVG, HTML, koala's summary.md).

A tampered sweep folder (results.json or sweep.json that is not a JSON object) is one located line, exit 2.
See docs/security.md, "What an error quotes" and "Escaping".
"""

from __future__ import annotations

import io
import json
import xml.etree.ElementTree as ET
from html.parser import HTMLParser
from pathlib import Path

import pytest

import bprog
from bprog.errors import printable

from conftest import run_cli

TOKEN = "SECRET-a2f9c1-ghp_Xy9"
KEY = "-----BEGIN OPENSSH PRIVATE KEY-----"
PASSPHRASE = "correct horse battery staple"
FOREIGN = {  # file name -> content: files that are not CSV, named as learn data
    "token.txt": f"{TOKEN}\n",
    "id_ed25519": f"{KEY}\nb3BlbnNzaC1rZXktdjEAAAAABG5vbmUAAAAEbm9uZQ\n-----END OPENSSH PRIVATE KEY-----\n",
    "passphrase": f"{PASSPHRASE}\n",
}
SECRETS = (TOKEN, "ghp_Xy9", KEY, "OPENSSH", "b3BlbnNzaC1rZXkt", PASSPHRASE, "horse")
LEARN = "variables:\n  A: [x, y]\ndecomposition: [P(A)]\nforms:\n  P(A): {learn: {form: table, data: DATA}}\n"
QUESTION = ("variables:\n  A: [x, y]\n  B: [x, y]\ndecomposition: [P(A), P(B | A)]\nforms:\n  P(A): uniform\n"
            "  P(B | A): {question: {spec: SPEC, ask: \"P(B | A)\"}}\n")
HOSTILE_LABELS = ["a\x1b[31mred", "b\x07bell", "c\rback", "d\nx   0.999  forged", "<script>&amp;"]
LABELS_SPEC = ("program: \"na\\x1bme<b>\"\nvariables:\n  A: " + json.dumps(HOSTILE_LABELS) + "\n  B: [u, v]\n"
               "decomposition: [P(A), P(B | A)]\nforms:\n  P(A): uniform\n  P(B | A): uniform\n")


def assert_no_secret(*texts: str) -> None:
    joined = "".join(texts)
    assert not [s for s in SECRETS if s in joined], joined


# -- item 4: never echo foreign content ------------------------------------------------------------------------
@pytest.mark.parametrize("name", sorted(FOREIGN))
def test_a_foreign_file_named_as_learn_data_is_never_echoed(tmp_path, capsys, monkeypatch, name):
    monkeypatch.chdir(tmp_path)
    Path(name).write_text(FOREIGN[name])
    Path("in_spec.yaml").write_text(LEARN.replace("DATA", name))
    Path("plain.yaml").write_text(LEARN.replace(", data: DATA", ""))
    said = []
    for argv in (("check", "in_spec.yaml"), ("learn", "plain.yaml", "--data", name),
                 ("repl", "plain.yaml")):
        status, out, err = run_cli(capsys, *argv, stdin=f"learn P(A) from {name}\n")
        assert status in (1, 2) and "missing column 'A'" in out + err, (argv, out, err)
        assert_no_secret(out, err)
        said.append(err.strip().splitlines()[-1] if err.strip() else out)
    if name != "id_ed25519":  # one line, no data row: not taken for a CSV file at all
        assert all("columns: not shown (the first line has 1 cell and no data row of as many follows it" in s
                   for s in said), said
    else:  # a header and a row of one cell each: a CSV shape, but the cell is no name
        assert all(s.endswith("columns: <35 characters>") for s in said), said


def test_a_real_csv_header_is_still_shown_with_its_rename_hint(tmp_path, capsys):
    (tmp_path / "s.yaml").write_text(LEARN.replace(", data: DATA", ""))
    (tmp_path / "log.csv").write_text("a,extra,Dir[2]\nx,1,2\n")
    status, _, err = run_cli(capsys, "learn", str(tmp_path / "s.yaml"), "--data", str(tmp_path / "log.csv"))
    assert (status, err) == (2, f"bprog: {tmp_path / 'log.csv'}: missing column 'A' (needed by P(A)); columns: a, "
                                "extra, Dir[2] (the file has 'a': give bprog learn --rename a=A)\n")


@pytest.mark.parametrize("suffix", [".uai", ".dsl", ".net", ".xdsl", ".bifxml"])
def test_a_network_reader_s_complaint_does_not_quote_the_file(tmp_path, capsys, suffix):
    (tmp_path / f"token{suffix}").write_text(FOREIGN["token.txt"])
    (tmp_path / "s.yaml").write_text(QUESTION.replace("SPEC", f"token{suffix}"))
    status, out, err = run_cli(capsys, "check", str(tmp_path / "s.yaml"))
    assert status == 2 and err.count("\n") == 1 and err.startswith("bprog: "), err
    assert_no_secret(out, err)


# -- item 6: escaped text ------------------------------------------------------------------------------------
def escaped_rows(table: str) -> list[str]:
    """The first cell of each row of a table (the header and any note left out)."""
    return [line.split("   ")[0].rstrip() for line in table.splitlines()[1:] if not line.startswith("(")]


def test_labels_print_escaped_in_ask_tables_best_and_draws(tmp_path, capsys):
    spec = tmp_path / "labels.yaml"
    spec.write_text(LABELS_SPEC)
    shown = [printable(label) for label in HOSTILE_LABELS]
    assert shown[:4] == ["a\\x1b[31mred", "b\\x07bell", "c\\rback", "d\\nx   0.999  forged"]
    status, out, _ = run_cli(capsys, "ask", str(spec), "P(A)")
    assert status == 0 and not any(c in out for c in "\x1b\x07\r")
    assert out.count("\n") == 1 + len(HOSTILE_LABELS)  # no forged row: one line per value and the header
    assert [line.split("   0.200")[0].rstrip() for line in out.splitlines()[1:]] == shown
    status, out, _ = run_cli(capsys, "ask", str(spec), "P(A | B=u)", "--best")
    assert status == 0 and out.splitlines()[1].startswith("a\\x1b[31mred   0.200")
    status, out, _ = run_cli(capsys, "ask", str(spec), "P(A)", "--draw", "40", "--seed", "3")
    assert status == 0 and out.count("\n") == 41 and set(out.splitlines()[1:]) <= set(shown)
    status, out, _ = run_cli(capsys, "ask", str(spec), "P(A)", "--json")  # JSON escapes on its own, and reads back
    assert [row["A"] for row in json.loads(out)["rows"]] == HOSTILE_LABELS


def test_labels_print_escaped_in_the_repl(tmp_path, capsys):
    spec = tmp_path / "labels.yaml"
    spec.write_text(LABELS_SPEC)
    status, out, err = run_cli(capsys, "repl", str(spec), stdin="P(A)\nvars\n")
    assert (status, err) == (0, "")
    assert not any(c in out for c in "\x1b\x07\r") and "forged" in out
    lines = out.splitlines()
    assert [line for line in lines if "0.999  forged" in line] == \
        ["d\\nx   0.999  forged   0.200  ████", "A   a\\x1b[31mred, b\\x07bell, c\\rback, d\\nx   0.999  forged, "
                                                "<script>&amp;"]


def test_the_svg_of_hostile_labels_parses_and_shows_them_escaped(tmp_path, capsys):
    spec, out = tmp_path / "labels.yaml", tmp_path / "g.svg"
    spec.write_text(LABELS_SPEC)
    status, _, err = run_cli(capsys, "draw", str(spec), "-o", str(out))
    assert status == 0, err
    root = ET.parse(out).getroot()  # well-formed: parses
    texts = [t.text or "" for t in root.iter()]
    assert "na\\x1bme<b>" in texts
    tooltip = next(t for t in texts if t.startswith("A: "))
    assert tooltip.split("\n")[0] == "A: " + ", ".join(printable(label) for label in HOSTILE_LABELS)


def test_the_notebook_html_of_hostile_labels_is_escaped(tmp_path):
    (tmp_path / "labels.yaml").write_text(LABELS_SPEC)
    page = bprog.load(tmp_path / "labels.yaml")._repr_html_()

    class Cells(HTMLParser):
        def __init__(self) -> None:
            super().__init__()
            self.tags: list[str] = []
            self.text: list[str] = []

        def handle_starttag(self, tag, attrs):
            self.tags.append(tag)

        def handle_data(self, data):
            self.text.append(data)

    cells = Cells()
    cells.feed(page)
    assert "script" not in cells.tags and not any(c in page for c in "\x1b\x07\r")
    assert any("a\\x1b[31mred" in t for t in cells.text) and any("<script>&amp;" in t for t in cells.text)


# -- koala: summary.md from a results file, and tampered sweep folders -----------------------------------------
def sweep_folder(out: Path, results: dict) -> None:
    """A sweep folder as `koala sweep --seeds 0 --quick --no-figures` leaves it, with seed 0's results given."""
    from dataclasses import replace

    from bprog.scale import SerialExecutor
    from koala.experiment.config import ExperimentConfig, quick
    from koala.experiment.sweep import sweep

    def finished(config, folder):  # stands for run_seed: the seed's folder, as a finished seed's
        (Path(folder) / f"seed-{config.seed}").mkdir()
        (Path(folder) / f"seed-{config.seed}" / "results.json").write_text(json.dumps(results))
        return config.seed

    sweep(replace(quick(ExperimentConfig()), figures=False), [0], out, SerialExecutor(), run=finished,
          stream=io.StringIO(), progress=False)


def koala_sweep(out: Path, capsys) -> tuple[int, str, str]:
    from koala.cli import main

    status = main(["sweep", "--seeds", "0", "--out", str(out), "--quick", "--no-figures", "--quiet"])
    captured = capsys.readouterr()
    return status, captured.out, captured.err


GOOD = {"turn_to_goal": {"900": {"success": 0.75}}}


def test_summary_md_escapes_the_keys_of_a_tampered_results_file(tmp_path, capsys):
    hostile = {**GOOD, "<script>alert(1)</script>": 1, "<img src=x onerror=alert(1)>": 2,
               "x\n# a fake heading\n| forged | row |": 3, "behaviours": {"a`b|<i>": {"collisions_per_min": 0.5}}}
    sweep_folder(tmp_path / "s", hostile)
    status, out, err = koala_sweep(tmp_path / "s", capsys)
    assert (status, err) == (0, ""), err
    text = (tmp_path / "s" / "summary.md").read_text()
    assert "<script" not in text and "<img" not in text and "<i>" not in text
    assert not [line for line in text.splitlines() if line.startswith("# a fake") or line.startswith("| forged")]
    assert "| &lt;script&gt;alert\\(1\\)&lt;/script&gt; | 1.00 |" in text
    assert "| x\\\\n\\# a fake heading\\\\n\\| forged \\| row \\| | 3.00 |" in text
    assert "| a\\`b\\|&lt;i&gt;: collisions per minute |" in text
    assert "| `turn_to_goal.900.success` | 0.75 |" in text  # a key koala writes stays code


@pytest.mark.parametrize("which, content, says", [
    ("results", "{not json", "seed-0/results.json:1:2: a finished seed's results is not JSON (Expecting property "
                             "name enclosed in double quotes); remove "),
    ("results", "[1, 2]", "seed-0/results.json: a finished seed's results is not a JSON object (it holds list)"),
    ("results", "[" * 200_000 + "]" * 200_000, "a finished seed's results is not JSON koala reads (RecursionError)"),
    ("sweep", "garbage", "sweep.json:1:1: the sweep's settings is not JSON (Expecting value); give another --out"),
    ("sweep", "\"a string\"", "sweep.json: the sweep's settings is not a JSON object (it holds str)"),
])
def test_a_tampered_sweep_folder_is_one_located_line(tmp_path, capsys, which, content, says):
    out = tmp_path / "s"
    sweep_folder(out, GOOD)
    (out / ("seed-0/results.json" if which == "results" else "sweep.json")).write_text(content)
    status, printed, err = koala_sweep(out, capsys)
    assert (status, printed, err.count("\n")) == (2, "", 1), err
    assert says in err and str(out) in err and "internal error" not in err
