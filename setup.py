"""What pyproject.toml cannot say: the folders the packages ship from elsewhere in the repository.

The example specs, their data and the tour notebook (bprog) and koala's specs stay where the docs name them
(``specs/``, ``docs/notebooks/``); the wheel carries each as package data inside its package, where
:mod:`bprog.shipped` finds it with importlib.resources. Every folder below one is listed as a package of its
own so that setuptools maps the whole tree (it maps packages, not folders).
"""

from pathlib import Path

from setuptools import find_packages, setup

SHIPPED = {"bprog._examples": "specs/examples", "bprog._notebooks": "docs/notebooks", "koala._specs": "specs/koala"}
DATA = ["*.yaml", "*.csv", "*.ipynb", "*.py"]


def shipped_packages() -> dict[str, str]:
    """Each shipped folder and every folder below it, as a package name and its folder."""
    mapped = {}
    for package, folder in SHIPPED.items():
        for sub in [Path(folder), *sorted(p for p in Path(folder).rglob("*") if p.is_dir())]:
            if sub.name != "__pycache__":
                relative = sub.relative_to(folder).parts
                mapped[".".join((package, *relative))] = sub.as_posix()
    return mapped


mapped = shipped_packages()
setup(packages=[*find_packages(include=["bprog", "bprog.*", "koala", "koala.*"]), *mapped],
      package_dir=mapped,
      package_data={"bprog": ["py.typed"], "koala": ["py.typed"], **{name: DATA for name in mapped}})
