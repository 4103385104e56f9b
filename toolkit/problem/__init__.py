"""Problem files: load, run, check, report (see :mod:`toolkit.problem.schema` for the format)."""

from __future__ import annotations

from .files import is_problem_file, problem_files, resolve_problem
from .loading import load_problem, run_problem
from .results import JSON_VERSION, CheckResult, Problem, ProblemResult, format_result, to_jsonable

__all__ = [
    "CheckResult",
    "JSON_VERSION",
    "Problem",
    "ProblemResult",
    "format_result",
    "is_problem_file",
    "load_problem",
    "problem_files",
    "resolve_problem",
    "run_problem",
    "to_jsonable",
]
