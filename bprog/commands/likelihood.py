"""``--likelihood``: soft evidence on the command line, the same as ``likelihood=`` in Python.

Each ``--likelihood`` is ``Var=label:weight,label:weight`` (values left out
weigh 0, as in Python), or the path of a JSON file (its name ends in
``.json``) holding ``{"Var": {"label": weight, ...}, ...}``. The weights are
checked as Python checks them (finite, non-negative, not all zero); a bad one
is refused with the flag or the file and line it came from.
"""

from __future__ import annotations

import argparse
import json
import os
from typing import TYPE_CHECKING, Any

from ..errors import BprogError, EvidenceError

if TYPE_CHECKING:  # the parser is built without numpy (docs/loading.md)
    from ..variables import Value

MAX_FILE_BYTES = 1 << 20  # a likelihood file is a few weights per variable; anything larger is refused unread
Likelihood = dict[str, dict["Value", float]]


def add_likelihood_argument(parser: argparse.ArgumentParser) -> None:
    """``--likelihood VAR=LABEL:W,LABEL:W | FILE.json``, repeatable."""
    parser.add_argument("--likelihood", action="append", default=None, metavar="VAR=LABEL:W,... | FILE.json",
                        help="soft evidence: weights of a variable's values (left out: 0), e.g. "
                             "'Cloudy=yes:0.9,no:0.1', or a JSON file {\"Cloudy\": {\"yes\": 0.9, \"no\": 0.1}}; "
                             "repeatable")


def read_likelihoods(program: Any, given: list[str] | None) -> Likelihood | None:
    """The soft evidence of every ``--likelihood`` (None without any), checked against ``program``.

    :param program: the loaded program (its variables' domains).
    :param given: the flag's values, in order.
    :returns: ``{"Var": {value: weight}}``, as ``Program.ask(likelihood=...)`` takes it.
    :raises EvidenceError: on a malformed flag or file, an unknown variable or value, a bad weight, or a
        variable weighted twice; the message names the flag or the file and line.
    """
    if not given:
        return None
    out: Likelihood = {}
    for text in given:
        items = _file_items(text) if text.endswith(".json") else [(f"--likelihood {text!r}", *_flag_item(text))]
        for where, name, weights in items:
            if name in out:
                raise EvidenceError(f"{where}: soft evidence for {name} is given twice")
            out[name] = _checked(program, where, name, weights)
    return out


def _flag_item(text: str) -> tuple[str, dict[str, Any]]:
    name, equals, pairs = text.partition("=")
    if not equals or not name.strip():
        raise EvidenceError(f"--likelihood {text!r}: expected VAR=LABEL:WEIGHT,LABEL:WEIGHT or a FILE.json")
    weights: dict[str, Any] = {}
    for pair in filter(None, (p.strip() for p in pairs.split(","))):
        label, colon, weight = pair.rpartition(":")
        if not colon or not label.strip():
            raise EvidenceError(f"--likelihood {text!r}: expected LABEL:WEIGHT, got {pair!r}")
        try:
            weights[label.strip()] = float(weight)
        except ValueError:
            raise EvidenceError(f"--likelihood {text!r}: the weight of {label.strip()} must be a number, "
                                f"got {weight.strip()!r:.40}") from None
    if not weights:
        raise EvidenceError(f"--likelihood {text!r}: give at least one LABEL:WEIGHT")
    return name.strip(), weights


def _file_items(path: str) -> list[tuple[str, str, Any]]:
    """(where, name, weights) for each variable of a JSON likelihood file."""
    try:
        size = os.path.getsize(path)
        if size > MAX_FILE_BYTES:
            raise EvidenceError(f"{path}: a likelihood file of {size:,} bytes is over the limit of "
                                f"{MAX_FILE_BYTES:,}")
        with open(path, encoding="utf-8") as handle:
            text = handle.read()
    except OSError as exc:
        raise EvidenceError(f"--likelihood {path}: cannot read it ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise EvidenceError(f"{path}: not UTF-8 text") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise EvidenceError(f"{path}: line {exc.lineno}, column {exc.colno}: not JSON ({exc.msg})") from None
    if not isinstance(data, dict) or not data:
        raise EvidenceError(f'{path}: line 1: expected an object {{"Var": {{"label": weight, ...}}, ...}}')
    items = []
    for name, weights in data.items():
        where = f"{path}: line {_line_of(text, name)}"
        if not isinstance(weights, dict) or not weights:
            raise EvidenceError(f'{where}: {name}: expected {{"label": weight, ...}}, got {json.dumps(weights):.40}')
        items.append((where, name, weights))
    return items


def _line_of(text: str, key: str) -> int:
    """The line where ``"key"`` first appears (1 if it is written with escapes)."""
    at = text.find(json.dumps(key))
    return 1 if at < 0 else text.count("\n", 0, at) + 1


def _checked(program: Any, where: str, name: str, weights: dict[str, Any]) -> dict["Value", float]:
    """Weights keyed by the variable's values, checked as ``likelihood=`` is (one error, located)."""
    from ..question import soft_weights

    try:
        var = program.variable(name)
        by_value = {var.parse(str(label)): weight for label, weight in weights.items()}
        soft_weights(var, by_value)
    except BprogError as exc:
        raise EvidenceError(f"{where}: {exc}") from None
    return {value: float(weight) for value, weight in by_value.items()}
