"""What a problem is once loaded (:class:`Problem`) and what running it gives
(:class:`ProblemResult`, :class:`CheckResult`), printed and as JSON."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from pydantic import BaseModel

from ..robot import Robot
from .runners import Outcome
from .schema import ProblemSpec

JSON_VERSION = 1


@dataclass
class Problem:
    """A validated problem file, its robot loaded.

    ``runs`` holds the inputs of each run: one per entry of ``configurations`` (each merged
    over ``inputs``), or ``[inputs]`` when the file has none.
    """

    file: str
    spec: ProblemSpec
    inputs: BaseModel
    options: BaseModel
    robot: Robot
    runs: list[BaseModel] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.runs:
            self.runs = [self.inputs]

    @property
    def kind(self) -> str:
        return self.spec.kind


@dataclass
class CheckResult:
    quantity: str
    op: str
    expected: Any
    """The expected value (a number, an array, or one per configuration)."""
    value: Any
    """The quantity's value, shaped as ``expected``."""
    tol: float
    passed: bool
    note: str = ""
    failed_configurations: list[int] = field(default_factory=list)
    """Indices of the configurations where the check failed (several configurations only)."""


@dataclass
class ProblemResult:
    """What running a problem gave: one :class:`Outcome` per configuration, and the checks.

    ``outcome`` is the one outcome, or, for several configurations, their results stacked
    (each result a list over the configurations, ``configurations`` the inputs of each) with
    the first one's series (its ``q`` the configurations' q stacked).
    """

    problem: Problem
    outcomes: list[Outcome]
    checks: list[CheckResult] = field(default_factory=list)

    @property
    def outcome(self) -> Outcome:
        if len(self.outcomes) == 1:
            return self.outcomes[0]
        first = self.outcomes[0]
        keys = list(dict.fromkeys(k for o in self.outcomes for k in o.results))
        results: dict[str, object] = {"configurations": [run.model_dump() for run in self.problem.runs]}
        results.update({k: [o.results.get(k) for o in self.outcomes] for k in keys})
        series = dict(first.series)
        if all("q" in o.series for o in self.outcomes):
            series["q"] = np.concatenate([np.asarray(o.series["q"]) for o in self.outcomes])
        return Outcome(results, first.units, series)

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.checks)

    @property
    def status(self) -> str:
        return "passed" if self.passed else "failed"

    def to_json(self) -> dict:
        """The stable JSON shape of one problem (see docs/reference/problem-file.md)."""
        p = self.problem
        return {
            "file": p.file,
            "title": p.spec.title,
            "source": p.spec.source,
            "robot": p.robot.name,
            "kind": p.kind,
            "status": self.status,
            "results": {k: to_jsonable(v) for k, v in self.outcome.results.items()},
            "units": self.outcome.units,
            "checks": [
                {
                    "quantity": c.quantity,
                    "op": c.op,
                    "value": to_jsonable(c.value),
                    "expected": to_jsonable(c.expected),
                    "tol": c.tol,
                    "passed": c.passed,
                    "note": c.note,
                }
                for c in self.checks
            ],
        }

    def __str__(self) -> str:
        return format_result(self)


def to_jsonable(value: object):
    """numpy arrays and scalars to lists and floats, recursively."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return value.item()
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {k: to_jsonable(v) for k, v in value.items()}
    return value


def _unsigned_zeros(value: np.ndarray) -> np.ndarray:
    """Entries that print as 0 (round-off beside larger ones, or −0.0) made +0.0, so that no
    ``-0.`` is printed."""
    if value.dtype.kind != "f" or value.size == 0:
        return value
    biggest = float(np.max(np.abs(value))) if np.all(np.isfinite(value)) else 0.0
    small = np.abs(value) < max(1e-300, 0.5e-6 * biggest)
    return np.where(small, 0.0, value) + 0.0


def _fmt(value: object) -> str:
    if isinstance(value, np.ndarray):
        value = _unsigned_zeros(value)
        return np.array2string(value, precision=6, suppress_small=True, max_line_width=100).replace(
            "\n", "\n" + " " * 27
        )
    if isinstance(value, float):
        return f"{value + 0.0:.6g}"
    if isinstance(value, list) and value and isinstance(value[0], (np.ndarray, str, list)):
        inner = "\n".join(" " * 27 + (_fmt(v) if not isinstance(v, str) else v) for v in value)
        return f"({len(value)})\n{inner}"
    return str(value)


def _format_results(outcome: Outcome, lines: list[str]) -> None:
    for key, value in outcome.results.items():
        if key == "frames" or value is None:
            continue
        unit = outcome.units.get(key, "")
        lines.append(f"   {key:<22} {_fmt(value)}{('  [' + unit + ']') if unit else ''}")


def _inputs_line(inputs: BaseModel) -> str:
    return ", ".join(f"{k} = {v}" for k, v in inputs.model_dump(exclude_defaults=True).items())


def format_result(result: ProblemResult) -> str:
    p = result.problem
    lines = [f"== {p.file}: {p.spec.title}  [{p.kind}, robot {p.robot.name}]"]
    if p.spec.question:
        lines.append(f"   question: {' '.join(p.spec.question.split())}")
    n = len(result.outcomes)
    for k, outcome in enumerate(result.outcomes):
        if n > 1:
            lines.append(f"   -- configuration {k + 1} of {n}: {_inputs_line(p.runs[k])}")
        _format_results(outcome, lines)
    for c in result.checks:
        tol = f" (tol {c.tol:g})" if c.op not in ("is",) and not isinstance(c.expected, str) else ""
        status = "ok" if c.passed else "FAILED"
        if n > 1:
            lines.append(
                f"   check {c.quantity} {c.op} its expected value at each of {n} configurations"
                f"{tol}: {status}"
            )
            for k in c.failed_configurations:
                lines.append(
                    f"      at configuration {k + 1}: {_fmt(c.value[k])}, expected {_fmt(c.expected[k])}"
                )
        else:
            expected = _fmt(c.expected) if not isinstance(c.expected, str) else repr(c.expected)
            lines.append(f"   check {c.quantity} {c.op} {expected}{tol}: {status}")
        if c.note:
            lines[-1 - (len(c.failed_configurations) if n > 1 else 0)] += f"  ({c.note})"
    n_ok = sum(c.passed for c in result.checks)
    if result.checks:
        lines.append(f"   {result.status.upper()} ({n_ok}/{len(result.checks)} checks)")
    else:
        lines.append("   ran, no checks")
    return "\n".join(lines)
