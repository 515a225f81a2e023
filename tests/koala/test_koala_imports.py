"""koala stands on bprog's public API, the imports between the two go one way, and koala's floors hold.

Every module is parsed with ``ast``, so an import inside a function counts as
much as one at the top. koala may import from bprog only the names a bprog
module lists in its ``__all__`` (and no underscore name); ``import bprog``
then ``bprog.X`` counts as importing ``X`` from ``bprog``. bprog never
imports koala; koala's robot layer (protocol, transports, simulator, control
loop, recording) never imports bprog: only the behaviours, the experiment and
the CLI build on it. Within koala, a module imports only from its own floor
or the floors below (:data:`FLOORS`, as docs/architecture.md describes them).
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
from pathlib import Path

import pytest

import bprog
import koala

KOALA = Path(koala.__file__).parent
BPROG = Path(bprog.__file__).parent
BUILT_ON_BPROG = ("behaviours", "cli.py", "recordings_cli.py", "experiment")  # koala modules that may import bprog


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
    faults: list[str] = []

    def check(line: int, module: str, name: str) -> None:
        why = _listed(module, name)
        if why is not None:
            faults.append(f"{line}: {module}.{name} ({why})")

    _visit_bprog_names(ast.parse(source), check, faults)
    return faults


def bprog_names(source: str) -> set[tuple[str, str]]:
    """The (bprog module, name) pairs ``source`` takes from bprog."""
    found: set[tuple[str, str]] = set()
    _visit_bprog_names(ast.parse(source), lambda line, module, name: found.add((module, name)), [])
    return found


def _visit_bprog_names(tree: ast.AST, check, faults: list[str]) -> None:
    """Call ``check(line, module, name)`` for every bprog name ``tree`` takes; an import through a string is a
    fault at once."""
    aliases: set[str] = set()  # local names bound to the bprog package itself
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


def test_the_architecture_doc_lists_the_bprog_names_koala_takes():
    import re

    text = (KOALA.parent / "docs" / "architecture.md").read_text(encoding="utf-8")
    listed = text[text.index("names a bprog module lists in its"):text.index("## bprog")]
    documented = {name for name in re.findall(r"`([\w.]+)`", listed) if name != "__all__"}
    taken = set().union(*(bprog_names(path.read_text(encoding="utf-8")) for path in koala_modules()))
    assert documented == {module for module, _ in taken} | {name for _, name in taken}


def test_the_check_accepts_the_public_api():
    source = ("import bprog\nfrom bprog import Data, SpecError, learn\nfrom bprog.learn import find_term\n"
              "def f(p: bprog.Program):\n    return bprog.load(p)\n")
    assert bprog_import_faults(source) == []


# koala's floors, lowest first (docs/architecture.md). ``pkg.*`` stands for a package and all its modules.
FLOORS = (
    ("koala.errors", "koala.motion"),
    ("koala.protocol", "koala.sim.*", "koala.recording", "koala.dropout", "koala.foxglove", "koala.mcap_log", "koala.mcap_read"),
    ("koala.transport", "koala.firmware", "koala.robot", "koala.replay", "koala.run_file", "koala.view",
     "koala.view_assets"),
    ("koala.control",),
    ("koala.random_behaviour", "koala.calibration"),
    ("koala.behaviours.spec", "koala.behaviours"),  # floor 6 of docs/architecture.md: the spec, then its policy
    ("koala.behaviours.policy",),
    ("koala.experiment.config", "koala.experiment.results", "koala.experiment.wording", "koala.experiment.failures"),
    ("koala.experiment.sensor", "koala.experiment.prediction"),
    ("koala.experiment.exploration", "koala.experiment.trials"),
    ("koala.experiment.hierarchy.light",),
    ("koala.experiment.hierarchy.superposed",),
    ("koala.experiment.hierarchy.places",),
    ("koala.experiment.hierarchy.run", "koala.experiment.hierarchy"),
    ("koala.experiment.hierarchy.report", "koala.experiment.hierarchy.figures"),
    ("koala.experiment.report", "koala.experiment.figures", "koala.experiment.summary",
     "koala.experiment.summary_figures"),
    ("koala.experiment.reproduce", "koala.experiment"),
    ("koala.experiment.sweep",),
    ("koala.experiment.sensitivity", "koala.experiment.sweep_docs"),
    ("koala.cli", "koala.recordings_cli", "koala", "koala.__main__"),
)


def floor_of(module: str) -> int:
    """The floor of a koala module in :data:`FLOORS`."""
    for level, names in enumerate(FLOORS):
        for name in names:
            package = name.removesuffix(".*")
            if module == package or (name.endswith(".*") and module.startswith(package + ".")):
                return level
    raise LookupError(f"{module} is on no floor: add it to FLOORS and to docs/architecture.md")


def koala_imports(source: str) -> set[str]:
    """The koala modules ``source`` imports, at any depth; ``from koala import protocol`` is koala.protocol."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names if alias.name.split(".")[0] == "koala")
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and (node.module or "").split(".")[0] == "koala":
            package = hasattr(importlib.import_module(node.module), "__path__")
            for alias in node.names:
                submodule = f"{node.module}.{alias.name}"
                is_module = package and importlib.util.find_spec(submodule) is not None
                found.add(submodule if is_module else node.module)
    return found


def module_name(path: Path) -> str:
    parts = path.relative_to(KOALA.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def test_every_koala_module_imports_only_its_floor_and_below():
    for path in koala_modules():
        module = module_name(path)
        above = {m for m in koala_imports(path.read_text(encoding="utf-8")) if floor_of(m) > floor_of(module)}
        assert not above, f"{module} (floor {floor_of(module)}) imports from higher floors: {sorted(above)}"


def test_the_floor_check_sees_an_import_going_up():
    assert koala_imports("def f():\n    from koala import control\n") == {"koala.control"}
    assert floor_of("koala.sim.geometry") < floor_of("koala.control") < floor_of("koala.experiment.results")
    assert floor_of("koala.experiment.hierarchy.light") > floor_of("koala.experiment.trials")
    with pytest.raises(LookupError, match="koala.elsewhere is on no floor"):
        floor_of("koala.elsewhere")


ARCHITECTURE = KOALA.parent / "docs" / "architecture.md"


def test_the_architecture_doc_names_every_floor_and_only_names_that_exist():
    import re

    text = ARCHITECTURE.read_text(encoding="utf-8")
    koala_part = text[text.index("## koala"):]
    for names in FLOORS:
        for name in names:
            assert f"`{name.removesuffix('.*')}`" in koala_part, f"docs/architecture.md does not describe {name}"
    for dotted in set(re.findall(r"`(koala(?:\.\w+)+)`", text)):
        parts = dotted.split(".")
        for cut in range(len(parts), 0, -1):  # the longest importable prefix, then attributes
            try:
                target = importlib.import_module(".".join(parts[:cut]))
            except ImportError:
                continue
            for attribute in parts[cut:]:
                assert hasattr(target, attribute), f"docs/architecture.md names {dotted}, which does not exist"
                target = getattr(target, attribute)
            break
