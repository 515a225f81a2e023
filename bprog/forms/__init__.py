"""Parametric forms, one family per module, resolved by name through a registry."""

from .base import BuildContext, Form, FormRegistry, Scope
from .deterministic import Deterministic, build_deterministic
from .gaussian import Gaussian, build_gaussian
from .table import Table, build_table
from .uniform import Uniform, build_uniform


def basic_registry() -> FormRegistry:
    """A fresh registry holding the form kinds of this package. The kinds built on higher floors
    (``learn``, ``question``) are added by the composition root, :func:`bprog.api.default_registry`."""
    registry = FormRegistry()
    registry.register("uniform", build_uniform)
    registry.register("table", build_table)
    registry.register("gaussian", build_gaussian)
    registry.register("deterministic", build_deterministic)
    return registry


__all__ = [
    "BuildContext", "Deterministic", "Form", "FormRegistry", "Gaussian", "Scope", "Table", "Uniform",
    "basic_registry", "build_deterministic", "build_gaussian", "build_table", "build_uniform",
]
