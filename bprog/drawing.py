"""The two renderers of a :class:`~bprog.graph.Layout` (SVG as text, PNG through matplotlib), and a program's HTML.

Both renderers draw the same geometry: the layout's pixels are the SVG's user
units and, times ``scale``, the PNG's pixels. The SVG is self-contained (no
ids, no stylesheet, so several can sit in one notebook page); each node is a
``<g class="node">`` whose ``data-variables`` lists its variables, with one
``<text class="label">`` and a ``<title>`` tooltip (domain, term, form).
"""

from __future__ import annotations

import io
import math
from typing import TYPE_CHECKING, Any, Literal
from xml.sax.saxutils import escape as _xml_escape, quoteattr as _xml_quoteattr

from .errors import BprogError, printable, printable_lines
from .graph import (ARROW, COUNT_W, LEGEND_H, LEGEND_TEXT, NODE_H, PAD, PLAIN_FILL, ROLE_FILL, STACK, STROKE, SWATCH,
                    Arrow, Layout, Node, layout, legend_positions, structure_of)
from .html import section_html, table_html
from .plot import require_matplotlib

if TYPE_CHECKING:
    from .program import Program

HEAD_LEN, HEAD_HALF = 8.0, 4.0
DASH = (5.0, 3.0)
RADIUS = 6.0
INLINE_NODES = 400  # a notebook shows the graph of programs with at most this many variables
ROWS_LISTED = 60  # variables listed at most in a program's HTML
MAX_PNG_NODES = 500  # nodes a PNG draws at most (see to_png); an SVG draws up to graph.MAX_NODES
MAX_PNG_PIXELS = 24_000_000  # pixels in all (about 96 MB as matplotlib draws them)
MAX_PNG_SIDE = 12_000  # pixels (matplotlib refuses images over 2**16; SVG suits huge graphs better)


def escape(text: str) -> str:
    """Text for an XML element: control characters (which XML 1.0 forbids, even as references) shown as
    escapes (:func:`bprog.errors.printable`), but the line ends of a tooltip; then ``& < >`` as entities: the
    SVG is always well-formed."""
    return _xml_escape(printable_lines(text))


def quoteattr(text: str) -> str:
    """A quoted XML attribute value, as :func:`escape`."""
    return _xml_quoteattr(printable(text))


def arrow_head(points: tuple[tuple[float, float], ...]) -> tuple[list[tuple[float, float]], list[tuple[float, float]]]:
    """The arrow's line (stopping at the head's base) and its head's three corners."""
    (x0, y0), (x1, y1) = points[-2], points[-1]
    length = math.hypot(x1 - x0, y1 - y0) or 1.0
    ux, uy = (x1 - x0) / length, (y1 - y0) / length
    bx, by = x1 - HEAD_LEN * ux, y1 - HEAD_LEN * uy
    head = [(x1, y1), (bx - HEAD_HALF * uy, by + HEAD_HALF * ux), (bx + HEAD_HALF * uy, by - HEAD_HALF * ux)]
    return list(points[:-1]) + [(bx, by)], head


def _box(node: Node) -> tuple[float, float, float, float]:
    return node.x - node.width / 2, node.y - NODE_H / 2, node.width, NODE_H


def _label_x(node: Node) -> float:
    """A family's label sits left of its count."""
    return node.x - COUNT_W / 2 if node.family else node.x


def _fill(node: Node) -> str:
    return ROLE_FILL.get(node.role or "", PLAIN_FILL)


# -- SVG ---------------------------------------------------------------------
def _pts(points: list[tuple[float, float]]) -> str:
    return " ".join(f"{x:.1f},{y:.1f}" for x, y in points)


def _rect(x: float, y: float, w: float, h: float, fill: str, dashed: bool = False, width: float = 1.2,
          radius: float = RADIUS) -> str:
    dash = f' stroke-dasharray="{DASH[0]:g} {DASH[1]:g}"' if dashed else ""
    return (f'<rect x="{x:.1f}" y="{y:.1f}" width="{w:.1f}" height="{h:.1f}" rx="{radius:g}" fill="{fill}" '
            f'stroke="{STROKE}" stroke-width="{width:g}"{dash}/>')


def _arrow_svg(arrow: Arrow) -> str:
    line, head = arrow_head(arrow.points)
    dash = f' stroke-dasharray="{DASH[0]:g} {DASH[1]:g}"' if arrow.mark == "question" else ""
    width = 1.8 if arrow.mark == "deterministic" else 1.1
    return (f'<g class="arrow" data-from={quoteattr(arrow.source)} data-to={quoteattr(arrow.target)}>'
            f'<polyline points="{_pts(line)}" fill="none" stroke="{ARROW}" stroke-width="{width:g}"{dash}/>'
            f'<polygon points="{_pts(head)}" fill="{ARROW}"/></g>')


def _node_svg(node: Node) -> str:
    x, y, w, h = _box(node)
    parts = [f'<g class="node" data-variables={quoteattr(" ".join(node.members))}>',
             f"<title>{escape(node.detail)}</title>"]
    if node.family:  # a stack of cards
        parts += [_rect(x + STACK, y - STACK, w, h, _fill(node)),
                  _rect(x + STACK / 2, y - STACK / 2, w, h, _fill(node))]
    parts.append(_rect(x, y, w, h, _fill(node), dashed=node.mark == "question"))
    if node.mark == "deterministic":
        parts.append(_rect(x + 3, y + 3, w - 6, h - 6, "none", width=0.9))
    parts.append(f'<text class="label" x="{_label_x(node):.1f}" y="{node.y + 4:.1f}" text-anchor="middle">'
                 f"{escape(node.label)}</text>")
    if node.family:
        parts.append(f'<text class="count" x="{x + w - PAD:.1f}" y="{node.y + 4:.1f}" text-anchor="end" '
                     f'font-size="10" fill="#555555">×{len(node.members)}</text>')
    parts.append("</g>")
    return "".join(parts)


def _legend_svg(lay: Layout) -> list[str]:
    out = []
    top = lay.legend_y + (LEGEND_H - SWATCH) / 2
    for what, text, x in legend_positions(lay):
        if what == "family":
            out.append(_rect(x + 3, top - 3, SWATCH, SWATCH, PLAIN_FILL, width=0.9, radius=2))
        out.append(_rect(x, top, SWATCH, SWATCH, ROLE_FILL.get(what, PLAIN_FILL), dashed=what == "question",
                         width=0.9, radius=2))
        if what == "deterministic":
            out.append(_rect(x + 2.5, top + 2.5, SWATCH - 5, SWATCH - 5, "none", width=0.8, radius=1))
        out.append(f'<text class="legend" x="{x + SWATCH + LEGEND_TEXT:.1f}" y="{top + SWATCH - 2:.1f}" font-size="11">'
                   f"{escape(text)}</text>")
    return out


def to_svg(lay: Layout) -> str:
    """The layout as a standalone SVG document."""
    w, h = lay.width, lay.height
    parts = [f'<svg xmlns="http://www.w3.org/2000/svg" class="bprog-graph" width="{w}" height="{h}" '
             f'viewBox="0 0 {w} {h}" font-family="DejaVu Sans, Verdana, sans-serif" font-size="12">',
             f"<title>{escape(lay.name)}</title>", f'<rect width="{w}" height="{h}" fill="white"/>']
    parts += [_arrow_svg(a) for a in lay.arrows]
    parts += [_node_svg(n) for n in lay.nodes]
    parts += _legend_svg(lay)
    parts.append("</svg>")
    return "\n".join(parts) + "\n"


# -- PNG ---------------------------------------------------------------------
def png_scale(lay: Layout, scale: float = 2.0) -> float:
    """``scale``, reduced so that neither side of the PNG exceeds :data:`MAX_PNG_SIDE` pixels, nor its area
    :data:`MAX_PNG_PIXELS` (matplotlib holds 4 bytes a pixel: 12,000 x 12,000 took 580 MB)."""
    return min(scale, MAX_PNG_SIDE / max(lay.width, lay.height), math.sqrt(MAX_PNG_PIXELS / (lay.width * lay.height)))


def to_png(lay: Layout, scale: float = 2.0) -> bytes:
    """The layout as PNG bytes, ``scale`` pixels per layout pixel (less for a huge graph; see :func:`png_scale`).

    Drawn by matplotlib (the extra ``figures``) on a figure of its own: no pyplot, no global state. Patches and
    lines are added as plain artists (the limits are set: add_patch's and plot's updates of them cost half the
    time). A graph of
    more than :data:`MAX_PNG_NODES` nodes is refused: it would not be legible, and matplotlib draws each of its
    artists one by one (3000 nodes took 10 s); the SVG has no such limit.
    """
    if len(lay.nodes) > MAX_PNG_NODES:
        raise BprogError(f"{lay.name}: {len(lay.nodes):,} nodes to draw; a PNG shows at most {MAX_PNG_NODES:,} "
                         "(draw it as FILE.svg: any size, in about a second for thousands of nodes)")
    require_matplotlib("a PNG drawing")
    scale = png_scale(lay, scale)
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D
    from matplotlib.patches import FancyBboxPatch, Polygon

    dpi = 100.0
    fig = Figure(figsize=(lay.width * scale / dpi, lay.height * scale / dpi), dpi=dpi, facecolor="white")
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.set_xlim(0, lay.width)
    ax.set_ylim(lay.height, 0)
    ax.set_axis_off()
    pt = scale * 72.0 / dpi  # points per layout pixel

    def box(x: float, y: float, w: float, h: float, fill: str, dashed: bool = False, width: float = 1.2,
            radius: float = RADIUS) -> None:
        ax.add_artist(FancyBboxPatch((x, y), w, h, boxstyle=f"round,pad=0,rounding_size={radius}", facecolor=fill,
                                    edgecolor=STROKE, linewidth=width * pt,
                                    linestyle=(0, (DASH[0] / width, DASH[1] / width)) if dashed else "solid"))

    for arrow in lay.arrows:
        line, head = arrow_head(arrow.points)
        width = 1.8 if arrow.mark == "deterministic" else 1.1
        style: tuple[float, tuple[float, float]] | Literal["solid"] = \
            (0, (DASH[0] / width, DASH[1] / width)) if arrow.mark == "question" else "solid"
        ax.add_artist(Line2D([p[0] for p in line], [p[1] for p in line], color=ARROW, linewidth=width * pt,
                             linestyle=style))
        ax.add_artist(Polygon(head, closed=True, facecolor=ARROW, edgecolor="none"))
    for node in lay.nodes:
        x, y, w, h = _box(node)
        if node.family:
            box(x + STACK, y - STACK, w, h, _fill(node))
            box(x + STACK / 2, y - STACK / 2, w, h, _fill(node))
        box(x, y, w, h, _fill(node), dashed=node.mark == "question")
        if node.mark == "deterministic":
            box(x + 3, y + 3, w - 6, h - 6, "none", width=0.9)
        ax.text(_label_x(node), node.y, node.label, ha="center", va="center", fontsize=12 * pt)
        if node.family:
            ax.text(x + w - PAD, node.y, f"×{len(node.members)}", ha="right", va="center", fontsize=10 * pt,
                    color="#555555")
    top = lay.legend_y + (LEGEND_H - SWATCH) / 2
    for what, text, x in legend_positions(lay):
        if what == "family":
            box(x + 3, top - 3, SWATCH, SWATCH, PLAIN_FILL, width=0.9, radius=2)
        box(x, top, SWATCH, SWATCH, ROLE_FILL.get(what, PLAIN_FILL), dashed=what == "question", width=0.9, radius=2)
        if what == "deterministic":
            box(x + 2.5, top + 2.5, SWATCH - 5, SWATCH - 5, "none", width=0.8, radius=1)
        ax.text(x + SWATCH + LEGEND_TEXT, top + SWATCH / 2, text, ha="left", va="center", fontsize=11 * pt)
    out = io.BytesIO()
    fig.savefig(out, format="png", dpi=dpi, facecolor="white", metadata={"Software": None})
    return out.getvalue()


# -- a program in a notebook ---------------------------------------------------
def program_html(program: "Program") -> str:
    """Variables (values, role), the decomposition (term, form), named questions, and the graph as inline SVG."""
    s = structure_of(program)
    names = list(program.variables)
    rows = [[n, program.variables[n].describe(), s.roles.get(n, "")] for n in names]
    header = ["variable", "values", "role"] if s.roles else ["variable", "values"]
    parts = [table_html(header, _listed([r[: len(header)] for r in rows]), f"{len(names)} variables")]
    terms = [[t.text(), t.kind] for t in s.terms]
    parts.append(table_html(["term", "form"], _listed(terms), f"decomposition: {len(terms)} terms"))
    if program.questions:
        parts.append(table_html(["question", "text"], program.questions.items(), "named questions"))
    if len(names) <= INLINE_NODES:
        picture = to_svg(layout(s))
    else:
        picture = f"<p>(graph not drawn inline: {len(names):,} variables; <code>bprog draw SPEC -o FILE.svg</code>)</p>"
    tables = "".join(parts)
    body = (f'<div style="display:flex;flex-wrap:wrap;gap:24px;align-items:flex-start">'
            f"<div>{tables}</div><div>{picture}</div></div>")
    return section_html(f"program {program.name}", body)


def _listed(rows: list[list[str]]) -> list[list[str]]:
    """The first :data:`ROWS_LISTED` rows, and a row counting the others."""
    if len(rows) <= ROWS_LISTED:
        return rows
    return rows[:ROWS_LISTED] + [[f"... {len(rows) - ROWS_LISTED} more"] + [""] * (len(rows[0]) - 1)]


def program_picture(program: "Program", suffix: str) -> Any:
    """The program's graph as SVG text (``.svg``) or PNG bytes (``.png``)."""
    lay = layout(structure_of(program))
    return to_svg(lay) if suffix == ".svg" else to_png(lay)
