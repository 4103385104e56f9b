"""Robot files: the bundled ones load; broken ones are refused naming the file and the field."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

import toolkit
from toolkit.bundled import robots_dir


def _write(tmp_path: Path, mutate) -> Path:
    data = yaml.safe_load((robots_dir() / "phantom.yaml").read_text())
    mutate(data)
    path = tmp_path / "broken.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_bundled_robots_describe_themselves(phantom, rrpr):
    assert (phantom.dof, phantom.joint_types) == (3, ["revolute"] * 3)
    assert (rrpr.dof, rrpr.joint_types) == (4, ["revolute", "revolute", "prismatic", "revolute"])
    assert rrpr.joint_names == ["theta1", "theta2", "d3", "theta4"]
    for r in (phantom, rrpr):
        assert (r.lower < r.upper).all() and (r.velocity_limit > 0).all() and (r.effort_limit > 0).all()


def test_limits_hold_the_sheet_configurations(phantom, rrpr):
    assert phantom.within_limits([0.0, 0.0, 0.0])
    assert rrpr.lower[2] == 0.0  # d3 = 0 is the lower limit


def test_params_override(phantom):
    r = toolkit.load_robot("phantom", params={"L1": 0.0})
    assert r.params["L1"] == 0.0 and phantom.params["L1"] != 0.0


def _set(path: str, value):
    def mutate(data):
        keys = path.split(".")
        node = data
        for k in keys[:-1]:
            node = node[int(k)] if k.isdigit() else node[k]
        last = keys[-1]
        if value is _DELETE:
            del node[int(last) if last.isdigit() else last]
        else:
            node[int(last) if last.isdigit() else last] = value

    return mutate


_DELETE = object()

BROKEN = [
    ("joints.2.limits.lower", _DELETE, "joints[2].limits.lower", "missing"),
    ("joints.0.colour", "red", "joints[0].colour", "unknown key"),
    ("joints.1.a", [1, 2], "joints[1].a", ""),
    ("joints.1.type", "spherical", "joints[1].type", "revolute"),
    ("params.L2", float("nan"), "params.L2", "finite"),
    ("joints.2.limits.lower", 4.0, "joints[2].limits.lower", "above the upper"),  # upper: π
    ("joints.1.d", "-L9", "joints[1].d", "unknown parameter 'L9'"),
    ("joints.1.d", "__import__('os')", "joints[1].d", "only numbers"),
    ("joints.0.limits.effort", -1.0, "joints[0].limits.effort", "> 0"),
    ("bodies.1.com", [0, 0], "bodies[1].com", "3 coordinates"),
    ("bodies.1.mass", -0.1, "bodies[1].mass", ">= 0"),
    ("base", [[1, 0, 0], [0, 1, 0]], "base", "4 × 4"),
    ("base", [[2, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]], "base", "orthonormal"),
    ("params.g", _DELETE, "params.g", "missing parameter 'g'"),
    ("joints.1.name", "theta1", "joints[1].name", "duplicate"),
    ("joints.0.limits.velocity", True, "joints[0].limits.velocity", ""),
]


@pytest.mark.parametrize(
    ("path", "value", "field", "words"),
    BROKEN,
    ids=[f"{b[0]}={'(deleted)' if b[1] is _DELETE else repr(b[1])}"[:40] for b in BROKEN],
)
def test_broken_file_names_file_and_field(tmp_path, path, value, field, words):
    file = _write(tmp_path, _set(path, value))
    with pytest.raises(toolkit.RobotFileError) as info:
        toolkit.load_robot(file)
    message = str(info.value)
    assert message.startswith(f"{file}: {field}: "), message
    assert words in message
    assert isinstance(info.value, ValueError)


def test_bodies_must_match_joints(tmp_path):
    file = _write(tmp_path, lambda d: d["bodies"].pop())
    with pytest.raises(toolkit.RobotFileError, match="bodies: expected one body per joint"):
        toolkit.load_robot(file)


def test_not_yaml_and_missing_files(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(toolkit.RobotFileError, match="not valid YAML"):
        toolkit.load_robot(bad)
    with pytest.raises(toolkit.RobotFileError, match="no such robot file"):
        toolkit.load_robot(tmp_path / "absent.yaml")
    with pytest.raises(toolkit.RobotFileError, match="unknown robot 'puma'.*omni, phantom, puma560, rrpr"):
        toolkit.load_robot("puma")


def test_unknown_override_is_refused():
    with pytest.raises(toolkit.RobotFileError, match="params.L7: cannot override"):
        toolkit.load_robot("phantom", params={"L7": 1.0})


def test_a_third_arm_is_a_third_file(tmp_path):
    """A planar 2R arm, no closed form: every model still agrees."""
    text = """
name: planar2r
params: {l1: 0.3, l2: 0.2, g: 9.81}
base: [[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0.1], [0, 0, 0, 1]]
joints:
  - {name: j1, type: revolute, theta: 0.1, d: 0, a: l1, alpha: 0,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
  - {name: j2, type: revolute, theta: 0, d: 0.05, a: l2, alpha: 0,
     limits: {lower: -3, upper: 3, velocity: 1, effort: 5}}
bodies:
  - {mass: 1.0, com: [-0.15, 0, 0]}
  - {mass: 0.5, com: [-0.1, 0.01, 0]}
"""
    path = tmp_path / "planar2r.yaml"
    path.write_text(text)
    robot = toolkit.load_robot(path)
    report = toolkit.check_consistency(robot, samples=50)
    assert report.ok, str(report)
    assert "position: casadi vs closed form" not in report.gaps
    with pytest.raises(toolkit.InputError, match="no closed-form IK"):
        robot.ik([0.3, 0.0, 0.2])


def test_every_schema_mistake_in_one_error_unknown_keys_first(tmp_path):
    def mutate(data):
        del data["base"]
        data["joints"][1]["alfa"] = data["joints"][1].pop("alpha")
        del data["bodies"][0]["mass"]
        data["colour"] = "red"

    file = _write(tmp_path, mutate)
    with pytest.raises(toolkit.RobotFileError) as info:
        toolkit.load_robot(file)
    parts = info.value.message.split("; ")
    assert info.value.field == "joints[1].alfa" and parts[0].startswith("unknown key (did you mean 'alpha'?")
    assert parts[1].startswith("colour: unknown key (valid: base, bodies, ")  # nothing close to 'colour'
    assert set(parts[2:]) == {
        "base: missing field",
        "joints[1].alpha: missing field",
        "bodies[0].mass: missing field",
    }
