"""Answers to questions: a distribution over the searched variables."""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Any, Iterator, Sequence

import numpy as np

from .errors import BprogError, EvidenceError
from .variables import Value, Variable


_set = object.__setattr__  # a Distribution refuses attribute writes; its constructor writes through this
_accumulate = np.add.accumulate


class Distribution:
    """P(search | known): ``probs`` has one axis per searched variable and sums to 1.

    Immutable and cheap to make (a control loop makes one per step): ``log_probs``,
    the exact log-probabilities (finite where ``probs`` underflow to 0), are given
    by log-space answers and otherwise computed from ``probs`` when first asked for.
    An approximate answer says how good it is: sampling methods give ``stderr``
    (shaped like ``probs``), ``samples`` and ``effective_samples``, loopy belief
    propagation ``converged`` and ``change`` (its last update's largest difference).
    """

    __slots__ = ("variables", "probs", "_given", "_log", "_quality")
    variables: tuple[Variable, ...]
    probs: np.ndarray
    _given: dict[str, Value] | tuple[tuple[Variable, ...], Sequence[int]] | None  # see __init__
    _log: np.ndarray | tuple[np.ndarray, float] | None
    _quality: tuple[str, np.ndarray | None, bool | None, float | None, int | None, float | None] | None

    def __init__(self, variables: tuple[Variable, ...], probs: np.ndarray, known: dict[str, Value] | None = None,
                 log_probs: np.ndarray | None = None, method: str = "exact", stderr: np.ndarray | None = None,
                 converged: bool | None = None, change: float | None = None, *,
                 evidence: tuple[tuple[Variable, ...], Sequence[int]] | None = None,
                 log_weights: tuple[np.ndarray, float] | None = None, samples: int | None = None,
                 effective_samples: float | None = None) -> None:
        """An answer; a question makes it (a user rarely does).

        :param variables: the searched variables, one axis of ``probs`` each.
        :param probs: the probabilities, shaped by the variables' domains, summing to 1.
        :param known: the Known values it is conditioned on, by name.
        :param log_probs: the exact log-probabilities, if the answer was computed in logs.
        :param method: ``"exact"``, or the approximate method that gave it (``"importance"``, ``"gibbs"``,
            ``"lbp"``).
        :param stderr: sampling methods: the standard error of each probability, shaped like ``probs``.
        :param converged: loopy belief propagation: whether it converged.
        :param change: loopy belief propagation: its last update's largest difference.
        :param evidence: the Known variables and their domain indices, instead of ``known``: the dict of
            Known values is then made when first asked for (a control loop never asks).
        :param log_weights: unnormalised log-weights and the log of their total, instead of ``log_probs``:
            the exact log-probabilities are then their difference, taken when first asked for.
        :param samples: sampling methods: the samples the estimate averages.
        :param effective_samples: sampling methods: the effective sample size (see the property).
        :raises BprogError: if both ``known`` and ``evidence``, or both ``log_probs`` and ``log_weights``, are
            given.
        """
        if known is not None and evidence is not None:
            raise BprogError("a Distribution takes known= or evidence=, not both")
        if log_probs is not None and log_weights is not None:
            raise BprogError("a Distribution takes log_probs= or log_weights=, not both")
        _set(self, "variables", variables)
        _set(self, "probs", probs)
        _set(self, "_given", known if evidence is None else evidence)  # a dict, or (variables, indices)
        _set(self, "_log", log_probs if log_weights is None else log_weights)  # an array, or (weights, log total)
        quality = (method, stderr, converged, change, samples, effective_samples)
        _set(self, "_quality", None if method == "exact" and quality[1:] == (None,) * 5 else quality)

    @classmethod
    def exact(cls, variables: tuple[Variable, ...], probs: np.ndarray, evidence: tuple[tuple[Variable, ...], Sequence[int]],
              log_probs: np.ndarray | None = None) -> "Distribution":
        """An exact answer given its Known variables and their indices: what ``Distribution(variables, probs,
        log_probs=log_probs, evidence=evidence)`` makes, without checking its arguments (a question's call).

        :param variables: the searched variables.
        :param probs: the probabilities.
        :param evidence: the Known variables and their domain indices.
        :param log_probs: the exact log-probabilities, if computed in logs.
        :returns: the answer.
        """
        self = cls.__new__(cls)
        _set(self, "variables", variables)
        _set(self, "probs", probs)
        _set(self, "_given", evidence)
        _set(self, "_log", log_probs)
        _set(self, "_quality", None)
        return self

    @property
    def known(self) -> dict[str, Value]:
        """The Known values the answer is conditioned on, by variable name."""
        given = self._given
        if not isinstance(given, dict):
            given = {} if given is None else {v.name: v.values[i] for v, i in zip(*given)}
            _set(self, "_given", given)
        return given

    @property
    def method(self) -> str:
        """``exact``, or the approximate method that gave the answer."""
        return "exact" if self._quality is None else self._quality[0]

    @property
    def stderr(self) -> np.ndarray | None:
        """Sampling methods: the standard error of each probability (shaped like ``probs``)."""
        return None if self._quality is None else self._quality[1]

    @property
    def converged(self) -> bool | None:
        """Loopy belief propagation: whether it converged."""
        return None if self._quality is None else self._quality[2]

    @property
    def change(self) -> float | None:
        """Loopy belief propagation: its last update's largest difference."""
        return None if self._quality is None else self._quality[3]

    @property
    def samples(self) -> int | None:
        """Sampling methods: the samples the estimate averages (after burn-in for Gibbs)."""
        return None if self._quality is None else self._quality[4]

    @property
    def effective_samples(self) -> float | None:
        """Sampling methods: the effective sample size.

        Importance sampling: Kish's (sum w)^2 / sum w^2, the independent draws
        the weighted ones are worth; far below ``samples`` means the evidence is
        unlikely under the prior and few draws carry the answer. Gibbs: the
        independent draws that would give its standard errors; close to its
        number of chains (256) means the chains hardly move.
        """
        return None if self._quality is None else self._quality[5]

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"a Distribution is immutable; cannot set {name}")

    def __repr__(self) -> str:
        return f"Distribution({', '.join(self.names)} | {self.known}, probs={self.probs!r})"

    @property
    def log_probs(self) -> np.ndarray:
        """The log-probabilities (exact where given by a log-space answer)."""
        log = self._log
        if isinstance(log, tuple):
            weights, log_total = log
            log = weights - log_total
            _set(self, "_log", log)
        elif log is None:
            with np.errstate(divide="ignore"):
                log = np.log(self.probs)
            _set(self, "_log", log)
        return log

    def log_prob(self, value: Value | tuple[Value, ...]) -> float:
        """log P(value): finite even when the probability itself underflows to 0.

        :param value: a value of the searched variable (a tuple of values for several).
        :returns: the natural log of its probability.
        :raises EvidenceError: if the value is not in the domain.
        """
        values = value if isinstance(value, tuple) else (value,)
        index = tuple(v.index(x) for v, x in zip(self.variables, values))
        return float(self.log_probs[index])

    @property
    def names(self) -> tuple[str, ...]:
        """The searched variables' names, in order."""
        return tuple(v.name for v in self.variables)

    def __getitem__(self, value: Value | tuple[Value, ...]) -> float:
        values = value if isinstance(value, tuple) else (value,)
        if len(values) != len(self.variables):
            raise EvidenceError(f"expected {len(self.variables)} values ({', '.join(self.names)}), got {values!r}")
        return float(self.probs[tuple(v.index(x) for v, x in zip(self.variables, values))])

    def rows(self) -> Iterator[tuple[tuple[Value, ...], float]]:
        """(values, probability) for every configuration, in row-major domain order.

        :returns: an iterator over the pairs.
        """
        for combo in itertools.product(*(range(v.card) for v in self.variables)):
            yield tuple(v.values[i] for v, i in zip(self.variables, combo)), float(self.probs[combo])

    def _unflatten(self, flat: int) -> Value | tuple[Value, ...]:
        return value_at(self.variables, flat)

    def best(self) -> Value | tuple[Value, ...]:
        """The most probable value (a tuple for several searched variables); first on ties.

        :returns: the value.
        """
        return self._unflatten(int(np.argmax(self.probs)))

    def draw(self, rng: np.random.Generator, size: int | None = None) -> Any:
        """Values drawn from the distribution with the given generator.

        Inverse CDF on one uniform per draw: the same values, from the same stream,
        as ``rng.choice(n, p=probs)``, without its checks on every call.

        :param rng: the generator (``numpy.random.default_rng(seed)``).
        :param size: the number of draws; None draws one.
        :returns: a value (a tuple for several searched variables), or a list of ``size`` of them.
        :raises BprogError: if ``rng`` is not a numpy Generator.
        """
        if not isinstance(rng, np.random.Generator):
            raise BprogError("draw needs a numpy.random.Generator, e.g. numpy.random.default_rng(0)")
        picks = cumulative(self.probs).searchsorted(rng.random(size), "right")
        if size is None:
            return self._unflatten(int(picks))
        return [self._unflatten(int(i)) for i in np.atleast_1d(picks)]

    def expectation(self) -> float | tuple[float, ...]:
        """The mean of each numeric searched variable; for a circular one, the circular mean.

        The circular mean is the angle of the probability-weighted sum of unit
        vectors, in value units, within [lo - step/2, hi + step/2) for values lo..hi:
        a posterior symmetric about 0 gives 0, one split between the two ends of
        the range gives the wrap point between them.

        :returns: the mean (a tuple, one per searched variable, for several).
        :raises BprogError: if a searched variable has labels, not numbers.
        """
        means = []
        for axis, var in enumerate(self.variables):
            if not var.numeric:
                raise BprogError(f"expectation needs numbers; {var.name} has labels ({var.describe()})")
            marginal = self._marginal_of(axis)
            means.append(_circular_mean(var, marginal) if var.circular else float(marginal @ var.points))
        return means[0] if len(means) == 1 else tuple(means)

    def circular_spread(self) -> float | tuple[float, ...]:
        """1 - the mean resultant length, for each circular searched variable (0: all mass on one value).

        :returns: the spread (a tuple, one per searched variable, for several).
        :raises BprogError: if a searched variable is not circular and numeric.
        """
        spreads = []
        for axis, var in enumerate(self.variables):
            if not var.circular or not var.numeric:
                raise BprogError(f"circular_spread needs circular numeric variables; {var.name} is not circular")
            c, s = _resultant(var, self._marginal_of(axis))
            spreads.append(float(1.0 - np.hypot(c, s)))
        return spreads[0] if len(spreads) == 1 else tuple(spreads)

    def _marginal_of(self, axis: int) -> np.ndarray:
        other = tuple(i for i in range(self.probs.ndim) if i != axis)
        return self.probs.sum(axis=other) if other else self.probs

    def entropy(self, base: float = 2.0) -> float:
        """Shannon entropy, in bits by default.

        :param base: the logarithm's base (2: bits; e: nats).
        :returns: the entropy.
        """
        p = self.probs[self.probs > 0]
        return float(-(p * np.log(p)).sum() / np.log(base))

    def marginal(self, names: list[str] | tuple[str, ...]) -> "Distribution":
        """The distribution of some of the searched variables, the others summed out.

        :param names: the variables kept, in the order wanted.
        :returns: their distribution, with the same Known values.
        :raises ValueError: if a name is not a searched variable.
        """
        keep = [self.names.index(n) for n in names]
        other = tuple(i for i in range(len(self.variables)) if i not in keep)
        probs = self.probs.sum(axis=other) if other else self.probs
        order = np.argsort(np.argsort(keep))
        probs = np.transpose(probs, order) if len(keep) > 1 else probs
        return Distribution(tuple(self.variables[i] for i in keep), probs, dict(self.known))

    def to_json(self) -> dict[str, Any]:
        """The answer as ``bprog ask --json`` prints it.

        :returns: ``{"search": [...], "known": {...}, "rows": [{NAME: value, ..., "p": p}, ...]}``, and the
            method and its quality for an approximate answer (``stderr`` per row, ``samples`` and
            ``effective_samples`` for a sampling method; ``converged`` and ``change`` for lbp).
        """
        rows = [{**{n: _plain(x) for n, x in zip(self.names, values)}, "p": p} for values, p in self.rows()]
        if self.stderr is not None:
            for row, se in zip(rows, self.stderr.reshape(-1)):
                row["stderr"] = float(se)
        data: dict[str, Any] = {"search": list(self.names), "known": {k: _plain(v) for k, v in self.known.items()},
                                "rows": rows}
        if self.method != "exact":
            data["method"] = self.method
            if self.converged is not None:
                data["converged"] = bool(self.converged)
                data["change"] = None if self.change is None else float(self.change)
            if self.samples is not None:  # a sampling method (Gibbs' effective size may be unknown: null)
                data["samples"] = self.samples
                data["effective_samples"] = None if self.effective_samples is None else float(self.effective_samples)
        return data

    def quality(self) -> str:
        """One line on how good an approximate answer is ('' for an exact one).

        :returns: the line.
        """
        if self.method == "exact":
            return ""
        if self.stderr is not None:
            line = f"{self.method}: largest standard error {float(np.max(self.stderr)):.2g}"
            if self.effective_samples is None:
                return line
            of = "" if self.samples is None else f" of {self.samples:,} samples"
            return f"{line}, effective sample size {self.effective_samples:,.0f}{of}"
        state = "converged" if self.converged else "did not converge"
        return f"{self.method}: {state}, last change {self.change:.2g}"

    def _repr_html_(self) -> str:
        """A table with bars, as the command line prints (notebooks show it)."""
        from .html import answer_html

        return answer_html(self.to_json(), note="" if self.method == "exact" else self.method)

    def plot(self, ax: Any = None) -> Any:
        """A bar chart (one searched variable) or a heat map (two) on ``ax``, or a new figure.

        :param ax: matplotlib Axes to draw on (default: a new figure's).
        :returns: the Axes.
        :raises bprog.plot.MissingExtraError: without matplotlib (the ``figures`` extra).
        :raises BprogError: for three searched variables or more.
        """
        from .plot import plot_answer

        return plot_answer(self, ax)


@dataclass(frozen=True, eq=False)
class ConditionalTable:
    """P(search | given, known) for every configuration of the unbound ``given`` variables.

    ``probs`` has the given axes first, then the searched ones. Configurations
    of ``given`` that have probability zero under the evidence are marked
    impossible in ``possible`` and carry no distribution. ``table[value, ...]`` (one value per given
    variable) is the :class:`Distribution` for that configuration, or raises :class:`ImpossibleEvidence`.

    :param given: the Known variables left unbound, one leading axis of ``probs`` each.
    :param variables: the searched variables, the trailing axes of ``probs``.
    :param probs: the probabilities, each given configuration's summing to 1 (or 0 where impossible).
    :param possible: a boolean array over the given axes: whether that configuration is possible.
    :param known: the Known values bound, by name.
    """

    given: tuple[Variable, ...]
    variables: tuple[Variable, ...]
    probs: np.ndarray
    possible: np.ndarray
    known: dict[str, Value] = field(default_factory=dict)

    def __getitem__(self, values: Value | tuple[Value, ...]) -> Distribution:
        values = values if isinstance(values, tuple) else (values,)
        index = tuple(v.index(x) for v, x in zip(self.given, values))
        if not self.possible[index]:
            from .errors import ImpossibleEvidence

            raise ImpossibleEvidence({**self.known, **{v.name: x for v, x in zip(self.given, values)}})
        known = {**self.known, **{v.name: x for v, x in zip(self.given, values)}}
        return Distribution(self.variables, self.probs[index], known)

    def to_json(self) -> dict[str, Any]:
        """The table as ``bprog ask --json`` prints it: a row per possible configuration of the given and
        searched variables.

        :returns: ``{"search": [...], "known": {...}, "rows": [...]}``.
        """
        rows = []
        given_names = [v.name for v in self.given]
        names = [v.name for v in self.variables]
        for gcombo in itertools.product(*(range(v.card) for v in self.given)):
            if not self.possible[gcombo]:
                continue
            gvals = {n: _plain(v.values[i]) for n, v, i in zip(given_names, self.given, gcombo)}
            sub = self.probs[gcombo]
            for scombo in itertools.product(*(range(v.card) for v in self.variables)):
                svals = {n: _plain(v.values[i]) for n, v, i in zip(names, self.variables, scombo)}
                rows.append({**gvals, **svals, "p": float(sub[scombo])})
        return {"search": names, "known": {k: _plain(v) for k, v in self.known.items()}, "rows": rows}

    def _repr_html_(self) -> str:
        """A table with bars over the given and searched variables (notebooks show it)."""
        from .html import answer_html

        return answer_html(self.to_json())


@dataclass(frozen=True, eq=False)
class MostProbable:
    """The most probable configuration of the searched variables given the evidence, and its probability.

    ``p`` is P(best | evidence), with the free variables summed out (marginal MAP).
    """

    variables: tuple[Variable, ...]
    values: dict[str, Value]
    p: float
    log_p: float
    known: dict[str, Value] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {"search": [v.name for v in self.variables], "known": {k: _plain(v) for k, v in self.known.items()},
                "best": {k: _plain(v) for k, v in self.values.items()}, "p": self.p}


def value_at(variables: Sequence[Variable], flat: int) -> Value | tuple[Value, ...]:
    """The value (a tuple for several variables) at a flat row-major index of their joint domain."""
    if len(variables) == 1:
        return variables[0].values[flat]
    values = []
    for var in reversed(variables):  # row-major: the last variable varies fastest
        flat, i = divmod(flat, var.card)
        values.append(var.values[i])
    return tuple(reversed(values))


def cumulative(probs: np.ndarray) -> np.ndarray:
    """The cumulative distribution :meth:`Distribution.draw` inverts: flat, row-major, its last entry exactly 1.

    For a stack of answers (rows, ...), :func:`cumulative_rows` gives each row's, bit for bit the same.
    """
    cdf = _accumulate(probs.reshape(-1))  # ndarray.cumsum without its Python wrapper
    cdf /= cdf[-1]
    return cdf


def cumulative_rows(probs: np.ndarray) -> np.ndarray:
    """:func:`cumulative` of each ``probs[r]`` at once, shape (rows, size): the same sums in the same order."""
    cdf = _accumulate(probs.reshape(len(probs), -1), 1)
    cdf /= cdf[:, -1:]
    return cdf


def _resultant(var: Variable, marginal: np.ndarray) -> tuple[float, float]:
    angles = 2.0 * np.pi * (var.points - var.points[0]) / var.period
    return float(marginal @ np.cos(angles)), float(marginal @ np.sin(angles))


def _circular_mean(var: Variable, marginal: np.ndarray) -> float:
    c, s = _resultant(var, marginal)
    step = var.period / var.card
    turns = np.arctan2(s, c) / (2.0 * np.pi) * var.period  # offset from the first value, in value units
    offset = round(turns + step / 2.0, 9) % var.period - step / 2.0
    return float(var.points[0] + offset)


def _plain(value: Value) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    return value
