"""Fuzzing the files a user writes: robot YAMLs, problem files and URDFs, mutated.

Each example starts from a bundled file (``toolkit/data/robots``, ``toolkit/data/problems``)
and applies one to three mutations at random places of it: a value replaced by a huge integer,
NaN, infinity, a string, an expression that overflows, null, a list, a mapping, a boolean; a
key deleted or an unknown one added; a list item deleted or duplicated; a name given control
characters. The outcome must be one of two: the file loads (and what it gives is sound: finite
kinematics, an exported URDF that loads back with the same kinematics, a problem that runs),
or a ``ToolkitError`` in one line. Any other exception is a bug, and so is a wrong answer. A few
examples go through the command line too: exit 0, 1 or 2, a one-line ``toolkit: error: ...``
on exit 2, never a traceback.

The work is bounded by ``max_examples`` (no wall-clock assertion; ``deadline=None``); the
examples are the same on every run (``derandomize``). To search for more bugs, run with
``TOOLKIT_FUZZ_EXAMPLES=2000`` (random examples, that many per test).
"""

from __future__ import annotations

import copy
import json
import os
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import toolkit

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

DATA = Path(toolkit.__file__).parent / "data"
ROBOTS = sorted((DATA / "robots").glob("*.yaml"))
PROBLEMS = sorted((DATA / "problems").glob("*.yaml"))
URDFS = sorted((DATA / "robots").glob("*.urdf"))
EXAMPLES = int(os.environ.get("TOOLKIT_FUZZ_EXAMPLES", "0"))
CHEAP_KINDS = ("forward_model", "jacobian", "singularity", "gravity", "statics", "ik_closed_form")
"""Problem kinds run in-process after loading (each run takes milliseconds)."""

HUGE = "@@HUGE_INTEGER@@"
"""Stands for a 5,000-digit integer in a mutated tree (yaml cannot write one: str() refuses)."""
VALUES = [
    HUGE,
    10**400,
    2**63,
    float("nan"),
    float("inf"),
    -float("inf"),
    1e300,
    -1e300,
    0,
    -1,
    0.5,
    "x",
    "",
    "1/0",
    "L2**100000",
    "pi/2",
    "a\x00b",
    "a\nb",
    "\x1b[31mred",
    None,
    True,
    [],
    [1, 2],
    [[1, 2], [3]],
    {"a": 1},
]
"""What a mutation may put in place of a value."""
SCALES = [0.0, -1.0, 0.5, 2.0, 10.0, 1e-3, 1e3, 1 + 1e-12]
"""What a number may be multiplied by (a robot that still loads, with other numbers)."""
NAMES = ["a\x00b", "line\nbreak", "tab\there", "\x1b[2J", "", " ", "é<&>\"'", "x" * 300]


def _settings(examples: int):
    return settings(
        max_examples=EXAMPLES or examples,
        deadline=None,
        derandomize=not EXAMPLES,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
    )


# -- mutations of a YAML tree ------------------------------------------------------------


def _paths(tree: object, prefix: tuple = ()) -> list[tuple]:
    """Every place in a tree of dicts and lists (the root excluded)."""
    out = []
    items = tree.items() if isinstance(tree, dict) else enumerate(tree) if isinstance(tree, list) else ()
    for key, value in items:
        out.append((*prefix, key))
        out += _paths(value, (*prefix, key))
    return out


def _parent(tree: object, path: tuple) -> object:
    for key in path[:-1]:
        tree = tree[key]
    return tree


def _is_number(value: object) -> bool:
    """A number a float can hold (10**400 is not scaled: it stays what it is)."""
    return isinstance(value, float) or (
        isinstance(value, int) and not isinstance(value, bool) and abs(value) < 2**53
    )


def _mutate(tree: object, data) -> tuple[object, list[str]]:
    """One to three mutations of a copy of ``tree``, and their descriptions."""
    tree = copy.deepcopy(tree)
    done = []
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        paths = _paths(tree)
        if not paths:
            break
        path = data.draw(st.sampled_from(paths), label="where")
        parent, key = _parent(tree, path), path[-1]
        kind = data.draw(
            st.sampled_from(["value", "value", "scale", "scale", "delete", "add", "name", "duplicate"])
        )
        if kind == "scale" and not _is_number(parent[key]):
            kind = "value"
        if kind == "scale":  # a robot that still loads, often: then its answers are checked
            parent[key] = parent[key] * data.draw(st.sampled_from(SCALES), label="scale")
        elif kind == "value":  # a copy: a later mutation must not change VALUES itself
            parent[key] = copy.deepcopy(data.draw(st.sampled_from(VALUES), label="value"))
        elif kind == "delete":
            del parent[key]
        elif kind == "add":
            target = parent[key] if isinstance(parent[key], (dict, list)) else parent
            if isinstance(target, dict):
                target[data.draw(st.sampled_from(["unknown", "frobnicate", "name", "x\x00"]))] = 1
            else:
                target.append(copy.deepcopy(data.draw(st.sampled_from(VALUES))))
        elif kind == "name":
            parent[key] = data.draw(st.sampled_from(NAMES), label="name")
        elif isinstance(parent, list):  # duplicate
            parent.insert(key, copy.deepcopy(parent[key]))
        else:
            parent[f"{key}_copy"] = copy.deepcopy(parent[key])
        done.append(f"{kind} at {'/'.join(map(str, path))}")
    return tree, done


class _NoAliases(yaml.SafeDumper):
    def ignore_aliases(self, data) -> bool:
        return True


def _dump(tree: object) -> str:
    text = yaml.dump(tree, Dumper=_NoAliases, allow_unicode=True, sort_keys=False, width=10**6)
    return text.replace(f"'{HUGE}'", "9" * 5000).replace(HUGE, "9" * 5000)


# -- mutations of a URDF -----------------------------------------------------------------

URDF_VALUES = ["nan", "inf", "1e300", "-1e300", "abc", "", "-1", "0 0", "1 2 3 4", "1e999", "0x10", "-0"]


def _mutate_urdf(text: str, data) -> tuple[str, list[str]]:
    root = ET.fromstring(text)
    elements = list(root.iter())
    done = []
    for _ in range(data.draw(st.integers(1, 3), label="mutations")):
        element = data.draw(st.sampled_from(elements), label="element")
        kind = data.draw(
            st.sampled_from(["attribute", "scale", "scale", "delete attribute", "delete", "copy", "name"])
        )
        names = sorted(element.attrib)
        if kind in ("attribute", "scale", "delete attribute", "name") and not names:
            kind = "copy"
        if kind == "scale":
            attr = data.draw(st.sampled_from(names))
            factor = data.draw(st.sampled_from(SCALES))
            try:
                element.set(attr, " ".join(repr(float(v) * factor) for v in element.get(attr).split()))
            except ValueError:  # not numbers: replace it instead
                kind = "attribute"
        if kind == "attribute":
            attr = data.draw(st.sampled_from(names))
            element.set(attr, data.draw(st.sampled_from(URDF_VALUES)))
        elif kind == "delete attribute":
            del element.attrib[data.draw(st.sampled_from(names))]
        elif kind == "name":
            attr = "name" if "name" in names else data.draw(st.sampled_from(names))
            element.set(
                attr, data.draw(st.sampled_from([n for n in NAMES if "\x00" not in n and "\x1b" not in n]))
            )
        elif kind in ("delete", "copy"):
            parent = next((p for p in root.iter() if element in list(p)), None)
            if parent is None:
                continue
            if kind == "delete":
                parent.remove(element)
            else:
                parent.append(copy.deepcopy(element))
            elements = list(root.iter())
        done.append(f"{kind} <{element.tag}>")
    return ET.tostring(root, encoding="unicode"), done


# -- what a sound outcome is -------------------------------------------------------------


def _refused_in_one_line(exc: toolkit.ToolkitError, path: Path) -> None:
    message = str(exc)
    assert "\n" not in message and "\r" not in message, f"a message of several lines: {message!r}"
    assert message.strip(), "an empty message"


def _sound_robot(robot: toolkit.Robot, tmp_path: Path) -> None:
    """What a robot that loaded must give: finite kinematics, and an export that loads back."""
    q = (robot.lower + robot.upper) / 2
    T, J, g = robot.fk(q), robot.jacobian(q), robot.gravity(q)
    assert np.all(np.isfinite(T)) and np.all(np.isfinite(J)) and np.all(np.isfinite(g)), (T, J, g)
    robot.pinocchio()  # what toolkit check builds first (a negative inertia raised here)
    exported = tmp_path / "exported.urdf"
    exported.write_text(robot.to_urdf())
    back = toolkit.load_robot(exported, tool="tool")  # any error here is a wrong answer
    assert back.joint_names == robot.joint_names
    scale = 1.0 + float(np.max(np.abs(T[:3, 3])))
    assert np.allclose(back.fk(q), T, atol=1e-9 * scale), (back.fk(q), T)


def _load_robot(path: Path, tmp_path: Path, tool: str | None = None) -> str:
    try:
        robot = toolkit.load_robot(path, tool=tool)
    except toolkit.ToolkitError as exc:
        _refused_in_one_line(exc, path)
        return "refused"
    _sound_robot(robot, tmp_path)
    return "loaded"


def _load_problem(path: Path) -> str:
    try:
        problem = toolkit.load_problem(path)
        if problem.kind not in CHEAP_KINDS:
            return "loaded"
        result = toolkit.run_problem(problem)
    except toolkit.ToolkitError as exc:
        _refused_in_one_line(exc, path)
        return "refused"
    str(result)
    json.dumps(result.to_json(), allow_nan=True)
    return "ran"


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "toolkit", *args], capture_output=True, text=True, timeout=600
    )


def _sound_exit(result: subprocess.CompletedProcess) -> None:
    assert result.returncode in (0, 1, 2), (result.returncode, result.stderr[-3000:])
    assert "Traceback" not in result.stderr, result.stderr[-3000:]
    if result.returncode == 2:
        assert result.stderr.startswith("toolkit: error: ") and result.stderr.count("\n") == 1, result.stderr


# -- the tests ---------------------------------------------------------------------------


def _copy_robot(source: Path, tmp_path: Path, text: str) -> Path:
    path = tmp_path / source.name
    path.write_text(text)
    for urdf in URDFS:  # a YAML that points at a URDF finds it beside itself
        shutil.copy(urdf, tmp_path / urdf.name)
    return path


@_settings(120)
@given(data=st.data())
def test_mutated_robot_files_load_or_are_refused_in_one_line(tmp_path_factory, data):
    source = data.draw(st.sampled_from(ROBOTS), label="robot file")
    tree, done = _mutate(yaml.safe_load(source.read_text()), data)
    tmp_path = tmp_path_factory.mktemp("robot")
    path = _copy_robot(source, tmp_path, _dump(tree))
    _load_robot(path, tmp_path)


@_settings(100)
@given(data=st.data())
def test_mutated_urdfs_load_or_are_refused_in_one_line(tmp_path_factory, data):
    source = data.draw(st.sampled_from(URDFS), label="URDF")
    text, done = _mutate_urdf(source.read_text(), data)
    tmp_path = tmp_path_factory.mktemp("urdf")
    path = tmp_path / "arm.urdf"
    path.write_text(text)
    _load_robot(path, tmp_path)


@_settings(150)
@given(data=st.data())
def test_mutated_problem_files_load_run_or_are_refused_in_one_line(tmp_path_factory, data):
    source = data.draw(st.sampled_from(PROBLEMS), label="problem file")
    tree, done = _mutate(yaml.safe_load(source.read_text()), data)
    path = tmp_path_factory.mktemp("problem") / source.name
    path.write_text(_dump(tree))
    _load_problem(path)


@_settings(3)
@given(data=st.data())
def test_mutated_robot_files_through_the_command_line(tmp_path_factory, data):
    source = data.draw(st.sampled_from(ROBOTS), label="robot file")
    tree, done = _mutate(yaml.safe_load(source.read_text()), data)
    tmp_path = tmp_path_factory.mktemp("cli_robot")
    path = _copy_robot(source, tmp_path, _dump(tree))
    _sound_exit(_cli("check", str(path), "--samples", "2"))
    _sound_exit(_cli("export-urdf", str(path), "-o", str(tmp_path / "out.urdf")))


@_settings(3)
@given(data=st.data())
def test_mutated_problem_files_through_the_command_line(tmp_path_factory, data):
    cheap = [p for p in PROBLEMS if yaml.safe_load(p.read_text()).get("kind") in CHEAP_KINDS]
    source = data.draw(st.sampled_from(cheap), label="problem file")
    tree, done = _mutate(yaml.safe_load(source.read_text()), data)
    path = tmp_path_factory.mktemp("cli_problem") / source.name
    path.write_text(_dump(tree))
    if isinstance(tree, dict) and tree.get("kind") not in CHEAP_KINDS:
        tree = {**tree, "kind": yaml.safe_load(source.read_text())["kind"]}  # keep each run short
        path.write_text(_dump(tree))
    _sound_exit(_cli("run", str(path)))


@pytest.mark.parametrize("source", ROBOTS + URDFS, ids=lambda p: p.name)
def test_the_unmutated_files_load_and_are_sound(source, tmp_path):
    """The starting points load (so that the mutations, not the sources, are what is refused)."""
    path = _copy_robot(source, tmp_path, source.read_text())
    tool = None if source.suffix == ".yaml" else "tip"
    assert _load_robot(path, tmp_path, tool) == "loaded"
