"""numpy's einsum entry point, for every module of the engine (the one place that reaches into numpy's privates).

``einsum`` is numpy's C function ``c_einsum``: ``np.einsum`` without its Python wrapper, which costs about as
much as a small contraction (half of a row program's call on a small network). ``np.einsum`` calls it
itself when not asked to optimise, so the results are the same. Another numpy layout without it gets the
public function.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

einsum: Callable[..., Any]
try:
    from numpy._core.multiarray import c_einsum as einsum
except ImportError:  # another numpy layout: the public function, the same result
    einsum = np.einsum

__all__ = ["einsum"]
