"""Small inputs that asked for unbounded work (class 2), tracebacks (class 4), silent acceptance (class 5)
and unbounded echo (class 6): each refused before the work, in one located line naming the limit.

The limits and their defaults are in bprog/limits.py and docs/security.md; a test that needs a big input
to cross a default lowers the limit with ``--max`` instead, so that it stays fast and checks the same code.
"""

from __future__ import annotations

import gzip
import json

import numpy as np
import pytest

import bprog
from bprog.errors import MESSAGE_CHARS, LimitError, SpecError
from bprog.limits import DEFAULT_LIMITS, GiB, KiB, Limits, MiB, parse_size
from bprog.syntax import repeated
from bprog.yamlsrc import load_yaml

from conftest import ROOT, run_cli

SPRINKLER = str(ROOT / "specs" / "examples" / "sprinkler.yaml")
TWO = "decomposition: [P(A)]\nforms:\n  P(A): uniform\n"


def refusal(capsys, spec, *extra: str) -> str:
    status, out, err = run_cli(capsys, "check", str(spec), *extra)
    assert status == 2 and out == "" and err.count("\n") == 1, err
    return err.rstrip("\n")


def alias_bomb(levels: int = 9) -> str:
    """The billion laughs: each level lists the previous one nine times (578 bytes for nine levels)."""
    lines = ["a: &a [lol, lol, lol, lol, lol, lol, lol, lol, lol]"]
    for previous, name in zip("abcdefghijklm", "bcdefghijklmn"[: levels - 1]):
        lines.append(f"{name}: &{name} [" + ", ".join([f"*{previous}"] * 9) + "]")
    return "\n".join(lines) + "\n"


# -- YAML: aliases, nesting, integers, tags (classes 2 and 5) ---------------------------------------------
def test_an_alias_bomb_is_counted_before_it_is_expanded(write_spec, capsys):
    text = alias_bomb()
    assert len(text) < 600
    spec = write_spec(text)
    assert refusal(capsys, spec) == (f"bprog: {spec}:7: values in the document (aliases counted as often as they "
                                     "are used): 1,270,483 is more than the limit yaml_nodes = 1,000,000 (see "
                                     "docs/security.md; raise it with --max yaml_nodes=N)")


def test_aliases_within_the_limit_share_their_anchor_and_keep_its_lines():
    doc = load_yaml("a: &x {p: 1, q: [1, 2]}\nb: *x\nc: [*x, *x]\n", "s.yaml")
    assert doc["b"] == doc["c"][0] == {"p": 1, "q": [1, 2]}
    assert (doc.line_of("b"), doc["b"].line_of("q")) == (2, 1)  # an alias is its anchor: lines of the anchor
    # every scalar (keys too), list and mapping counts, an alias as much as its anchor: the anchor {p: 1, q: [1, 2]}
    # holds 7 values, so the document 1 + (1 + 7) + (1 + 7) + (1 + 1 + 7 + 7) = 33
    assert load_yaml("a: &x {p: 1, q: [1, 2]}\nb: *x\nc: [*x, *x]\n", "s.yaml", Limits(yaml_nodes=33)) == doc
    with pytest.raises(SpecError, match=r"s.yaml:3: values in the document .*: 33 is more than the limit "
                                        r"yaml_nodes = 32"):
        load_yaml("a: &x {p: 1, q: [1, 2]}\nb: *x\nc: [*x, *x]\n", "s.yaml", Limits(yaml_nodes=32))


@pytest.mark.parametrize("text, message", [
    ("a: &a [1, *a]\n", "1: unknown alias *'a' (an alias names an anchor &NAME written before it, outside itself)"),
    ("a: " + "[" * 65 + "]" * 65 + "\n", "1: nesting of lists and mappings: 65 is more than the limit yaml_depth = 64"),
    ("a: " + "{b: " * 70 + "1" + "}" * 70 + "\n", "1: nesting of lists and mappings: 65 is more than the limit"),
    ("a: " + "[" * 5000 + "\n", "1: YAML syntax error: exceeded maximum nesting depth"),
    ("a: " + "9" * 5000 + "\n", "1: digits of an integer: 5,000 is more than the limit int_digits = 30"),
    ("a: -0x" + "f" * 40 + "\n", None),  # not an integer in the 1.2 core schema: the text '-0xff...'
    ("a: 0x" + "f" * 40 + "\n", "1: digits of an integer: 40 is more than the limit int_digits = 30"),
    ("a: !!python/object/apply:os.system [echo]\n", "1: YAML tag '!!python/object/apply:os.system' is not allowed"),
    ("a: [x, !custom y]\n", "1: YAML tag '!custom' is not allowed"),
    ("a: !!binary aGk=\n", "1: YAML tag '!!binary' is not allowed"),
    ("a: !!str 5\n", "1: YAML tag '!!str' is not allowed: a spec holds plain values (numbers, words, lists, "
                     "mappings); remove the tag or quote the value"),
    ("a: 1\n---\nb: 2\n", "2: a spec holds one YAML document; found a second one (a '---' line?)"),
    ("? [a, b]\n: 1\n", "1: a mapping key must be a plain value"),
])
def test_yaml_limits_and_tags_are_located(text, message):
    if message is None:
        assert load_yaml(text, "s.yaml") == {"a": "-0x" + "f" * 40}
        return
    with pytest.raises(SpecError) as info:
        load_yaml(text, "s.yaml")
    assert str(info.value).startswith(f"s.yaml:{message}"), str(info.value)


def test_a_nan_value_is_an_error_not_a_value_no_evidence_can_name(write_spec, capsys):
    spec = write_spec("variables:\n  A: {values: [0, .nan]}\n" + TWO)
    assert refusal(capsys, spec) == (f"bprog: {spec}:2: variables: A: .nan is not a value a variable can take (it "
                                     "equals nothing, not even itself)")


def test_a_tagged_label_is_an_error_not_a_plain_label(write_spec, capsys):
    spec = write_spec("variables:\n  A: [x, !!python/object/apply:os.system ['echo hi']]\n" + TWO)
    assert refusal(capsys, spec).startswith(f"bprog: {spec}:2: YAML tag '!!python/object/apply:os.system' is not")


# -- domains, families, indexed terms (class 2) -------------------------------------------------------------
@pytest.mark.parametrize("variables, message", [
    ("A: {range: [0, 1000000000000000000]}", "2: variables: A: values of range [0, 1000000000000000000]: "
     "1,000,000,000,000,000,001 is more than the limit domain_values = 1,000,000"),
    ("A: {range: [0, 1], count: 1000000000}", "2: variables: A: count: 1,000,000,000 is more than the limit "
     "family_count = 10,000"),
    ("A: {range: [0, " + "9" * 5000 + "]}", "2: digits of an integer: 5,000 is more than the limit int_digits = 30"),
])
def test_domains_and_families_are_counted_before_they_are_made(write_spec, capsys, variables, message):
    spec = write_spec(f"variables:\n  {variables}\n" + TWO)
    assert refusal(capsys, spec).startswith(f"bprog: {spec}:{message}")


def test_an_indexed_term_is_counted_before_it_is_expanded(write_spec, capsys):
    spec = write_spec("variables:\n  X: {range: [0, 1], count: 3}\n"
                      "decomposition: ['P(X[i]) for i in 0..1000000000000000']\nforms:\n  P(X[i]): uniform\n")
    assert refusal(capsys, spec) == (f"bprog: {spec}:3: decomposition[0]: terms of 'P(X[i]) for i in "
                                     "0..1000000000000000': 1,000,000,000,000,001 is more than the limit family_count "
                                     "= 10,000 (see docs/security.md; raise it with --max family_count=N)")


def test_the_limits_can_be_raised_and_the_input_then_works(write_spec, capsys):
    spec = write_spec("variables:\n  A: {range: [1, 20000]}\n" + TWO)
    assert "domain_values = 10,000" in refusal(capsys, spec, "--max", "domain_values=10000")
    status, out, err = run_cli(capsys, "ask", str(spec), "P(A)", "--json", "--max", "domain_values=20K")
    assert status == 0, err
    assert [row["p"] for row in json.loads(out)["rows"]] == pytest.approx([1 / 20000] * 20000)
    program = bprog.load(spec, limits=Limits(domain_values=20_000))
    assert program.variables["A"].card == 20_000


@pytest.mark.parametrize("setting, message", [
    ("domain_vales=5", "bprog: --max domain_vales=5: unknown limit 'domain_vales'; limits: spec_bytes, yaml_nodes"),
    ("domain_values=lots", "bprog: --max domain_values: expected a positive whole number, optionally ending in K, M "
                           "or G; got 'lots'"),
    ("domain_values=0", "bprog: --max domain_values: expected a positive whole number"),
])
def test_a_bad_max_is_a_located_error(capsys, setting, message):
    status, _, err = run_cli(capsys, "check", SPRINKLER, "--max", setting)
    assert status == 2 and err.startswith(message), err


def test_sizes_read_with_binary_suffixes():
    assert [parse_size(t, "x") for t in ("4096", "64K", "8M", "2G", "3 MiB")] == [4096, 64 * KiB, 8 * MiB, 2 * GiB,
                                                                                    3 * MiB]
    assert DEFAULT_LIMITS.changed(["spec_bytes=1M", "yaml_depth=10"]) == Limits(spec_bytes=MiB, yaml_depth=10)


# -- expressions (classes 2 and 4) --------------------------------------------------------------------------
EXPRESSION = ("variables:\n  X: [0, 1]\n  Y: [0, 1, x, y]\ndecomposition: [P(X), P(Y | X)]\nforms:\n"
              "  P(X): uniform\n  P(Y | X): {deterministic: \"EXPR\"}\n")


@pytest.mark.parametrize("expression, extra, message", [
    ("'ab' * 2000000000", (), "deterministic P(Y | X) at X=0: characters of a string the expression makes: "
     "4,000,000,000 is more than the limit expression_string = 1,000"),
    ("2000000000 * 'ab'", (), "deterministic P(Y | X) at X=0: characters of a string the expression makes: 4,000,"),
    ("'%0999999999d' % X", (), "deterministic P(Y | X) at X=0: % takes numbers, not strings"),
    ("X" + " + 0" * 1000, (), "deterministic P(Y | X): characters of the expression: 4,001 is more than the limit "
     "expression_chars = 1,000"),
    ("X" + " + 0" * 1000, ("--max", "expression_chars=10000"), "deterministic P(Y | X): nesting of 'X + 0 + 0 + 0 + "),
    ("-" * 1000 + "X", ("--max", "expression_chars=10000"), "deterministic P(Y | X): nesting of '-----"),
    ("round(X * 1e308 * 10)", (), "deterministic P(Y | X) at X=1: cannot convert float infinity to integer in "
     "'round(X * 1e308 * 10)'"),
    ("'x' < X", (), "deterministic P(Y | X) at X=0: '<' not supported between instances of 'str' and 'int'"),
    ("(X + 1)" + " * 99999999999999999999" * 17 + " * 0.5", (),
     "deterministic P(Y | X) at X=0: the expression makes a whole number of 1,064 bits, more than 1024"),
])
def test_expressions_are_bounded_before_they_run(write_spec, capsys, expression, extra, message):
    spec = write_spec(EXPRESSION.replace("EXPR", expression))
    err = refusal(capsys, spec, *extra)
    assert err.startswith(f"bprog: {spec}:7: {message}"), err


def test_an_expression_over_too_many_configurations_is_refused_before_the_first(write_spec, capsys):
    spec = write_spec("variables:\n  A: {range: [0, 999]}\n  B: {range: [0, 999]}\n  C: [0, 1]\n"
                      "decomposition: [P(A), P(B), P(C | A B)]\nforms:\n  P(A): uniform\n  P(B): uniform\n"
                      "  P(C | A B): {deterministic: \"(A + B) % 2\"}\n")
    assert refusal(capsys, spec) == (f"bprog: {spec}:9: deterministic P(C | A B): configurations of A B to evaluate "
                                     "the expression at: 1,000,000 is more than the limit expression_cells = 200,000 "
                                     "(see docs/security.md; raise it with --max expression_cells=N)")


def test_expressions_within_the_limits_still_answer(write_spec):
    spec = write_spec(EXPRESSION.replace("EXPR", "'x' * (X + 1) if X else 1").replace("[0, 1, x, y]", "[1, x, xx]"))
    program = bprog.load(spec)
    assert program.ask("P(Y | X=0)")["1"] == 1.0 and program.ask("P(Y | X=1)")["xx"] == 1.0


# -- CSV files (classes 2 and 5) ----------------------------------------------------------------------------
LEARN = "variables:\n  A: [x, y]\ndecomposition: [P(A)]\nforms:\n  P(A): {learn: {form: table}}\n"


def learn_from(capsys, tmp_path, content: bytes, *extra: str) -> tuple[int, str, str]:
    spec, data = tmp_path / "s.yaml", tmp_path / "d.csv"
    spec.write_text(LEARN)
    data.write_bytes(content)
    return run_cli(capsys, "learn", str(spec), "--data", str(data), *extra)


def test_a_byte_order_mark_is_accepted(tmp_path, capsys):
    status, out, err = learn_from(capsys, tmp_path, b"\xef\xbb\xbfA\nx\nx\ny\n")
    assert status == 0, err
    learned = bprog.read_spec(out)
    assert np.allclose(learned.ask("P(A)").probs, [3 / 5, 2 / 5])  # Laplace: (2 + 1, 1 + 1) / (3 + 2)


@pytest.mark.parametrize("content, where", [
    (b"A\nx\n\xe9y\n", "d.csv:3:1: byte 0xe9 is not UTF-8 text (save the file as UTF-8)"),
    (b"A\nx\nx\xe9\n", "d.csv:3:2: byte 0xe9"),
    (b"Caf\xe9,A\n1,x\n", "d.csv:1:4: byte 0xe9"),
    (b"A\n" + b"x\n" * 300_000 + "\u00e9".encode() + b"\xff\n", "d.csv:300002:2: byte 0xff"),  # in a later chunk
])
def test_an_undecodable_byte_is_reported_with_line_and_column(tmp_path, capsys, content, where):
    status, _, err = learn_from(capsys, tmp_path, content)
    assert status == 2 and err.startswith(f"bprog: {tmp_path / where}"), err


@pytest.mark.parametrize("content, extra, message", [
    (b"A\n" + b"x" * 2_000_000 + b"\n", (), "d.csv:2: bytes in one line: more than the limit csv_line_bytes = "
     "1,048,576"),
    (b"A\n" + b"x" * 5000 + b"\n", ("--max", "csv_line_bytes=1000"), "d.csv:2: bytes in one line: more than the "
     "limit csv_line_bytes = 1,000"),
    (b"A\n" + b"x" * 70_000 + b"\n", (), "d.csv:2: characters in cell 1: 70,000 is more than the limit "
     "csv_field_chars = 65,536"),
    (b"A\n" + b"x\n" * 100 + b"\"" + b"x" * 200_000 + b"\"\n", ("--max", "csv_field_chars=300000"),
     "d.csv:102: cannot read the line: field larger than field limit (131072)"),  # the csv module's own limit
    (b"A\rx\ry\r", (), "d.csv:1: the lines end with a bare carriage return (CR); save the file with LF or CRLF"),
])
def test_csv_lines_and_cells_are_bounded(tmp_path, capsys, content, extra, message):
    status, _, err = learn_from(capsys, tmp_path, content, *extra)
    assert status == 2 and err.startswith(f"bprog: {tmp_path / message}"), err


def test_a_text_chunk_after_a_number_chunk_is_merged(tmp_path):
    path = tmp_path / "d.csv"
    path.write_text("A,B\n" + "1,2\n" * 5 + "x,3\n")
    chunks = list(bprog.iter_csv(path, chunk_lines=5))
    assert [c.column("A").dtype.kind for c in chunks] == ["f", "U"]
    whole = bprog.read_csv(path)
    assert whole.column("A").tolist() == ["1"] * 5 + ["x"] and whole.column("B").tolist() == [2.0] * 5 + [3.0]


def test_a_long_label_does_not_widen_every_cell(tmp_path):
    path = tmp_path / "d.csv"
    path.write_text("A\n" + "x\n" * 300_000 + "y" * 5000 + "\n")  # the long cell is in the second chunk
    column = bprog.read_csv(path).column("A")
    assert column.dtype == object and column[0] == "x" and column[-1] == "y" * 5000  # not 300,001 x 20 kB
    assert column.tolist().count("x") == 300_000


def test_repeated_is_one_pass_and_keeps_the_order():
    assert repeated(["b", "a", "b", "c", "a", "b"]) == ["b", "a"]
    names = [f"V{i}" for i in range(250_000)]
    assert repeated(names + ["V7"]) == ["V7"]


# -- REPL lines and echo (classes 2 and 6) ------------------------------------------------------------------
def test_a_repl_line_is_bounded_and_never_echoed_whole(capsys):
    status, out, err = run_cli(capsys, "repl", SPRINKLER, stdin="x" * 1_000_000 + "\nP(Rain)\n")
    assert status == 1
    assert err == ("error: characters in the line " + "x" * 37 + "...: more than the limit repl_line_chars = "
                   "100,000 (see docs/security.md; raise it with --max repl_line_chars=N)\n")
    assert out.splitlines()[0].split() == ["Rain", "P"]  # the next line is still answered


def test_an_unknown_command_is_echoed_cut(capsys):
    status, _, err = run_cli(capsys, "repl", SPRINKLER, stdin="\x1b[2J" + "y" * 50_000 + "\n")
    assert status == 1
    assert err == "error: unknown command '\\x1b[2J" + "y" * 49 + "...; type 'help' for the list\n"


def test_a_question_naming_many_variables_is_answered_in_one_pass(capsys):
    line = "P(Rain | " + " ".join(f"V{i}" for i in range(250_000)) + ")"
    status, _, err = run_cli(capsys, "repl", SPRINKLER, "--max", "repl_line_chars=4M", stdin=line + "\n")
    assert (status, err) == (1, "error: unknown variable 'V0'; known: Cloudy, Rain, Sprinkler, Wet\n")
    status, _, err = run_cli(capsys, "repl", SPRINKLER, "--max", "repl_line_chars=4M",
                             stdin="P(Rain | " + "Wet=wet " * 100_000 + ")\n")
    assert status == 1 and err.startswith("error: Wet appears twice in 'P(Rain | Wet=wet Wet=wet")


def test_echo_mode_cuts_and_escapes_the_line(capsys):
    status, out, _ = run_cli(capsys, "repl", SPRINKLER, "--echo", stdin="# \x1b]0;title\x07" + "z" * 2000 + "\n")
    assert status == 0
    assert out.startswith("bprog> # \\x1b]0;title\\x07zzz") and out.endswith("...\n") and len(out) < MESSAGE_CHARS + 10


def test_every_error_message_is_one_line_and_bounded():
    error = LimitError("a\nb\tc\x00" + "d" * 10_000, "f" * 1000, 3)
    text = str(error)
    assert "\n" not in text and "\\x00" in text and text.endswith("...")
    assert len(text) <= MESSAGE_CHARS + 200 + len(":3: ")


# -- compressed network files (class 2) ---------------------------------------------------------------------
def test_a_gzip_bomb_is_inflated_only_up_to_the_limit(tmp_path, capsys):
    member = gzip.compress(b"\0" * MiB, 9)  # about 1 kB
    small = tmp_path / "small.bif.gz"
    small.write_bytes(member * 200)  # 200 kB that inflate to 200 MB
    status, _, err = run_cli(capsys, "check", str(small))
    assert (status, err) == (2, f"bprog: {small}: bytes after inflating: more than the limit network_bytes = 262,144 "
                                "(see docs/security.md; raise it with --max network_bytes=N)\n")
    big = tmp_path / "big.bif.gz"
    big.write_bytes(member * 5000)  # 5 MB that inflate to 5 GB: refused for its size, before inflating
    status, _, err = run_cli(capsys, "check", str(big))
    assert (status, err) == (2, f"bprog: {big}: its size in bytes: {len(member) * 5000:,} is more than the limit "
                                "network_bytes = 262,144 (see docs/security.md; raise it with --max network_bytes=N)\n")
    broken = tmp_path / "broken.bif.gz"
    broken.write_bytes(gzip.compress(b"network unknown {}\n" * 100)[:-30])  # cut short
    status, _, err = run_cli(capsys, "check", str(broken))
    assert status == 2 and err.startswith(f"bprog: {broken}: cannot decompress: "), err


def test_a_spec_file_is_bounded_by_its_size(write_spec, capsys):
    spec = write_spec("# " + "x" * 3000 + "\n" + "variables:\n  A: [x]\n" + TWO)
    assert refusal(capsys, spec, "--max", "spec_bytes=1000") == (
        f"bprog: {spec}: its size in bytes: {spec.stat().st_size:,} is more than the limit spec_bytes = 1,000 (see "
        "docs/security.md; raise it with --max spec_bytes=N)")


# -- the serial adapter (class 6) ---------------------------------------------------------------------------
class FloodingPeer:
    """A transport whose peer answers every command with 300 kB and no line end."""

    def write(self, data: bytes) -> None:
        pass

    def read_line(self, timeout: float) -> bytes:
        return b"n," + b"9" * 300_000

    def discard_input(self) -> None:
        pass

    def close(self) -> None:
        pass


def test_a_flooding_peer_is_quoted_short():
    from koala.errors import PartialReply
    from koala.robot import KoalaRobot

    robot = KoalaRobot(FloodingPeer())
    with pytest.raises(PartialReply) as info:
        robot.query("N")
    assert str(info.value) == "reply to N cut short: b'n," + "9" * 62 + "'... (300,002 bytes)"
    assert len(info.value.raw) == 300_002  # the bytes stay available to the code, not to the log
