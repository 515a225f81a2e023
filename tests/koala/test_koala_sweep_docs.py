"""docs/koala-experiment.md's 20-seed tables are the committed sweeps' (docs/results/{realistic,ideal}/)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from koala.experiment.summary import summarize
from koala.experiment.sweep_docs import (END, PROFILES, START, SweepDocsError, current_section, replace_section,
                                         run_record, section_lines)

ROOT = Path(__file__).resolve().parent.parent.parent
RESULTS = ROOT / "docs" / "results"
FIGURE = re.compile(r"(?<![\w.])\d+\.\d+%?")


def _figures(entry: dict) -> set[str]:
    """Every way the doc may print one of a measurement's statistics (a percentage, a number to 2 places, or minutes to 1)."""
    values = [entry["mean"], entry["min"], entry["max"], entry["paper"], *(entry["ci95"] or ()),
              *(entry["prediction95"] or ())]
    return {f for v in values if v is not None for f in (f"{100 * v:.1f}%", f"{v:.2f}", f"{v:.1f}")}


def test_the_docs_sweep_tables_are_the_committed_sweeps():
    # No skip: without docs/results/ this fails, so the doc is merged only with the data it quotes.
    text = (ROOT / "docs" / "koala-experiment.md").read_text(encoding="utf-8")
    assert current_section(text) == section_lines(RESULTS)
    for profile in PROFILES:
        summary = json.loads((RESULTS / profile / "summary.json").read_text(encoding="utf-8"))
        assert summary["seeds"] == list(range(20)) and summary["sim_profile"] == profile
        # And independently of the renderer: every figure of the profile's table rows is one of its statistics.
        allowed = set().union(*(_figures(e) for e in summary["measurements"].values()))
        block = _block(current_section(text), profile)
        rows = [line for line in block if line.startswith("| ") and not line.startswith("| measurement")]
        assert len(rows) >= 10
        for row in rows:
            assert set(FIGURE.findall(row)) <= allowed, row


def _block(lines: list[str], profile: str) -> list[str]:
    starts = [k for k, line in enumerate(lines) if line.startswith("**The ")]
    ends = starts[1:] + [len(lines)]
    found = [lines[a:b] for a, b in zip(starts, ends) if lines[a].startswith(f"**The {profile} profile**")]
    assert len(found) == 1
    return found[0]


def _crafted(tmp_path: Path) -> Path:
    """docs/results/ with two three-seed sweeps whose turn-to-goal rates are 0.8, 0.9, 1.0 (and 0.5 each)."""
    for profile, rates in (("realistic", (0.8, 0.9, 1.0)), ("ideal", (0.5, 0.5, 0.5))):
        results = [{"turn_to_goal": {"900": {"success": r}}, "fig7": {"100": 0.7}} for r in rates]
        folder = tmp_path / profile
        folder.mkdir()
        (folder / "summary.json").write_text(json.dumps({"sim_profile": profile, **summarize([0, 1, 2], results, 900)}))
        (folder / "README.md").write_text(f"# {profile}\n\n- commit: `abc1234`\n- command: `koala sweep --x {profile}`\n")
    return tmp_path


def test_the_rendered_section_holds_each_profiles_statistics(tmp_path):
    lines = section_lines(_crafted(tmp_path))
    assert lines[0] == ("**The realistic profile**, 3 seeds (0–2), `docs/results/realistic/summary.json`: "
                        "`koala sweep --x realistic` at commit abc1234.")
    row = next(line for line in lines if line.startswith("| turn to a goal at 900 ms, Dir as in the paper"))
    # mean 0.9, sd 0.1, t(0.975, 2) = 4.303: interval of the mean 0.9 ± 0.248 cut at 1, prediction ± 0.497.
    assert row == ("| turn to a goal at 900 ms, Dir as in the paper | roughly 90% | 90.0% | 65.2%–100.0% | "
                   "40.3%–100.0% | 80.0% | 100.0% | the paper's 90.0% is inside the prediction interval: an "
                   "ordinary single run here |")
    assert "**The ideal profile**, 3 seeds (0–2), `docs/results/ideal/summary.json`: `koala sweep --x ideal` at " \
           "commit abc1234." in lines


def test_the_section_goes_between_the_markers_and_nothing_else_moves(tmp_path):
    text = f"before\n{START}\nold table\n{END}\nafter\n"
    updated = replace_section(text, ["new", "table"])
    assert updated == f"before\n{START}\nnew\ntable\n{END}\nafter\n"
    assert current_section(updated) == ["new", "table"] and replace_section(updated, ["new", "table"]) == updated
    with pytest.raises(SweepDocsError, match="needs one"):
        replace_section("no markers\n", ["x"])


def test_a_results_folder_without_its_run_record_is_refused(tmp_path):
    results = _crafted(tmp_path)
    (results / "ideal" / "README.md").write_text("# ideal\n\ncommand: koala sweep\n")
    with pytest.raises(SweepDocsError, match=r"ideal/README.md: no 'commit: \.\.\.' line"):
        section_lines(results)
    (results / "ideal" / "summary.json").write_text(json.dumps({"sim_profile": "realistic", "seeds": [],
                                                                "measurements": {}}))
    with pytest.raises(SweepDocsError, match="sim_profile is 'realistic', the folder says 'ideal'"):
        section_lines(results)
    assert run_record(results / "realistic" / "README.md") == {"commit": "abc1234", "command": "koala sweep --x realistic"}
