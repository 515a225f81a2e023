"""bprog.tools.layers on small packages written for the test: it finds cycles, imports from a floor above
and imports through strings, with the semantics its docstring gives (the architecture issue's check)."""

from __future__ import annotations

from pathlib import Path

from bprog.tools import layers


def package(tmp_path: Path, files: dict[str, str]) -> dict[str, layers.Module]:
    for name, text in {"bprog/__init__.py": "", **files}.items():
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return layers.read_package(tmp_path)


def test_a_cycle_is_found_even_through_a_function_level_import(tmp_path):
    modules = package(tmp_path, {
        "bprog/errors.py": "",
        "bprog/variables.py": "from .errors import X\n",
        "bprog/distribution.py": "def f():\n    from .variables import Y\n",
        "bprog/logspace.py": "from .distribution import Z\n",
    })
    assert layers.problems(modules) == []
    (tmp_path / "bprog/variables.py").write_text("from .errors import X\nfrom .logspace import W\n")
    found = layers.problems(layers.read_package(tmp_path))
    assert "import cycle: bprog.distribution -> bprog.logspace -> bprog.variables" in found


def test_type_checking_imports_do_not_count_and_a_package_init_does(tmp_path):
    modules = package(tmp_path, {
        "bprog/engine/__init__.py": "from .plan import P\n",
        "bprog/engine/plan.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from ..program import Q\n",
        "bprog/program.py": "from .engine.plan import P\n",
    })
    assert modules["bprog.program"].imports == {"bprog.engine", "bprog.engine.plan"}
    assert modules["bprog.engine.plan"].imports == frozenset()
    assert layers.problems(modules) == []


def test_an_import_from_a_floor_above_and_a_string_import_are_named(tmp_path):
    modules = package(tmp_path, {
        "bprog/forms/__init__.py": "",
        "bprog/forms/table.py": "from ..engine import plan\n",
        "bprog/engine/__init__.py": "",
        "bprog/engine/plan.py": "import importlib\nM = importlib.import_module('bprog.forms')\nS = 'bprog.maps.x:f'\n",
    })
    found = layers.problems(modules)
    assert "bprog.forms.table (forms) imports bprog.engine (the engine), a floor above" in found
    assert "bprog.engine.plan: imports through a string (line 2, 3); only bprog.api may" in found


def test_the_root_package_re_exports_the_composition_root_only(tmp_path):
    modules = package(tmp_path, {"bprog/__init__.py": "from .errors import E\n", "bprog/errors.py": ""})
    assert any("bprog/__init__.py imports bprog modules other than bprog.api when loaded" in p
               for p in layers.problems(modules))
    root = package(tmp_path, {"bprog/__init__.py": "from .api import *\n", "bprog/api.py": "", "bprog/errors.py": ""})
    assert not any("when loaded" in p for p in layers.problems(root))


def test_bprog_floors_hold():
    """The real package: no cycle, no import from a floor above, no string import outside the composition root,
    no import of koala (``python -m bprog.tools.layers`` prints the same)."""
    from conftest import ROOT

    assert layers.problems(layers.read_package(ROOT)) == []


def test_bprog_importing_koala_is_named(tmp_path):
    modules = package(tmp_path, {"bprog/errors.py": "def f():\n    import koala.sim\n"})
    assert "bprog.errors imports koala.sim: bprog never imports koala" in layers.problems(modules)
