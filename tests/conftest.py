"""Shared fixtures: the bundled robots, built once per session."""

from __future__ import annotations

import numpy as np
import pytest

import toolkit


@pytest.fixture(scope="session")
def phantom() -> toolkit.Robot:
    return toolkit.load_robot("phantom")


@pytest.fixture(scope="session")
def rrpr() -> toolkit.Robot:
    return toolkit.load_robot("rrpr")


@pytest.fixture(params=["phantom", "rrpr"], scope="session")
def robot(request) -> toolkit.Robot:
    return toolkit.load_robot(request.param)


def random_q(robot: toolkit.Robot, n: int, seed: int = 1) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.uniform(robot.lower, robot.upper, size=(n, robot.dof))


@pytest.fixture(scope="session")
def bundled_results() -> list:
    """Every bundled problem run once (about 20 s), in the report's order; shared by the scene
    and report tests."""
    from toolkit.bundled import problems_dir
    from toolkit.problem import load_problem, problem_files, run_problem
    from toolkit.problem.order import sheet_order

    problems = sorted((load_problem(f) for f in problem_files(problems_dir())), key=sheet_order)
    return [run_problem(p) for p in problems]
