"""The REPL's pictures: ``draw-graph FILE.svg|FILE.png`` (the decomposition, as ``bprog draw``) and
``plot P(Search | Known) > FILE.png|FILE.svg`` (an answer, as ``Distribution.plot``).

Files are written atomically, and only where the REPL may read (the working
folder, the folders of the specs given to it, the allowed folders), so a
script from elsewhere cannot write over the user's files.
"""

from __future__ import annotations

import io
from typing import TYPE_CHECKING

from ..commands.draw import picture_format
from ..drawing import program_picture
from ..outputs import atomic_write
from ..html import answer_title
from ..plot import plot_answer, require_matplotlib
from .complete import complete_question, path_candidates
from .render import single
from .table import Reply, ReplError

if TYPE_CHECKING:
    from .session import Session

PLOT_USAGE = "plot P(Search | Known) > FILE.png"


def draw_graph(session: "Session", args: str) -> Reply:
    """The current program's decomposition as a graph, written to an SVG or PNG file."""
    words = args.split()
    if len(words) != 1:
        raise ReplError("expected: draw-graph FILE.svg (or FILE.png)")
    path = session.typed_path(words[0], "draw-graph")
    suffix = picture_format(path, "draw-graph")
    program = session.program
    atomic_write(path, program_picture(program, suffix))
    return Reply(f"wrote {words[0]}: the graph of {program.name} "
                 f"({len(program.variables)} variables, {len(program.terms)} terms)")


def plot(session: "Session", args: str) -> Reply:
    """An answer (one or two searched variables, every Known valued) as a bar chart or heat map, to a file."""
    question, sep, target = args.rpartition(">")
    if not sep or not question.strip() or len(target.split()) != 1:
        raise ReplError(f"expected: {PLOT_USAGE}")
    path = session.typed_path(target.strip(), "plot")
    suffix = picture_format(path, "plot", png_needs_matplotlib=False)
    require_matplotlib("plot")  # an SVG plot needs it too
    answer = single(session.ask(question.strip()), "plot")
    from matplotlib.figure import Figure  # no pyplot: no global figure, no window

    figure = Figure(figsize=(6.0, 3.6) if len(answer.variables) == 1 else (6.0, 4.2))
    plot_answer(answer, figure.subplots())
    figure.tight_layout()
    picture = io.BytesIO()
    figure.savefig(picture, format=suffix[1:])
    atomic_write(path, picture.getvalue())
    return Reply(f"wrote {target.strip()}: {answer_title(answer.names, answer.known)}")


def complete_picture(session: "Session", before: str, text: str) -> list[str]:
    return path_candidates(text) if not before.strip() else []


def complete_plot(session: "Session", before: str, text: str) -> list[str]:
    if ">" in before:
        return path_candidates(text)
    return complete_question(session, before, text)
