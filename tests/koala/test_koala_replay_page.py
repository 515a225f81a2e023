"""The replay page of koala view, in a real headless Chromium (installed by tests/browser.py when missing),
opened from file:// with no network: the step the URL selects, its 16 readings against the recording, the
arena as SVG, nothing fetched from outside, a screenshot that is not blank; and a map behaviour's belief and
P(Rot) against the ones recorded at that step."""

from __future__ import annotations

import re
from html.parser import HTMLParser

import pytest
from PIL import Image

from browser import chromium, render, screenshot
from koala.cli import main
from koala.mcap_log import read_mcap


class Elements(HTMLParser):
    """Every element's attributes and its text (the text directly inside it), in document order."""

    def __init__(self, markup: str) -> None:
        super().__init__()
        self.found: list[tuple[str, dict[str, str], list[str]]] = []
        self._open: list[int] = []
        self.feed(markup)

    def handle_starttag(self, tag, attrs):
        self.found.append((tag, dict(attrs), []))
        if tag not in ("line", "polyline", "polygon", "circle", "input", "meta", "br", "rect"):
            self._open.append(len(self.found) - 1)

    def handle_endtag(self, tag):
        for k in range(len(self._open) - 1, -1, -1):
            if self.found[self._open[k]][0] == tag:
                del self._open[k:]
                break

    def handle_data(self, data):
        if self._open:
            self.found[self._open[-1]][2].append(data)

    def where(self, attribute: str) -> dict[str, tuple[str, dict[str, str], str]]:
        return {a[attribute]: (tag, a, "".join(text)) for tag, a, text in self.found if attribute in a}

    def tags(self, tag: str) -> list[dict[str, str]]:
        return [a for t, a, _ in self.found if t == tag]


@pytest.fixture(scope="module")
def browser():
    return chromium()


@pytest.fixture(scope="module")
def random_page(tmp_path_factory):
    folder = tmp_path_factory.mktemp("page")
    assert main(["run", "random", "--sim", "--steps", "300", "--seed", "1", "--out", str(folder / "run.mcap")]) == 0
    assert main(["view", str(folder / "run.mcap"), "-o", str(folder / "run.html")]) == 0
    return folder


def test_the_page_at_step_120_shows_that_steps_readings_and_the_arena(browser, random_page):
    run = read_mcap((random_page / "run.mcap").read_bytes(), "run.mcap")
    dom = Elements(render(browser, random_page / "run.html", "#step=120"))
    step = dom.where("data-step")
    assert list(step) == ["120"] and step["120"][2] == "120"
    readings = dom.where("data-sensor")
    shown = [int(readings[str(i)][2]) for i in range(16)]
    assert shown == [run.records[120][f"px{i}"] for i in range(16)]
    assert all(shown != [run.records[k][f"px{i}"] for i in range(16)] for k in (119, 121))  # not a neighbour's
    svg = [a for a in dom.tags("svg") if a.get("id") == "arena"]
    walls = [a for a in dom.tags("line") if a.get("class") == "wall"]
    assert svg and [(float(w["x1"]), float(w["y1"]), float(w["x2"]), float(w["y2"])) for w in walls] == \
        [(-3.0, -0.0, 3.0, -0.0)]  # the single wall, y drawn downwards
    robot = [a for a in dom.tags("g") if a.get("id") == "robot"][0]["transform"]
    x, minus_y, degrees = map(float, re.match(r"translate\(([-\d.]+),([-\d.]+)\) rotate\(([-\d.]+)\)", robot).groups())
    record = run.records[120]
    assert (x, -minus_y) == pytest.approx((record["x"], record["y"]), abs=1e-4)
    assert degrees == pytest.approx(-record["heading"] * 180 / 3.141592653589793, abs=1e-3)
    assert len([a for a in dom.tags("line") if "data-ray" in a]) == 16
    assert [a for a in dom.tags("input") if a.get("id") == "slider"][0]["max"] == "299"


def test_play_moves_through_the_steps_ten_a_second(browser, random_page):
    run = read_mcap((random_page / "run.mcap").read_bytes(), "run.mcap")
    dom = Elements(render(browser, random_page / "run.html", "#step=100&play", budget_ms=1000))
    [(shown, (_, _, text))] = dom.where("data-step").items()
    assert 108 <= int(shown) <= 110 and text == shown  # one step per 100 ms of the page's (virtual) time
    readings = dom.where("data-sensor")
    assert [int(readings[str(i)][2]) for i in range(16)] == [run.records[int(shown)][f"px{i}"] for i in range(16)]


def test_a_logs_text_is_shown_as_text_not_markup(browser, random_page, tmp_path, capsys):
    assert main(["convert", str(random_page / "run.mcap"), str(tmp_path / "run.csv")]) == 0
    header, *rows = (tmp_path / "run.csv").read_text().splitlines()
    hostile = '<img src=x onerror="document.title=1">'
    quoted = hostile.replace('"', '""')
    (tmp_path / "hostile.csv").write_text("\n".join([header + ',"note ""<b>"""', *(f'{row},"{quoted}"' for row in rows)]))
    assert main(["view", str(tmp_path / "hostile.csv"), "-o", str(tmp_path / "hostile.html")]) == 0
    dom = Elements(render(browser, tmp_path / "hostile.html", "#step=3"))
    assert dom.where("data-column")['note "<b>"'][2] == hostile and not dom.tags("img") and not dom.tags("b")


def test_the_page_needs_nothing_from_outside(random_page):
    text = (random_page / "run.html").read_text()
    assert not re.search(r"(?i)\b(?:https?|ftp|wss?|file):", text)
    assert not re.search(r"(?i)<(?:link|img|iframe|object|embed)\b|\bsrc\s*=|@import|url\(", text)


def test_a_screenshot_of_the_page_is_not_blank(browser, random_page):
    png = screenshot(browser, random_page / "run.html", random_page / "shot.png", "#step=120")
    with Image.open(png) as image:
        pixels = image.convert("RGB")
        colours = pixels.getcolors(maxcolors=1 << 20)
        size = pixels.size[0] * pixels.size[1]
    assert len(colours) > 50  # text, the wall, the robot, its rays and the bars, antialiased
    background = max(colours)[0]
    assert size - background > 0.05 * size  # more than a twentieth of the page is drawn


def test_a_map_behaviours_page_shows_the_recorded_belief_and_decision(browser, tmp_path, learned_koala):
    learned_koala["plain"].save(tmp_path / "map.yaml")
    assert main(["run", "obstacle_avoidance", "--sim", "--steps", "60", "--seed", "6", "--map",
                 str(tmp_path / "map.yaml"), "--out", str(tmp_path / "oa.mcap")]) == 0
    assert main(["view", str(tmp_path / "oa.mcap"), "-o", str(tmp_path / "oa.html")]) == 0
    run = read_mcap((tmp_path / "oa.mcap").read_bytes(), "oa.mcap")
    differs = lambda k: all(run.beliefs[k] != run.beliefs[j] for j in (k - 1, k + 1))  # noqa: E731
    chosen = next(k for k in range(30, 59) if differs(k))  # a step the page cannot show by showing a neighbour
    dom = Elements(render(browser, tmp_path / "oa.html", f"#step={chosen}"))
    belief, decision = run.beliefs[chosen], run.decisions[chosen]
    cells = dom.where("data-cell")
    names = [f"Dir={d},Prox={p}" for d in belief["values"][0] for p in belief["values"][1]]
    assert sorted(cells) == sorted(names)
    assert [float(cells[name][1]["data-p"]) for name in names] == belief["probabilities"]
    bars = dom.where("data-action")
    assert [float(bars[str(v)][1]["data-p"]) for v in decision["values"][0]] == decision["probabilities"]
    taken = [text for tag, a, text in dom.found if tag == "text" and "(taken)" in "".join(text)]
    assert len(taken) == 1 and f"Rot={decision['chosen']}:" in "".join(taken[0])
