"""The floors of bprog, checked: ``python -m bprog.tools.layers`` prints them and exits 0 when they hold.

The import graph is read from the source (``ast``, nothing is imported):

- every ``import`` and ``from ... import`` statement counts, inside functions too; those under
  ``if TYPE_CHECKING:`` do not (they never run);
- importing ``bprog.a.b`` also runs the ``__init__`` of the package ``bprog.a``, so it counts as an
  import of ``bprog.a`` as well, except from inside ``bprog.a`` (a module's own packages are loaded
  before it is); the root package ``bprog`` only re-exports the composition root (it imports nothing
  else when it is loaded, which the check asserts), so it is not such an edge.

Four rules hold (each a failure naming the modules involved):

1. no cycle: no module reaches itself through the graph;
2. floors: a module imports only from its own floor or the floors below it (:data:`FLOORS`, top first);
3. one composition root: no module imports through a string (``importlib.import_module``,
   ``__import__``, ``"pkg.mod:attr"`` loader strings), but :data:`ROOT_MODULE` and the loader of
   optional third-party libraries, :data:`LIBRARY_LOADER`;
4. bprog never imports koala (koala is built on bprog's public names; its own test checks that side).
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

PACKAGE = "bprog"
ROOT_MODULE = "bprog.api"  # the composition root: registers every form kind, section and loader
# The one module that imports optional third-party libraries (pgmpy, pyAgrum) by name, never a bprog module.
LIBRARY_LOADER = "bprog.interop.libraries"

# Top first. A module belongs to the first floor with a prefix it starts with (a package name covers its modules).
FLOORS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("package", ("bprog",)),  # the public names, resolved lazily from the composition root
    ("front ends: command line, REPL, scale-out, tools", ("bprog.console", "bprog.cli", "bprog.commands", "bprog.repl",
                                                           "bprog.scale", "bprog.tools")),
    ("composition root", ("bprog.api",)),
    ("network files and other libraries", ("bprog.interop",)),
    ("operators and learning", ("bprog.maps", "bprog.learn")),
    ("reading and writing specs", ("bprog.reading", "bprog.loading", "bprog.assembly", "bprog.spec", "bprog.timeslice",
                                   "bprog.formkeys", "bprog.cache")),
    ("programs and questions", ("bprog.program", "bprog.question", "bprog.approximate", "bprog.graph",
                                "bprog.drawing")),
    ("the engine", ("bprog.engine",)),
    ("forms", ("bprog.forms",)),
    ("foundations", ("bprog.addresses", "bprog.variables", "bprog.distribution", "bprog.errors", "bprog.logspace",
                     "bprog.yamlsrc", "bprog.syntax", "bprog.indexing", "bprog.data", "bprog.headers", "bprog.files",
                     "bprog.outputs", "bprog.limits", "bprog.format",
                     "bprog.writing", "bprog.roundtrip", "bprog.layout", "bprog.html",
                     "bprog.plot", "bprog.progress", "bprog.shipped")),
)


@dataclass(frozen=True)
class Module:
    name: str
    path: Path
    imports: frozenset[str]
    string_imports: tuple[int, ...]  # lines importing through a string
    root_imports: bool  # for the root package: whether it imports anything but the composition root when loaded
    koala: tuple[str, ...] = ()  # koala modules it imports (bprog never may: koala is built on bprog)


def module_name(path: Path, src: Path) -> str:
    parts = path.relative_to(src).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _absolute(node: ast.ImportFrom, name: str, is_package: bool) -> str:
    if not node.level:
        return node.module or ""
    base = name.split(".") if is_package else name.split(".")[:-1]
    base = base[: len(base) - node.level + 1]
    return ".".join(base + ([node.module] if node.module else []))


def _type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _statements(tree: ast.AST) -> Iterable[tuple[ast.AST, bool]]:
    """Every node with whether it is at module level (not inside a function or class), TYPE_CHECKING skipped."""
    todo: list[tuple[ast.AST, bool]] = [(tree, True)]
    while todo:
        node, top = todo.pop()
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _type_checking(child):
                for other in child.orelse:
                    todo.append((other, top))
                continue
            inner = top and not isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef))
            yield child, inner
            todo.append((child, inner))


def _string_import(node: ast.AST) -> bool:
    if isinstance(node, ast.Call):
        func = node.func
        name = func.attr if isinstance(func, ast.Attribute) else func.id if isinstance(func, ast.Name) else ""
        return name in ("import_module", "__import__")
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        text = node.value
        return text.startswith(PACKAGE + ".") and ":" in text and " " not in text
    return False


def read_module(path: Path, src: Path, known: set[str]) -> Module:
    name = module_name(path, src)
    is_package = path.name == "__init__.py"
    tree = ast.parse(path.read_text(), str(path))
    imports: set[str] = set()
    strings: list[int] = []
    koala: list[str] = []
    at_load: set[str] = set()
    for node, top in _statements(tree):
        targets: list[str] = []
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = _absolute(node, name, is_package)
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names]
        elif _string_import(node):
            strings.append(getattr(node, "lineno", 0))
        for target in targets:
            if target == "koala" or target.startswith("koala."):
                koala.append(target)
            if target == PACKAGE or target.startswith(PACKAGE + "."):
                if top:
                    at_load.add(target)
                parts = target.split(".")
                for i in range(2, len(parts) + 1):  # the module and the packages above it, but not the root
                    candidate = ".".join(parts[:i])
                    own_package = name.startswith(candidate + ".")
                    if candidate in known and candidate != name and not own_package:
                        imports.add(candidate)
                if target == PACKAGE and name != PACKAGE:
                    imports.add(PACKAGE)
    return Module(name, path, frozenset(imports), tuple(strings), bool(at_load - {ROOT_MODULE}), tuple(koala))


def read_package(src: Path) -> dict[str, Module]:
    paths = sorted((src / PACKAGE).rglob("*.py"))
    known = {module_name(p, src) for p in paths}
    return {m.name: m for m in (read_module(p, src, known) for p in paths)}


def floor_of(name: str) -> int:
    best, best_len = len(FLOORS), -1
    for index, (_, prefixes) in enumerate(FLOORS):
        for prefix in prefixes:
            if (name == prefix or name.startswith(prefix + ".")) and len(prefix) > best_len:
                best, best_len = index, len(prefix)
    return best


def cycles(modules: dict[str, Module]) -> list[list[str]]:
    """Strongly connected groups of more than one module (Tarjan's algorithm, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    counter = 0
    for start in sorted(modules):
        if start in index:
            continue
        work = [(start, iter(sorted(modules[start].imports)))]
        index[start] = low[start] = counter
        counter += 1
        stack.append(start)
        on_stack.add(start)
        while work:
            node, edges = work[-1]
            for nxt in edges:
                if nxt not in modules:
                    continue
                if nxt not in index:
                    index[nxt] = low[nxt] = counter
                    counter += 1
                    stack.append(nxt)
                    on_stack.add(nxt)
                    work.append((nxt, iter(sorted(modules[nxt].imports))))
                    break
                if nxt in on_stack:
                    low[node] = min(low[node], index[nxt])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    group = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        group.append(member)
                        if member == node:
                            break
                    if len(group) > 1:
                        found.append(sorted(group))
    return found


def problems(modules: dict[str, Module]) -> list[str]:
    out: list[str] = []
    root = modules.get(PACKAGE)
    if root is not None and root.root_imports:
        out.append(f"{PACKAGE}/__init__.py imports bprog modules other than {ROOT_MODULE} when loaded")
    for group in cycles(modules):
        out.append("import cycle: " + " -> ".join(group))
    for name, module in sorted(modules.items()):
        mine = floor_of(name)
        if mine == len(FLOORS):
            out.append(f"{name}: on no floor; add it to bprog.tools.layers.FLOORS")
        for target in sorted(module.imports):
            if floor_of(target) < mine:
                out.append(f"{name} ({FLOORS[mine][0]}) imports {target} ({FLOORS[floor_of(target)][0]}), a floor above")
        for target in module.koala:
            out.append(f"{name} imports {target}: bprog never imports koala")
        if module.string_imports and name not in (ROOT_MODULE, LIBRARY_LOADER):
            lines = ", ".join(map(str, sorted(module.string_imports)))
            out.append(f"{name}: imports through a string (line {lines}); only {ROOT_MODULE} may")
    return out


def describe(modules: dict[str, Module]) -> str:
    lines = []
    for index, (title, prefixes) in enumerate(FLOORS):
        members = sorted(n for n in modules if floor_of(n) == index)
        lines.append(f"{index + 1}. {title}: {', '.join(prefixes)} ({len(members)} modules)")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    src = Path(__file__).resolve().parents[2]
    modules = read_package(src)
    print(f"bprog floors, top first (a module imports only from its floor or below):\n{describe(modules)}")
    found = problems(modules)
    for problem in found:
        print(f"FAIL {problem}")
    print(f"{len(modules)} modules; " + ("the floors hold" if not found else f"{len(found)} problems"))
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
