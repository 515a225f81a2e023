"""Writing programs back as specs: the inverse of :mod:`bprog.spec` (which only reads).

A saved spec loads back to the same program: variables as ranges, values or
labels, the decomposition's terms one per line, each form as its ``to_spec()``,
a learned form's comment as ``#`` lines above its entry.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import yaml

from .variables import Variable
from .yamlsrc import LList, LMap, resolve_plain

if TYPE_CHECKING:
    from .program import Program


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
    pass


def _represent_str(dumper: yaml.SafeDumper, value: str):
    # Quote anything a YAML 1.1 reader would take for another type (no, on, 5_12, 1e3).
    style = None
    if not isinstance(resolve_plain(value), str) or value.lower() in {"yes", "no", "on", "off", "y", "n"}:
        style = '"'
    return dumper.represent_scalar("tag:yaml.org,2002:str", value, style=style)


_Dumper.add_representer(str, _represent_str)
_Dumper.add_representer(LMap, yaml.representer.SafeRepresenter.represent_dict)
_Dumper.add_representer(LList, yaml.representer.SafeRepresenter.represent_list)


def dump_spec(program: "Program", header: str = "") -> str:
    body = yaml.dump(program_to_spec(program), Dumper=_Dumper, sort_keys=False, default_flow_style=None, width=100)
    lines = "".join(f"# {line}\n" if line else "#\n" for line in header.splitlines())
    return lines + _with_form_comments(body, program)


def _with_form_comments(body: str, program: "Program") -> str:
    """A form's ``comment`` (e.g. how it was learned) written as # lines above its entry in ``forms:``."""
    comments = [getattr(form, "comment", "") for form in program.terms]
    if not any(comments):
        return body
    out, entry, in_forms = [], 0, False
    for line in body.splitlines(keepends=True):
        if not line.startswith(" "):
            in_forms = line.startswith("forms:")
        elif in_forms and line[2:3] not in ("", " ", "\n") and entry < len(comments):
            out += [f"  # {text}\n" if text else "  #\n" for text in comments[entry].splitlines()]
            entry += 1
        out.append(line)
    return "".join(out)
