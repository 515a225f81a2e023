"""docs/koala.md's section on recordings (MCAP for Foxglove, the replay page): its commands print what it
shows and its Python example holds. The rest of docs/koala.md shows the API without running it, so only
this section is run: the doc's other lines are blanked, which keeps every example's line number."""

from __future__ import annotations

from conftest import ROOT
from docrunner import run_doc

SECTION = "## Recordings: MCAP for Foxglove, and a replay page"


def test_the_recordings_section_of_docs_koala_md_runs(tmp_path):
    lines = (ROOT / "docs" / "koala.md").read_text().splitlines(keepends=True)
    start = next(k for k, line in enumerate(lines) if line.strip() == SECTION)
    end = next(k for k in range(start + 1, len(lines)) if lines[k].startswith("## "))
    section = ["\n"] * start + lines[start:end] + ["\n"] * (len(lines) - end)
    doc = tmp_path / "doc" / "koala.md"
    doc.parent.mkdir()
    doc.write_text("".join(section))
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    assert run_doc(doc, scratch) == 6  # 5 commands, 1 Python example
