"""docs/notebooks/tour.ipynb runs in a real Jupyter kernel (extra bprog[notebook]), and shows what it says.

The kernel runs from the repository's root, as a reader would; its runtime,
IPython and matplotlib folders are the test's temporary folder, and it talks
to this process over local sockets (IPC), so it writes nowhere else.
"""

from __future__ import annotations

import base64
import re
import struct
import xml.etree.ElementTree as ET

import pytest

import bprog
from bprog.engine.oracle import enumerate_answer
from conftest import ROOT
from docrunner import repository_state
from test_display_graph import SVG
from test_display_html import answer_rows

REASON = "the notebook test needs the extra bprog[notebook] (make test installs it)"
NOTEBOOK = ROOT / "docs" / "notebooks" / "tour.ipynb"


untracked = repository_state  # every changed or untracked file of the repository


@pytest.fixture(scope="module")
def executed(tmp_path_factory):
    nbformat = pytest.importorskip("nbformat", reason=REASON)
    nbclient = pytest.importorskip("nbclient", reason=REASON)
    from traitlets.config import Config

    home = tmp_path_factory.mktemp("jupyter")
    with pytest.MonkeyPatch.context() as env:
        for name, sub in (("JUPYTER_RUNTIME_DIR", "runtime"), ("JUPYTER_DATA_DIR", "data"),
                          ("JUPYTER_CONFIG_DIR", "config"), ("IPYTHONDIR", "ipython"), ("MPLCONFIGDIR", "mpl")):
            env.setenv(name, str(home / sub))
        env.setenv("JUPYTER_PLATFORM_DIRS", "1")
        before = untracked()
        notebook = nbformat.read(NOTEBOOK, as_version=4)
        local = Config({"KernelManager": {"transport": "ipc", "ip": str(home / "kernel")}})
        client = nbclient.NotebookClient(notebook, timeout=120, kernel_name="python3", config=local,
                                         resources={"metadata": {"path": str(ROOT)}})
        client.execute()
        after = untracked()
    return notebook, before, after


def outputs(notebook, tag: str) -> list[dict]:
    cells = [c for c in notebook.cells if tag in c.get("metadata", {}).get("tags", [])]
    assert len(cells) == 1, tag
    return cells[0]["outputs"]


def html_of(notebook, tag: str) -> str:
    (html,) = [o["data"]["text/html"] for o in outputs(notebook, tag) if "text/html" in o.get("data", {})]
    return html


def svg_of(html: str) -> ET.Element:
    match = re.search(r"<svg .*?</svg>", html, re.S)
    assert match, "no inline SVG"
    return ET.fromstring(match.group(0))


def names_in(svg: ET.Element) -> set[str]:
    """Every word of the SVG's texts and tooltips."""
    words = set()
    for element in list(svg.iter(f"{SVG}text")) + list(svg.iter(f"{SVG}title")):
        words |= set(re.split(r"[\s,:()|]+", element.text or ""))
    return words


def png_outputs(notebook, tag: str) -> list[bytes]:
    return [base64.b64decode(o["data"]["image/png"]) for o in outputs(notebook, tag)
            if "image/png" in o.get("data", {})]


def test_notebook_runs_without_errors_and_writes_nothing_in_the_repository(executed):
    notebook, before, after = executed
    errors = [o for c in notebook.cells if c.cell_type == "code" for o in c["outputs"] if o["output_type"] == "error"]
    assert errors == []
    assert after == before


def test_notebook_shows_an_answer_as_an_html_table(executed):
    notebook, _, _ = executed
    caption, header, rows = answer_rows(html_of(notebook, "answer"))
    assert caption == "P(Rain | Wet=wet)" and header == ["Rain", "P", ""]
    expected = enumerate_answer(bprog.load(ROOT / "specs" / "examples" / "sprinkler.yaml"), ["Rain"], {"Wet": "wet"})
    assert [(cells, printed) for cells, printed, _ in rows] == [(["no"], f"{expected[0]:.3f}"),
                                                                (["yes"], f"{expected[1]:.3f}")]
    caption, header, rows = answer_rows(html_of(notebook, "table"))
    assert caption == "P(Rain | Wet)" and [cells for cells, _, _ in rows] == [
        ["dry", "no"], ["dry", "yes"], ["wet", "no"], ["wet", "yes"]]


@pytest.mark.parametrize("tag, spec", [("program", "specs/examples/sprinkler.yaml"),
                                       ("robot", "specs/examples/robot.yaml"),
                                       ("superposition", None)])
def test_notebook_draws_programs_as_svg_with_every_variable(executed, tag, spec):
    notebook, _, _ = executed
    if spec is None:
        maps = ROOT / "specs" / "examples" / "maps"
        program = bprog.superpose(bprog.load(maps / "obstacle.yaml"), bprog.load(maps / "light.yaml"))
    else:
        program = bprog.load(ROOT / spec)
    svg = svg_of(html_of(notebook, tag))
    assert set(program.variables) <= names_in(svg)
    labels = [t.text for t in svg.iter(f"{SVG}text") if t.get("class") == "label"]
    if tag == "robot":  # the four sensors are one node
        assert sorted(labels) == sorted(["Dir", "Prox", "Rot", "Dir_next", "Prox_next", "Px[0..3]"])
    else:
        assert sorted(labels) == sorted(program.variables)


def test_notebook_shows_a_question_as_its_plan(executed):
    notebook, _, _ = executed
    html = html_of(notebook, "question")
    plan = bprog.load(ROOT / "specs" / "examples" / "sprinkler.yaml").question(["Rain"], ["Wet"]).explain()
    assert ET.fromstring(html).find("pre").text == plan


@pytest.mark.parametrize("tag", ["bars", "heat_map"])
def test_notebook_plots_are_pngs(executed, tag):
    notebook, _, _ = executed
    (png,) = png_outputs(notebook, tag)
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and png[12:16] == b"IHDR"
    width, height = struct.unpack(">II", png[16:24])
    assert width > 200 and height > 150
