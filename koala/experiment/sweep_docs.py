"""The 20-seed tables of docs/koala-experiment.md, rendered from the committed sweeps under docs/results/.

Each profile's folder, ``docs/results/PROFILE/``, holds a ``koala sweep``'s ``summary.json`` and ``summary.md`` and
a ``README.md`` naming the run: a line ``commit: HASH`` and a line ``command: koala sweep ...`` (either may be a
list item, the value may be in backquotes; a ``machine: ...`` line is quoted too when there is one).
:func:`section_lines` is what docs/koala-experiment.md holds between :data:`START` and :data:`END`: per profile,
where its figures come from, summary.md's headline table (:func:`koala.experiment.summary.headline_table`) and its
seed-by-seed differences. ``bench/sweep_tables.py`` writes or checks it; a test checks the doc against the data.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from koala.experiment.config import ExperimentConfig
from koala.experiment.summary import difference_lines, headline_table

PROFILES = ("realistic", "ideal")
START = "<!-- sweep tables: docs/results/{realistic,ideal}/summary.json -->"
END = "<!-- end of sweep tables -->"
_FIELD = re.compile(r"^\s*(?:[-*]\s+)?(commit|command|machine)\s*:\s*`?(.+?)`?\s*$", re.IGNORECASE | re.MULTILINE)


class SweepDocsError(ValueError):
    """A committed sweep that cannot be rendered: missing, or not the profile its folder names."""


def run_record(readme: Path) -> dict[str, str]:
    """The ``commit``, ``command`` (required) and ``machine`` (optional) lines of a results folder's README.md."""
    if not readme.is_file():
        raise SweepDocsError(f"{readme}: missing (it names the run: a 'commit: HASH' and a 'command: ...' line)")
    found = {name.lower(): value for name, value in _FIELD.findall(readme.read_text(encoding="utf-8"))}
    missing = [name for name in ("commit", "command") if name not in found]
    if missing:
        raise SweepDocsError(f"{readme}: no {' and no '.join(repr(n + ': ...') for n in missing)} line")
    return found


def load_summary(folder: Path, profile: str) -> dict[str, Any]:
    """A profile's summary.json, checked to be that profile's."""
    path = folder / "summary.json"
    if not path.is_file():
        raise SweepDocsError(f"{path}: missing (copy the {profile} sweep's summary.json and summary.md there)")
    summary = json.loads(path.read_text(encoding="utf-8"))
    if summary.get("sim_profile") != profile:
        raise SweepDocsError(f"{path}: sim_profile is {summary.get('sim_profile')!r}, the folder says {profile!r}")
    return summary


def profile_lines(profile: str, summary: Mapping[str, Any], record: Mapping[str, str], main_dt: int) -> list[str]:
    """One profile's block: where the figures come from, the headline table, the seed-by-seed differences."""
    m = summary["measurements"]
    if f"turn_to_goal.{main_dt}.success" not in m:
        raise SweepDocsError(f"docs/results/{profile}/summary.json: no turn_to_goal.{main_dt}.success")
    seeds = summary["seeds"]
    machine = f", on {record['machine']}" if "machine" in record else ""
    return [f"**The {profile} profile**, {len(seeds)} seeds ({min(seeds)}–{max(seeds)}), "
            f"`docs/results/{profile}/summary.json`: `{record['command']}` at commit {record['commit']}{machine}.",
            "", *headline_table(m, main_dt), "", "Seed by seed:", "", *difference_lines(m, main_dt)]


def section_lines(results: Path, main_dt: int = ExperimentConfig().main_dt_ms) -> list[str]:
    """Everything between the markers: every profile's block, from ``results/PROFILE/``."""
    lines: list[str] = []
    for profile in PROFILES:
        folder = results / profile
        block = profile_lines(profile, load_summary(folder, profile), run_record(folder / "README.md"), main_dt)
        lines += [*([""] if lines else []), *block]
    return lines


def replace_section(text: str, lines: list[str], where: str = "docs/koala-experiment.md") -> str:
    """``text`` with the lines between :data:`START` and :data:`END` replaced by ``lines``."""
    if text.count(START) != 1 or text.count(END) != 1 or text.index(START) > text.index(END):
        raise SweepDocsError(f"{where}: needs one {START!r} line, then one {END!r} line")
    head, rest = text.split(START + "\n", 1)
    _, tail = rest.split(END, 1)
    return f"{head}{START}\n" + "\n".join(lines) + f"\n{END}{tail}"


def current_section(text: str) -> list[str]:
    """The lines the doc holds between the markers now."""
    return text.split(START + "\n", 1)[1].split(END, 1)[0].rstrip("\n").split("\n")
