"""Spec files made by an operator: ``compose:`` documents, loaded as ordinary programs.

::

    program: avoid_and_seek
    compose:
      superposition:
        - proximity.yaml
        - {spec: light.yaml, rename: {Dir: LightDir, Dir_next: LightDir_next}}
      joint_prediction: {form: table, data: both.csv}   # optional: one learned prediction term
      behaviours: {seek: {goal: {LightDir_next: 0}}}     # optional: named joint goals

    program: places
    compose:
      abstraction: {corner: corner.yaml, wall: wall.yaml}   # place: spec (or a list: places are the names)
      behaviours: {to_wall: {map: corner, goal: {Dir_next: 0}}}
      location: Place                                       # optional, as are action, observe, prediction
      prediction: {form: table, data: transitions.csv}

Files are relative to the compose spec. A compose spec may also hold
``program`` and ``questions``; its variables, terms and roles come from the operator.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..errors import BprogError, SpecError, shown, shown_name
from ..forms.base import BuildContext
from ..program import Program
from ..yamlsrc import line_of
from .abstraction import abstraction_of
from .parts import Part, part_of
from .subquestion import load_other
from .superposition import superposition_of

if TYPE_CHECKING:
    from ..spec import SpecReader

DOC_KEYS = ("program", "compose", "questions")
OPERATORS = {"superposition": ("joint_prediction", "behaviours"),
             "abstraction": ("behaviours", "location", "action", "observe", "prediction")}


def read_compose(reader: "SpecReader") -> Program:
    doc = reader.doc
    for key in doc:
        if key not in DOC_KEYS:
            raise reader.fail(f"a compose spec has the keys {', '.join(DOC_KEYS)} (its variables, terms and roles "
                              f"come from the operator); unknown key {shown_name(key)}", doc.line_of(key))
    raw, line = doc["compose"], doc.line_of("compose")
    name = doc.get("program")
    if name is not None and not isinstance(name, str):
        raise reader.fail("program: the name must be a string", doc.line_of("program"))
    operator = _operator(raw, reader, line)
    options = {k: v for k, v in raw.items() if k != operator}
    _check_options(options, reader, raw)
    ctx = reader.context(line)
    try:
        if operator == "superposition":
            parts = _parts(raw[operator], reader, ctx)
            program = superposition_of(parts, name, options.get("joint_prediction"), options.get("behaviours"),
                                       ctx=ctx, source=reader.source)
        else:
            parts, places = _abstraction_parts(raw[operator], reader, ctx)
            settings = {k: options[k] for k in ("location", "action", "observe", "prediction") if k in options}
            program = abstraction_of(parts, options.get("behaviours"), name=name, places=places, ctx=ctx,
                                     source=reader.source, **settings)
    except SpecError:
        raise
    except BprogError as exc:
        raise reader.fail(f"compose: {exc}", line) from None
    if "questions" in doc:
        extra = reader.read_questions(doc["questions"] or {}, dict(program.variables), doc.line_of("questions"))
        program = program.replace_terms({}, questions={**program.questions, **extra})
    return program


def _operator(raw: Any, reader: "SpecReader", line: int) -> str:
    example = "compose: {superposition: [a.yaml, b.yaml]} or compose: {abstraction: [a.yaml, b.yaml]}"
    if not isinstance(raw, dict):
        raise reader.fail(f"compose: expected a mapping like {example}", line)
    found = [k for k in raw if k in OPERATORS]
    if len(found) != 1:
        raise reader.fail(f"compose: give exactly one operator ({', '.join(OPERATORS)})"
                          + (f", got {', '.join(found)}" if found else f", like {example}"), line)
    operator = found[0]
    for key in raw:
        if key != operator and key not in OPERATORS[operator]:
            valid = ", ".join(OPERATORS[operator])
            raise reader.fail(f"compose: unknown option {shown_name(key)} for the {operator}; valid: {valid}",
                              line_of(raw, key))
    return operator


def _check_options(options: dict[str, Any], reader: "SpecReader", raw: Any) -> None:
    """The options' types (their values are checked by the operators)."""
    expected: dict[str, tuple[type | tuple[type, ...], str]] = {"location": (str, "a variable name"), "action": (str, "a variable name"),
                "observe": (list, "a list of roles"), "prediction": (dict, "learn settings like {form: table}"),
                "joint_prediction": ((dict, bool), "true, or learn settings like {form: table, data: FILE}"),
                "behaviours": ((dict, list), "a mapping of names to {goal: {...}} (or a list of names)")}
    for key, value in options.items():
        kind, what = expected[key]
        if not isinstance(value, kind):
            raise reader.fail(f"compose: {key} is {what}, got {shown(value)}", line_of(raw, key))


def _parts(raw: Any, reader: "SpecReader", ctx: BuildContext) -> list[Part]:
    if not isinstance(raw, list) or not raw:
        raise reader.fail("compose: list the maps' spec files, e.g. [a.yaml, b.yaml]", ctx.line)
    return [_part(entry, raw, i, reader, ctx) for i, entry in enumerate(raw)]


def _abstraction_parts(raw: Any, reader: "SpecReader", ctx: BuildContext) -> tuple[list[Part], list[str] | None]:
    if isinstance(raw, dict):
        if not raw:
            raise reader.fail("compose: abstraction: name at least one map (place: spec file)", ctx.line)
        return [_part(entry, raw, key, reader, ctx) for key, entry in raw.items()], [str(k) for k in raw]
    return _parts(raw, reader, ctx), None


def _part(entry: Any, container: Any, key: Any, reader: "SpecReader", ctx: BuildContext) -> Part:
    at = line_of(container, key, ctx.line)
    rename: dict[str, str]
    if isinstance(entry, str):
        path, rename = entry, {}
    elif isinstance(entry, dict) and isinstance(entry.get("spec"), str) and set(entry) <= {"spec", "rename"}:
        path, rename = entry["spec"], entry.get("rename") or {}
        if not isinstance(rename, dict):
            raise reader.fail("compose: rename maps the map's names to new ones: {Dir: LightDir}", at)
    else:
        raise reader.fail("compose: a map is a spec file or {spec: FILE, rename: {OLD: NEW}}, got " + shown(entry), at)
    program, spec = load_other(path, reader.context(at))
    try:
        return part_of(program, {str(k): v for k, v in rename.items()}, spec=spec)
    except BprogError as exc:
        raise reader.fail(f"compose: {path}: {exc}", at) from None
