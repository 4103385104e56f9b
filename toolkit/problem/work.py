"""Bounds on the work a whole problem file may ask for, checked when it is loaded.

A file runs once per entry of ``configurations``: the bounds of one run (a tracking run's
steps, a simulation's periods) are not enough, 500 configurations of a 100 s circle are 50
million steps. Each kind counts its work in one unit, summed over the file's runs, and the
total is refused past the kind's bound (:data:`WORK`) with a message naming the file, the
field and the count, before anything runs. The bounds keep a file under about a minute on a
2-core machine at the per-unit rates measured on the PHANTOM (``docs/explanation/benchmarks.md``,
"Bounds on a problem file's work").
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, cast

from pydantic import BaseModel

from ..errors import ProblemFileError
from ..expressions import MATH_FUNCTIONS, ExpressionError, evaluate
from ..haptics.servo import MAX_PERIODS, MIN_PERIOD
from ..ik.diffik import MIN_DT
from .runners import MAX_HAPTIC_TICKS, MAX_TRACKING_STEPS


def _number(value: object, params: dict[str, float]) -> float | None:
    """A file's number or expression, or None when it is not one (the run reports that)."""
    try:
        x = float(evaluate(cast(Any, value), params, functions=MATH_FUNCTIONS))
    except (ExpressionError, ZeroDivisionError, OverflowError, TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def _ratio(a: object, b: object, params: dict[str, float], smallest: float, most: int) -> int:
    """``round(a / b)``; 0 when b < smallest or the ratio exceeds ``most``: the run's own checks
    refuse those with their own message."""
    x, y = _number(a, params), _number(b, params)
    if x is None or y is None or x <= 0 or y < smallest:
        return 0
    count = round(x / y)
    return count if count <= most else 0


def _tracking(i: Any, o: Any, params: dict[str, float]) -> int:
    return _ratio(i.duration, i.dt, params, MIN_DT, MAX_TRACKING_STEPS)


def _servo(i: Any, o: Any, params: dict[str, float]) -> int:
    return _ratio(i.duration, o.period, params, MIN_PERIOD, MAX_PERIODS) * (1 + len(o.sweep or []))


def _haptic(i: Any, o: Any, params: dict[str, float]) -> int:
    ticks = round(max(_number(i.duration, params) or 0.0, 0.0) * o.rate)
    ticks += 2 * len(o.sweep or []) * round(1.5 * o.rate)
    return ticks if ticks <= MAX_HAPTIC_TICKS else 0


def _capability(i: Any, o: Any, params: dict[str, float]) -> int:
    return len(i.directions) + (i.slice.resolution**2 if i.slice is not None else 0)


WORK: dict[str, tuple[str, str, int, Callable[[BaseModel, BaseModel, dict], int]]] = {
    "tracking": ("tracking steps", "duration / dt each", 1_000_000, _tracking),
    "force_servo": (
        "servo periods",
        "duration / period each, once more per value of options.sweep",
        50_000,
        _servo,
    ),
    "haptic_rendering": (
        "haptic ticks",
        "duration × rate each, and 1.5 s twice per value of options.sweep",
        200_000,
        _haptic,
    ),
    "force_capability": ("capability evaluations", "directions and slice points", 400_000, _capability),
    "workspace": ("workspace samples", "samples each", 5_000_000, lambda i, o, params: i.samples),
    "singular_set": ("symbolic singular-set analyses", "one each", 5, lambda i, o, params: 1),
    "ik_qp": ("IK solves", "one each", 200, lambda i, o, params: 1),
}
"""Per kind: what its work counts and how, the most one file may ask for, and the count of a run."""
MAX_RUNS = 10_000
"""Most runs (configurations) of a file of any other kind."""


def _field(kind: str, options: BaseModel) -> str:
    """The field of a single run that sets its work."""
    if kind in ("force_servo", "haptic_rendering") and getattr(options, "sweep", None):
        return "options.sweep"
    return {"workspace": "inputs.samples", "force_capability": "inputs.directions"}.get(
        kind, "inputs.duration"
    )


def check_work(
    file: str, kind: str, runs: list[BaseModel], options: BaseModel, params: dict[str, float]
) -> None:
    """Refuse a problem file whose runs together ask for more than its kind's bound.

    Raises:
        ProblemFileError: naming the file, and ``configurations`` (several runs) or ``inputs``.
    """
    what, how, bound, count = WORK.get(kind, ("runs", "one each", MAX_RUNS, lambda i, o, params: 1))
    total = sum(count(run, options, params) for run in runs)
    if total > bound:
        each = f"{len(runs):,} configurations" if len(runs) > 1 else "one run"
        raise ProblemFileError(
            f"asks for {total:,} {what} in all ({each}: {how}); at most {bound:,} per file: "
            "split it into several files, or ask for less",
            file=file,
            field="configurations" if len(runs) > 1 else _field(kind, options),
        )
