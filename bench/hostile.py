"""Peak memory and time of the worst hostile inputs (issue 12), each in its own limited child process.

Run by hand: ``.venv/bin/python bench/hostile.py``. The inputs are those of
``tests/hostile_corpus.py`` and ``tests/hostile_budget_corpus.py`` (issue 24)
at bprog's default limits (a few megabytes each at most); each runs as
``bprog ...`` in a child under a 1 GiB address-space limit
(``tests/sandbox.py``), which reports its own peak resident memory (its
``VmHWM``) and wall time. The acceptance of issue 12: every one answers
or refuses within 1 GB and 10 s.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import hostile_budget_corpus  # noqa: E402
import hostile_corpus  # noqa: E402
from sandbox import run_limited  # noqa: E402


def main() -> int:
    with tempfile.TemporaryDirectory(prefix="bprog-hostile-") as folder:
        cases = hostile_corpus.build(Path(folder)) + hostile_budget_corpus.build(Path(folder) / "budgets")
        print(f"{'input':<48} {'status':>6} {'peak MB':>8} {'seconds':>8}  message")
        worst_mb = worst_s = 0.0
        for case in cases:
            run = run_limited(case.argv, Path(folder), stdin=case.stdin)
            mb, seconds = run.peak_kb / 1024, run.seconds
            worst_mb, worst_s = max(worst_mb, mb), max(worst_s, seconds)
            message = (run.err.strip().splitlines() or [""])[-1]
            print(f"{case.name:<48} {run.status:>6} {mb:>8.0f} {seconds:>8.2f}  {message[:90]}")
        print(f"worst: {worst_mb:.0f} MB, {worst_s:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
