"""Reading the YAML of robot and problem files, with bounds on what a file may ask for.

A file is refused (with a one-line error naming it) when it is larger than
``MAX_FILE_BYTES``, nested deeper than ``MAX_DEPTH``, uses more than ``MAX_ALIASES``
aliases, or would expand to more than ``MAX_NODES`` values once its aliases are followed
(a "billion laughs" bomb is a kilobyte of YAML): no file makes the toolkit hang or run out
of memory before it is checked. An integer beyond the range of a float (a 5,000-digit one, say)
and a value YAML cannot build (a date such as ``2001-13-45``) are refused with their line.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from .errors import ToolkitError
from .validation import beyond_floats

MAX_FILE_BYTES = 1_000_000
MAX_DEPTH = 64
MAX_ALIASES = 100
MAX_NODES = 100_000


class _Refused(Exception):
    """Raised inside the loader when a bound is exceeded."""


class _BadValue(Exception):
    """Raised inside the loader for a value that cannot be built, with its node."""

    def __init__(self, message: str, node: yaml.Node) -> None:
        super().__init__(message)
        self.field = getattr(node, "field_path", "") or None
        self.line = node.start_mark.line + 1


def _integer(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    """A YAML integer that a float can hold (beyond ±1.8e308 every model overflows)."""
    try:
        value = yaml.SafeLoader.construct_yaml_int(loader, node)
    except ValueError:  # Python refuses to read integers of more than 4,300 digits
        value = None
    if value is None or beyond_floats(value):
        digits = len(node.value.lstrip("+-"))
        raise _BadValue(
            f"an integer of {digits:,} digits is beyond the range of a float (about ±1.8e308)", node
        )
    return value


def _field_path(base: str, index: object) -> str:
    """The dotted path (``joints[2].limits.lower``) of the node composed at ``index`` of the
    node at path ``base``."""
    if isinstance(index, int):
        return f"{base}[{index}]"
    if isinstance(index, yaml.ScalarNode):
        return f"{base}.{index.value}" if base else str(index.value)
    return base  # the document, or a key


class _BoundedLoader(yaml.SafeLoader):
    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self._depth = 0
        self._aliases = 0
        self._paths: list[str] = []

    def compose_node(self, parent: yaml.Node | None, index: object):
        if self.check_event(yaml.events.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise _Refused(f"more than {MAX_ALIASES} YAML aliases")
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise _Refused(f"nested deeper than {MAX_DEPTH} levels")
        self._paths.append(_field_path(self._paths[-1] if self._paths else "", index))
        try:
            node = super().compose_node(parent, index)
        finally:
            self._depth -= 1
            path = self._paths.pop()
        if not hasattr(node, "field_path"):  # an alias keeps its anchor's path
            node.field_path = path
        return node

    def compose_mapping_node(self, anchor: str | None) -> yaml.MappingNode:
        """A mapping node whose keys are unique, as YAML requires (PyYAML would keep the last),
        checked as written, before merge keys (``<<``) are flattened into it: keys are compared
        by their resolved value (``1`` and ``1.0`` are one key, ``1`` and ``"1"`` two)."""
        node = super().compose_mapping_node(anchor)
        seen: dict[tuple[str, object], int] = {}
        for key_node, _ in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag == "tag:yaml.org,2002:merge":
                continue
            key = self._key(key_node)
            if key in seen:
                key_node.field_path = _field_path(getattr(node, "field_path", ""), key_node)
                raise _BadValue(f"duplicate key {key_node.value!r} (first on line {seen[key]})", key_node)
            seen[key] = key_node.start_mark.line + 1
        return node

    def _key(self, key_node: yaml.ScalarNode) -> tuple[str, object]:
        """A scalar key as YAML compares it: its kind (text or number) and its value."""
        value = self.construct_object(key_node)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            return ("text" if isinstance(value, str) else type(value).__name__, value)
        return ("number", value)

    def construct_object(self, node: yaml.Node, deep: bool = False):
        try:
            return super().construct_object(node, deep)
        except (ValueError, TypeError, OverflowError) as exc:  # a date such as 2001-13-45
            raise _BadValue(f"cannot read {str(node.value)[:60]!r}: {exc}", node) from None


_BoundedLoader.add_constructor("tag:yaml.org,2002:int", _integer)


def _count_nodes(value: object, budget: list[int]) -> None:
    """Count values as if aliases were copies; raise past the budget (early, so it is bounded)."""
    budget[0] -= 1
    if budget[0] < 0:
        raise _Refused(f"more than {MAX_NODES:,} values once its aliases are expanded")
    if isinstance(value, dict):
        for k, v in value.items():
            _count_nodes(k, budget)
            _count_nodes(v, budget)
    elif isinstance(value, list):
        for v in value:
            _count_nodes(v, budget)


def load_yaml(path: str | Path, error: type[ToolkitError]) -> object:
    """The YAML document of ``path``, within the bounds above.

    Raises:
        error: (a :class:`ToolkitError` subclass) naming the file (and the line for syntax
            errors) when it cannot be read, is not valid YAML, or exceeds a bound.
    """
    path = Path(path)
    file = str(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise error(f"file too large ({size:,} bytes; at most {MAX_FILE_BYTES:,})", file=file)
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise error(f"cannot read: {exc}", file=file) from None
    try:
        data = yaml.load(text, Loader=_BoundedLoader)  # noqa: S506 (a SafeLoader, bounded)
        _count_nodes(data, [MAX_NODES])
    except _Refused as exc:
        raise error(f"refused: {exc}", file=file) from None
    except _BadValue as exc:
        raise error(f"{exc} (line {exc.line})", file=file, field=exc.field) from None
    except RecursionError:
        raise error(f"refused: nested too deeply (at most {MAX_DEPTH} levels)", file=file) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark else None
        if isinstance(exc, yaml.reader.ReaderError):  # a control character: its message has two lines
            line = text.count("\n", 0, exc.position) + 1
            problem = f"the character #x{exc.character:04x} is not allowed (write it as an escape in quotes)"
        else:
            problem = " ".join(str(getattr(exc, "problem", None) or exc).split())
        raise error(f"not valid YAML: {problem}", file=file, field=f"line {line}" if line else None) from None
    return data
