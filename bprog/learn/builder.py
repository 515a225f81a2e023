"""The ``learn`` form kind: ``{learn: {form: table|gaussian, data: FILE, ...}}``.

With ``data`` the term is learned when the spec loads (the file is relative to
the spec) and becomes an ordinary learned table or gaussian. Without it, the
term is declared but not learned: the program loads, and a question that needs
the term raises :class:`~bprog.learn.forms.NotLearnedError`.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from ..data import read_csv
from ..errors import DataError
from ..forms.base import BuildContext, Form, Scope
from .config import read_config
from .fit import fit, learner_for
from .forms import Unlearned
from ..yamlsrc import line_of


def build_learn(scope: Scope, params: Any, ctx: BuildContext) -> Form:
    config = read_config(scope, params, ctx)
    if config.data is None:
        return Unlearned(scope, config, ctx.source, ctx.line)
    where = ctx.at(line_of(params, "data", ctx.line))
    path = where.file(config.data, f"learn {scope.text()}: data")
    learner = learner_for(scope, config)
    try:
        lag = config.lag
        columns = list(lag.state + lag.action) + ([lag.segment] if lag.segment else []) if lag \
            else [v.name for v in scope.variables]
        # named as the spec names it (relative to the spec), never by a path the user did not write
        data = replace(read_csv(path, columns, scope.text(), files=ctx.files), source=config.data)
        return fit(learner, lag.apply(data) if lag else data)
    except DataError as exc:
        raise where.error(f"learn {scope.text()}: {exc}") from None
