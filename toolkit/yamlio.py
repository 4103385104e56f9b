"""Reading the YAML of robot and problem files, with bounds on what a file may ask for.

A file is refused (with a one-line error naming it) when it is larger than
``MAX_FILE_BYTES``, nested deeper than ``MAX_DEPTH``, uses more than ``MAX_ALIASES``
aliases, or would expand to more than ``MAX_NODES`` values once its aliases are followed
(a "billion laughs" bomb is a kilobyte of YAML): no file makes the toolkit hang or run out
of memory before it is checked.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from .errors import ToolkitError

MAX_FILE_BYTES = 1_000_000
MAX_DEPTH = 64
MAX_ALIASES = 100
MAX_NODES = 100_000


class _Refused(Exception):
    """Raised inside the loader when a bound is exceeded."""


class _BoundedLoader(yaml.SafeLoader):
    def __init__(self, stream) -> None:
        super().__init__(stream)
        self._depth = 0
        self._aliases = 0

    def compose_node(self, parent, index):
        if self.check_event(yaml.events.AliasEvent):
            self._aliases += 1
            if self._aliases > MAX_ALIASES:
                raise _Refused(f"more than {MAX_ALIASES} YAML aliases")
        self._depth += 1
        if self._depth > MAX_DEPTH:
            raise _Refused(f"nested deeper than {MAX_DEPTH} levels")
        try:
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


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
    except RecursionError:
        raise error(f"refused: nested too deeply (at most {MAX_DEPTH} levels)", file=file) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        raise error(
            f"not valid YAML: {getattr(exc, 'problem', None) or exc}",
            file=file,
            field=f"line {mark.line + 1}" if mark else None,
        ) from None
    return data
