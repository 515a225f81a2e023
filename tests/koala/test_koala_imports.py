"""koala stands on bprog's public API, and the imports between the two go one way.

Every module is parsed with ``ast``, so an import inside a function counts as
much as one at the top. koala may import from bprog only the names a bprog
module lists in its ``__all__`` (and no underscore name); ``import bprog``
then ``bprog.X`` counts as importing ``X`` from ``bprog``. bprog never
imports koala; koala's robot layer (protocol, transports, simulator, control
loop, recording) never imports bprog: only the behaviours, the experiment and
the CLI build on it.
"""

from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

import bprog
import koala

KOALA = Path(koala.__file__).parent
BPROG = Path(bprog.__file__).parent
BUILT_ON_BPROG = ("behaviour.py", "cli.py", "experiment")  # koala modules that may import bprog


def _is_bprog(module: str | None) -> bool:
    return module is not None and (module == "bprog" or module.startswith("bprog."))


def _listed(module: str, name: str) -> str | None:
    """Why importing ``name`` from ``module`` breaks the rule, or None if the module lists it."""
    if any(part.startswith("_") for part in module.split(".")) or name.startswith("_"):
        return "a private name"
    try:
        exported = importlib.import_module(module).__dict__.get("__all__")
    except ImportError:
        return "no such module"
    if exported is None:
        return f"{module} has no __all__"
    if name not in exported:
        return f"not in {module}.__all__"
    return None


def bprog_import_faults(source: str) -> list[str]:
    """Every place where ``source`` takes a bprog name that bprog does not export, as ``line: what (why)``."""
    tree = ast.parse(source)
    faults: list[str] = []
    aliases: set[str] = set()  # local names bound to the bprog package itself

    def check(line: int, module: str, name: str) -> None:
        why = _listed(module, name)
        if why is not None:
            faults.append(f"{line}: {module}.{name} ({why})")

    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and _is_bprog(node.module):
            for alias in node.names:
                check(node.lineno, node.module, alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "bprog":
                    aliases.add(alias.asname or "bprog")
                elif _is_bprog(alias.name):
                    parent, _, name = alias.name.rpartition(".")
                    check(node.lineno, parent, name)
        elif isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            called = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", None)
            target = node.args[0].value
            if called in ("import_module", "__import__") and isinstance(target, str) and _is_bprog(target):
                faults.append(f"{node.lineno}: {target} (imported through a string)")
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name) and node.value.id in aliases:
            check(node.lineno, "bprog", node.attr)
    return faults


def imported_modules(source: str) -> set[str]:
    """Every absolute module an ``import`` or ``from ... import`` of ``source`` names, at any depth."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            found.add(node.module)
    return found


def koala_modules() -> list[Path]:
    return sorted(KOALA.rglob("*.py"))


@pytest.mark.parametrize("path", koala_modules(), ids=lambda p: str(p.relative_to(KOALA.parent)))
def test_koala_imports_only_what_bprog_exports(path):
    assert bprog_import_faults(path.read_text(encoding="utf-8")) == []


def test_bprog_never_imports_koala():
    for path in BPROG.rglob("*.py"):
        modules = imported_modules(path.read_text(encoding="utf-8"))
        assert not {m for m in modules if m == "koala" or m.startswith("koala.")}, path


def test_the_robot_layer_never_imports_bprog():
    for path in koala_modules():
        relative = path.relative_to(KOALA)
        if relative.parts[0] in BUILT_ON_BPROG:
            continue
        assert not {m for m in imported_modules(path.read_text(encoding="utf-8")) if _is_bprog(m)}, relative


@pytest.mark.parametrize("source,fault", [
    ("from bprog.yamlsrc import load_yaml\n", "bprog.yamlsrc.load_yaml (bprog.yamlsrc has no __all__)"),
    ("from bprog.learn import LearnConfig, _private\n", "bprog.learn._private (a private name)"),
    ("def f():\n    from bprog.learn.program import find_term\n", "2: bprog.learn.program.find_term"),
    ("from bprog import Program, yamlsrc\n", "bprog.yamlsrc (not in bprog.__all__)"),
    ("import bprog.yamlsrc\n", "bprog.yamlsrc (not in bprog.__all__)"),
    ("import bprog as bp\n\ndef f():\n    return bp.yamlsrc.LMap\n", "4: bprog.yamlsrc (not in bprog.__all__)"),
    ("import importlib\nimportlib.import_module('bprog.yamlsrc')\n", "2: bprog.yamlsrc (imported through a string)"),
])
def test_the_check_finds_each_kind_of_reach_into_bprog(source, fault):
    faults = bprog_import_faults(source)
    assert len(faults) == 1 and fault in faults[0], faults


def test_the_check_accepts_the_public_api():
    source = ("import bprog\nfrom bprog import Data, SpecError, learn\nfrom bprog.learn import find_term\n"
              "def f(p: bprog.Program):\n    return bprog.load(p)\n")
    assert bprog_import_faults(source) == []
