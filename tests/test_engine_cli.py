"""The bprog CLI as a subprocess: exit codes, no traceback, JSON shape."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from conftest import ROOT

SPRINKLER = str(ROOT / "specs" / "examples" / "sprinkler.yaml")


def bprog(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bprog.cli", *args], capture_output=True, text=True, cwd=ROOT,
                          timeout=60)


def test_check_ok():
    out = bprog("check", SPRINKLER)
    assert out.returncode == 0
    assert "program 'sprinkler' is valid" in out.stdout
    assert "4 variables: Cloudy, Rain, Sprinkler, Wet" in out.stdout
    assert "2 questions: rain_given_wet, causes" in out.stdout


def test_ask_table_has_bars():
    out = bprog("ask", SPRINKLER, "P(Rain | Wet=wet)")
    assert out.returncode == 0
    lines = out.stdout.splitlines()
    assert lines[0].split() == ["Rain", "P"]
    assert lines[1].startswith("no     0.292  █████")
    assert lines[2].startswith("yes    0.708  ██████████████")


def test_ask_json_shape():
    out = bprog("ask", SPRINKLER, "P(Rain Sprinkler | Wet=wet)", "--json")
    assert out.returncode == 0
    data = json.loads(out.stdout)
    assert set(data) == {"search", "known", "rows"}
    assert data["search"] == ["Rain", "Sprinkler"]
    assert data["known"] == {"Wet": "wet"}
    assert [set(r) for r in data["rows"]] == [{"Rain", "Sprinkler", "p"}] * 4
    assert sum(r["p"] for r in data["rows"]) == pytest.approx(1.0)
    assert out.stdout.count("\n") == 1  # exactly one JSON object


def test_ask_json_with_unbound_known_and_numbers():
    out = bprog("ask", str(ROOT / "specs/examples/dice.yaml"), "P(Double | Sum)", "--json")
    data = json.loads(out.stdout)
    assert data["known"] == {}
    assert {"Sum": 4, "Double": "yes", "p": pytest.approx(1 / 3)} in data["rows"]
    assert isinstance(data["rows"][0]["Sum"], int)
    assert sum(r["p"] for r in data["rows"] if r["Sum"] == 6) == pytest.approx(1.0)


def test_named_question():
    out = bprog("ask", SPRINKLER, "rain_given_wet", "--json")
    assert json.loads(out.stdout)["known"] == {"Wet": "wet"}


@pytest.mark.parametrize("args,message", [
    (("ask", SPRINKLER, "P(Rainn | Wet=wet)"), "unknown variable 'Rainn'"),
    (("ask", SPRINKLER, "P(Cloudy | Wet=wet Sprinkler=no Rain=no)"), "impossible evidence"),
    (("check", "no/such/file.yaml"), "no such file"),
    (("ask", SPRINKLER, "P(Rain | Wet"), "expected the form P(Search | Known)"),
])
def test_errors_exit_2_without_traceback(args, message):
    out = bprog(*args)
    assert out.returncode == 2
    assert "Traceback" not in out.stderr
    assert message in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_spec_error_is_located(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("variables:\n  A: [no, yes]\ndecomposition:\n  - P(A | B)\nforms: {}\n")
    out = bprog("check", str(bad))
    assert out.returncode == 2
    assert out.stderr.strip() == f"bprog: {bad}:4: decomposition[0]: unknown variable 'B'; known: A"


def _limited(max_bytes: int):
    """A preexec_fn capping the child's address space: an allocation of the refused size would fail in it."""
    import resource

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (max_bytes, max_bytes))
    return limit


def test_ask_best_prints_the_configuration_and_its_probability():
    out = bprog("ask", SPRINKLER, "P(Rain Sprinkler | Wet=wet)", "--best")
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[0].split() == ["Rain", "Sprinkler", "P"]
    assert out.stdout.splitlines()[1].split()[:3] == ["yes", "no", "0.570"]
    data = json.loads(bprog("ask", SPRINKLER, "P(Rain Sprinkler | Wet=wet)", "--best", "--json").stdout)
    assert set(data) == {"search", "known", "best", "p"}
    assert data["search"] == ["Rain", "Sprinkler"] and data["known"] == {"Wet": "wet"}
    assert data["best"] == {"Rain": "yes", "Sprinkler": "no"}
    rain_wet = 0.5 * 0.2 * (0.5 * 0.9 + 0.5 * 0.99) + 0.5 * 0.8 * (0.9 * 0.9 + 0.1 * 0.99)
    dry_wet = 0.5 * 0.8 * (0.5 * 0.0 + 0.5 * 0.9) + 0.5 * 0.2 * (0.9 * 0.0 + 0.1 * 0.9)
    assert data["p"] == pytest.approx((0.5 * 0.2 * 0.5 * 0.9 + 0.5 * 0.8 * 0.9 * 0.9) / (rain_wet + dry_wet), rel=1e-12)


def test_ask_best_needs_every_known_value():
    out = bprog("ask", SPRINKLER, "P(Rain | Wet)", "--best")
    assert out.returncode == 2
    assert out.stderr == "bprog: --best needs a value for every Known variable; no value for: Wet\n"


def test_a_question_over_the_memory_budget_is_one_line_and_allocates_nothing(tmp_path):
    spec = tmp_path / "big.yaml"
    spec.write_text("variables:\n  X: {range: [0, 999], count: 4}\ndecomposition: ['P(X[i]) for i in 0..3']\n"
                    "forms:\n  'P(X[i]) for i in 0..3': uniform\n")
    out = subprocess.run([sys.executable, "-m", "bprog.cli", "ask", str(spec), "P(X0 X1 X2 X3)"], capture_output=True,
                         text=True, cwd=ROOT, timeout=60, preexec_fn=_limited(3 * 1024**3))
    assert out.returncode == 2 and out.stdout == ""
    assert out.stderr.count("\n") == 1 and "Traceback" not in out.stderr
    assert out.stderr.startswith("bprog: a table of 1,000,000,000,000 entries (21.8 TiB with working copies) is over "
                                 "the memory budget of 2 GiB, for P(X0 X1 X2 X3); ")
    assert "over the memory budget of 2 GiB" in out.stderr and "--best" in out.stderr
    small = bprog("ask", str(spec), "P(X0 X1)", "--memory", "8M")
    assert small.returncode == 2 and "over the memory budget of 8 MiB" in small.stderr
    best = bprog("ask", str(spec), "P(X0 X1 X2 X3)", "--best", "--json")
    assert best.returncode == 0 and json.loads(best.stdout)["p"] == pytest.approx(1e-12, rel=1e-9)
    bad = bprog("ask", str(spec), "P(X0)", "--memory", "lots")
    assert bad.returncode == 2 and bad.stderr.startswith("bprog: memory: expected a size such as 512M")


def test_ask_with_an_approximate_method_reports_its_quality():
    out = bprog("ask", SPRINKLER, "P(Rain | Wet=wet)", "--method", "importance", "--samples", "5000", "--seed", "3")
    assert out.returncode == 0, out.stderr
    assert out.stdout.splitlines()[-1].startswith("(importance: largest standard error 0.0")
    again = bprog("ask", SPRINKLER, "P(Rain | Wet=wet)", "--method", "importance", "--samples", "5000", "--seed", "3")
    assert again.stdout == out.stdout  # seeded
    data = json.loads(bprog("ask", SPRINKLER, "P(Rain | Wet=wet)", "--method", "lbp", "--json").stdout)
    assert data["method"] == "lbp" and data["converged"] is True
    bad = bprog("ask", SPRINKLER, "P(Rain | Wet=wet)", "--method", "magic")
    assert bad.returncode == 2 and "invalid choice: 'magic'" in bad.stderr


def test_ask_draw_explain_limit_and_version():
    drawn = bprog("ask", SPRINKLER, "P(Rain Sprinkler | Wet=wet)", "--draw", "400", "--seed", "5")
    lines = drawn.stdout.splitlines()
    assert drawn.returncode == 0 and lines[0].split() == ["Rain", "Sprinkler"] and len(lines) == 401
    assert bprog("ask", SPRINKLER, "P(Rain Sprinkler | Wet=wet)", "--draw", "400", "--seed", "5").stdout == drawn.stdout
    rows = [tuple(line.split()) for line in lines[1:]]
    assert ("no", "no") not in rows  # P(Rain=no, Sprinkler=no | Wet=wet) = 0
    share = rows.count(("yes", "no")) / 400  # 0.570: within 4 standard errors of 400 draws
    assert abs(share - 0.5702) < 4 * (0.5702 * 0.4298 / 400) ** 0.5
    as_json = json.loads(bprog("ask", SPRINKLER, "P(Rain | Wet=wet)", "--draw", "3", "--json").stdout)
    assert len(as_json) == 3 and all(set(d) == {"Rain"} for d in as_json)
    explained = bprog("ask", SPRINKLER, "P(Rain | Wet)", "--explain")
    assert explained.returncode == 0 and explained.stdout.startswith("P(Rain | Wet)\nsearch: Rain\nknown:  Wet\n")
    assert "elimination order: Cloudy Sprinkler" in explained.stdout
    everything = bprog("ask", SPRINKLER, "P(Cloudy Rain Sprinkler Wet)", "--limit", "0")
    assert len(everything.stdout.splitlines()) == 17  # 16 rows and the header
    assert "rows not shown" in bprog("ask", SPRINKLER, "P(Cloudy Rain Sprinkler Wet)", "--limit", "3").stdout
    assert bprog("--version").stdout.startswith("bprog ")
    both = bprog("ask", SPRINKLER, "P(Rain | Wet=wet)", "--best", "--draw", "2")
    assert both.returncode == 2 and both.stderr == "bprog: give one of --best, --draw, not several\n"
    assert bprog("ask", SPRINKLER, "P(Rain | Wet)", "--draw", "2").stderr.startswith(
        "bprog: --draw needs a value for every Known variable; no value for: Wet")
