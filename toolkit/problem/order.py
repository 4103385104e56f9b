"""The order problems are shown in: the sheet's PHANTOM Q1–Q6, then its RRPR Q1–Q11, then the
rest by topic (the report, ``toolkit problems``)."""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .results import Problem

TOPICS = (
    "forward_model",
    "jacobian",
    "singularity",
    "singular_set",
    "workspace",
    "ik_closed_form",
    "ik_qp",
    "tracking",
    "statics",
    "force_capability",
    "gravity",
    "force_servo",
    "haptic_rendering",
)
"""The order of the problems beyond the sheet, by kind."""
_SHEET = re.compile(r"^sheet (PHANTOM|RRPR) Q(\d+)")


def sheet_key(file: str | Path, source: str, kind: str, robot: str) -> tuple:
    """Sort key of a problem file from its ``source``, ``kind`` and ``robot`` fields: the sheet's
    questions by arm and number, then the rest by topic (:data:`TOPICS`) and robot; ties by
    file name (rrpr_2 before rrpr_11)."""
    name = Path(file).name
    natural = [int(p) if p.isdigit() else p for p in re.split(r"(\d+)", name)]
    m = _SHEET.match(str(source))
    if m:
        return (0 if m.group(1) == "PHANTOM" else 1, int(m.group(2)), "", natural)
    topic = TOPICS.index(kind) if kind in TOPICS else len(TOPICS)
    return (2, topic, str(robot), natural)


def sheet_order(problem: Problem) -> tuple:
    """:func:`sheet_key` of a loaded :class:`~toolkit.problem.Problem`."""
    return sheet_key(problem.file, problem.spec.source, problem.kind, problem.robot.name)
