"""Parametric forms, one family per module, resolved by name through a registry.

``table`` is imported with the package; the other families when a spec first builds one, or when their
names are first asked for here (``bprog.forms.Gaussian``): a program of tables (a cached ``bprog ask`` on a
network) imports no other family.
"""

import types
from typing import Any, Callable

from .base import BuildContext, Form, FormRegistry, Scope
from .table import Table, build_table

_LATER = {"Deterministic": "deterministic", "build_deterministic": "deterministic", "Gaussian": "gaussian",
          "build_gaussian": "gaussian", "Uniform": "uniform", "build_uniform": "uniform"}


def __getattr__(name: str) -> Any:
    family = _LATER.get(name)
    module: types.ModuleType
    if family == "deterministic":
        from . import deterministic as module
    elif family == "gaussian":
        from . import gaussian as module
    elif family == "uniform":
        from . import uniform as module
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(module, name)


def basic_registry() -> FormRegistry:
    """A fresh registry holding the form kinds of this package. The kinds built on higher floors
    (``learn``, ``question``) are added by the composition root, :func:`bprog.api.default_registry`."""
    registry = FormRegistry()
    registry.register("uniform", _later("uniform"))
    registry.register("table", build_table)
    registry.register("gaussian", _later("gaussian"))
    registry.register("deterministic", _later("deterministic"))
    return registry


def _later(family: str) -> Callable[[Scope, Any, BuildContext], Form]:
    """The builder of ``family``, whose module is imported when it first builds a form."""

    def build(scope: Scope, params: Any, ctx: BuildContext) -> Form:
        return __getattr__(f"build_{family}")(scope, params, ctx)

    return build


__all__ = [
    "BuildContext", "Deterministic", "Form", "FormRegistry", "Gaussian", "Scope", "Table", "Uniform",
    "basic_registry", "build_deterministic", "build_gaussian", "build_table", "build_uniform",
]
