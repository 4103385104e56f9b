"""The one progress protocol, ``progress(done, total)``: its parts and its callers."""

from __future__ import annotations

from toolkit import haptics
from toolkit.bundled import problems_dir
from toolkit.problem import load_problem, run_problem
from toolkit.progress import part


def test_part_maps_a_sub_calls_count_into_the_whole():
    seen = []
    third = part(lambda done, total: seen.append((done, total)), 1, 3)
    assert third is not None
    third(0, 10)
    third(5, 10)
    third(10, 10)
    assert seen == [(10, 30), (15, 30), (20, 30)]  # the second third of 30
    assert part(None, 0, 2) is None


def _monotone_to_the_end(seen: list) -> None:
    """Every call two ints with 0 ≤ done ≤ total, the fraction never going back, the last one whole."""
    assert seen and all(type(d) is int and type(t) is int and 0 <= d <= t and t >= 1 for d, t in seen)
    fractions = [d / t for d, t in seen]
    assert fractions == sorted(fractions) and seen[-1][0] == seen[-1][1]


def test_the_servo_problem_reports_its_periods_then_its_sweep():
    """phantom_virtual_wall_sweep: the run (1,000 periods) is the first half, the sweep's 7
    runs the second."""
    seen: list[tuple[int, int]] = []
    result = run_problem(
        load_problem(problems_dir() / "phantom_virtual_wall_sweep.yaml"),
        progress=lambda done, total: seen.append((done, total)),
    )
    assert result.passed
    _monotone_to_the_end(seen)
    assert (1000, 2000) in seen  # the simulation done: half of the whole
    assert seen[-7:] == [(7 + k, 14) for k in range(1, 8)]  # the sweep, one call per run


def test_a_sweep_reports_each_run(phantom):
    q0 = [0.0, 0.6, 0.7]
    wall = haptics.Plane([0, 0, 1], phantom.position(q0)[2] - 0.01, stiffness=400.0)
    seen: list[tuple[int, int]] = []
    trial = haptics.ServoTrial(wall, {"duration": 0.05})
    haptics.stiffness_sweep(phantom, q0, [100.0, 200.0], trial, progress=lambda d, t: seen.append((d, t)))
    assert seen == [(1, 2), (2, 2)]
