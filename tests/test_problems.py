"""Every bundled problem through the CLI, the JSON shape, failing checks, the broken-file corpus."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

import toolkit
from toolkit.problem import load_problem, problem_files, run_problem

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
