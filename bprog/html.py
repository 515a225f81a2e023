"""HTML for notebooks: pure string functions over plain data (no bprog objects, no state).

Answers are drawn from their JSON form (:meth:`Distribution.to_json`), the
same data the command line prints as a table with bars: one column per
variable, then P with three decimals and a bar of width proportional to P.
Every name and value is escaped, so a label such as ``<b>`` shows as written.
"""

from __future__ import annotations

from typing import Any, Iterable, Mapping, Sequence

from .errors import printable_lines


def escape(text: str) -> str:
    """``&``, ``<`` and ``>`` as entities (quotes are left: cells are element text, not attributes), after
    control characters but line ends are shown as escapes (:func:`bprog.errors.printable_lines`)."""
    # the standard library's (xml.sax.saxutils pulls in urllib, http, email), imported when a page is drawn:
    # the html package loads its entity table (bprog ask prints text and needs only kept_rows from here)
    from html import escape as standard_escape

    return standard_escape(printable_lines(text), quote=False)

BAR_PX = 160  # the width of a bar of probability 1
ROWS_SHOWN = 40  # rows of an answer shown at most (the most probable), as the CLI's default --limit
_BAR_STYLE = "height:0.9em;background:#4c72b0;width:{:.1f}px"
_CELL = "padding:1px 8px;text-align:left"
_NUMBER = "padding:1px 8px;text-align:right;font-family:monospace"


def answer_title(search: Sequence[str], known: Mapping[str, Any], given: Sequence[str] = ()) -> str:
    """``P(Rain | Wet=wet)``: the question an answer answers (plain text, not escaped)."""
    right = list(given) + [f"{name}={value}" for name, value in known.items()]
    return f"P({' '.join(search)} | {' '.join(right)})" if right else f"P({' '.join(search)})"


def kept_rows(probabilities: Sequence[float], limit: int | None) -> list[int]:
    """Indices of the rows shown: all of them, or the ``limit`` most probable in their own order."""
    if limit is None or len(probabilities) <= limit:
        return list(range(len(probabilities)))
    return sorted(sorted(range(len(probabilities)), key=lambda i: -probabilities[i])[:limit])


def answer_html(data: Mapping[str, Any], limit: int | None = ROWS_SHOWN, note: str = "") -> str:
    """A table with bars from an answer's JSON form (``search``, ``known``, ``rows``: ``{name: value, "p": P}``).

    Columns that are neither searched nor ``p`` are the given (unbound Known)
    variables of a conditional table; they come first, as in its rows.
    """
    rows = data["rows"]
    names = [k for k in (rows[0] if rows else {}) if k != "p"]
    given = [n for n in names if n not in data["search"]]
    title = answer_title(data["search"], data["known"], given)
    shown = kept_rows([row["p"] for row in rows], limit)
    header = "".join(f'<th style="{_CELL}">{escape(n)}</th>' for n in names)
    header += f'<th style="{_NUMBER}">P</th><th></th>'
    body = []
    for i in shown:
        row = rows[i]
        cells = "".join(f'<td style="{_CELL}">{escape(str(row[n]))}</td>' for n in names)
        p = row["p"]
        bar = f'<div style="{_BAR_STYLE.format(max(0.0, min(1.0, p)) * BAR_PX)}"></div>'
        body.append(f'<tr>{cells}<td style="{_NUMBER}">{p:.3f}</td><td style="{_CELL}">{bar}</td></tr>')
    hidden = len(rows) - len(shown)
    if hidden:
        body.append(f'<tr><td colspan="{len(names) + 2}" style="{_CELL}">... {hidden} less probable rows '
                    "not shown</td></tr>")
    caption = escape(title) + (f" <small>({escape(note)})</small>" if note else "")
    return (f'<table class="bprog-answer"><caption style="text-align:left">{caption}</caption>'
            f"<thead><tr>{header}</tr></thead><tbody>{''.join(body)}</tbody></table>")


def table_html(header: Sequence[str], rows: Iterable[Sequence[Any]], caption: str = "") -> str:
    """A plain table of text cells (escaped)."""
    head = "".join(f'<th style="{_CELL}">{escape(str(h))}</th>' for h in header)
    body = "".join("<tr>" + "".join(f'<td style="{_CELL}">{escape(str(c))}</td>' for c in row) + "</tr>"
                   for row in rows)
    cap = f'<caption style="text-align:left">{escape(caption)}</caption>' if caption else ""
    return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def text_html(title: str, text: str) -> str:
    """A titled block of preformatted text (an explanation, a plan)."""
    return f"<div><b>{escape(title)}</b><pre>{escape(text)}</pre></div>"


def section_html(title: str, body: str) -> str:
    """A heading over already-built HTML."""
    return f"<div><b>{escape(title)}</b>{body}</div>"
