"""Every bundled problem through the CLI, the JSON shape, failing checks, the broken-file corpus."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import toolkit
from toolkit.problem import load_problem, problem_files, run_problem

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"
BROKEN = sorted((Path(__file__).parent / "broken_problems").glob("*.yaml"))


def toolkit_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "toolkit", *args], capture_output=True, text=True, timeout=600, cwd=ROOT
    )


def test_every_bundled_problem_passes_through_the_cli(tmp_path):
    out = tmp_path / "results.json"
    result = toolkit_cli("run", "problems", "--json", str(out))
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr
    assert result.stderr == ""  # no progress bar when piped
    files = problem_files(PROBLEMS)
    assert len(files) >= 20
    assert f"{len(files)} passed, 0 failed" in result.stdout
    payload = json.loads(out.read_text())
    assert payload["version"] == 1
    assert payload["summary"] == {"passed": len(files), "failed": 0}
    assert [p["file"] for p in payload["problems"]] == [str(f.relative_to(ROOT)) for f in files]
    for p in payload["problems"]:
        assert set(p) == {"file", "title", "source", "robot", "kind", "status", "results", "units", "checks"}
        assert p["status"] == "passed" and p["checks"]
        for c in p["checks"]:
            assert set(c) == {"quantity", "op", "value", "expected", "tol", "passed", "note"}


def test_every_sheet_question_has_a_problem():
    names = [f.name for f in problem_files(PROBLEMS)]
    for q in range(1, 7):
        assert any(n.startswith(f"phantom_{q}_") for n in names), f"PHANTOM Q{q}"
    covered = set()
    for n in names:
        if n.startswith("rrpr_"):
            covered |= {int(x) for x in n.split("_")[1:3] if x.isdigit()}
    assert covered >= set(range(1, 12)), f"RRPR questions missing: {set(range(1, 12)) - covered}"


def test_problems_quote_their_question():
    for f in problem_files(PROBLEMS):
        text = f.read_text()
        assert text.startswith("#"), f
        problem = load_problem(f)
        assert problem.spec.question and problem.spec.expect, f


def test_a_failing_check_exits_1(tmp_path):
    bad = tmp_path / "wrong.yaml"
    bad.write_text(
        (PROBLEMS / "phantom_4_jacobian_at_zero.yaml").read_text().replace("[-L1, 0, 0]", "[L1, 0, 0]")
    )
    result = toolkit_cli("run", str(bad))
    assert result.returncode == 1
    assert "check J == " in result.stdout and "FAILED" in result.stdout


@pytest.mark.parametrize("path", BROKEN, ids=[p.stem for p in BROKEN])
def test_broken_problem_files_exit_2_naming_file_and_field(path):
    expected = path.read_text().splitlines()[0].removeprefix("# expect: ")
    result = toolkit_cli("run", str(path))
    assert result.returncode == 2, result.stdout + result.stderr
    assert (
        result.stderr.startswith(f"toolkit: error: {path}: ")
        or "robot file" in result.stderr
        or "no such robot file" in result.stderr
    )
    assert expected in result.stderr
    assert "Traceback" not in result.stderr and result.stderr.count("\n") == 1


def test_broken_corpus_covers_the_mistakes_the_contract_names():
    stems = {p.stem for p in BROKEN}
    for needed in (
        "syntax_error",
        "wrong_type_option",
        "wrong_length",
        "nan_input",
        "unknown_top_key",
        "unknown_robot",
        "missing_robot_file",
        "string_for_number",
    ):
        assert needed in stems


def test_missing_problem_file_and_empty_directory(tmp_path):
    assert toolkit_cli("run", str(tmp_path / "none.yaml")).returncode == 2
    result = toolkit_cli("run", str(tmp_path))
    assert result.returncode == 2 and "no *.yaml problem files" in result.stderr


def test_run_problem_api(phantom):
    result = run_problem(load_problem(PROBLEMS / "phantom_4_statics.yaml"))
    assert result.passed and result.problem.robot.name == "phantom"
    assert "PASSED (2/2 checks)" in str(result)
    assert isinstance(load_problem(PROBLEMS / "rrpr_5_unreachable_ball.yaml").robot, toolkit.Robot)


def test_progress_bar_on_a_terminal_only():
    """A simulation shows a progress bar when stderr is a terminal (a pty here)."""
    import os

    master, slave = os.openpty()
    try:
        result = subprocess.run(
            [sys.executable, "-m", "toolkit", "run", "problems/phantom_6_force_servo.yaml", "-q"],
            stdout=subprocess.PIPE,
            stderr=slave,
            cwd=ROOT,
            timeout=300,
        )
        os.set_blocking(master, False)
        shown = b""
        try:
            while chunk := os.read(master, 65536):
                shown += chunk
        except BlockingIOError:
            pass
    finally:
        os.close(slave)
        os.close(master)
    assert result.returncode == 0
    assert b"running [" in shown and b"phantom_6_force_servo.yaml" in shown


# -- several configurations, formulas over the inputs, quantity expressions, limits ------------


def _problem(tmp_path, text: str, name: str = "p.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_wrong_formula_fails_only_where_it_is_wrong(tmp_path):
    """⁰T₂[0][3] with the sign of L1 S1 flipped: right at θ1 = 0 (configurations 1-2), wrong at
    the general ones (3-4); the printout names those, and the exit code is 1."""
    text = (PROBLEMS / "phantom_1_dh_transforms.yaml").read_text()
    wrong = text.replace(
        "L2*cos(theta2)*cos(theta1) - L1*sin(theta1)]", "L2*cos(theta2)*cos(theta1) + L1*sin(theta1)]"
    )
    assert wrong != text
    result = toolkit_cli("run", str(_problem(tmp_path, wrong)))
    assert result.returncode == 1
    assert (
        "check T_0_2 == its expected value at each of 4 configurations (tol 1e-15): FAILED" in result.stdout
    )
    assert "at configuration 3:" in result.stdout and "at configuration 4:" in result.stdout
    assert "at configuration 1:" not in result.stdout and "at configuration 2:" not in result.stdout
    failed = run_problem(load_problem(_problem(tmp_path, wrong)))
    (check,) = [c for c in failed.checks if not c.passed]
    assert check.failed_configurations == [2, 3]


def test_configurations_merge_over_inputs_and_stack_in_json(tmp_path):
    path = _problem(
        tmp_path,
        """# t
title: t
question: q
robot: phantom
kind: statics
inputs: {q: [0, 0, 0], F: [0.3, -0.2, 0.5]}
configurations: [{F: [0.3, -0.2, 0.5]}, {q: [0.3, 0.5, 0.4]}, {F: [0, 0, 1]}]
options: {gravity: false}
expect:
  - quantity: "tau[2]"
    value: "L3*cos(theta2 + theta3)*Fz
            + L3*sin(theta2 + theta3)*(sin(theta1)*Fx - cos(theta1)*Fy)"
""",
    )
    result = run_problem(load_problem(path))
    assert result.passed
    runs = result.problem.runs
    assert [r.q for r in runs] == [[0, 0, 0], [0.3, 0.5, 0.4], [0, 0, 0]]
    assert [r.F for r in runs] == [[0.3, -0.2, 0.5], [0.3, -0.2, 0.5], [0, 0, 1]]
    payload = result.to_json()
    assert len(payload["results"]["configurations"]) == 3 and len(payload["results"]["tau"]) == 3
    (check,) = payload["checks"]
    L3 = result.problem.robot.params["L3"]
    # independent: τ3 = L3 Fz at θ = 0; at (0.3, 0.5, 0.4) the Jacobian's third column, by hand
    np.testing.assert_allclose(check["expected"][0], L3 * 0.5, atol=1e-15)
    np.testing.assert_allclose(check["expected"][2], L3, atol=1e-15)
    col3 = L3 * np.array([np.sin(0.9) * np.sin(0.3), -np.sin(0.9) * np.cos(0.3), np.cos(0.9)])
    np.testing.assert_allclose(check["expected"][1], col3 @ [0.3, -0.2, 0.5], atol=1e-15)


def test_outside_the_limits_only_when_asked(tmp_path):
    text = """# t
title: t
question: q
robot: phantom
kind: forward_model
inputs: {q: [0, 0, 3.5]}
{options}expect:
  - {quantity: position, value: ["-L1", "L2 + L3*cos(3.5)", "L0 + L3*sin(3.5)"], tol: 1e-15}
"""
    refused = toolkit_cli("run", str(_problem(tmp_path, text.replace("{options}", ""), "a.yaml")))
    assert (
        refused.returncode == 2 and "inputs.q[2]: theta3 = 3.5 is outside its joint limits" in refused.stderr
    )
    asked = _problem(tmp_path, text.replace("{options}", "options: {outside_limits: true}\n"), "b.yaml")
    assert toolkit_cli("run", str(asked)).returncode == 0


def test_every_bundled_configuration_is_within_the_limits():
    """No bundled problem asks for outside_limits: the sheet's configurations are all inside."""
    for f in problem_files(PROBLEMS):
        problem = load_problem(f)
        assert not problem.options.outside_limits, f
        for run in problem.runs:
            for key in ("q", "q0"):
                if getattr(run, key, None) is not None:
                    q = [
                        float(
                            toolkit.expressions.evaluate(
                                v, problem.robot.params, functions=toolkit.expressions.MATH_FUNCTIONS
                            )
                        )
                        for v in getattr(run, key)
                    ]
                    assert problem.robot.within_limits(q, tol=1e-12), (f, q)


def test_a_variable_named_like_a_parameter_is_refused(tmp_path):
    robot_text = (
        (ROOT / "robots" / "phantom.yaml").read_text().replace("params:\n", "params:\n  theta1: 0.0\n", 1)
    )
    (tmp_path / "r.yaml").write_text(robot_text)
    path = _problem(
        tmp_path,
        "# t\ntitle: t\nrobot: r.yaml\nkind: jacobian\ninputs: {q: [0, 0.2, 0.3]}\n"
        "expect:\n  - {quantity: det, value: 0}\n",
    )
    result = toolkit_cli("run", str(path))
    assert result.returncode == 2
    assert "['theta1'] are also parameter names" in result.stderr and result.stderr.count("\n") == 1


def test_quantity_expressions_and_indexing(tmp_path):
    """|O1O3|² = L1² + L2² + L3² + 2 L2 L3 cos θ3 (law of cosines in the arm's plane, plus the
    L1 offset along the shoulder axis), as a quantity expression over position."""
    path = _problem(
        tmp_path,
        """# t
title: t
robot: phantom
kind: forward_model
configurations: [{q: [0.3, 0.5, 0.4]}, {q: [-0.7, 1.2, 2.5]}, {q: [0.1, 0.2, -0.6]}]
expect:
  - {quantity: "position[0]**2 + position[1]**2 + (position[2] - L0)**2",
     value: "L1**2 + L2**2 + L3**2 + 2*L2*L3*cos(theta3)", tol: 1e-15}
  - {quantity: "T_0_3[2][3] - T_0_2[2][3]", value: "L3*sin(theta2 + theta3)", tol: 1e-15}
""",
    )
    assert run_problem(load_problem(path)).passed


def test_stacking_of_formulas_over_arrays():
    """A list of formulas over ticks becomes (ticks, ...) with the list's axes last."""
    from toolkit.problem.checks import resolve

    problem = load_problem(PROBLEMS / "phantom_4_statics.yaml")
    x = np.linspace(0, 1, 5)
    vector = resolve(problem, [0, "cos(a)", "2*a"], "v", {"a": x})
    np.testing.assert_array_equal(vector, np.stack([0 * x, np.cos(x), 2 * x], axis=-1))
    matrix = resolve(problem, [["a", 0], [1, "-a"]], "m", {"a": x})
    assert matrix.shape == (5, 2, 2)
    np.testing.assert_array_equal(matrix[:, 0, 0], x)
    np.testing.assert_array_equal(matrix[:, 1, 1], -x)
    np.testing.assert_array_equal(matrix[:, 0, 1], 0)
    np.testing.assert_array_equal(matrix[:, 1, 0], 1)
    np.testing.assert_array_equal(resolve(problem, [[1, 2], [3, 4]], "m", {}), [[1, 2], [3, 4]])


def test_boundary_points_are_told_from_interior_ones(tmp_path):
    """θ3 = 0.5 is not on a boundary: both neighbours along the radius are reachable."""
    path = _problem(
        tmp_path,
        """# t
title: t
robot: phantom
kind: workspace
inputs: {centre: [0, 0, L0], samples: 10, boundary_q: [[0.3, 0.5, 0.5], [0.3, 0.5, 0]]}
expect:
  - {quantity: farther_reachable, op: is, value: [true, false]}
  - {quantity: nearer_reachable, op: is, value: [true, true]}
  - quantity: boundary_distance
    value: ["sqrt(L1**2 + L2**2 + L3**2 + 2*L2*L3*cos(0.5))", "sqrt(L1**2 + (L2 + L3)**2)"]
    tol: 1e-15
""",
    )
    assert run_problem(load_problem(path)).passed


def test_the_servo_law_check_fails_when_the_law_is_written_wrong(tmp_path):
    """The tick-by-tick checks can fail: k written with G + 1 instead of G."""
    text = (PROBLEMS / "phantom_6_force_servo.yaml").read_text()
    wrong = text.replace(
        'value: "torque_loop_gain*resistance/', 'value: "(torque_loop_gain + 1)*resistance/', 1
    )
    assert wrong != text
    result = run_problem(load_problem(_problem(tmp_path, wrong)))
    failed = [c.quantity for c in result.checks if not c.passed]
    assert failed == ["voltage"]
