"""The 20-seed tables of docs/koala-experiment.md, from the committed sweeps in docs/results/{realistic,ideal}/.

    .venv/bin/python bench/sweep_tables.py --write    # render them into the doc, between the markers
    .venv/bin/python bench/sweep_tables.py --check    # exit 1 if the doc's tables are not the sweeps'

Without an option, prints the lines. Each docs/results/PROFILE/ holds the sweep's summary.json and summary.md and a
README.md with a 'commit: HASH' and a 'command: koala sweep ...' line (koala.experiment.sweep_docs);
tests/koala/test_koala_sweep_docs.py checks that the doc's tables are these summaries'.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from bprog import atomic_write

from koala.experiment.sweep_docs import SweepDocsError, current_section, replace_section, section_lines

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "koala-experiment.md"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = parser.add_mutually_exclusive_group()
    mode.add_argument("--write", action="store_true", help="write the tables into docs/koala-experiment.md")
    mode.add_argument("--check", action="store_true", help="exit 1 if the doc's tables differ from the sweeps'")
    args = parser.parse_args()
    try:
        lines = section_lines(ROOT / "docs" / "results")
        text = DOC.read_text(encoding="utf-8")
        updated = replace_section(text, lines)
    except SweepDocsError as error:
        print(f"sweep_tables: {error}", file=sys.stderr)
        return 2
    if args.write:
        if updated != text:
            atomic_write(DOC, updated)
        print(f"{DOC.relative_to(ROOT)}: {'rewritten' if updated != text else 'already up to date'}")
    elif args.check:
        if current_section(text) != lines:
            print(f"{DOC.relative_to(ROOT)}: its sweep tables differ from docs/results/ (run --write)",
                  file=sys.stderr)
            return 1
    else:
        print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
