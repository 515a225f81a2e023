"""YAML 1.2 core-schema reading with source lines and duplicate-key detection.

PyYAML resolves scalars with YAML 1.1 rules (``no`` is a boolean, ``1e-6`` a
string, ``5_12`` the integer 512). Specs need the YAML 1.2 core schema, so we
take PyYAML's parser events (which give line marks) and build the values
ourselves.  Mappings become :class:`LMap` and sequences :class:`LList`:
ordinary ``dict``/``list`` that also remember the line of themselves and of
each of their items, so later validation can name the line of any value.

Specs hold plain data: a YAML tag (``!!python/object:...``, ``!custom``) is an
error, never a silently ignored annotation. The limits of :mod:`bprog.limits`
(values, nesting, integer digits) are checked while the events arrive.
"""

from __future__ import annotations

import math
import re
from typing import Any, TypeGuard

from .errors import LimitError, SpecError, shown
from .limits import DEFAULT_LIMITS, Limits, over

_INT = re.compile(r"^[-+]?[0-9]+$")
_OCT = re.compile(r"^0o[0-7]+$")
_HEX = re.compile(r"^0x[0-9a-fA-F]+$")
_FLOAT = re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$")
_INF = re.compile(r"^[-+]?\.(inf|Inf|INF)$")
_NAN = re.compile(r"^\.(nan|NaN|NAN)$")
_NULL = {"null", "Null", "NULL", "~", ""}
_TRUE = {"true", "True", "TRUE"}
_FALSE = {"false", "False", "FALSE"}


class LMap(dict):
    """A mapping that remembers its line and the line of each key."""

    line: int
    key_lines: dict[Any, int]

    def line_of(self, key: Any) -> int:
        """The line of ``key``.

        :param key: a key of the mapping.
        :returns: its line, or the mapping's own line for a key it does not have.
        """
        return self.key_lines.get(key, self.line)


class LList(list):
    """A sequence that remembers its line and the line of each item."""

    line: int
    item_lines: list[int]

    def line_of(self, index: int) -> int:
        if 0 <= index < len(self.item_lines):
            return self.item_lines[index]
        return self.line


def is_mapping(value: object) -> TypeGuard[LMap]:
    """Whether a value read from a spec is a mapping: this reader makes every mapping an :class:`LMap`, whose
    lines a reader may then ask for (a plain dict, a default the reader supplies, passes too)."""
    return isinstance(value, dict)


def is_sequence(value: object) -> TypeGuard[LList]:
    """Whether a value read from a spec is a sequence: this reader makes every sequence an ``LList``."""
    return isinstance(value, list)


def line_of(container: Any, key: Any, default: int | None = None) -> int | None:
    """The line of ``container[key]`` if the container knows it."""
    if isinstance(container, (LMap, LList)):
        return container.line_of(key)
    return getattr(container, "line", default)




_SPECIAL = {**dict.fromkeys(_NULL), **dict.fromkeys(_TRUE, True), **dict.fromkeys(_FALSE, False)}
_NUMBER_START = frozenset("0123456789+-.")


def resolve_plain(text: str, limits: Limits = DEFAULT_LIMITS) -> Any:
    """Resolve an untagged plain scalar by the YAML 1.2 core schema (integers of at most ``limits.int_digits``)."""
    if not text or text[0] not in _NUMBER_START:  # most plain scalars are words: one look at the first character
        return _SPECIAL.get(text, text) if len(text) <= 5 else text
    if _INT.match(text):
        _check_digits(len(text) - (text[0] in "+-"), limits)
        return int(text)
    if _FLOAT.match(text):
        return float(text)
    for pattern, base in ((_OCT, 8), (_HEX, 16)):
        if pattern.match(text):
            _check_digits(len(text) - 2, limits)
            return int(text[2:], base)
    if _INF.match(text):
        return -math.inf if text.startswith("-") else math.inf
    if _NAN.match(text):
        return math.nan
    return text


def _check_digits(digits: int, limits: Limits) -> None:
    if digits > limits.int_digits:
        raise LimitError(over("digits of an integer", digits, "int_digits", limits.int_digits))


class _Composer:
    """Builds plain values, LMap and LList straight from the parser's events, checking the limits as it goes.

    No node tree is built (PyYAML's takes some 300 bytes per value) and nothing
    is expanded before it is counted: every value counts against
    ``limits.yaml_nodes``, an alias as many values as its anchor holds, so an
    alias bomb is refused before it is expanded (an alias shares its anchor's
    value). Nesting is bounded by ``limits.yaml_depth``; tags are refused.
    """

    def __init__(self, text: str, source: str, limits: Limits) -> None:
        import yaml  # here, not at the top: a program taken from the cache reads no YAML (docs/loading.md)

        self.source, self.limits, self.yaml = source, limits, yaml
        # libyaml's parser when PyYAML was built with it (same nodes and marks, several times faster)
        self.loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)(text)
        self.anchors: dict[str, tuple[Any, int]] = {}  # anchor -> (value, how many values it holds)
        self.count = 0

    def fail(self, message: str, event: Any) -> SpecError:
        return SpecError(message, self.source, event.start_mark.line + 1 if event.start_mark else None)

    def document(self) -> Any:
        yaml = self.yaml
        try:
            return self._document()
        except yaml.MarkedYAMLError as exc:
            mark = exc.problem_mark or exc.context_mark
            line = mark.line + 1 if mark is not None else None
            problem = exc.problem or str(exc)
            raise SpecError(f"YAML syntax error: {problem}", self.source, line) from None
        except yaml.YAMLError as exc:
            raise SpecError(f"YAML error: {exc}", self.source) from None
        finally:
            self.loader.dispose()

    def _document(self) -> Any:
        yaml = self.yaml
        get = self.loader.get_event
        get()  # the stream's start
        event = get()
        if isinstance(event, yaml.StreamEndEvent):
            raise SpecError("the file is empty", self.source, 1)
        value = self._value(get())
        get()  # the document's end
        event = get()
        if not isinstance(event, yaml.StreamEndEvent):
            raise self.fail("a spec holds one YAML document; found a second one (a '---' line?)", event)
        return value

    def _value(self, first: Any) -> Any:
        """The value whose first event is ``first`` (an explicit stack: no recursion, whatever the depth)."""
        yaml = self.yaml
        get = self.loader.get_event
        stack: list[list[Any]] = []  # frames: [container, start event, count at start, pending key, key line]
        event = first
        while True:
            kind = type(event)
            if kind is yaml.ScalarEvent:  # the common case first: most events are numbers and words
                self.count += 1
                if self.count > self.limits.yaml_nodes:
                    self._add(0, event)
                if event.tag is not None:
                    self._check_tag(event)
                if event.style:  # quoted: a string (libyaml marks a plain scalar with "", PyYAML with None)
                    value = event.value
                else:
                    try:
                        value = resolve_plain(event.value, self.limits)
                    except LimitError as exc:
                        raise self.fail(exc.message, event) from None
                if event.anchor is not None:
                    self._anchor(event, value, 1)
            elif kind is yaml.SequenceStartEvent or kind is yaml.MappingStartEvent:
                stack.append(self._open(event, stack))
                event = get()
                continue
            elif kind is yaml.SequenceEndEvent or kind is yaml.MappingEndEvent:
                value, event, counted, _, _ = stack.pop()
                self._anchor(event, value, self.count - counted + 1)
            elif kind is yaml.AliasEvent:
                if event.anchor not in self.anchors:
                    raise self.fail(f"unknown alias *{shown(event.anchor)} (an alias names an anchor "
                                    "&NAME written before it, outside itself)", event)
                value, size = self.anchors[event.anchor]
                self._add(size, event)
            else:
                raise self.fail(f"unexpected YAML event {kind.__name__}", event)
            if not stack:
                return value
            frame = stack[-1]
            if type(frame[0]) is LList:
                frame[0].append(value)
                frame[0].item_lines.append(event.start_mark.line + 1)
            else:
                self._put(frame, value, event)
            event = get()

    def _open(self, event: Any, stack: list[list[Any]]) -> list[Any]:
        """The frame of a list or mapping that starts at ``event``."""
        yaml = self.yaml
        self._check_tag(event)
        if len(stack) >= self.limits.yaml_depth:
            raise self.fail(over("nesting of lists and mappings", len(stack) + 1, "yaml_depth",
                                 self.limits.yaml_depth), event)
        if stack and type(stack[-1][0]) is LMap and stack[-1][3] is _NO_KEY:
            raise self.fail("a mapping key must be a plain value", event)
        self._add(1, event)
        container: Any = LList() if type(event) is yaml.SequenceStartEvent else LMap()
        container.line = event.start_mark.line + 1
        if type(container) is LList:
            container.item_lines = []
        else:
            container.key_lines = {}
        return [container, event, self.count, _NO_KEY, None]

    def _put(self, frame: list[Any], value: Any, event: Any) -> None:
        """``value`` (which started at ``event``) into the mapping of ``frame``: as its next key or value."""
        container = frame[0]
        line = event.start_mark.line + 1
        if frame[3] is _NO_KEY:
            if isinstance(value, (LMap, LList)):
                raise self.fail("a mapping key must be a plain value", event)
            frame[3], frame[4] = value, line
        else:
            key, key_line = frame[3], frame[4]
            if key in container:
                raise SpecError(f"duplicate key {shown(key)} (first at line {container.key_lines[key]})",
                                self.source, key_line)
            container[key] = value
            container.key_lines[key] = key_line
            frame[3] = _NO_KEY

    def _check_tag(self, event: Any) -> None:
        tag = event.tag
        if tag is not None and tag != "!":
            raise self.fail(f"YAML tag {shown(_short_tag(tag))} is not allowed: a spec holds plain values "
                            "(numbers, words, lists, mappings); remove the tag or quote the value", event)

    def _add(self, size: int, event: Any) -> None:
        self.count += size
        if self.count > self.limits.yaml_nodes:
            raise self.fail(over("values in the document (aliases counted as often as they are used)",
                                 self.count, "yaml_nodes", self.limits.yaml_nodes), event)

    def _anchor(self, event: Any, value: Any, size: int) -> None:
        if event.anchor is not None:
            self.anchors[event.anchor] = (value, size)


_NO_KEY = object()


def _short_tag(tag: str) -> str:
    return "!!" + tag[len("tag:yaml.org,2002:"):] if tag.startswith("tag:yaml.org,2002:") else tag


def load_yaml(text: str, source: str = "<string>", limits: Limits = DEFAULT_LIMITS) -> Any:
    """Parse one YAML document into plain values, LMap and LList, within ``limits``.

    :param text: the YAML text (one document; bprog's own reader: no tags, anchors or aliases).
    :param source: the name its errors give it.
    :param limits: what may be read (nodes, depth, digits).
    :returns: the document: mappings as :class:`LMap`, sequences as ``LList``, each knowing its lines.
    :raises SpecError: if the text is not such a YAML document (the line named).
    :raises LimitError: if it has more nodes or depth than the limits allow.
    """
    return _Composer(text, source, limits).document()
