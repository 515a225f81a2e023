"""Notebook display: _repr_html_ of answers, tables, questions and programs; Distribution.plot."""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET

import numpy as np
import pytest

import bprog
from bprog.engine.oracle import enumerate_answer
from bprog.html import BAR_PX, ROWS_SHOWN
from bprog.plot import MissingExtraError
from conftest import SPECS
from test_display_graph import SVG

SPRINKLER = SPECS / "examples" / "sprinkler.yaml"


def parse(html: str) -> ET.Element:
    """The HTML is well-formed XML (every attribute quoted, every element closed): parse it as such."""
    return ET.fromstring(html)


def answer_rows(html: str) -> tuple[str, list[str], list[tuple[list[str], str, float]]]:
    """(caption, header, [(cells, printed P, bar width)]) of an answer table."""
    table = parse(html)
    caption = "".join(table.find("caption").itertext())
    header = [th.text or "" for th in table.find("thead").iter("th")]
    rows = []
    for tr in table.find("tbody").iter("tr"):
        tds = list(tr.iter("td"))
        if len(tds) == 1:
            rows.append(([tds[0].text], "", 0.0))
            continue
        bar = tds[-1].find("div")
        width = float(bar.get("style").split("width:")[1].rstrip("px"))
        rows.append(([td.text for td in tds[:-2]], tds[-2].text, width))
    return caption, header, rows


def test_distribution_html_is_the_answer_with_bars():
    prog = bprog.load(SPRINKLER)
    answer = prog.ask("P(Rain Sprinkler | Wet=wet)")
    caption, header, rows = answer_rows(answer._repr_html_())
    assert caption == "P(Rain Sprinkler | Wet=wet)"
    assert header == ["Rain", "Sprinkler", "P", ""]
    expected = enumerate_answer(prog, ["Rain", "Sprinkler"], {"Wet": "wet"})  # brute force, axes Rain, Sprinkler
    values = [["no", "no"], ["no", "yes"], ["yes", "no"], ["yes", "yes"]]
    assert [cells for cells, _, _ in rows] == values
    for (cells, printed, width), (r, s) in zip(rows, [(0, 0), (0, 1), (1, 0), (1, 1)]):
        assert printed == f"{expected[r, s]:.3f}"
        assert width == pytest.approx(expected[r, s] * BAR_PX, abs=0.05)


def test_a_long_answer_shows_its_most_probable_rows(write_spec):
    text = """
variables: {A: {range: [0, 59]}}
decomposition: [P(A)]
forms: {P(A): {gaussian: {mean: 20, sd: 9}}}
"""
    answer = bprog.load(write_spec(text)).ask("P(A)")
    _, _, rows = answer_rows(answer._repr_html_())
    assert rows[-1][0] == [f"... {60 - ROWS_SHOWN} less probable rows not shown"]
    shown = [int(cells[0]) for cells, _, _ in rows[:-1]]
    top = np.sort(np.argsort(-answer.probs, kind="stable")[:ROWS_SHOWN])
    assert shown == top.tolist()  # the most probable rows, in domain order
    assert min(answer.probs[shown]) >= max(np.delete(answer.probs, shown))


def test_conditional_table_html_lists_the_given_variables_first():
    prog = bprog.load(SPRINKLER)
    table = prog.ask("P(Rain | Wet)")
    caption, header, rows = answer_rows(table._repr_html_())
    assert caption == "P(Rain | Wet)"
    assert header == ["Wet", "Rain", "P", ""]
    for cells, printed, _ in rows:
        wet, rain = cells
        expected = enumerate_answer(prog, ["Rain"], {"Wet": wet})[["no", "yes"].index(rain)]
        assert printed == f"{expected:.3f}"


def test_html_escapes_labels(write_spec):
    text = """
variables: {Level: {labels: ["<5", "a&b"]}}
decomposition: [P(Level)]
forms: {P(Level): {table: [0.25, 0.75]}}
"""
    answer = bprog.load(write_spec(text)).ask("P(Level)")
    _, _, rows = answer_rows(answer._repr_html_())
    assert [(cells, printed) for cells, printed, _ in rows] == [(["<5"], "0.250"), (["a&b"], "0.750")]


def test_question_html_is_its_explanation():
    question = bprog.load(SPRINKLER).question(["Rain"], ["Wet"])
    block = parse(question._repr_html_())
    assert block.find("b").text == "P(Rain | Wet)"
    assert block.find("pre").text == question.explain()


def test_program_html_lists_variables_and_terms_and_draws_the_graph():
    prog = bprog.load(SPECS / "examples" / "maps" / "obstacle.yaml")
    page = parse(prog._repr_html_())
    tables = list(page.iter("table"))
    variables = [[td.text for td in tr.iter("td")] for tr in tables[0].find("tbody").iter("tr")]
    assert variables == [[n, v.describe(), role] for n, v, role in zip(
        prog.variables, prog.variables.values(), ["location", "action", "perception", "perception", "next"])]
    terms = [[td.text for td in tr.iter("td")] for tr in tables[1].find("tbody").iter("tr")]
    assert terms == [[t.scope.text(), t.kind] for t in prog.terms]
    svg = page.find(f".//{SVG}svg")
    names = sorted(t.text for t in svg.iter(f"{SVG}text") if t.get("class") == "label")
    assert names == sorted(prog.variables)


def test_plot_of_one_variable_is_a_bar_chart():
    from matplotlib.figure import Figure

    answer = bprog.load(SPRINKLER).ask("P(Rain | Wet=wet)")
    ax = Figure().add_subplot()
    assert answer.plot(ax) is ax
    assert [p.get_height() for p in ax.patches] == pytest.approx(answer.probs.tolist())
    assert [t.get_text() for t in ax.get_xticklabels()] == ["no", "yes"]
    assert ax.get_title() == "P(Rain | Wet=wet)" and ax.get_xlabel() == "Rain"


def test_plot_of_two_variables_is_a_heat_map():
    from matplotlib.figure import Figure

    answer = bprog.load(SPRINKLER).ask("P(Rain Sprinkler | Wet=wet)")
    ax = Figure().add_subplot()
    answer.plot(ax)
    (image,) = ax.get_images()
    assert np.array_equal(image.get_array(), answer.probs.T)  # Rain along x, Sprinkler along y
    assert (ax.get_xlabel(), ax.get_ylabel()) == ("Rain", "Sprinkler")
    assert [t.get_text() for t in ax.get_yticklabels()] == ["no", "yes"]


def test_plot_without_axes_draws_a_new_figure():
    import matplotlib.pyplot as plt

    answer = bprog.load(SPRINKLER).ask("P(Rain | Wet=wet)")
    ax = answer.plot()
    try:
        assert [p.get_height() for p in ax.patches] == pytest.approx(answer.probs.tolist())
    finally:
        plt.close(ax.figure)


def test_plot_of_three_variables_asks_for_a_marginal():
    answer = bprog.load(SPRINKLER).ask("P(Rain Sprinkler Cloudy | Wet=wet)")
    with pytest.raises(bprog.BprogError, match=r"plot draws one or two searched variables, not 3 .*marginal"):
        answer.plot()


def test_plot_without_matplotlib_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    answer = bprog.load(SPRINKLER).ask("P(Rain | Wet=wet)")
    with pytest.raises(MissingExtraError, match=r"plot needs matplotlib: install the extra bprog\[figures\]"):
        answer.plot()


def test_program_html_of_a_large_program_lists_the_first_rows_and_counts_the_rest(write_spec):
    names = [f"V{i}" for i in range(70)]
    text = ("variables:\n" + "".join(f"  {n}: [a, b]\n" for n in names)
            + "decomposition:\n" + "".join(f"  - P({n})\n" for n in names)
            + "forms:\n" + "".join(f"  P({n}): uniform\n" for n in names))
    page = parse(bprog.load(write_spec(text))._repr_html_())
    variables, terms = list(page.iter("table"))[:2]
    for table, first in ((variables, ["V0", "a, b"]), (terms, ["P(V0)", "uniform"])):
        rows = [[td.text for td in tr.iter("td")] for tr in table.find("tbody").iter("tr")]
        assert len(rows) == 61 and rows[0] == first and rows[-1][0] == "... 10 more"
    assert "".join(variables.find("caption").itertext()) == "70 variables"
