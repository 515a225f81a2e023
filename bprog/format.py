"""Text rendering of answers: aligned tables with bars, shared by the CLI and the REPL.

Every cell and header goes through :func:`bprog.errors.printable`: a label
with ESC, BEL, CR or a newline is shown escaped, so it can neither drive the
terminal nor forge a row.
"""

from __future__ import annotations

from typing import Any, Sequence

from .distribution import ConditionalTable, Distribution
from .errors import printable
from .html import kept_rows

BAR_WIDTH = 20
_EIGHTHS = " ▏▎▍▌▋▊▉"


def bar(p: float, width: int = BAR_WIDTH) -> str:
    """A horizontal bar of ``p * width`` characters, in eighths of a character."""
    eighths = int(round(max(0.0, min(1.0, p)) * width * 8))
    full, rest = divmod(eighths, 8)
    return "█" * full + (_EIGHTHS[rest] if rest else "")


def render_rows(header: list[str], rows: list[tuple[list[Any], float]], limit: int | None = None) -> str:
    """Columns of values, then P with three decimals and a bar; most probable rows kept if ``limit``."""
    shown = [rows[i] for i in kept_rows([p for _, p in rows], limit)]
    hidden = len(rows) - len(shown)
    header = [printable(str(h)) for h in header]
    cells = [[printable(str(v)) for v in values] for values, _ in shown]
    widths = [max([len(h)] + [len(c[i]) for c in cells]) for i, h in enumerate(header)]
    lines = ["   ".join(h.ljust(w) for h, w in zip(header, widths)) + "   P"]
    for (values, p), c in zip(shown, cells):
        lines.append("   ".join(x.ljust(w) for x, w in zip(c, widths)) + f"   {p:.3f}  {bar(p)}".rstrip())
    if hidden:
        lines.append(f"... {hidden} less probable rows not shown")
    return "\n".join(lines)


def render(answer: Distribution | ConditionalTable, limit: int | None = 40) -> str:
    data = answer.to_json()
    names = [k for k in (data["rows"][0] if data["rows"] else {}) if k != "p"]
    rows = [([row[n] for n in names if n != "stderr"], row["p"]) for row in data["rows"]]
    text = render_rows([n for n in names if n != "stderr"], rows, limit)
    quality = answer.quality() if isinstance(answer, Distribution) else ""
    return f"{text}\n({quality})" if quality else text


def columns(rows: Sequence[Sequence[str]], header: Sequence[str] | None = None) -> str:
    """Left-aligned columns three spaces apart, trailing spaces trimmed."""
    table = [[printable(str(h)) for h in header]] if header else []
    table += [[printable(str(cell)) for cell in row] for row in rows]
    if not table:
        return ""
    widths = [max(len(row[i]) for row in table if i < len(row)) for i in range(max(map(len, table)))]
    return "\n".join("   ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip() for row in table)
