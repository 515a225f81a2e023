"""Reproducible installs (issue 12, class 8): make test installs exactly the pinned versions, every time.

A fresh clone once failed where the machine that last ran the tests passed, because ``hypothesis>=6``
was unpinned. constraints.txt now pins every package the Makefile installs; these tests fail if a
dependency is added without a pin, if the Makefile stops using the pins, or if the environment the
tests run in is not the pinned one.
"""

from __future__ import annotations

import re
import tomllib
from importlib import metadata

from conftest import ROOT

PIN = re.compile(r"^([A-Za-z0-9][A-Za-z0-9._-]*)==([A-Za-z0-9.+!_-]+)$")


def normal(name: str) -> str:
    return re.sub(r"[-_.]+", "-", name).lower()


def pins() -> dict[str, str]:
    out = {}
    for line in (ROOT / "constraints.txt").read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        match = PIN.match(line.strip())
        assert match, f"constraints.txt: {line!r} is not an exact pin NAME==VERSION"
        out[normal(match[1])] = match[2]
    return out


def requirements() -> list[str]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = list(project["dependencies"])
    for extra in project["optional-dependencies"].values():
        names += extra
    return [normal(re.split(r"[<>=!~;\[ ]", r, maxsplit=1)[0]) for r in names]


def test_every_dependency_and_extra_is_pinned_exactly():
    pinned = pins()
    missing = [name for name in requirements() if name not in pinned]
    assert not missing, f"not pinned in constraints.txt: {missing} (run make constraints)"
    assert "hypothesis" in pinned and "pytest" in pinned and "pip" in pinned


def test_the_makefile_installs_with_the_pins_and_can_regenerate_them():
    makefile = (ROOT / "Makefile").read_text()
    assert "PIN := -c constraints.txt" in makefile
    installs = [line for line in makefile.splitlines() if "pip install" in line and "constraints-venv" not in line]
    assert installs and all("$(PIN)" in line for line in installs), installs
    assert re.search(r"^constraints:", makefile, re.M) and "pip freeze --exclude bprog" in makefile


def test_the_tests_run_with_the_pinned_versions():
    installed = {normal(d.metadata["Name"]): d.version for d in metadata.distributions()}
    wrong = {name: (installed[name], version) for name, version in pins().items()
             if name in installed and installed[name] != version}
    assert not wrong, f"installed (found, pinned): {wrong}; rebuild .venv with make test"
    for name in requirements():
        assert name in installed, f"{name} is not installed"
