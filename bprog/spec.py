"""Parse, validate, build: a YAML spec becomes an immutable :class:`Program`.

Every check on the user's input happens here, and every error names the file
and line (``sprinkler.yaml:14: decomposition[2]: unknown variable 'Wett'``).
"""

from __future__ import annotations

import os
import re
from pathlib import Path
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Iterable, Mapping


from .errors import BprogError, LimitError, QuestionError, SpecError, excerpt, shown, shown_name
from .files import FilePolicy, text_digest
from .forms import BuildContext, Form, FormRegistry, Scope, basic_registry
from .limits import Limits, over
from .program import Program, unknown_name_message, with_memory
from .roundtrip import with_layout
from .syntax import NAME, expand_term, parse_question, parse_term, repeated
from .variables import Variable, _is_number
from .yamlsrc import LList, LMap, load_yaml

TOP_LEVEL = ("program", "variables", "decomposition", "forms", "questions")
# Sections read by layers built on the engine, as "module:function", imported only when a spec has them:
# a hook gets (program, raw section, reader, line) and returns the program; ``compose`` reads the whole document.
VARIABLE_KEYS = ("range", "values", "labels", "like", "circular", "count")
_NAME_RE = re.compile(rf"^{NAME}$")


@dataclass(frozen=True)
class Assembly:
    """What a spec may use: its form kinds, the sections layers above add (``map:``), the ``compose``
    reader, and the loaders of other file kinds. Assembled once by the composition root (:mod:`bprog.api`);
    this floor sees only what it is handed."""

    registry: FormRegistry
    sections: Mapping[str, Callable[..., Program]] = field(default_factory=dict)  # (program, raw, reader, line)
    compose: Callable[["SpecReader"], Program] | None = None
    loaders: Mapping[str, Callable[..., Program]] = field(default_factory=dict)  # suffix -> (path, files=, referrer=)


BASIC = Assembly(basic_registry())  # this floor's own: the basic form kinds, no layers


class SpecReader:
    """Reads one spec document; ``fail`` raises located errors."""

    def __init__(self, doc: Any, source: str, directory: Path, assembly: Assembly = BASIC,
                 shared: dict[str, Any] | None = None,
                 files: FilePolicy | None = None) -> None:
        self.doc, self.source, self.directory = doc, source, directory
        self.assembly, self.registry = assembly, assembly.registry
        self.shared = {} if shared is None else shared  # work form builders share within one load
        self.files = (files or FilePolicy()).rooted(directory)  # the files this spec may name
        self.limits: Limits = self.files.limits
        self.form_keys: tuple[str, ...] | None = None  # the forms key of each term, once read (for saving)

    def context(self, line: int | None) -> BuildContext:
        """What a form builder or an operator needs: where it is, and the files it may read."""
        return BuildContext(self.source, line, self.directory, self.shared, self.files, self.assembly)

    def fail(self, message: str, line: int | None) -> SpecError:
        return SpecError(message, self.source, line)

    def read(self) -> Program:
        doc = self.doc
        if not isinstance(doc, dict):
            raise self.fail("a spec is a mapping with keys: " + ", ".join(TOP_LEVEL), getattr(doc, "line", 1))
        if "compose" in doc and self.assembly.compose is not None:
            return self.assembly.compose(self)
        valid = TOP_LEVEL + tuple(self.assembly.sections) + (("compose",) if self.assembly.compose else ())
        for key in doc:
            if key not in valid:
                raise self.fail(f"unknown top-level key {shown_name(key)}; valid: {', '.join(valid)}", doc.line_of(key))
        for key in ("variables", "decomposition", "forms"):
            if key not in doc:
                raise self.fail(f"missing top-level key {key!r}", doc.line)
        name = doc.get("program", Path(self.source).stem)
        if not isinstance(name, str):
            raise self.fail("program: the name must be a string", doc.line_of("program"))
        variables = self.read_variables(doc["variables"], doc.line_of("variables"))
        scopes = self.read_decomposition(doc["decomposition"], variables, doc.line_of("decomposition"))
        terms = self.read_forms(doc["forms"], scopes, variables, doc.line_of("forms"))
        questions = self.read_questions(doc.get("questions") or {}, variables, doc.line_of("questions"))
        program = Program(name, variables, terms, questions, self.source)
        for key, read_section in self.assembly.sections.items():
            if key in doc:
                program = read_section(program, doc[key], self, doc.line_of(key))
        return program

    # -- variables -------------------------------------------------------
    def read_variables(self, raw: Any, line: int) -> dict[str, Variable]:
        if not isinstance(raw, dict) or not raw:
            raise self.fail("variables: expected a mapping of names to domains", line)
        out: dict[str, Variable] = {}
        for name, spec in raw.items():
            at = raw.line_of(name)
            if not isinstance(name, str) or not _NAME_RE.match(name):
                raise self.fail(f"variables: {shown_name(name)} is not a valid name (letters, digits, _)", at)
            for var in self.read_variable(name, spec, out, at):
                if var.name in out:
                    raise self.fail(f"variables: {var.name} is defined twice", at)
                out[var.name] = var
        return out

    def read_variable(self, name: str, spec: Any, known: dict[str, Variable], at: int) -> list[Variable]:
        if isinstance(spec, list):
            return [Variable(name, self.read_values(spec, name, at, labels=None))]
        if not isinstance(spec, dict):
            raise self.fail(f"variables: {name}: expected a list of values or a mapping with one of "
                            "range, values, labels, like", at)
        for key in spec:
            if key not in VARIABLE_KEYS:
                raise self.fail(f"variables: {name}: unknown key {shown_name(key)}; valid: {', '.join(VARIABLE_KEYS)}",
                                spec.line_of(key))
        kinds = [k for k in ("range", "values", "labels", "like") if k in spec]
        if len(kinds) != 1:
            raise self.fail(f"variables: {name}: give exactly one of range, values, labels, like"
                            + (f" (got {', '.join(kinds)})" if kinds else ""), at)
        kind = kinds[0]
        line = spec.line_of(kind)
        circular = spec.get("circular", None)
        if circular is not None and not isinstance(circular, bool):
            raise self.fail(f"variables: {name}: circular must be true or false", spec.line_of("circular"))
        if kind == "range":
            values = self.read_range(spec["range"], name, line)
        elif kind == "like":
            other = spec["like"]
            if other not in known:
                raise self.fail(f"variables: {name}: like: " + unknown_name_message(str(other), list(known))
                                + " (define it above)", line)
            values = known[other].values
            if circular is None:
                circular = known[other].circular
        else:
            values = self.read_values(spec[kind], name, line, labels=(kind == "labels"))
        circular = bool(circular)
        if circular:
            self.check_circular(name, values, spec.line_of("circular"))
        count = spec.get("count")
        if count is None:
            return [Variable(name, values, circular)]
        if not isinstance(count, int) or isinstance(count, bool) or count < 1:
            raise self.fail(f"variables: {name}: count must be a positive integer", spec.line_of("count"))
        self.check_limit("family_count", count, f"variables: {name}: count", spec.line_of("count"))
        return [Variable(f"{name}{i}", values, circular) for i in range(count)]

    def check_limit(self, name: str, value: int, what: str, line: int | None) -> None:
        """Refuse ``value`` over the limit ``name``, located at ``line`` of this spec."""
        limit = getattr(self.limits, name)
        if value > limit:
            raise LimitError(over(what, value, name, limit), self.source, line)

    def read_range(self, raw: Any, name: str, line: int) -> tuple[int, ...]:
        if (not isinstance(raw, list) or len(raw) != 2
                or not all(isinstance(x, int) and not isinstance(x, bool) for x in raw)):
            raise self.fail(f"variables: {name}: range is [low, high] with two integers, got {shown(raw)}", line)
        lo, hi = raw
        if hi < lo:
            raise self.fail(f"variables: {name}: empty range [{lo}, {hi}]", line)
        self.check_limit("domain_values", hi - lo + 1, f"variables: {name}: values of range [{lo}, {hi}]", line)
        return tuple(range(lo, hi + 1))

    def read_values(self, raw: Any, name: str, line: int, labels: bool | None) -> tuple[Any, ...]:
        if not isinstance(raw, list) or not raw:
            raise self.fail(f"variables: {name}: expected a non-empty list of values", line)
        self.check_limit("domain_values", len(raw), f"variables: {name}: values", line)
        if labels is None:  # a bare list: all numbers, or all labels
            labels = not all(_is_number(v) for v in raw)
        values: list[Any] = []
        for i, v in enumerate(raw):
            at = raw.line_of(i) if isinstance(raw, LList) else line
            if labels:
                if not isinstance(v, (str, int)) or isinstance(v, bool):
                    raise self.fail(f"variables: {name}: label {shown(v)} must be a plain word"
                                    + (" (write it in quotes)" if isinstance(v, bool) or v is None else ""), at)
                values.append(str(v))
            else:
                if not _is_number(v):
                    raise self.fail(f"variables: {name}: {shown(v)} is not a number", at)
                if v != v:
                    raise self.fail(f"variables: {name}: .nan is not a value a variable can take (it equals nothing, "
                                    "not even itself)", at)
                values.append(int(v) if float(v).is_integer() else float(v))
        dupes = repeated(values)
        if dupes:
            raise self.fail(f"variables: {name}: value {excerpt(str(dupes[0]))} appears twice", line)
        return tuple(values)

    def check_circular(self, name: str, values: tuple[Any, ...], line: int) -> None:
        if not all(_is_number(v) for v in values):
            return  # labels wrap in index space
        steps = {round(b - a, 12) for a, b in zip(values, values[1:])}
        if len(steps) > 1 or (steps and min(steps) <= 0):
            raise self.fail(f"variables: {name}: a circular variable needs evenly spaced increasing values", line)

    # -- decomposition ---------------------------------------------------
    def read_decomposition(self, raw: Any, variables: dict[str, Variable], line: int) -> list[tuple[Scope, int, str]]:
        if not isinstance(raw, list) or not raw:
            raise self.fail("decomposition: expected a list of terms like 'P(A | B)'", line)
        scopes: list[tuple[Scope, int, str]] = []
        owner: dict[str, int] = {}
        for i, entry in enumerate(raw):
            at = raw.line_of(i)
            if not isinstance(entry, str):
                raise self.fail(f"decomposition[{i}]: expected a term like 'P(A | B)', got {shown(entry)}", at)
            try:
                expanded = expand_term(entry, self.limits)
            except QuestionError as exc:
                raise self.fail(f"decomposition[{i}]: {exc}", at) from None
            except LimitError as exc:
                raise LimitError(f"decomposition[{i}]: {exc.message}", self.source, at) from None
            template = _template_key(entry)
            for left, right in expanded:
                scope = self.scope_of(left, right, variables, f"decomposition[{i}]", at)
                for var in scope.left:
                    if var.name in owner:
                        raise self.fail(f"decomposition[{i}]: {var.name} is on a left side twice "
                                        f"(first at line {owner[var.name]})", at)
                    owner[var.name] = at
                scopes.append((scope, at, template))
        never = [n for n in variables if n not in owner]
        if never:
            raise self.fail("decomposition: no term has " + ", ".join(never) + " on its left side "
                            "(every variable must stand on a left side exactly once)", line)
        self.check_acyclic(scopes)
        return scopes

    def scope_of(self, left, right, variables, where: str, at: int) -> Scope:
        for name in left + right:
            if name not in variables:
                raise self.fail(f"{where}: " + unknown_name_message(name, list(variables)), at)
        both = sorted(set(left) & set(right))
        if both:
            raise self.fail(f"{where}: {both[0]} is on both sides of the term", at)
        twice = repeated(left + right)
        if twice:
            raise self.fail(f"{where}: {twice[0]} appears twice in the term", at)
        return Scope(tuple(variables[n] for n in left), tuple(variables[n] for n in right))

    def check_acyclic(self, scopes: list[tuple[Scope, int, str]]) -> None:
        import networkx as nx  # imported here: it is slow to import and only needed for this check

        graph = nx.DiGraph()
        line_of: dict[str, int] = {}
        for scope, at, _ in scopes:
            for child in scope.left:
                line_of[child.name] = at
                graph.add_node(child.name)
                for parent in scope.right:
                    graph.add_edge(parent.name, child.name)
        try:
            cycle = nx.find_cycle(graph)
        except nx.NetworkXNoCycle:
            return
        path = " -> ".join([edge[0] for edge in cycle] + [cycle[0][0]])
        raise self.fail(f"decomposition: the terms form a cycle: {path}", line_of.get(cycle[0][1]))

    # -- forms -----------------------------------------------------------
    def read_forms(self, raw: Any, scopes, variables, line: int) -> tuple[Form, ...]:
        if not isinstance(raw, dict):
            raise self.fail("forms: expected a mapping from terms to forms", line)
        exact: dict[tuple, int] = {}
        templates: dict[tuple, list[int]] = {}
        for index, (scope, _, template) in enumerate(scopes):
            exact[_scope_key(scope)] = index
            if template:
                templates.setdefault(template, []).append(index)
        chosen: dict[int, tuple[Any, Any, Scope]] = {}  # index -> (key, value, scope as written)
        for key in raw:
            at = raw.line_of(key)
            targets = self.match_form_key(key, exact, templates, scopes, variables, at)
            for index, written in targets:
                if index in chosen and _template_key(str(chosen[index][0])) and not _template_key(str(key)):
                    pass  # an exact key overrides a template key
                elif index in chosen and not _template_key(str(key)):
                    raise self.fail(f"forms: {scopes[index][0].text()} has two forms", at)
                elif index in chosen:
                    continue
                chosen[index] = (key, raw[key], written)
        missing = [scopes[i][0].text() for i in range(len(scopes)) if i not in chosen]
        if missing:
            raise self.fail("forms: no form for " + ", ".join(missing[:5])
                            + (f" and {len(missing) - 5} more" if len(missing) > 5 else ""), line)
        terms = []
        for index in range(len(scopes)):
            key, value, written = chosen[index]
            terms.append(self.build_form(value, written, raw, key))
        self.form_keys = tuple(str(chosen[index][0]) for index in range(len(scopes)))
        return tuple(terms)

    def match_form_key(self, key, exact, templates, scopes, variables, at) -> list[tuple[int, Scope]]:
        if not isinstance(key, str):
            raise self.fail(f"forms: {shown(key)} is not a term like 'P(A | B)'", at)
        template = _template_key(key)
        if template:
            if template not in templates:
                raise self.fail(f"forms: {shown(key)} matches no indexed term of the decomposition", at)
            return [(i, scopes[i][0]) for i in templates[template]]
        try:
            left, right = parse_term(key)
        except QuestionError as exc:
            raise self.fail(f"forms: {exc}", at) from None
        written = self.scope_of(left, right, variables, "forms", at)
        index = exact.get(_scope_key(written))
        if index is None:
            terms = ", ".join(s.text() for s, _, _ in scopes[:8])
            raise self.fail(f"forms: {written.text()} is not a term of the decomposition; terms: {terms}"
                            + (" ..." if len(scopes) > 8 else ""), at)
        return [(index, written)]

    def build_form(self, value: Any, scope: Scope, container: LMap, key: Any) -> Form:
        at = container.line_of(key)
        ctx = self.context(at)
        if isinstance(value, str):
            kind, params = value, None
        elif isinstance(value, dict) and len(value) == 1:
            kind, params = next(iter(value.items()))
            if isinstance(params, (LMap, LList)):
                ctx.line = params.line
        else:
            raise self.fail(f"forms: {scope.text()}: a form is written {{KIND: PARAMETERS}} or as a bare KIND; "
                            f"valid kinds: {', '.join(self.registry.kinds())}", at)
        return self.registry.build(str(kind), scope, params, ctx)

    # -- questions -------------------------------------------------------
    def read_questions(self, raw: Any, variables: dict[str, Variable], line: int) -> dict[str, str]:
        if not isinstance(raw, dict):
            raise self.fail("questions: expected a mapping from names to questions like 'P(A | B=b)'", line)
        out: dict[str, str] = {}
        for name, text in raw.items():
            at = raw.line_of(name)
            if not isinstance(text, str):
                raise self.fail(f"questions: {name}: expected a question like 'P(A | B=b)'", at)
            try:
                parsed = parse_question(text)
                for var_name, value in parsed.known + tuple((s, None) for s in parsed.search):
                    if var_name not in variables:
                        raise QuestionError(unknown_name_message(var_name, list(variables)))
                    if value is not None:
                        variables[var_name].parse(value)
            except BprogError as exc:
                raise self.fail(f"questions: {name}: {exc}", at) from None
            out[str(name)] = text
        return out


def _scope_key(scope: Scope) -> tuple:
    return (frozenset(v.name for v in scope.left), frozenset(v.name for v in scope.right))


def _template_key(text: str) -> tuple | None:
    """For an indexed term (``P(Px[i] | Dir)`` with or without its for-clause): a matching key."""
    if "[" not in text:
        return None
    body = re.sub(r"\s+for\s+.*$", "", text.strip(), flags=re.S)
    body = re.sub(rf"\[\s*{NAME}\s*\]", "__INDEX__", body)
    try:
        left, right = parse_term(body)
    except QuestionError:
        return None
    return (frozenset(left), frozenset(right))


def read_spec(text: str, source: str = "<string>", directory: Path | None = None,
              assembly: Assembly = BASIC, *,
              allow_paths: Iterable[str | os.PathLike[str]] = (), limits: Limits | None = None) -> Program:
    """Build a program from spec text; the files it names are looked for in ``directory`` (default: here).

    As for :func:`load`, those files must be inside ``directory`` or one of ``allow_paths``.
    """
    files = FilePolicy.make(allow_paths, limits)
    doc = load_yaml(text, source, files.limits)
    reader = SpecReader(doc, source, directory or Path.cwd(), assembly, files=files)
    return with_layout(reader.read(), text, reader.form_keys)


def load(path: str | Path, assembly: Assembly = BASIC, *,
         allow_paths: Iterable[str | os.PathLike[str]] = (), limits: Limits | None = None,
         memory: int | str | None = None) -> Program:
    """Load a spec file into a :class:`Program`.

    The files the spec names (``data:``, ``spec:``, compose parts) must be in
    the spec's folder or below, or in one of ``allow_paths``; ``limits``
    (a :class:`~bprog.limits.Limits`) bounds what is read. See docs/security.md.
    ``memory`` is its questions' budget (``"512M"``, ``"2G"``, bytes; see bprog.engine.budget).
    """
    program = load_file(path, FilePolicy.make(allow_paths, limits), assembly)
    return program if memory is None else with_memory(program, memory)


def load_file(path: str | Path, files: FilePolicy, assembly: Assembly = BASIC,
              shared: dict[str, Any] | None = None, referrer: tuple[str, int | None] | None = None) -> Program:
    """The one way a spec file is read: through the file policy, within its limits.

    ``referrer`` is the (file, line) of the spec that names this one, if any:
    the errors about opening it are located there.
    """
    path = Path(path)
    source, line = referrer if referrer is not None else (None, None)
    text = files.read_text(path, "spec_bytes", "spec", source, line)
    doc = load_yaml(text, str(path), files.limits)
    reader = SpecReader(doc, str(path), path.parent, assembly, shared=shared, files=files)
    return with_layout(replace(reader.read(), origin=text_digest(text)), text, reader.form_keys)
