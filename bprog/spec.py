"""Parse, validate, build: a YAML spec becomes an immutable :class:`Program`.

Every check on the user's input happens here, and every error names the file
and line (``sprinkler.yaml:14: decomposition[2]: unknown variable 'Wett'``).
"""

from __future__ import annotations

import math
import os
import re
from contextlib import contextmanager
from pathlib import Path
from dataclasses import replace
from typing import Any, Iterable, Iterator, Mapping


from .assembly import BASIC, Assembly
from .cache import ProgramCache
from .errors import BprogError, LimitError, QuestionError, SpecError, excerpt, shown, shown_name
from .files import FilePolicy, text_digest
from .formkeys import Member, choose_forms, reordered_notes
from .forms import BuildContext, Form, Scope
from .indexing import Families, evaluate, parse_index, read_entry, template
from .limits import TABLE_ENTRIES, Limits, ProgramBudget, over, table_too_large
from .program import Program, unknown_name_message, with_memory
from .layout import with_layout
from .syntax import NAME, parse_question, parse_term, repeated
from .timeslice import read_time
from .variables import Variable, _is_number
from .yamlsrc import LList, LMap, is_mapping, is_sequence, load_yaml

TOP_LEVEL = ("program", "variables", "decomposition", "forms", "questions", "constants", "time")
# Sections read by layers built on the engine, as "module:function", imported only when a spec has them:
# a hook gets (program, raw section, reader, line) and returns the program; ``compose`` reads the whole document.
VARIABLE_KEYS = ("range", "values", "labels", "like", "circular", "count")
_NAME_RE = re.compile(rf"^{NAME}$")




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
        # the whole-program limits, shared with the specs this one reads in turn
        self.budget: ProgramBudget = self.shared.setdefault("budget", ProgramBudget(self.limits))
        self.notes: list[str] = []  # what the reader did that ``bprog check`` reports (reordered keys, unrolling)
        self.families: dict[tuple, list[int]] = {}  # a family term's signature -> its members' positions
        self.form_keys: tuple[str, ...] | None = None  # the forms key of each term, once read (for saving)

    def context(self, line: int | None) -> BuildContext:
        """What a form builder or an operator needs: where it is, and the files it may read."""
        return BuildContext(self.source, line, self.directory, self.shared, self.files, self.assembly)

    def fail(self, message: str, line: int | None) -> SpecError:
        return SpecError(message, self.source, line)

    def read(self) -> Program:
        doc = self.doc
        if not is_mapping(doc):
            raise self.fail("a spec is a mapping with keys: " + ", ".join(TOP_LEVEL), getattr(doc, "line", 1))
        if "compose" in doc and self.assembly.compose is not None:
            return self.assembly.compose(self)
        valid = TOP_LEVEL + tuple(self.assembly.sections) + (("compose",) if self.assembly.compose else ())
        for key in doc:
            if key not in valid:
                raise self.fail(f"unknown top-level key {shown_name(key)}; valid: {', '.join(valid)}", doc.line_of(key))
        time_raw = doc.get("time")
        for key in ("forms",) if time_raw is not None else ("variables", "decomposition", "forms"):
            if key not in doc:
                raise self.fail(f"missing top-level key {key!r}", doc.line)
        name = doc.get("program", Path(self.source).stem)
        if not isinstance(name, str):
            raise self.fail("program: the name must be a string", doc.line_of("program"))
        constants = self.read_constants(doc.get("constants", {}), doc.line_of("constants"))
        variables = self.read_variables(doc.get("variables", {}), doc.line_of("variables"), constants,
                                        required=time_raw is None)
        entries = self.decomposition_entries(doc.get("decomposition", []), doc.line_of("decomposition"))
        time = None if time_raw is None else read_time(self, time_raw, doc.line_of("time"), variables, constants)
        if time is not None:
            variables, entries = {**variables, **time.variables}, entries + time.entries
        members = self.read_decomposition(entries, variables, doc.line_of("decomposition"), constants)
        if time is not None:
            self.notes.append(time.note(len(variables), len(members)))
        terms = self.read_forms(doc["forms"], members, variables, doc.line_of("forms"), constants)
        questions = self.read_questions(doc.get("questions") or {}, variables, doc.line_of("questions"), constants)
        program = Program(name, variables, terms, questions, self.source, constants=constants)
        for key, read_section in self.assembly.sections.items():
            if key in doc:
                program = read_section(program, doc[key], self, doc.line_of(key))
        return replace(program, notes=tuple(self.notes))  # a new program: its own memo of compiled questions

    # -- constants -------------------------------------------------------
    def read_constants(self, raw: Any, line: int) -> dict[str, int]:
        """``constants: {T: 50, N: T-1}``: named integers, each a whole number or an expression of those above."""
        if not is_mapping(raw):
            raise self.fail("constants: expected a mapping of names to integers, like {T: 50}", line)
        out: dict[str, int] = {}
        for name, value in raw.items():
            at = raw.line_of(name)
            if not isinstance(name, str) or not _NAME_RE.match(name):
                raise self.fail(f"constants: {shown_name(name)} is not a valid name (letters, digits, _)", at)
            out[name] = self.integer(value, f"constants: {name}", at, out)
        return out

    def integer(self, value: Any, where: str, at: int, constants: Mapping[str, int]) -> int:
        """An integer written as a number or as an index expression of the constants (``T-1``)."""
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if not isinstance(value, str):
            raise self.fail(f"{where}: {shown(value)} is not an integer; write a whole number, a constant or "
                            f"an expression like T-1 (constants: {', '.join(constants) or 'none'})", at)
        with self.located(where, at):
            return evaluate(parse_index(value, self.limits), constants, value, self.limits)

    # -- variables -------------------------------------------------------
    def read_variables(self, raw: Any, line: int, constants: Mapping[str, int] | None = None,
                       required: bool = True, where: str = "variables", count: int | None = None,
                       known: Mapping[str, Variable] | None = None) -> dict[str, Variable]:
        """The variables of ``raw``; ``count``: each one is a family of that many (time variables),
        and ``known``: the variables already read, which ``like:`` may name."""
        if not is_mapping(raw) or (required and not raw):
            raise self.fail(f"{where}: expected a mapping of names to domains", line)
        out: dict[str, Variable] = dict(known or {})
        for name, spec in raw.items():
            at = raw.line_of(name)
            if not isinstance(name, str) or not _NAME_RE.match(name):
                raise self.fail(f"{where}: {shown_name(name)} is not a valid name (letters, digits, _)", at)
            for var in self.read_variable(name, spec, out, at, constants or {}, count, where):
                if var.name in out:
                    raise self.fail(f"{where}: {var.name} is defined twice", at)
                out[var.name] = var
        return {name: var for name, var in out.items() if name not in (known or {})}

    def read_variable(self, name: str, spec: Any, known: dict[str, Variable], at: int,
                      constants: Mapping[str, int], steps: int | None = None,
                      where: str = "variables") -> list[Variable]:
        """One entry of ``variables:`` (``steps``: a time variable, one copy a step)."""
        if is_sequence(spec):
            values = self.read_values(spec, name, at, labels=None, where=where)
            return self.made(name, values, False, steps, at, where)
        if not is_mapping(spec):
            raise self.fail(f"{where}: {name}: expected a list of values or a mapping with one of "
                            "range, values, labels, like", at)
        for key in spec:
            if key not in VARIABLE_KEYS:
                raise self.fail(f"{where}: {name}: unknown key {shown_name(key)}; valid: {', '.join(VARIABLE_KEYS)}",
                                spec.line_of(key))
        kinds = [k for k in ("range", "values", "labels", "like") if k in spec]
        if len(kinds) != 1:
            raise self.fail(f"{where}: {name}: give exactly one of range, values, labels, like"
                            + (f" (got {', '.join(kinds)})" if kinds else ""), at)
        kind = kinds[0]
        line = spec.line_of(kind)
        circular = spec.get("circular", None)
        if circular is not None and not isinstance(circular, bool):
            raise self.fail(f"{where}: {name}: circular must be true or false", spec.line_of("circular"))
        if kind == "range":
            values = self.read_range(spec["range"], name, line, constants, where)
        elif kind == "like":
            other = spec["like"]
            if other not in known:
                raise self.fail(f"{where}: {name}: like: " + unknown_name_message(str(other), list(known))
                                + " (define it above)", line)
            values = known[other].values
            if circular is None:
                circular = known[other].circular
        else:
            values = self.read_values(spec[kind], name, line, labels=(kind == "labels"), where=where)
        circular = bool(circular)
        if circular:
            self.check_circular(name, values, spec.line_of("circular"), where)
        if steps is not None:
            if "count" in spec:
                raise self.fail(f"{where}: {name}: a time variable has one value a step: its count is time: steps",
                                spec.line_of("count"))
            return self.made(name, values, circular, steps, at, where)
        if "count" not in spec:
            return self.made(name, values, circular, None, at, where)
        count = self.integer(spec["count"], f"{where}: {name}: count", spec.line_of("count"), constants)
        if count < 1:
            raise self.fail(f"{where}: {name}: count must be a positive integer, got {count}", spec.line_of("count"))
        self.check_limit("family_count", count, f"{where}: {name}: count", spec.line_of("count"))
        return self.made(name, values, circular, count, spec.line_of("count"), where)

    def made(self, name: str, values: tuple[Any, ...], circular: bool, count: int | None, at: int,
             where: str) -> list[Variable]:
        """The variable ``name`` (or the family of ``count``, NAME0 ...), charged to the program's budget first."""
        self.budget.charge_variables(count or 1, len(values), f"{where}: {name}", self.source, at)
        if count is None:
            return [Variable(name, values, circular)]
        return [Variable(f"{name}{i}", values, circular) for i in range(count)]

    def check_limit(self, name: str, value: int, what: str, line: int | None) -> None:
        """Refuse ``value`` over the limit ``name``, located at ``line`` of this spec."""
        limit = getattr(self.limits, name)
        if value > limit:
            raise LimitError(over(what, value, name, limit), self.source, line)

    def read_range(self, raw: Any, name: str, line: int, constants: Mapping[str, int] | None = None,
                   where: str = "variables") -> tuple[int, ...]:
        if not is_sequence(raw) or len(raw) != 2 or not all(isinstance(x, (int, str)) for x in raw) \
                or any(isinstance(x, bool) for x in raw):
            raise self.fail(f"{where}: {name}: range is [low, high] with two integers, got {shown(raw)}", line)
        lo, hi = (self.integer(x, f"{where}: {name}: range", line, constants or {}) for x in raw)
        if hi < lo:
            raise self.fail(f"{where}: {name}: empty range [{lo}, {hi}]", line)
        self.check_limit("domain_values", hi - lo + 1, f"{where}: {name}: values of range [{lo}, {hi}]", line)
        return tuple(range(lo, hi + 1))

    def read_values(self, raw: Any, name: str, line: int, labels: bool | None,
                    where: str = "variables") -> tuple[Any, ...]:
        if not is_sequence(raw) or not raw:
            raise self.fail(f"{where}: {name}: expected a non-empty list of values", line)
        self.check_limit("domain_values", len(raw), f"{where}: {name}: values", line)
        if labels is None:  # a bare list: all numbers, or all labels
            labels = not all(_is_number(v) for v in raw)
        values: list[Any] = []
        for i, v in enumerate(raw):
            at = raw.line_of(i) if isinstance(raw, LList) else line
            if labels:
                if not isinstance(v, (str, int)) or isinstance(v, bool):
                    raise self.fail(f"{where}: {name}: label {shown(v)} must be a plain word"
                                    + (" (write it in quotes)" if isinstance(v, bool) or v is None else ""), at)
                values.append(str(v))
            else:
                if not _is_number(v):
                    raise self.fail(f"{where}: {name}: {shown(v)} is not a number", at)
                if v != v:
                    raise self.fail(f"{where}: {name}: .nan is not a value a variable can take (it equals nothing, "
                                    "not even itself)", at)
                values.append(int(v) if float(v).is_integer() else float(v))
        dupes = repeated(values)
        if dupes:
            raise self.fail(f"{where}: {name}: value {excerpt(str(dupes[0]))} appears twice", line)
        return tuple(values)

    def check_circular(self, name: str, values: tuple[Any, ...], line: int, where: str = "variables") -> None:
        if not all(_is_number(v) for v in values):
            return  # labels wrap in index space
        steps = {round(b - a, 12) for a, b in zip(values, values[1:])}
        if len(steps) > 1 or (steps and min(steps) <= 0):
            raise self.fail(f"{where}: {name}: a circular variable needs evenly spaced increasing values", line)

    # -- decomposition ---------------------------------------------------
    def decomposition_entries(self, raw: Any, line: int) -> list[tuple[str, Any, int, tuple[str, int, int] | None]]:
        """(where, text, line, fixed index) of each entry of ``decomposition:``."""
        if not is_sequence(raw):
            raise self.fail("decomposition: expected a list of terms like 'P(A | B)'", line)
        return [(f"decomposition[{i}]", entry, raw.line_of(i), None) for i, entry in enumerate(raw)]

    def read_decomposition(self, entries, variables: dict[str, Variable], line: int,
                           constants: Mapping[str, int]) -> list[Member]:
        if not entries:
            raise self.fail("decomposition: expected a list of terms like 'P(A | B)'", line)
        members: list[Member] = []
        owner: dict[str, int] = {}
        families = Families(variables)
        for where, entry, at, fixed in entries:
            if not isinstance(entry, str):
                raise self.fail(f"{where}: expected a term like 'P(A | B)', got {shown(entry)}", at)
            with self.located(where, at):
                read = read_entry(entry, constants, self.limits, fixed)
                texts = read.members(constants, families, self.limits)
                signature = read.term.signature(constants, read.index) if read.index is not None else None
            if signature is not None:
                self.families.setdefault(signature, [])  # (a time term of one step has no member, its keys hold)
            for text, value in texts:
                with self.located(where, at):
                    left, right = parse_term(text)
                scope = self.scope_of(left, right, variables, where, at)
                for var in scope.left:
                    if var.name in owner:
                        raise self.fail(f"{where}: {var.name} is on a left side twice "
                                        f"(first at line {owner[var.name]})", at)
                    owner[var.name] = at
                self.charge_table(scope, where, at)
                members.append(Member(scope, at, value))
                if signature is not None:
                    self.families[signature].append(len(members) - 1)
        never = [n for n in variables if n not in owner]
        if never:
            raise self.fail("decomposition: no term has " + ", ".join(never) + " on its left side "
                            "(every variable must stand on a left side exactly once)", line)
        self.check_acyclic(members)
        return members

    def charge_table(self, scope: Scope, where: str, at: int) -> None:
        """A term's table, counted against one table's size and the program's, before any form is built."""
        entries = math.prod(v.card for v in scope.variables)
        if entries > TABLE_ENTRIES:
            raise LimitError(f"{where}: {table_too_large(scope.text(), entries)}", self.source, at)
        self.budget.charge_entries(entries, f"{where}: {scope.text()}", self.source, at)

    @contextmanager
    def located(self, where: str, at: int | None) -> Iterator[None]:
        """Turn the unlocated errors of the text parsers into errors at ``where`` (line ``at``) of this spec."""
        try:
            yield
        except LimitError as exc:
            raise LimitError(f"{where}: {exc.message}", self.source, at) from None
        except QuestionError as exc:
            raise self.fail(f"{where}: {exc.message}", at) from None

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

    def check_acyclic(self, members: list[Member]) -> None:
        import networkx as nx  # imported here: it is slow to import and only needed for this check

        graph: nx.DiGraph[str] = nx.DiGraph()
        line_of: dict[str, int] = {}
        for member in members:
            for child in member.scope.left:
                line_of[child.name] = member.line
                graph.add_node(child.name)
                for parent in member.scope.right:
                    graph.add_edge(parent.name, child.name)
        try:
            cycle = nx.find_cycle(graph)
        except nx.NetworkXNoCycle:
            return
        path = " -> ".join([edge[0] for edge in cycle] + [cycle[0][0]])
        raise self.fail(f"decomposition: the terms form a cycle: {path}", line_of.get(cycle[0][1]))

    # -- forms -----------------------------------------------------------
    def read_forms(self, raw: Any, members: list[Member], variables, line: int,
                   constants: Mapping[str, int]) -> tuple[Form, ...]:
        if not is_mapping(raw):
            raise self.fail("forms: expected a mapping from terms to forms", line)
        chosen = choose_forms(self, raw, members, variables, constants, line)
        self.notes += reordered_notes(chosen, members, raw)
        self.form_keys = tuple(str(c.key) for c in chosen)
        return tuple(self.build_form(raw[c.key], c.scope, raw, c.key, {**constants, **c.binding}) for c in chosen)

    def build_form(self, value: Any, scope: Scope, container: LMap, key: Any,
                   constants: Mapping[str, int] | None = None) -> Form:
        at = container.line_of(key)
        ctx = self.context(at).with_constants(constants or {})
        if isinstance(value, str):
            kind, params = value, None
        elif is_mapping(value) and len(value) == 1:
            kind, params = next(iter(value.items()))
            if isinstance(params, (LMap, LList)):
                ctx.line = params.line
        else:
            raise self.fail(f"forms: {scope.text()}: a form is written {{KIND: PARAMETERS}} or as a bare KIND; "
                            f"valid kinds: {', '.join(self.registry.kinds())}", at)
        return self.registry.build(str(kind), scope, params, ctx)

    # -- questions -------------------------------------------------------
    def read_questions(self, raw: Any, variables: dict[str, Variable], line: int,
                       constants: Mapping[str, int] | None = None) -> dict[str, str]:
        """Named questions, checked, their indexed names (``Y[0..T-1]``) written out."""
        if not is_mapping(raw):
            raise self.fail("questions: expected a mapping from names to questions like 'P(A | B=b)'", line)
        out: dict[str, str] = {}
        families = Families(variables)
        for name, text in raw.items():
            at = raw.line_of(name)
            if not isinstance(text, str):
                raise self.fail(f"questions: {name}: expected a question like 'P(A | B=b)'", at)
            try:
                if "[" in text:
                    text = template(text, self.limits, allow_values=True).render(constants or {}, families,
                                                                                self.limits)
                parsed = parse_question(text)
                for var_name, value in parsed.known + tuple((s, None) for s in parsed.search):
                    if var_name not in variables:
                        raise QuestionError(unknown_name_message(var_name, list(variables)))
                    if value is not None:
                        variables[var_name].parse(value)
            except LimitError as exc:
                raise LimitError(f"questions: {name}: {exc.message}", self.source, at) from None
            except BprogError as exc:
                raise self.fail(f"questions: {name}: {exc}", at) from None
            out[str(name)] = text
        return out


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
         memory: int | str | None = None, cache: bool = True) -> Program:
    """Load a spec file into a :class:`Program`.

    The files the spec names (``data:``, ``spec:``, compose parts) must be in
    the spec's folder or below, or in one of ``allow_paths``; ``limits``
    (a :class:`~bprog.limits.Limits`) bounds what is read. See docs/security.md.
    ``memory`` is its questions' budget (``"512M"``, ``"2G"``, bytes; see bprog.engine.budget).
    ``cache`` False reads and builds it even if the program cache (:mod:`bprog.cache`) holds it.
    """
    program = load_file(path, FilePolicy.make(allow_paths, limits), assembly, cache=assembly.cache(cache))
    return program if memory is None else with_memory(program, memory)


def load_file(path: str | Path, files: FilePolicy, assembly: Assembly = BASIC,
              shared: dict[str, Any] | None = None, referrer: tuple[str, int | None] | None = None,
              cache: ProgramCache | None = None) -> Program:
    """The one way a spec file is read: through the file policy, within its limits.

    ``referrer`` is the (file, line) of the spec that names this one, if any:
    the errors about opening it are located there. With a ``cache``, a spec
    the user named (no referrer) is taken from it when its entry still holds.
    """
    path = Path(path)
    source, line = referrer if referrer is not None else (None, None)
    text = files.read_text(path, "spec_bytes", "spec", source, line)
    if cache is None or referrer is not None or shared is not None:
        return build_program(path, text, files, assembly, shared)
    return cache.load(path, text, files, assembly.describe(),
                      lambda policy: build_program(path, text, policy, assembly))


def build_program(path: Path, text: str, files: FilePolicy, assembly: Assembly = BASIC,
                  shared: dict[str, Any] | None = None) -> Program:
    """The program of the spec at ``path`` whose text is ``text``: parsed, validated and built (never cached)."""
    doc = load_yaml(text, str(path), files.limits)
    reader = SpecReader(doc, str(path), path.parent, assembly, shared=shared, files=files)
    return with_layout(replace(reader.read(), origin=text_digest(text)), text, reader.form_keys)
