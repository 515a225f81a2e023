"""The renderer of docs/koala-experiment.md's 20-seed tables from committed sweeps (docs/results/{realistic,ideal}/),
on made-up summaries. The test that the doc quotes the committed sweeps comes with the sweeps themselves (issue 28,
item 7: not yet run)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from koala.experiment.summary import summarize
from koala.experiment.sweep_docs import (END, START, SweepDocsError, current_section, replace_section,
                                         run_record, section_lines)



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
