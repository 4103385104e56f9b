"""Help for a mistyped name: the close matches of a key, a problem or a robot (difflib), and the
keys a file's schema accepts at a field."""

from __future__ import annotations

import difflib
import re
import typing
from collections.abc import Iterable
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # the models are pydantic's; this module loads no pydantic (import toolkit stays light)
    from pydantic import BaseModel


def close_matches(word: str, choices: Iterable[str], n: int = 3) -> list[str]:
    """The choices nearest ``word``, best first: a case-insensitive match, then difflib's matches
    of ratio ≥ 0.6 within 0.15 of the best one (so that one clear match comes alone)."""
    choices = list(dict.fromkeys(choices))
    by_case = [c for c in choices if c.lower() == str(word).lower() and c != word]
    ratios = sorted(
        ((difflib.SequenceMatcher(None, str(word), c).ratio(), c) for c in choices), key=lambda rc: -rc[0]
    )
    best = ratios[0][0] if ratios else 0.0
    near = [c for r, c in ratios if r >= 0.6 and r >= best - 0.15]
    return list(dict.fromkeys(by_case + near))[:n]


def did_you_mean(word: str, choices: Iterable[str]) -> str:
    """``"did you mean 'alpha'?"`` (or two or three names), or ``""`` when none is close."""
    near = close_matches(word, choices)
    if not near:
        return ""
    return "did you mean " + " or ".join(repr(c) for c in near) + "?"


def _types(annotation: object) -> list:
    """An annotation and the types inside it (``X | None``, ``list[X]``)."""
    found, todo = [], [annotation]
    while todo:
        t = todo.pop()
        found.append(t)
        todo += list(typing.get_args(t))
    return found


def keys_at(model: type[BaseModel] | None, where: str) -> list[str]:
    """The keys a model accepts at the mapping that holds field path ``where`` (``circle.radiuss``
    → the circle's keys, ``joints[0].alfa`` → a joint's), or [] when that is not a model."""
    parts = [part for part in re.sub(r"\[\d+\]", "", where).split(".") if part][:-1]
    for part in parts:
        field_info = model.model_fields.get(part) if model is not None else None
        if field_info is None:
            return []
        model = next(
            (t for t in _types(field_info.annotation) if isinstance(t, type) and hasattr(t, "model_fields")),
            None,
        )
    return sorted(model.model_fields) if model is not None else []


def unknown_key(model: type[BaseModel] | None, where: str) -> str:
    """The message for an unknown key at ``where``: the close valid keys, then all of them."""
    keys = keys_at(model, where) if where else []
    if not keys:
        return "unknown key"
    hint = did_you_mean(re.split(r"[.\]]", where)[-1], keys)
    return f"unknown key ({hint + ' ' if hint else ''}valid: {', '.join(keys)})"
