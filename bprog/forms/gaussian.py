"""The gaussian form: a normal density discretised over an ordered domain.

P(Left = x | right) is the normal density at each domain point x, normalised
over the domain points (so the answer is a proper distribution whatever the
mean). On a circular variable the difference x - mean wraps into
[-period/2, period/2). Works in log space: a point far from the mean gets a
very negative log-probability, never an underflowed 0.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from typing import Any

import numpy as np
from ..logspace import logsumexp

from .base import BuildContext, Form, Scope
from .params import read_conditional, read_number
from .table import nested_spec


@dataclass(frozen=True, eq=False)
class Gaussian(Form):
    """``mean`` has shape (right..., k); ``cov`` (right..., k, k); k = len(left)."""

    kind = "gaussian"
    scope: Scope
    mean: np.ndarray
    cov: np.ndarray

    def compute_log_table(self) -> np.ndarray:
        left, right = self.scope.left, self.scope.right
        grid = np.array(list(itertools.product(*(v.points for v in left))))  # (n, k)
        r_shape = tuple(v.card for v in right)
        mean = self.mean.reshape(-1, len(left))
        prec = np.linalg.inv(self.cov.reshape(-1, len(left), len(left)))
        diff = grid[None, :, :] - mean[:, None, :]  # (R, n, k)
        for axis, var in enumerate(left):
            if var.circular:
                half = var.period / 2
                diff[..., axis] = np.mod(diff[..., axis] + half, var.period) - half
        quad = np.einsum("rnk,rkl,rnl->rn", diff, prec, diff)
        logp = -0.5 * quad
        logp -= logsumexp(logp, 1)[:, None]
        table = logp.reshape(r_shape + tuple(v.card for v in left))
        n_right = len(right)
        return np.transpose(table, tuple(range(n_right, table.ndim)) + tuple(range(n_right)))

    @property
    def shared_mean(self) -> bool:
        """True when every Right configuration has the same mean: it is written, and counted, once."""
        flat = self.mean.reshape(-1, len(self.scope.left))
        return bool(np.all(flat == flat[0]))

    @property
    def shared_covariance(self) -> bool:
        """True when every Right configuration has the same covariance (a tied one): it is written, and counted, once."""
        k = len(self.scope.left)
        flat = self.cov.reshape(-1, k, k)
        return bool(np.all(flat == flat[0]))

    def to_spec(self) -> Any:
        right, k = self.scope.right, len(self.scope.left)
        mean, mean_right = (self.mean.reshape(-1, k)[0], ()) if self.shared_mean else (self.mean, right)
        cov, cov_right = (self.cov.reshape(-1, k, k)[0], ()) if self.shared_covariance else (self.cov, right)
        if k == 1:
            params = {"mean": nested_spec(mean[..., 0], mean_right), "sd": nested_spec(np.sqrt(cov[..., 0, 0]), cov_right)}
        else:
            params = {"mean": nested_spec(mean, mean_right), "cov": nested_spec(cov, cov_right)}
        return {"gaussian": params}


def build_gaussian(scope: Scope, params: Any, ctx: BuildContext) -> Gaussian:
    for var in scope.left:
        if not var.numeric:
            raise ctx.error(f"gaussian needs numeric Left variables; {var.name} has labels ({var.describe()})")
    if not isinstance(params, dict):
        raise ctx.error(f"gaussian of {scope.text()} needs parameters, e.g. {{mean: 0, sd: 1}}")
    k = len(scope.left)
    allowed = {"mean", "sd", "cov"}
    unknown = sorted(set(map(str, params)) - allowed)
    if unknown:
        raise ctx.error(f"gaussian: unknown parameter {unknown[0]!r}; valid: cov, mean, sd", params, unknown[0])
    if "mean" not in params:
        raise ctx.error("gaussian: missing 'mean'", params)
    if ("sd" in params) == ("cov" in params):
        raise ctx.error("gaussian: give exactly one of 'sd' or 'cov'", params)
    what = f"gaussian of {scope.text()}"
    mean = read_conditional(params["mean"], scope.right, 0 if k == 1 else 1,
                            _vector_reader(k, ctx, "mean"), ctx, what + " mean", params, "mean")
    mean = mean.reshape(mean.shape[: len(scope.right)] + (k,))
    if "sd" in params:
        sd = read_conditional(params["sd"], scope.right, 0 if k == 1 else 1,
                              _vector_reader(k, ctx, "sd"), ctx, what + " sd", params, "sd")
        sd = sd.reshape(sd.shape[: len(scope.right)] + (k,))
        if (sd <= 0).any():
            raise ctx.error(f"{what}: sd must be positive, got {sd[sd <= 0].flat[0]:g}", params, "sd")
        cov = np.einsum("...k,kl->...kl", sd**2, np.eye(k))
    else:
        if k == 1:
            raise ctx.error(f"{what}: a 1-D gaussian takes 'sd', not 'cov'", params, "cov")
        cov = read_conditional(params["cov"], scope.right, 2, _matrix_reader(k, ctx), ctx, what + " cov", params, "cov")
        _check_covariances(cov, ctx, what, params)
    mean.setflags(write=False)
    cov.setflags(write=False)
    return Gaussian(scope, mean, cov)


def _vector_reader(k: int, ctx: BuildContext, name: str):
    def read(value: Any, container: Any, key: Any) -> np.ndarray:
        if k == 1:
            return np.array([read_number(value, ctx, f"gaussian {name}", container, key)])
        if not isinstance(value, list) or len(value) != k:
            raise ctx.error(f"gaussian {name}: expected a list of {k} numbers, got {value!r}", container, key)
        return np.array([read_number(v, ctx, f"gaussian {name}", value, i) for i, v in enumerate(value)])

    return read


def _matrix_reader(k: int, ctx: BuildContext):
    row = _vector_reader(k, ctx, "cov")

    def read(value: Any, container: Any, key: Any) -> np.ndarray:
        if not isinstance(value, list) or len(value) != k:
            raise ctx.error(f"gaussian cov: expected a {k}x{k} matrix, got {value!r}", container, key)
        return np.stack([row(v, value, i) for i, v in enumerate(value)])

    return read


def _check_covariances(cov: np.ndarray, ctx: BuildContext, what: str, params: Any) -> None:
    flat = cov.reshape(-1, cov.shape[-1], cov.shape[-1])
    if not np.allclose(flat, np.swapaxes(flat, 1, 2), rtol=1e-9, atol=1e-12):
        raise ctx.error(f"{what}: cov must be symmetric", params, "cov")
    eig = np.linalg.eigvalsh(flat)
    if (eig <= 0).any():
        raise ctx.error(f"{what}: cov must be positive definite (smallest eigenvalue {eig.min():.3g})", params, "cov")
