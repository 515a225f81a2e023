"""The ``learn`` form kind's parameters, read from a spec with located errors.

::

    P(Rot | Dir):       {learn: {form: table, prior: laplace}}
    P(Px | Dir Prox):   {learn: {form: gaussian, data: data/sensor.csv, min_sd: 2}}
    P(Dir_next Prox_next | Dir Prox Rot):
      learn:
        form: gaussian
        data: data/exploration.csv
        lagged: {state: [Dir, Prox], action: [Rot], lag: 9}

Keys: ``form`` (table or gaussian, required); ``data`` (a CSV file, relative to
the spec); ``unseen`` (uniform, pooled, ``{pooled: [some Right variables]}``
or error); for tables ``prior``
(laplace or none) or ``alpha`` (a Dirichlet pseudo-count); for gaussians
``min_sd`` (a number, or one number per Left variable), ``covariance`` (full:
one per cell; tied: one shared by all cells) and ``trim`` (a number, or one
number per Left variable: samples farther than that from their cell's median
are left out); ``lagged`` (build the records from a time series first, see
:mod:`bprog.learn.lagged`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from ..errors import DataError
from ..forms.base import BuildContext, Scope
from ..limits import TRIM_STATISTICS
from ..variables import Variable, is_number
from .lagged import Lag

FAMILIES = ("gaussian", "table")
UNSEEN = ("error", "pooled", "uniform")
PRIORS = {"laplace": 1.0, "none": 0.0}
COMMON_KEYS = ("form", "data", "unseen", "lagged")
FAMILY_KEYS = {"table": ("prior", "alpha"), "gaussian": ("min_sd", "covariance", "trim")}
COVARIANCES = ("full", "tied")
MAX_TRIM_STATISTICS = TRIM_STATISTICS  # cells x values of the trimmed variables
LAG_KEYS = ("state", "action", "lag", "suffix", "segment", "include_end")


@dataclass(frozen=True)
class LearnConfig:
    """How to learn one term. ``alpha`` is the Dirichlet pseudo-count (tables);
    ``min_sd`` maps Left variable names to their floor (gaussians; missing
    names get half their domain's grid step); ``covariance`` is ``full`` (one
    per cell) or ``tied`` (one for all cells); ``trim`` maps Left variable names
    to the largest distance from the cell's median a sample may have (gaussians)."""

    family: str
    alpha: float = 1.0
    prior: str | None = "laplace"  # how the prior was written: laplace, none, or None for alpha
    min_sd: Mapping[str, float] = field(default_factory=dict)
    covariance: str = "full"
    trim: Mapping[str, float] = field(default_factory=dict)
    unseen: str = "uniform"
    pool: tuple[str, ...] = ()  # unseen: {pooled: [...]}: pool over these Right variables only (empty: all)
    data: str | None = None
    lag: Lag | None = None

    def describe(self) -> str:
        """A few words for comments and reports: ``table, prior laplace``."""
        if self.family == "table":
            how = f"prior {self.prior}" if self.prior else f"alpha {self.alpha:g}"
        else:
            how = "min_sd " + (", ".join(f"{k} {v:g}" for k, v in self.min_sd.items()) or "default")
            if self.covariance != "full":
                how += f", covariance {self.covariance}"
            if self.trim:
                how += ", trim " + ", ".join(f"{k} {v:g}" for k, v in self.trim.items())
        lag = f", lag {self.lag.lag}" if self.lag else ""
        unseen = f"pooled over {' '.join(self.pool)}" if self.pool else self.unseen
        return f"{self.family}, {how}, unseen {unseen}{lag}"

    def to_spec(self) -> dict[str, Any]:
        spec: dict[str, Any] = {"form": self.family}
        if self.data is not None:
            spec["data"] = self.data
        if self.family == "table":
            if self.prior:
                spec["prior"] = self.prior
            else:
                spec["alpha"] = self.alpha
        else:
            if self.min_sd:
                spec["min_sd"] = dict(self.min_sd)
            if self.covariance != "full":
                spec["covariance"] = self.covariance
            if self.trim:
                spec["trim"] = dict(self.trim)
        spec["unseen"] = {"pooled": list(self.pool)} if self.pool else self.unseen
        if self.lag is not None:
            spec["lagged"] = _lag_spec(self.lag)
        return spec


def default_config(family: str) -> LearnConfig:
    return LearnConfig(family)


def read_config(scope: Scope, params: Any, ctx: BuildContext) -> LearnConfig:
    what = f"learn {scope.text()}"
    if not isinstance(params, dict):
        raise ctx.error(f"{what}: expected a mapping like {{form: table, prior: laplace}}")
    family = params.get("form")
    if family not in FAMILIES:
        got = f", got {family!r}" if "form" in params else ""
        raise ctx.error(f"{what}: 'form' must be one of {', '.join(FAMILIES)}{got}", params, "form")
    valid = COMMON_KEYS + FAMILY_KEYS[family]
    for key in params:
        if key not in valid:
            other = [f for f, keys in FAMILY_KEYS.items() if key in keys]
            hint = f" ({key} is for {other[0]} forms)" if other else ""
            raise ctx.error(f"{what}: unknown key {key!r}{hint}; valid: {', '.join(valid)}", params, key)
    fields: dict[str, Any] = {"family": family}
    if family == "table":
        fields.update(_read_prior(params, ctx, what))
    else:
        fields["min_sd"] = _read_per_left("min_sd", params, scope, ctx, what)
        fields["trim"] = _read_per_left("trim", params, scope, ctx, what)
        covariance = params.get("covariance", "full")
        if covariance not in COVARIANCES:
            raise ctx.error(f"{what}: covariance must be one of {', '.join(COVARIANCES)}, got {covariance!r}",
                            params, "covariance")
        fields["covariance"] = covariance
        _check_gaussian_scope(scope, ctx, what)
        _check_trim_size(scope, fields["trim"], params, ctx, what)
    fields["unseen"], fields["pool"] = _read_unseen(params, scope, ctx, what)
    if "data" in params:
        if not isinstance(params["data"], str) or not params["data"].strip():
            raise ctx.error(f"{what}: data is the path of a CSV file, got {params['data']!r}", params, "data")
        fields["data"] = params["data"]
    if "lagged" in params:
        fields["lag"] = _read_lag(params["lagged"], params, ctx, what)
    return LearnConfig(**fields)


def _read_unseen(params: Any, scope: Scope, ctx: BuildContext, what: str) -> tuple[str, tuple[str, ...]]:
    """``unseen``: a policy name, or ``{pooled: [Right variables]}`` to pool over those only."""
    unseen = params.get("unseen", "uniform")
    if isinstance(unseen, dict):
        names = [v.name for v in scope.right]
        pool = unseen.get("pooled")
        if list(unseen) != ["pooled"] or not isinstance(pool, list) or not pool \
                or not all(isinstance(n, str) for n in pool):
            raise ctx.error(f"{what}: unseen as a mapping is {{pooled: [some Right variables]}}, e.g. "
                            f"{{pooled: [{names[-1] if names else 'B'}]}}", params, "unseen")
        for name in pool:
            if name not in names:
                raise ctx.error(f"{what}: unseen: pooled: {name!r} is not a Right variable; valid: "
                                f"{', '.join(names) or '(none)'}", unseen, "pooled")
        return "pooled", tuple(dict.fromkeys(pool))
    if unseen not in UNSEEN:
        raise ctx.error(f"{what}: unseen must be one of {', '.join(UNSEEN)} (or {{pooled: [Right variables]}}), "
                        f"got {unseen!r}", params, "unseen")
    return unseen, ()


def _read_prior(params: Any, ctx: BuildContext, what: str) -> dict[str, Any]:
    if "prior" in params and "alpha" in params:
        raise ctx.error(f"{what}: give either prior (laplace or none) or alpha (a pseudo-count), not both",
                        params, "alpha")
    if "alpha" in params:
        alpha = params["alpha"]
        if not is_number(alpha) or not alpha >= 0 or alpha == float("inf"):
            raise ctx.error(f"{what}: alpha must be a number >= 0, got {alpha!r}", params, "alpha")
        return {"alpha": float(alpha), "prior": None}
    prior = params.get("prior", "laplace")
    if prior not in PRIORS:
        raise ctx.error(f"{what}: prior must be one of {', '.join(PRIORS)} (or give alpha), got {prior!r}",
                        params, "prior")
    return {"alpha": PRIORS[prior], "prior": prior}


def _read_per_left(key: str, params: Any, scope: Scope, ctx: BuildContext, what: str) -> dict[str, float]:
    """``min_sd`` or ``trim``: one positive number for every Left variable, or a mapping of some to numbers."""
    raw = params.get(key)
    if raw is None:
        return {}
    names = [v.name for v in scope.left]
    if is_number(raw):
        values = {n: raw for n in names}
    elif isinstance(raw, dict):
        for name in raw:
            if name not in names:
                raise ctx.error(f"{what}: {key}: {name!r} is not a Left variable; valid: {', '.join(names)}",
                                raw, name)
        values = dict(raw)
    else:
        raise ctx.error(f"{what}: {key} is a number, or a mapping of Left variables to numbers", params, key)
    for name, value in values.items():
        if not is_number(value) or not 0 < value < float("inf"):
            raise ctx.error(f"{what}: {key} must be a positive number, got {value!r}", params, key)
    return {n: float(v) for n, v in values.items()}


def grouped_left(scope: Scope, trim: Mapping[str, float]) -> tuple[Variable, ...]:
    """The Left variables a gaussian learner keeps statistics for per value: the circular and the trimmed ones."""
    return tuple(v for v in scope.left if v.circular or v.name in trim)


def _check_trim_size(scope: Scope, trim: Mapping[str, float], params: Any, ctx: BuildContext, what: str) -> None:
    """Trimming keeps statistics per value of the trimmed (and circular) variables; refuse sizes that cannot fit."""
    if not trim:
        return
    grouped = grouped_left(scope, trim)
    size = math.prod(v.card for v in scope.right + grouped)
    if size > MAX_TRIM_STATISTICS:
        names = ", ".join(v.name for v in grouped)
        raise ctx.error(f"{what}: trim keeps statistics per cell and per value of {names} (the trimmed "
                        f"and circular Left variables): {size:,} of them, more than {MAX_TRIM_STATISTICS:,}; trim "
                        "fewer variables", params, "trim")


def _check_gaussian_scope(scope: Scope, ctx: BuildContext, what: str) -> None:
    for var in scope.left:
        if not var.numeric:
            raise ctx.error(f"{what}: a gaussian needs numeric Left variables; {var.name} has labels "
                            f"({var.describe()})")


def _read_lag(raw: Any, params: Any, ctx: BuildContext, what: str) -> Lag:
    if not isinstance(raw, dict):
        raise ctx.error(f"{what}: lagged is a mapping like {{state: [Dir, Prox], action: [Rot], lag: 9}}",
                        params, "lagged")
    for key in raw:
        if key not in LAG_KEYS:
            raise ctx.error(f"{what}: lagged: unknown key {key!r}; valid: {', '.join(LAG_KEYS)}", raw, key)
    if "state" not in raw:
        raise ctx.error(f"{what}: lagged: missing 'state' (the variables observed at t and t + lag)", raw)
    names = {key: _names(raw.get(key, []), raw, key, ctx, what) for key in ("state", "action")}
    segment = raw.get("segment")
    if segment is not None and not isinstance(segment, str):
        raise ctx.error(f"{what}: lagged: segment is a column name", raw, "segment")
    include_end = raw.get("include_end", False)
    if not isinstance(include_end, bool):
        raise ctx.error(f"{what}: lagged: include_end is true or false", raw, "include_end")
    try:
        return Lag(names["state"], names["action"], raw.get("lag", 1), str(raw.get("suffix", "_next")),
                   segment, include_end)
    except DataError as exc:
        raise ctx.error(f"{what}: {exc}", raw) from None


def _names(value: Any, container: Any, key: str, ctx: BuildContext, what: str) -> tuple[str, ...]:
    items = [value] if isinstance(value, str) else value
    if not isinstance(items, list) or not all(isinstance(v, str) for v in items):
        raise ctx.error(f"{what}: lagged: {key} is a list of column names", container, key)
    return tuple(items)


def _lag_spec(lag: Lag) -> dict[str, Any]:
    spec: dict[str, Any] = {"state": list(lag.state), "action": list(lag.action), "lag": int(lag.lag)}
    if lag.suffix != "_next":
        spec["suffix"] = lag.suffix
    if lag.segment:
        spec["segment"] = lag.segment
    if lag.include_end:
        spec["include_end"] = True
    return spec
