"""The command line, run as a user runs it (a subprocess of the installed script)."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import toolkit

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "toolkit", *args], capture_output=True, text=True, cwd=cwd, timeout=300
    )


def test_export_urdf_writes_a_loadable_file(tmp_path, phantom):
    out = tmp_path / "phantom.urdf"
    result = run("export-urdf", "phantom", "-o", str(out))
    assert result.returncode == 0, result.stderr
    model = pin.buildModelFromUrdf(str(out))
    assert model.nq == 3 and model.existFrame("tool")


def test_check_exits_zero_and_prints_gaps():
    result = run("check", "rrpr", "--samples", "40")
    assert result.returncode == 0, result.stderr
    assert "casadi vs pinocchio" in result.stdout and "FAILED" not in result.stdout


def test_user_mistakes_exit_2_in_one_line(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: x\nparams: {g: 9.81}\n")
    for args, words in [
        (("check", "puma"), "unknown robot 'puma'"),
        (("check", str(bad)), f"{bad}: base: missing field"),
        (("export-urdf", "phantom"), "-o/--output"),
        (("frobnicate",), "invalid choice"),
    ]:
        result = run(*args)
        assert result.returncode == 2, (args, result.stderr)
        assert result.stderr.startswith("toolkit: error: ") and words in result.stderr, result.stderr
        assert "Traceback" not in result.stderr and result.stderr.count("\n") == 1


def test_singularities_prints_both_factors():
    result = run("singularities", "phantom", "--at", "0", "0", "0")
    assert result.returncode == 0, result.stderr
    assert (
        "sin(theta3) = 0" in result.stdout and "L2*cos(theta2) + L3*cos(theta2 + theta3) = 0" in result.stdout
    )
    assert "SINGULAR" in result.stdout
    bad = run("singularities", "rrpr", "--at", "0", "0")
    assert bad.returncode == 2 and bad.stderr == "toolkit: error: --at: expected 4 values, got 2\n"


def test_help_for_each_command():
    for command in ("export-urdf", "check", "singularities"):
        result = run(command, "--help")
        assert result.returncode == 0 and "usage: toolkit" in result.stdout


def test_version_and_help_read_as_plain_text():
    version = run("--version")
    assert version.returncode == 0 and version.stdout.startswith("toolkit ")
    top = run("--help")
    assert top.returncode == 0 and "``" not in top.stdout and "problems" in top.stdout


def test_bundled_problems_are_named_without_their_folder(tmp_path):
    listing = run("problems", cwd=tmp_path)
    assert listing.returncode == 0 and "phantom_4_statics" in listing.stdout
    result = run("run", "phantom_4_statics", cwd=tmp_path)
    assert result.returncode == 0 and "PASSED (2/2 checks)" in result.stdout, result.stderr
    printed = run("run", "phantom_4_jacobian_at_zero", cwd=tmp_path).stdout
    assert "[[-0.2665" in printed and not re.search(r"-0\.(?!\d)", printed), "no -0. printed"


def test_a_problem_without_checks_says_so(tmp_path):
    bare = tmp_path / "bare.yaml"
    bare.write_text("title: t\nrobot: phantom\nkind: jacobian\ninputs: {q: [0, 0, 0]}\n")
    result = run("run", str(bare))
    assert result.returncode == 0 and "ran, no checks" in result.stdout and "0/0" not in result.stdout


def test_an_unknown_key_lists_the_valid_ones(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        "title: t\nrobot: phantom\nkind: tracking\ninputs: {q0: [0, 0.7, 0.9], circle: {radiuss: 0.02}}\n"
    )
    result = run("run", str(bad))
    assert result.returncode == 2 and result.stderr == (
        f"toolkit: error: {bad}: inputs.circle.radiuss: unknown key "
        "(did you mean 'radius'? valid: centre_q, normal, offset, period, radius)\n"
    )


def _forward(q, L0=0.20, L1=0.30, L2=0.25):
    """The template's arm from its figure: a waist about z, then the upper arm L1 and the
    forearm L2 in the vertical plane the waist turns, the shoulder L0 above the floor."""
    r = L1 * np.cos(q[1]) + L2 * np.cos(q[1] + q[2])
    return np.array([r * np.cos(q[0]), r * np.sin(q[0]), L0 + L1 * np.sin(q[1]) + L2 * np.sin(q[1] + q[2])])


def _gravity(q, L1=0.30, L2=0.25, m2=0.8, m3=0.5, g=9.81):
    """∂V/∂q of the same arm, the centres of mass halfway along the links."""
    c2, c23 = np.cos(q[1]), np.cos(q[1] + q[2])
    return g * np.array([0.0, m2 * L1 / 2 * c2 + m3 * (L1 * c2 + L2 / 2 * c23), m3 * L2 / 2 * c23])


def test_new_robot_writes_a_file_that_check_passes(tmp_path):
    rng = np.random.default_rng(3)
    for convention, file in (("standard", "arm.yaml"), ("modified", "arm2.yaml"), ("urdf", "arm.urdf")):
        name = Path(file).stem
        made = run("new", "robot", name, "--dh", convention, "-o", file, cwd=tmp_path)
        assert made.returncode == 0 and f"toolkit check {file}" in made.stdout, made.stderr
        text = (tmp_path / file).read_text()
        assert text.count("#" if convention != "urdf" else "<!--") >= 3, "it says what each part is"
        checked = run("check", file, "--samples", "50", cwd=tmp_path)
        assert checked.returncode == 0 and "FAILED" not in checked.stdout, checked.stdout + checked.stderr
        arm = toolkit.load_robot(tmp_path / file)
        assert arm.name == name and arm.dof == 3
        for q in rng.uniform(arm.lower, arm.upper, (20, 3)):
            np.testing.assert_allclose(arm.position(q), _forward(q), atol=1e-12)
            np.testing.assert_allclose(arm.gravity(q), _gravity(q), atol=1e-12)
    default = run("new", "robot", "my_arm", cwd=tmp_path)
    assert default.returncode == 0 and (tmp_path / "my_arm.yaml").is_file()
    again = run("new", "robot", "my_arm", cwd=tmp_path)
    assert (
        again.returncode == 2
        and again.stderr
        == "toolkit: error: my_arm.yaml: already exists (give another -o FILE, or remove it)\n"
    )
    bad = run("new", "robot", "my arm", cwd=tmp_path)
    assert bad.returncode == 2 and bad.stderr.startswith("toolkit: error: NAME: a robot's name is a word")


def test_check_lists_every_mistake_at_once_with_did_you_mean(tmp_path):
    first = tmp_path / "my2r.yaml"
    first.write_text(
        "name: my2r\njoints:\n  - {name: q1, type: revolute, theta: 0, d: 0, a: 0.3, alfa: 0,\n"
        "     limits: {lower: -3, upper: 3, velocity: 2, effort: 5}}\n"
    )
    result = run("check", str(first))
    assert result.returncode == 2 and result.stderr.count("\n") == 1
    line = result.stderr
    assert line.startswith(
        f"toolkit: error: {first}: joints[0].alfa: unknown key (did you mean 'alpha'? valid: a, "
    )
    for words in (
        "params: missing field",
        "base: missing field",
        "joints[0].alpha: missing field",
        "bodies: missing field",
    ):
        assert words in line, line
    no_g = tmp_path / "no_g.yaml"
    no_g.write_text(first.read_text().replace("alfa", "alpha") + "params: {L: 1}\nbase: [[1]]\nbodies: []\n")
    assert "params.g: missing parameter 'g'" in run("check", str(no_g)).stderr
    for args, words in [
        (("check", "phantomm"), "unknown robot 'phantomm' (did you mean 'phantom'? bundled: "),
        (("check", "omni.urdff"), "(did you mean 'omni.urdf'?"),
        (
            ("run", "phantom_4_static"),
            "phantom_4_static: no such problem file or directory (did you mean 'phantom_4_statics'?)",
        ),
        (
            ("view", "phantom_4_static"),
            "unknown problem or robot 'phantom_4_static' (did you mean 'phantom_4_statics'?",
        ),
    ]:
        result = run(*args, cwd=tmp_path)
        assert result.returncode == 2 and words in result.stderr and result.stderr.count("\n") == 1, (
            result.stderr
        )


def test_problems_prints_commands_that_work(tmp_path):
    from toolkit.cli import build_parser

    listing = run("problems", cwd=tmp_path).stdout.splitlines()
    names = [line.split()[0] for line in listing if line and not line.startswith((" ", "60 "))]
    assert names[:3] == [
        "phantom_1_dh_transforms",
        "phantom_1_forward_model",
        "phantom_1_forward_model_formula",
    ]
    assert (
        names.index("rrpr_1_2_dh_frames") < names.index("rrpr_11_contact") < names.index("phantom_workspace")
    )
    commands = [shlex.split(line.split("#")[0]) for line in listing if line.strip().startswith("toolkit ")]
    assert len(commands) == 3
    for command in commands:
        build_parser().parse_args(command[1:])  # argparse's mistakes exit: these parse
    one = run(*commands[0][1:], cwd=tmp_path)
    assert one.returncode == 0 and "PASSED" in one.stdout
    assert len(toolkit.problem.problem_files(commands[1][2])) == len(names) == 60


def test_bundled_robot_files_load_by_name_outside_the_checkout(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    omni = toolkit.load_robot("omni.urdf", tool="tip")
    assert omni.dof == 3 and Path(omni.description.source) == toolkit.bundled.path("omni.urdf")
    assert toolkit.bundled.path("omni.urdf").is_file() and toolkit.bundled.path("phantom_4_statics").is_file()
    result = run("check", "robots/omni.urdf", cwd=tmp_path)
    assert result.returncode == 2 and "a bundled file is named without a folder: 'omni.urdf'" in result.stderr
