"""The gaussian form: a normal density discretised over an ordered domain.

P(Left = x | right) is the normal density at each domain point x, normalised
over the domain points (so the answer is a proper distribution whatever the
mean). On a circular variable the difference x - mean wraps into
[-period/2, period/2). Works in log space: a point far from the mean gets a
very negative log-probability, never an underflowed 0.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np
from ..logspace import logsumexp

from .base import BuildContext, Form, Scope, check_array
from .exprparams import cell_suffix, is_expression, read_parameter_grid, written
from .params import read_conditional, read_number
from .table import nested_spec


@dataclass(frozen=True, eq=False)
class Gaussian(Form):
    """``mean`` has shape (right..., k); ``cov`` (right..., k, k); k = len(left).

    ``expressions`` holds the parameters (``mean``, ``sd``, ``cov``) that were written as expressions,
    as written: :meth:`to_spec` writes them back instead of their values.
    """

    kind = "gaussian"
    scope: Scope
    mean: np.ndarray
    cov: np.ndarray
    expressions: Mapping[str, Any] = field(default_factory=dict, kw_only=True)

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

    def verify(self) -> None:
        right, k = tuple(v.card for v in self.scope.right), len(self.scope.left)
        mean = check_array(self.mean, right + (k,), "f", f"mean of {self.scope.text()}")
        cov = check_array(self.cov, right + (k, k), "f", f"covariance of {self.scope.text()}")
        if not (np.isfinite(mean).all() and np.isfinite(cov).all()):
            raise ValueError(f"gaussian {self.scope.text()}: a parameter is not finite")
        np.linalg.cholesky(cov)  # LinAlgError, a ValueError, unless every covariance is positive definite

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
        if {"sd", "cov"} & set(self.expressions):
            params.pop("sd", None)
            params.pop("cov", None)
        return {"gaussian": {**params, **self.expressions}}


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
    vector = () if k == 1 else (k,)
    mean = _read_parameter(params, "mean", vector, _vector_reader(k, ctx, "mean"), scope, ctx)
    if "sd" in params:
        sd = _read_parameter(params, "sd", vector, _vector_reader(k, ctx, "sd"), scope, ctx)
        flat = sd.reshape(-1, k)
        bad = np.flatnonzero((flat <= 0).any(axis=1))
        if bad.size:
            cell = int(bad[0])
            raise ctx.error(f"{what}: sd must be positive, got {flat[cell][flat[cell] <= 0][0]:g}"
                            f"{_where(scope, flat, cell)}", params, "sd")
        with np.errstate(over="ignore"):  # an overflow is refused below, by its value
            variance = sd**2
        huge = np.flatnonzero(~np.isfinite(variance.reshape(-1, k)).all(axis=1))
        if huge.size:
            cell = int(huge[0])
            raise ctx.error(f"{what}: sd {flat[cell].max():g} is too large for floats (its square overflows)"
                            f"{_where(scope, flat, cell)}", params, "sd")
        cov = np.einsum("...k,kl->...kl", variance, np.eye(k))
    else:
        if k == 1:
            raise ctx.error(f"{what}: a 1-D gaussian takes 'sd', not 'cov'", params, "cov")
        cov = _read_parameter(params, "cov", (k, k), _matrix_reader(k, ctx), scope, ctx)
        _check_covariances(cov, ctx, what, params, scope)
    _check_computable(mean, cov, scope, ctx, what, params, "sd" if "sd" in params else "cov")
    mean.setflags(write=False)
    cov.setflags(write=False)
    expressions = {name: written(params[name], ctx) for name in ("mean", "sd", "cov")
                   if name in params and is_expression(params[name])}
    return Gaussian(scope, mean, cov, expressions=expressions)


def _read_parameter(params: Any, name: str, leaf: tuple[int, ...], read_leaf, scope: Scope,
                    ctx: BuildContext) -> np.ndarray:
    """Parameter ``name`` at every Right configuration: shape (right..., k) for a vector, (right..., k, k) for cov."""
    value, what = params[name], f"gaussian of {scope.text()} {name}"
    if is_expression(value):
        array = read_parameter_grid(value, leaf, scope, ctx, what, params, name)
    else:
        array = read_conditional(value, scope.right, len(leaf), read_leaf, ctx, what, params, name)
    k = len(scope.left)
    return array.reshape(tuple(v.card for v in scope.right) + ((k,) if len(leaf) < 2 else (k, k)))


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


def _check_computable(mean: np.ndarray, cov: np.ndarray, scope: Scope, ctx: BuildContext, what: str, params: Any,
                      key: str) -> None:
    """Refuse a spread too small for floats: ((x - mean) / sd)^2 must stay finite over the domain, or every
    point would get -inf (a NaN table, an impossible program) instead of a density."""
    k = len(scope.left)
    lows = np.array([v.points.min() for v in scope.left])
    highs = np.array([v.points.max() for v in scope.left])
    flat_mean, flat_cov = mean.reshape(-1, k), cov.reshape(-1, k, k)
    far = np.maximum(np.abs(flat_mean - lows), np.abs(flat_mean - highs)).max(axis=1)
    smallest = np.linalg.eigvalsh(flat_cov).min(axis=1)
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        bound = k * far**2 / smallest
    bad = np.flatnonzero(~np.isfinite(bound) | (smallest < np.finfo(float).tiny))
    if bad.size:
        cell = int(bad[0])
        raise ctx.error(f"{what}: {key} is too small for floats: ((x - mean) / sd)^2 overflows at {far[cell]:g} from "
                        f"the mean (make {key} larger, or bring the mean nearer the domain)"
                        f"{_where(scope, np.concatenate([flat_mean, flat_cov.reshape(len(far), -1)], 1), cell)}",
                        params, key)


def _where(scope: Scope, flat: np.ndarray, cell: int) -> str:
    """`` at Pos=3``, naming the Right configuration of a bad parameter when the parameter varies with them."""
    return cell_suffix(scope, cell) if not (flat == flat[0]).all() else ""


def _check_covariances(cov: np.ndarray, ctx: BuildContext, what: str, params: Any, scope: Scope) -> None:
    flat = cov.reshape(-1, cov.shape[-1], cov.shape[-1])
    where = lambda cell: _where(scope, flat, cell)  # noqa: E731
    symmetric = np.isclose(flat, np.swapaxes(flat, 1, 2), rtol=1e-9, atol=1e-12).all(axis=(1, 2))
    if not symmetric.all():
        raise ctx.error(f"{what}: cov must be symmetric{where(int(np.flatnonzero(~symmetric)[0]))}", params, "cov")
    eig = np.linalg.eigvalsh(flat)
    bad = np.flatnonzero((eig <= 0).any(axis=1))
    if bad.size:
        cell = int(bad[0])
        raise ctx.error(f"{what}: cov must be positive definite (smallest eigenvalue {eig[cell].min():.3g})"
                        f"{where(cell)}", params, "cov")
