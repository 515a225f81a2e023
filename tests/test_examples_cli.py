"""``bprog examples`` and the shipped folders (bprog.shipped): in a checkout they are the repository's files,
in an installed package its package data; ``copy`` writes a spec and exactly the files it reads."""

from __future__ import annotations

import json
import sys

import pytest

import bprog
from bprog.cli import main
from bprog.shipped import EXAMPLES, NOTEBOOKS, Shipped
from conftest import ROOT, SPECS


def test_in_a_checkout_the_shipped_folders_are_the_repositorys():
    from koala.behaviours.spec import SHIPPED_SPECS

    assert EXAMPLES.folder() == SPECS / "examples"
    assert NOTEBOOKS.folder() == ROOT / "docs" / "notebooks"
    assert SHIPPED_SPECS == SPECS / "koala"


def test_a_package_that_carries_the_data_is_read_before_the_checkout(tmp_path, monkeypatch):
    package = tmp_path / "site" / "shipper"
    (package / "_data").mkdir(parents=True)
    (package / "__init__.py").write_text("")
    (tmp_path / "site" / "specs" / "here").mkdir(parents=True)
    monkeypatch.syspath_prepend(str(tmp_path / "site"))
    shipped = Shipped("shipper", "_data", "specs/here")
    assert shipped.folder() == (package / "_data").resolve()
    (package / "_data").rmdir()  # an editable install: no data in the package, the checkout's folder
    assert shipped.folder() == (tmp_path / "site" / "specs" / "here").resolve()
    sys.modules.pop("shipper", None)


def test_list_names_every_spec_and_the_tour(capsys):
    assert main(["examples", "list"]) == 0
    names = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    specs = sorted(p.relative_to(SPECS / "examples").with_suffix("").as_posix()
                   for p in (SPECS / "examples").rglob("*.yaml"))
    assert names == [*specs, "tour"] and "maps/both" in names and "sprinkler" in names


def test_copy_writes_the_spec_and_the_files_it_reads(tmp_path, capsys):
    assert main(["examples", "copy", "robot", str(tmp_path / "r")]) == 0
    assert sorted(p.relative_to(tmp_path / "r").as_posix() for p in (tmp_path / "r").rglob("*") if p.is_file()) \
        == ["data/sensor.csv", "robot.yaml"]
    assert (tmp_path / "r" / "data" / "sensor.csv").read_bytes() == (SPECS / "examples/data/sensor.csv").read_bytes()
    assert main(["examples", "copy", "maps/both", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.glob("*.yaml")) == ["both.yaml", "light.yaml", "obstacle.yaml"]
    question = "P(Rot | Obs=near Light=side Obs_next=far Light_next=ahead)"
    copied, shipped = bprog.load(tmp_path / "both.yaml"), bprog.load(SPECS / "examples/maps/both.yaml")
    assert (copied.ask(question).probs == shipped.ask(question).probs).all()


def test_the_copied_sprinkler_gives_the_documented_answer(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["examples", "copy", "sprinkler", "."]) == 0
    capsys.readouterr()
    assert main(["ask", "sprinkler.yaml", "P(Rain | Wet=wet)", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert [round(r["p"], 3) for r in rows] == [0.292, 0.708]  # the README's table


def test_the_tour_comes_with_every_spec_its_cells_open(tmp_path):
    assert main(["examples", "copy", "tour", str(tmp_path)]) == 0
    cells = json.loads((tmp_path / "tour.ipynb").read_text())["cells"]
    code = "".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
    opened = {part.split('"')[0] for part in code.split('"specs/')[1:]}
    assert {"examples/sprinkler.yaml", "examples/robot.yaml", "examples/maps/light.yaml"} <= opened
    assert all((tmp_path / "specs" / name).is_file() for name in opened), opened


def test_copy_over_an_existing_file_writes_nothing(tmp_path, capsys):
    (tmp_path / "robot.yaml").write_text("mine")
    assert main(["examples", "copy", "robot", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "already exists" in err and "robot.yaml" in err and "nothing was copied" in err
    assert (tmp_path / "robot.yaml").read_text() == "mine" and not (tmp_path / "data").exists()


@pytest.mark.parametrize("name", ["nope", "../sprinkler", "data/sensor"])
def test_an_unknown_name_is_one_line_with_the_choices(tmp_path, capsys, name):
    assert main(["examples", "copy", name, str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"no example {name!r}" in err and "sprinkler" in err and "tour" in err
    assert list(tmp_path.iterdir()) == []
