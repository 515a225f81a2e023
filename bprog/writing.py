"""Writing programs back as specs: the inverse of :mod:`bprog.spec` (which only reads).

A spec written here loads back to the same program: variables as ranges,
values or labels, the decomposition's terms one per line, each form as its
``to_spec()``, a learned form's ``comment`` (the data it was learned from, how
many records, the settings) as ``#`` lines above its entry.

This module writes a program afresh, section by section. :mod:`bprog.roundtrip`
uses the same section and entry writers to rewrite only what changed in the
source text a program was read from; :func:`bprog.roundtrip.spec_text` is what
``Program.save`` and ``bprog learn`` use. No line ever folds a scalar: a term
such as ``P(Cough | Flu Cold Covid)`` stays on one line, keys are written as
plain one-line scalars, and only flow lists of numbers wrap at :data:`WIDTH`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import yaml

from .variables import Variable
from .yamlsrc import LList, LMap, resolve_plain

if TYPE_CHECKING:
    from .forms import Form
    from .program import Program

WIDTH = 100  # where flow lists of numbers wrap
_ONE_LINE = 1 << 30  # a width no line reaches: flow style on one line


def variable_spec(var: Variable) -> Any:
    values = list(var.values)
    if var.numeric and all(isinstance(v, int) for v in values) and values == list(range(values[0], values[0] + len(values))) and len(values) > 1:
        spec: Any = {"range": [values[0], values[-1]]}
    elif var.numeric:
        spec = {"values": values}
    else:
        spec = {"labels": values}
    if var.circular:
        spec["circular"] = True
    return spec


def program_to_spec(program: "Program") -> dict[str, Any]:
    spec: dict[str, Any] = {"program": program.name}
    if program.constants:
        spec["constants"] = dict(program.constants)
    spec["variables"] = {name: variable_spec(var) for name, var in program.variables.items()}
    spec["decomposition"] = [form.scope.text() for form in program.terms]
    spec["forms"] = {form.scope.text(): form.to_spec() for form in program.terms}
    if program.questions:
        spec["questions"] = dict(program.questions)
    for key, value in program.extras.items():
        spec[key] = value
    return spec


class _Dumper(yaml.SafeDumper):
    """PyYAML's safe dumper that never folds a scalar over lines (flow collections still wrap between items)."""

    def write_plain(self, text: str, split: bool = True) -> None:
        super().write_plain(text, False)

    def write_single_quoted(self, text: str, split: bool = True) -> None:
        super().write_single_quoted(text, False)

    def write_double_quoted(self, text: str, split: bool = True) -> None:
        super().write_double_quoted(text, False)


def _represent_str(dumper: yaml.SafeDumper, value: str):
    # Quote anything a YAML 1.1 reader would take for another type (no, on, 5_12, 1e3).
    style = None
    if not isinstance(resolve_plain(value), str) or value.lower() in {"yes", "no", "on", "off", "y", "n"}:
        style = '"'
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=style)


_Dumper.add_representer(str, _represent_str)
_Dumper.add_representer(LMap, yaml.representer.SafeRepresenter.represent_dict)
_Dumper.add_representer(LList, yaml.representer.SafeRepresenter.represent_list)


def _dump(value: Any, flow: bool | None, width: int) -> str:
    text = yaml.dump(value, Dumper=_Dumper, sort_keys=False, default_flow_style=flow, width=width,
                     allow_unicode=True)
    return text[:-len("\n...\n")] if text.endswith("\n...\n") else text.rstrip("\n")


def scalar_text(value: Any) -> str:
    """A scalar (a key, a term, a name) as YAML on one line, quoted only where YAML needs it."""
    return _dump(value, False, _ONE_LINE)


def entry_lines(key_text: str, value: Any, indent: int) -> list[str]:
    """``key: value`` at ``indent``: one line if the value fits there in flow style, else a block under the key."""
    pad = " " * indent
    if not isinstance(value, (dict, list)):
        return [f"{pad}{key_text}: {scalar_text(value)}"]
    if len(repr(value)) < 2 * WIDTH:  # small enough to try one line
        flow = _dump(value, True, _ONE_LINE)
        if len(pad) + len(key_text) + 2 + len(flow) <= WIDTH:
            return [f"{pad}{key_text}: {flow}"]
    return [f"{pad}{key_text}:"] + [f"{pad}  {line}" for line in _dump(value, None, WIDTH).splitlines()]


def comment_lines(text: str, indent: int) -> list[str]:
    """``text`` as ``#`` lines at ``indent`` (an empty line of text as a bare ``#``)."""
    pad = " " * indent
    return [f"{pad}# {line}" if line else f"{pad}#" for line in text.splitlines()]


def form_lines(form: "Form", key_text: str, indent: int) -> list[str]:
    """One entry of ``forms:``: the form's comment (how it was learned) above ``key: to_spec()``."""
    return comment_lines(getattr(form, "comment", ""), indent) + entry_lines(key_text, form.to_spec(), indent)


def section_lines(program: "Program", spec: dict[str, Any], key: str) -> list[str]:
    """The top-level section ``key`` of the program (``spec`` is its ``program_to_spec``) written afresh
    ([] if the program has none)."""
    if key not in spec:
        return []
    if key == "decomposition":
        return ["decomposition:"] + [f"  - {scalar_text(term)}" for term in spec[key]]
    if key == "forms":
        return ["forms:"] + [line for form in program.terms for line in form_lines(form, scalar_text(form.scope.text()), 2)]
    value = spec[key]
    if isinstance(value, dict) and value:
        return [f"{key}:"] + [line for name, item in value.items() for line in entry_lines(scalar_text(name), item, 2)]
    return entry_lines(key, value, 0)


def header_lines(header: str) -> list[str]:
    return comment_lines(header, 0)


def dump_spec(program: "Program", header: str = "") -> str:
    """The program written afresh as a spec (``header`` as ``#`` lines on top); see :func:`bprog.roundtrip.spec_text`
    for a program read from a spec, which keeps the source's comments and layout."""
    lines = header_lines(header)
    spec = program_to_spec(program)
    for key in spec:
        lines += section_lines(program, spec, key)
    return "".join(f"{line}\n" for line in lines)
