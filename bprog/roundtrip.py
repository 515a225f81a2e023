"""Saving a program read from a spec: the source text kept, only what changed rewritten.

A program read from a spec file or text carries a :class:`SourceLayout`: the
text as read, the program as it was built from it, and the ``forms:`` key each
term's form came from. :func:`spec_text` writes the program back by editing
that text, not by dumping the program afresh:

- PyYAML composes the text into its node tree (which gives every key and value
  its line and column) and scans it into tokens (whatever lies after a line's
  last token is that line's comment); nothing else is parsed, so the writer
  stays generic over sections it does not know (``constants:``, ``time:``):
  their text is kept as it is.
- A top-level section is kept, comments, blank lines, flow or block layout and
  all, when the program still has what was read from it: the same name, the
  same variables in the same order, the same terms, the same questions, the
  same ``extras`` (``map:``). A changed section is written afresh by
  :mod:`bprog.writing`, in place.
- In ``forms:``, each entry is kept while every term it gave is still the very
  form read from it. Else the entry alone is rewritten at its indentation: the
  form's ``to_spec()`` under the same key (a template key such as
  ``P(Px[i] | Dir Prox)`` becomes one entry per term it covers), the form's
  comment above it (for a learned form: which data, how many records, the
  settings), and every comment the old entry held kept: one after its key
  stays there, the others become ``#`` lines right under the key. A learned
  mark written by an earlier save (``# learned (...)`` down to the key) is
  replaced, not repeated. A form learned at load (``learn: {data: ...}``) and
  a form whose source names a file (``spec:``, ``data:``, relative to the
  source's folder) are rewritten with their numbers or real paths, so the
  saved spec loads to the same program wherever it is written.
- The ``program:`` key is added if the source had none (the name came from its
  file name, which the saved file need not share).

A program with no source (built in Python, by an operator, from a network
file or a ``compose`` spec) is written afresh by :func:`bprog.writing.dump_spec`,
and so is one whose source the editor cannot place line for line (a flow-style
document, a line break other than LF and CR LF, such as U+2028).
Either way, every term is written on one line and the result loads to the
same program (``tests/test_roundtrip.py`` compares every table).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import yaml

from .layout import SourceLayout, with_layout  # noqa: F401 (re-exported: the layout is part of this module's API)
from .writing import comment_lines, dump_spec, form_lines, header_lines, program_to_spec, scalar_text, section_lines

if TYPE_CHECKING:
    from .program import Program

FILE_KEYS = ("spec", "data")  # keys whose values name files relative to the spec's folder
MARK = "# learned ("  # the first line of a learned form's comment (bprog.learn.forms.provenance_comment)
_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
# Line breaks other than LF and CR LF (the edits keep to those): a text holding one is written afresh.
_ODD_BREAKS = re.compile("\r(?!\n)|[\x0b\x0c\x1c\x1d\x1e\x85\u2028\u2029]")


def spec_text(program: "Program", header: str = "") -> str:
    """The program as spec text: its source edited where it changed (see the module's notes), else written afresh."""
    layout = getattr(program, "layout", None)
    text = _edited(program, layout, header) if layout is not None else None
    return dump_spec(program, header) if text is None else text


@dataclass(frozen=True)
class _Edit:
    start: int  # first line replaced (0-based)
    end: int  # first line after them
    lines: tuple[str, ...]


class _Source:
    """The source text as lines, its top-level entries (key node, value node) and each line's comment."""

    def __init__(self, text: str, root: yaml.MappingNode) -> None:
        self.lines = text.splitlines(keepends=True)
        self.entries = {key.value: (key, value) for key, value in root.value}
        self.first_key_line = root.value[0][0].start_mark.line if root.value else len(self.lines)
        covered = [0] * len(self.lines)
        for token in yaml.scan(text, Loader=_LOADER):
            start, end = token.start_mark, token.end_mark
            for line in range(start.line, min(end.line, len(self.lines) - 1) + 1):
                covered[line] = max(covered[line], end.column if line == end.line else len(self.lines[line]))
        self.comments: dict[int, str] = {}
        for number, text_line in enumerate(self.lines):
            rest = text_line[covered[number]:].strip()
            if rest.startswith("#"):
                self.comments[number] = rest

    def is_comment_line(self, number: int) -> bool:
        """Whether line ``number`` holds a comment and nothing else."""
        return number in self.comments and self.lines[number].lstrip().startswith("#")

    def last_line(self, node: yaml.Node) -> int:
        """The last line holding part of ``node`` (a block collection ends with its last item)."""
        if isinstance(node, yaml.MappingNode) and not node.flow_style and node.value:
            return self.last_line(node.value[-1][1])
        if isinstance(node, yaml.SequenceNode) and not node.flow_style and node.value:
            return self.last_line(node.value[-1])
        end = node.end_mark
        line = end.line if end.column > 0 else end.line - 1
        line = min(line, len(self.lines) - 1)
        while line > node.start_mark.line and not self.lines[line].strip():
            line -= 1
        return line

    def region(self, key: yaml.Node, value: yaml.Node) -> tuple[int, int]:
        return key.start_mark.line, self.last_line(value) + 1

    def kept_comments(self, start: int, end: int, value_indent: int) -> tuple[str, list[str]]:
        """The comments of lines start..end-1: the one after the key (line ``start``), and the others as lines."""
        after_key = self.comments.get(start, "") if not self.is_comment_line(start) else ""
        rest = []
        for number in range(start + 1, end):
            if number not in self.comments:
                continue
            if self.is_comment_line(number):
                rest.append(self.lines[number].rstrip("\r\n"))
            else:
                rest.append(" " * value_indent + self.comments[number])
        return after_key, rest

    def old_mark_start(self, key_line: int) -> int:
        """The first line of a learned mark written right above ``key_line`` by an earlier save (else key_line)."""
        indent = _indent(self.lines[key_line])
        number = key_line - 1
        while number >= 0 and self.is_comment_line(number) and _indent(self.lines[number]) == indent:
            if self.lines[number].strip().startswith(MARK):
                return number
            number -= 1
        return key_line


def _indent(line: str) -> int:
    return len(line) - len(line.lstrip(" "))


def _compose(text: str) -> yaml.MappingNode | None:
    if _ODD_BREAKS.search(text):
        return None
    try:
        root = yaml.compose(text, Loader=_LOADER)
    except yaml.YAMLError:
        return None
    if not isinstance(root, yaml.MappingNode) or root.flow_style or not root.value:
        return None
    if not all(isinstance(key, yaml.ScalarNode) for key, _ in root.value):
        return None
    return root


def _edited(program: "Program", layout: SourceLayout, header: str) -> str | None:
    root = _compose(layout.text)
    if root is None:
        return None
    source = _Source(layout.text, root)
    read, spec = layout.read, program_to_spec(program)
    edits: list[_Edit] = [_Edit(0, 0, (*header_lines(header), ""))] if header else []  # then a blank line
    if "program" not in source.entries:
        edits.append(_Edit(source.first_key_line, source.first_key_line, (f"program: {scalar_text(program.name)}",)))
    elif program.name != read.name:
        edits.append(_section(source, program, spec, "program"))
    if list(program.variables.items()) != list(read.variables.items()):
        edits.append(_section(source, program, spec, "variables"))
    if [t.scope.text() for t in program.terms] != [t.scope.text() for t in read.terms]:
        edits += [_section(source, program, spec, "decomposition"), _section(source, program, spec, "forms")]
    else:
        edits += _forms(source, program, layout, spec)
    if dict(program.questions) != dict(read.questions):
        edits.append(_section(source, program, spec, "questions"))
    for key in dict.fromkeys([*read.extras, *program.extras]):
        if program.extras.get(key) != read.extras.get(key):
            edits.append(_section(source, program, spec, key))
    return _apply(source.lines, edits)


def _section(source: _Source, program: "Program", spec: dict[str, Any], key: str) -> _Edit:
    """The top-level section ``key`` written afresh in place (added at the end if the source had none)."""
    new = section_lines(program, spec, key)
    if key not in source.entries:
        return _Edit(len(source.lines), len(source.lines), tuple(new))
    key_node, value = source.entries[key]
    start, end = source.region(key_node, value)
    return _Edit(start, end, tuple(_with_comments(source, new, start, end, 2)))


def _with_comments(source: _Source, new: list[str], start: int, end: int, value_indent: int) -> list[str]:
    """``new`` (a key line, then its value's lines) with the comments of the source lines start..end-1."""
    after_key, rest = source.kept_comments(start, end, value_indent)
    if not new:
        return rest
    first = new[0] + (f"  {after_key}" if after_key else "")
    return [first] + rest + new[1:]


def _forms(source: _Source, program: "Program", layout: SourceLayout, spec: dict[str, Any]) -> list[_Edit]:
    """One edit per ``forms:`` entry whose terms changed (or the whole section if it is not a block mapping)."""
    changed = [i for i, form in enumerate(program.terms) if not _same(form, layout.read.terms[i])]
    node = source.entries.get("forms", (None, None))[1]
    if not isinstance(node, yaml.MappingNode) or node.flow_style:
        return [_section(source, program, spec, "forms")] if changed or _names_file(node) else []
    by_key: dict[str, list[int]] = {}
    for index, key in enumerate(layout.keys):
        by_key.setdefault(key, []).append(index)
    edits = []
    for key_node, value in node.value:
        indices = by_key.get(key_node.value, [])
        if not any(i in changed for i in indices) and not (indices and _names_file(value)):
            continue
        start, end = source.region(key_node, value)
        indent = key_node.start_mark.column
        value_indent = value.start_mark.column if value.start_mark.line > start else indent + 2
        new: list[str] = []
        for n, index in enumerate(indices):
            form = program.terms[index]
            lines = form_lines(form, _key_text(source, key_node, len(indices), form), indent)
            if n == 0:
                marks = len(comment_lines(getattr(form, "comment", ""), indent))
                lines = lines[:marks] + _with_comments(source, lines[marks:], start, end, value_indent)
            new += lines
        edits.append(_Edit(source.old_mark_start(start), end, tuple(new)))
    return edits


def _same(form: Any, read: Any) -> bool:
    """Whether a term still holds the form read from its entry (a form learned at load is written anew)."""
    return form is read and not getattr(form, "comment", "")


def _key_text(source: _Source, key_node: yaml.ScalarNode, terms: int, form: Any) -> str:
    """The entry's key as the source wrote it, or the term's own text for one of a template's terms."""
    if terms == 1 and "[" not in key_node.value and key_node.start_mark.line == key_node.end_mark.line:
        line = source.lines[key_node.start_mark.line]
        return line[key_node.start_mark.column:key_node.end_mark.column]
    return scalar_text(form.scope.text())


def _names_file(node: yaml.Node | None) -> bool:
    """Whether a value names a file (a ``spec:`` or ``data:`` key anywhere in it)."""
    if isinstance(node, yaml.MappingNode):
        return any((isinstance(k, yaml.ScalarNode) and k.value in FILE_KEYS) or _names_file(v) for k, v in node.value)
    if isinstance(node, yaml.SequenceNode):
        return any(_names_file(item) for item in node.value)
    return False


def _apply(lines: list[str], edits: list[_Edit]) -> str:
    """The lines with the edits made (from the last up, so that line numbers hold), in the source's line ending."""
    out = list(lines)
    newline = "\r\n" if out and out[0].endswith("\r\n") else "\n"
    if out and not out[-1].endswith(("\n", "\r")):
        out[-1] += newline
    order = sorted(range(len(edits)), key=lambda i: (edits[i].start, edits[i].end, i), reverse=True)
    for edit in (edits[i] for i in order):  # at one line, the edit made first ends on top
        out[edit.start:edit.end] = [line + newline for line in edit.lines]
    return "".join(out)
