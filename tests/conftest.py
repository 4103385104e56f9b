"""Shared fixtures: the bundled robots, built once per session."""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence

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


def in_threads(function: Callable, items: Sequence) -> list:
    """``function(item)`` for each item, each in a thread of its own, all started together
    (results in the items' order): for tests that threads give the single-threaded answers."""
    results: list = [None] * len(items)

    def run(i: int) -> None:
        results[i] = function(items[i])

    threads = [threading.Thread(target=run, args=(i,)) for i in range(len(items))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return results
