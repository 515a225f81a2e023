"""Generate ``sprinkler.csv`` next to this script: 2000 rows drawn from specs/examples/sprinkler.yaml (seeded).

    python specs/examples/data/make_sprinkler_data.py

The tables are the spec's, written out here so that the file depends on numpy's
generator only: Cloudy first, then Rain and Sprinkler given Cloudy, then Wet
given Sprinkler and Rain. docs/learning.md learns the network's structure back
from it (``bprog structure``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
ROWS = 2000
P_RAIN = {"no": 0.2, "yes": 0.8}  # P(Rain=yes | Cloudy)
P_SPRINKLER = {"no": 0.5, "yes": 0.1}  # P(Sprinkler=yes | Cloudy)
P_WET = {("no", "no"): 0.0, ("no", "yes"): 0.9, ("yes", "no"): 0.9, ("yes", "yes"): 0.99}  # (Sprinkler, Rain)


def rows(rng: np.random.Generator, n: int) -> list[tuple[str, str, str, str]]:
    out = []
    for _ in range(n):
        cloudy = "yes" if rng.random() < 0.5 else "no"
        rain = "yes" if rng.random() < P_RAIN[cloudy] else "no"
        sprinkler = "yes" if rng.random() < P_SPRINKLER[cloudy] else "no"
        wet = "wet" if rng.random() < P_WET[sprinkler, rain] else "dry"
        out.append((cloudy, rain, sprinkler, wet))
    return out


def main(folder: Path = HERE) -> None:
    lines = ["Cloudy,Rain,Sprinkler,Wet"] + [",".join(r) for r in rows(np.random.default_rng(1913), ROWS)]
    (folder / "sprinkler.csv").write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
