"""Bad inputs give one clear error, never a traceback, a hang or a crash of the machine.

Every public function that takes numbers is called with each of its numbers replaced, one at a
time, by a value no caller should get an answer for (10**400, NaN, a string, a complex number,
an empty list): each call must raise a ``ToolkitError`` naming that argument. Files (YAML,
URDF) and the command line are held to the same rule: one line naming the file and the field,
exit code 2.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import toolkit
from toolkit import batch, haptics
from toolkit.ik import limits, tasks

pytestmark = pytest.mark.slow  # subprocesses, browsers, compiles or long runs

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "toolkit" / "data"
HUGE = 10**400
"""An integer beyond the range of a float: ``float(HUGE)`` raises OverflowError."""
BAD_NUMBERS = [HUGE, float("nan"), "x", 1j, []]


def _entry_points(r: toolkit.Robot) -> dict[str, tuple]:
    """Every public function and class of the API that takes numbers, with valid arguments."""
    q = (r.lower + r.upper) / 2
    p = r.position(q)
    Q = [list(q)]
    plane = haptics.Scene([haptics.Plane([0, 0, 1])])
    wall = haptics.Plane([0, 0, 1.0], p[2], stiffness=400.0)
    return {
        "Robot.fk": (r.fk, dict(q=list(q))),
        "Robot.position": (r.position, dict(q=list(q))),
        "Robot.jacobian": (r.jacobian, dict(q=list(q))),
        "Robot.jacobian_pose": (r.jacobian_pose, dict(q=list(q))),
        "Robot.gravity": (r.gravity, dict(q=list(q))),
        "Robot.frames": (r.frames, dict(q=list(q))),
        "Robot.frame": (r.frame, dict(name="tool", q=list(q))),
        "Robot.com_positions": (r.com_positions, dict(q=list(q))),
        "Robot.ik": (r.ik, dict(target=list(p), q_hint=list(q))),
        "Robot.within_limits": (r.within_limits, dict(q=list(q), tol=0.0)),
        "load_robot": (toolkit.load_robot, dict(name_or_path="phantom", params={"L1": 0.0})),
        "check_consistency": (toolkit.check_consistency, dict(robot=r, samples=2, seed=0)),
        "singularity": (toolkit.singularity, dict(robot=r, q=list(q), tol=1e-6)),
        "singular_set": (toolkit.singular_set, dict(robot=r, budget=10.0)),
        "solve_ik": (
            toolkit.solve_ik,
            dict(
                robot=r,
                target=list(p),
                q0=list(q),
                tol=1e-9,
                max_iterations=30,
                restarts=1,
                tol_rotation=1e-8,
            ),
        ),
        "solve_ik_batch": (
            toolkit.solve_ik_batch,
            dict(
                robot=r,
                targets=[list(p)],
                q0s=Q,
                tol=1e-9,
                max_iterations=30,
                restarts=1,
                workers=1,
                tol_rotation=1e-8,
                memory_budget=2**25,
            ),
        ),
        "DifferentialIK": (
            toolkit.DifferentialIK,
            dict(robot=r, gain=1.0, damping=0.01, sigma_threshold=0.01),
        ),
        "DifferentialIK.step": (toolkit.DifferentialIK(r).step, dict(q=list(q), target=list(p), dt=1e-3)),
        "DifferentialIK.qp": (toolkit.DifferentialIK(r).qp, dict(q=list(q), target=list(p), dt=1e-3)),
        "allocate_force": (
            toolkit.allocate_force,
            dict(robot=r, q=list(q), F=[0.1, 0.0, 0.0], weights=[1, 1, 1], tol=1e-6),
        ),
        "contact_torques": (toolkit.contact_torques, dict(robot=r, q=list(q), F_env_on_robot=[0.1, 0, 0])),
        "gravity_compensation": (toolkit.gravity_compensation, dict(robot=r, q=list(q))),
        "force_capability": (toolkit.force_capability, dict(robot=r, q=list(q))),
        "ForceCapability.max_force": (toolkit.force_capability(r, q).max_force, dict(direction=[1, 0, 0])),
        "ForceCapability.contains": (
            toolkit.force_capability(r, q).contains,
            dict(F=[0.01, 0, 0], tol=1e-12),
        ),
        "capability_slice": (
            haptics.capability_slice,
            dict(
                robot=r,
                origin=list(p),
                axis_u=[0, 1, 0],
                axis_v=[0, 0, 1],
                extent=0.01,
                resolution=2,
                q_ref=list(q),
            ),
        ),
        "passivity_bound": (
            haptics.passivity_bound,
            dict(robot=r, q=list(q), normal=[0, 0, 1], period=1e-3, damping=0.0),
        ),
        "stiffness_sweep": (
            haptics.stiffness_sweep,
            dict(robot=r, q0=list(q), stiffnesses=[100.0], tail=0.3, duration=0.05),
        ),
        "Plane": (
            haptics.Plane,
            dict(normal=[0, 0, 1], offset=0.0, stiffness=700.0, damping=0.0, friction=0.0),
        ),
        "Sphere": (
            haptics.Sphere,
            dict(centre=[0, 0, 0], radius=0.1, stiffness=700.0, damping=0.0, friction=0.0),
        ),
        "Box": (haptics.Box, dict(centre=[0, 0, 0], half_sizes=[0.1, 0.1, 0.1], stiffness=700.0)),
        "GuidanceLine": (
            haptics.GuidanceLine,
            dict(point=[0, 0, 0], direction=[1, 0, 0], stiffness=200.0, damping=0.0, max_force=1.0),
        ),
        "GuidancePath": (
            haptics.GuidancePath,
            dict(points=[[0, 0, 0], [1, 0, 0]], stiffness=200.0, damping=0.0, max_force=1.0),
        ),
        "Scene.signed_distance": (plane.signed_distance, dict(x=[0, 0, 0])),
        "Proxy": (haptics.Proxy, dict(scene=plane, position=[0, 0, 1], iterations=4, skin=1e-9)),
        "Proxy.update": (haptics.Proxy(plane, [0, 0, 1]).update, dict(goal=[0, 0, 1], velocity=[0, 0, 0])),
        "UserHand": (
            haptics.UserHand,
            dict(mass=0.1, stiffness=300.0, damping=3.0, path=((0.0, 0.0, 0.0, 0.0),)),
        ),
        "SimulatedDevice": (
            haptics.SimulatedDevice,
            dict(
                robot=r,
                q0=list(q),
                encoder_counts=15000,
                velocity_cutoff=50.0,
                substep=2.5e-4,
                torque_loop_gain=20.0,
            ),
        ),
        "SimulatedDevice.command": (haptics.SimulatedDevice(r).command, dict(tau=[0, 0, 0])),
        "SimulatedDevice.advance": (haptics.SimulatedDevice(r).advance, dict(dt=1e-3)),
        "SimulatedDevice.reset": (haptics.SimulatedDevice(r).reset, dict(q0=list(q))),
        "PassivityController": (haptics.PassivityController, dict(period=1e-3, max_damping=5.0)),
        "HapticLoop": (
            haptics.HapticLoop,
            dict(
                device=haptics.SimulatedDevice(r),
                scene=haptics.Scene([]),
                rate=1000.0,
                proxy_iterations=4,
                watchdog=3.0,
                ramp_in=0.5,
            ),
        ),
        "HapticLoop.run": (
            haptics.HapticLoop(haptics.SimulatedDevice(r), haptics.Scene([])).run,
            dict(seconds=0.002, realtime=False),
        ),
        "MotorModel": (haptics.MotorModel, dict(resistance=2.0, inductance=2.4e-4, supply_voltage=24.0)),
        "ForceServo": (haptics.ForceServo, dict(robot=r, torque_loop_gain=20.0)),
        "simulate_wall": (
            haptics.simulate_wall,
            dict(
                robot=r, wall=wall, q0=list(q), duration=0.01, period=1e-3, substeps=2, encoder_counts=15000
            ),
        ),
        "servo_sweep": (
            haptics.stiffness_sweep,
            dict(
                robot=r, q0=list(q), stiffnesses=[100.0], trial=haptics.ServoTrial(wall, {"duration": 0.01})
            ),
        ),
        "LinearJointLimit": (toolkit.LinearJointLimit, dict(G=[[0, 1, 1]], lower=[-1.0], upper=[1.0])),
        "VelocityLimits": (limits.VelocityLimits, dict(scale=1.0)),
        "HalfSpace": (limits.HalfSpace, dict(normal=[0, 0, 1], offset=0.0)),
        "PositionTask": (tasks.PositionTask, dict(weight=1.0, gain=1.0)),
        "OrientationTask": (tasks.OrientationTask, dict(weight=1.0, gain=1.0)),
        "PoseTask": (tasks.PoseTask, dict(weight=1.0, gain=1.0, orientation_weight=1.0)),
        "PostureTask": (tasks.PostureTask, dict(q_ref=list(q), weight=0.01, gain=1.0)),
        "kinematics_batch": (batch.kinematics_batch, dict(robot=r, q=Q, workers=1, memory_budget=2**25)),
        "positions": (batch.positions, dict(robot=r, q=Q)),
        "jacobians": (batch.jacobians, dict(robot=r, q=Q)),
        "gravities": (batch.gravities, dict(robot=r, q=Q)),
        "dexterity_map": (batch.dexterity_map, dict(robot=r, q=Q, workers=1, memory_budget=2**25)),
        "batch.capability_map": (
            batch.capability_map,
            dict(robot=r, q=Q, direction=[1, 0, 0], workers=1, memory_budget=2**25),
        ),
        "gci": (batch.gci, dict(robot=r, samples=100, seed=0, chunk=64, workers=1)),
        "workspace_map": (
            batch.workspace_map,
            dict(robot=r, samples=100, voxel=0.01, seed=0, chunk=64, memory_budget=2**25, workers=1),
        ),
        "isotropic_forces": (
            batch.isotropic_forces,
            dict(J=[r.jacobian(q)], g=[r.gravity(q)], effort=r.effort_limit),
        ),
        "max_forces": (
            batch.max_forces,
            dict(J=[r.jacobian(q)], g=[r.gravity(q)], effort=r.effort_limit, direction=[1.0, 0, 0]),
        ),
    }


NOT_YET = {  # files of another change of this issue (the haptic loop and the IK's own checks)
    ("solve_ik", "target"): "ik/solve.py: np.shape(target) of a ragged list raises ValueError",
    ("UserHand", "path"): "haptics/device.py: np.asarray(path, dtype=float) before any check",
    ("HalfSpace", "offset"): "ik/limits.py: math.isfinite(10**400) raises OverflowError",
    ("HapticLoop", "proxy_iterations"): "haptics/loop.py: reported as the Proxy's 'iterations'",
    ("allocate_force", "weights"): "forces.py: weights are checked on the saturated path only",
}


ALIASES = {("Robot.ik", "target"): ("p: ", "T: ")}
"""Arguments whose messages use the formula's symbol (the sheet's p, T), not the argument's name."""


def _variants(value: object):
    """(where, value with one of its numbers replaced by each bad value), for its first number."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return
    if isinstance(value, (int, float, np.floating, np.integer)):
        for bad in BAD_NUMBERS:
            yield "", bad
    elif isinstance(value, dict):
        for key, item in value.items():
            for where, bad in _variants(item):
                yield f"[{key!r}]{where}", {**value, key: bad}
    elif isinstance(value, (list, tuple, np.ndarray)):
        items = list(value.tolist() if isinstance(value, np.ndarray) else value)
        for where, bad in _variants(items[0]) if items else ():
            yield (
                f"[0]{where}",
                type(value)([bad, *items[1:]]) if isinstance(value, tuple) else [bad, *items[1:]],
            )


@pytest.fixture(scope="module")
def entry_points(phantom) -> dict[str, tuple]:
    return _entry_points(phantom)


def _wrong_calls(entry_points: dict, pairs: set | None) -> list[str]:
    """The calls with one bad number that do not raise a ToolkitError naming the argument (only
    the (entry point, argument) ``pairs`` given, or all but NOT_YET's)."""
    wrong = []
    for name, (fn, kwargs) in entry_points.items():
        for arg, value in kwargs.items():
            if (pairs is None and (name, arg) in NOT_YET) or (pairs is not None and (name, arg) not in pairs):
                continue
            for where, bad in _variants(value):
                call = f"{name}({arg}{where}={bad!r:.20})"
                try:
                    fn(**{**kwargs, arg: bad})
                except toolkit.ToolkitError as exc:
                    if not any(f"{word}" in str(exc) for word in ALIASES.get((name, arg), (arg,))):
                        wrong.append(f"{call}: the message does not name {arg!r}: {exc}")
                except Exception as exc:  # noqa: BLE001 (what the test is about)
                    wrong.append(f"{call}: {type(exc).__name__}: {exc}")
                else:
                    wrong.append(f"{call}: accepted")
    return wrong


def test_every_number_of_the_api_is_checked_naming_its_argument(entry_points):
    """Each number replaced by 10**400, NaN, a string, a complex number or a list: an InputError
    (or another ToolkitError) that names the argument, never an OverflowError, a numpy error, a
    hang (``workers=nan`` made a thread pool of no thread) or an answer. On the code before,
    of these 915 calls 206 raised something else (OverflowError, numpy's errors), one hung, 63
    were accepted, in 60 entry points."""
    for fn, kwargs in entry_points.values():
        fn(**kwargs)  # each valid call works, so that each refusal is the bad number's
    wrong = _wrong_calls(entry_points, None)
    assert not wrong, f"{len(wrong)} calls:\n" + "\n".join(wrong)


@pytest.mark.xfail(
    strict=True, reason="checks in files of the haptic-loop and IK changes: " + "; ".join(NOT_YET.values())
)
def test_numbers_checked_in_the_haptic_loop_and_ik_files(entry_points):
    wrong = _wrong_calls(entry_points, set(NOT_YET))
    assert not wrong, f"{len(wrong)} calls:\n" + "\n".join(wrong)


_VIEW = """
import resource, sys
import numpy as np
resource.setrlimit(resource.RLIMIT_AS, (2**31, 2**31))  # 2 GiB: a copy of the view cannot happen
import toolkit
from toolkit.batch import capability_map, dexterity_map, kinematics_batch
robot = toolkit.load_robot("phantom")
q = np.broadcast_to((robot.lower + robot.upper) / 2, (10**9, 3))  # 24 GB seen, 24 B stored
p = np.broadcast_to(robot.position(q[0]), (10**9, 3))
for call in (
    lambda: kinematics_batch(robot, q),
    lambda: dexterity_map(robot, q),
    lambda: capability_map(robot, q),
    lambda: toolkit.solve_ik_batch(robot, p),
    lambda: toolkit.solve_ik_batch(robot, p[:10], q0s=q[:10]),
):
    try:
        call()
    except toolkit.InputError as exc:
        print(exc)
"""


def test_a_zero_copy_view_of_a_billion_rows_is_refused_before_any_copy():
    """``np.broadcast_to`` makes 10⁹ rows of 24 bytes: the row count is checked against the
    memory budget before anything is allocated (before, the float copy raised MemoryError, or
    the kernel killed the process). Run under a 2 GiB address-space limit, in a subprocess."""
    result = subprocess.run([sys.executable, "-c", _VIEW], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0 and "Traceback" not in result.stderr, result.stderr[-2000:]
    lines = result.stdout.splitlines()
    assert len(lines) == 4, result.stdout  # the last call is fine: 10 rows
    for line, name in zip(lines, ("q", "q", "q", "targets")):
        assert line.startswith(f"{name}: 1,000,000,000 rows: their copy"), line
        assert "more than the memory budget of 512 MiB" in line, line


def _cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "toolkit", *args], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


def _one_line_exit_2(result: subprocess.CompletedProcess, *needles: str) -> None:
    assert result.returncode == 2, result.stdout[-2000:] + result.stderr[-2000:]
    assert "Traceback" not in result.stderr and result.stderr.count("\n") == 1, result.stderr[-2000:]
    assert result.stderr.startswith("toolkit: error: "), result.stderr
    for needle in needles:
        assert needle in result.stderr, result.stderr


def test_an_integer_of_5000_digits_is_refused_naming_the_file_and_field(tmp_path):
    """Python reads at most 4,300 digits (ValueError in the YAML reader, a traceback); shorter
    integers beyond the floats overflowed later."""
    digits = "9" * 5000
    robot = tmp_path / "robot.yaml"
    robot.write_text((DATA / "robots" / "phantom.yaml").read_text().replace("g: 9.81", f"g: {digits}"))
    _one_line_exit_2(_cli("check", str(robot)), f"{robot}: params.g: an integer of 5,000 digits", "line ")
    problem = tmp_path / "problem.yaml"
    problem.write_text(f"title: t\nrobot: phantom\nkind: jacobian\ninputs: {{q: [0, 0x{'f' * 300}, 0]}}\n")
    _one_line_exit_2(_cli("run", str(problem)), f"{problem}: inputs.q[1]: an integer of 302 digits")
    with pytest.raises(toolkit.ProblemFileError, match=r"inputs\.q\[1\]: an integer of 302 digits"):
        toolkit.load_problem(problem)
    dated = tmp_path / "dated.yaml"
    dated.write_text("title: 2001-13-45\nrobot: phantom\nkind: jacobian\ninputs: {q: [0, 0, 0]}\n")
    _one_line_exit_2(
        _cli("run", str(dated)), f"{dated}: title: cannot read '2001-13-45': month must be in 1..12"
    )


def test_a_negative_seed_and_an_unknown_scheduler_scheme_are_one_line(tmp_path, phantom):
    """``--seed -1`` raised numpy's "expected non-negative integer"; a scheduler address with an
    unknown scheme (``garbage://x``) raised distributed's ValueError: tracebacks, both."""
    _one_line_exit_2(_cli("check", "phantom", "--seed", "-1", "--samples", "1"), "--seed: must be between 0")
    with pytest.raises(toolkit.InputError, match="seed: must be between 0"):
        toolkit.check_consistency(phantom, samples=1, seed=-1)
    pytest.importorskip("distributed")
    sweep = DATA / "sweeps" / "phantom_l2_l3_isotropic_force.yaml"
    result = _cli("sweep", str(sweep), "--scheduler", "garbage://x", "-o", str(tmp_path / "out"))
    _one_line_exit_2(result, "error: --scheduler: cannot reach the scheduler 'garbage://x'", "scheme")
    p = phantom.position((phantom.lower + phantom.upper) / 2)
    with pytest.raises(toolkit.ToolkitError, match="client: cannot reach the scheduler 'garbage://x'"):
        toolkit.solve_ik_batch(phantom, [p], client="garbage://x")


def _urdf(fixed: int = 0, extra: str = "", name: str = "jm") -> str:
    """A one-joint URDF: a revolute joint about z from the root ``l0`` to ``tip``, and a branch of
    ``fixed`` links hanging from the root by fixed joints, 1 cm apart."""
    links = "".join(f'<link name="l{i}"/>' for i in range(fixed + 1))
    joints = "".join(
        f'<joint name="j{i}" type="fixed"><parent link="l{i}"/><child link="l{i + 1}"/>'
        '<origin xyz="0 0 0.01"/></joint>'
        for i in range(fixed)
    )
    moving = (
        f'<joint name="{name}" type="revolute"><parent link="l0"/><child link="tip"/><axis xyz="0 0 1"/>'
        '<origin xyz="0.1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        '<link name="tip"><inertial><mass value="0.1"/>'
        '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>'
    )
    return f'<robot name="one">{links}{joints}{moving}{extra}</robot>'


def test_toolkit_check_of_a_one_joint_arm_compares_like_shapes(tmp_path):
    """Pinocchio gives a one-joint arm's pose Jacobian flat, (6,): compared with CasADi's (6, 1)
    it broadcast to a 6 × 6 difference, and ``toolkit check`` reported a gap of 1 (FAILED) on a
    correct model."""
    path = tmp_path / "one.urdf"
    path.write_text(_urdf())
    robot = toolkit.load_robot(path, tool="tip")
    report = toolkit.check_consistency(robot, samples=5)
    assert report.ok, str(report)
    result = _cli("check", str(path), "--tool", "tip", "--samples", "5")
    assert result.returncode == 0 and "FAILED" not in result.stdout, result.stdout + result.stderr


@pytest.mark.parametrize(
    "old, new, field, words",
    [
        ('<origin xyz="0.1 0 0"/>', '<origin xyz="0.1 0 1e300"/>', "joint[jm].origin.xyz", "within ±1e+06"),
        ('ixx="1e-4"', 'ixx="-1e-4"', "link[tip].inertial.inertia", "must be positive semi-definite"),
        ('ixy="0"', 'ixy="1e-3"', "link[tip].inertial.inertia", "principal moments are -0.0009"),
        ('name="jm"', 'name="j&#10;m"', "joint[0].name", "must be printable characters only"),
        ('<link name="tip">', '<link name="t&#9;ip">', "link[1].name", "(with '\\t')"),
        ('name="jm"', 'name=""', "joint[0].name", "must not be empty"),
        ("</robot>", "<a>" * 100_000 + "</a>" * 100_000 + "</robot>", None, "nested deeper than 64 levels"),
    ],
)
def test_a_urdf_is_held_to_the_rules_of_a_robot_yaml(tmp_path, old, new, field, words):
    """Numbers within ±1e6 (an origin of 1e300 was accepted, and its Jacobians failed), inertias
    positive semi-definite (a negative one was accepted, then Pinocchio raised in toolkit check),
    printable names (a newline was accepted, and the export did not load back), and no deep
    nesting (100,000 nested elements: RecursionError in the URDF writer)."""
    text = _urdf()
    assert old in text
    path = tmp_path / "arm.urdf"
    path.write_text(text.replace(old, new, 1))
    expected = f"{path}: {field}: " if field else f"{path}: "
    with pytest.raises(toolkit.RobotFileError) as error:
        toolkit.load_robot(path, tool="tip")
    assert str(error.value).startswith(expected) and words in str(error.value), str(error.value)
    if "inertia" in (field or "") or "nested" in words:  # tracebacks from toolkit check before
        _one_line_exit_2(_cli("check", str(path), "--tool", "tip", "--samples", "1"), expected, words)


def test_a_urdf_of_thousands_of_links_is_walked_without_recursion(tmp_path):
    """2,000 fixed links hanging from the root: the reader's recursive walk raised RecursionError.
    They are named frames now, each 1 cm above the last."""
    path = tmp_path / "long.urdf"
    path.write_text(_urdf(fixed=2000))
    robot = toolkit.load_robot(path, tool="tip")
    assert robot.dof == 1 and len(robot.frame_names) >= 2002
    assert np.allclose(robot.frame("l2000", [0.3])[:3, 3], [0, 0, 20.0], atol=1e-9)
    assert toolkit.check_consistency(robot, samples=2).ok


@pytest.mark.parametrize(
    "old, new, field",
    [
        ("name: theta1", 'name: "the\\0ta1"', "joints[0].name"),
        ("name: theta2", 'name: "theta\\n2"', "joints[1].name"),
        ("name: phantom", 'name: "phantom\\x1b[31m"', "name"),
        ("name: phantom", 'name: ""', "name"),
    ],
)
def test_names_in_a_robot_yaml_are_printable(tmp_path, old, new, field):
    """A NUL in a joint name was accepted, and toolkit check then failed in Pinocchio (the exported
    URDF did not load back); a terminal escape in a name printed as one."""
    path = tmp_path / "robot.yaml"
    path.write_text((DATA / "robots" / "phantom.yaml").read_text().replace(old, new, 1))
    with pytest.raises(toolkit.RobotFileError, match=rf"{path}: {re.escape(field)}: must "):
        toolkit.load_robot(path)
    _one_line_exit_2(_cli("export-urdf", str(path), "-o", str(tmp_path / "out.urdf")), f"{field}: must")
    assert not (tmp_path / "out.urdf").exists()


def test_export_urdf_of_names_with_xml_characters_loads_back(tmp_path):
    path = tmp_path / "robot.yaml"
    text = (DATA / "robots" / "phantom.yaml").read_text()
    path.write_text(
        text.replace("name: theta1", 'name: "t<h>e&t\'a\\"1 é"').replace("name: phantom", "name: a&b")
    )
    robot = toolkit.load_robot(path)
    out = tmp_path / "out.urdf"
    assert _cli("export-urdf", str(path), "-o", str(out)).returncode == 0
    back = toolkit.load_robot(out, tool="tool")
    assert back.joint_names == robot.joint_names and back.name == "a&b"
    q = (robot.lower + robot.upper) / 2
    assert np.allclose(back.fk(q), robot.fk(q), atol=1e-12)


def _with_rows(tmp_path, rows: list[tuple[str, list, object, object]]) -> Path:
    path = tmp_path / "coupled.yaml"
    text = (DATA / "robots" / "phantom.yaml").read_text()
    lines = "".join(
        f"  - {{name: {n}, coefficients: {c}, lower: {lo}, upper: {hi}}}\n" for n, c, lo, hi in rows
    )
    path.write_text(text + "joint_constraints:\n" + lines)
    return path


def test_coupled_limits_that_no_configuration_meets_are_refused_at_load(tmp_path):
    """PHANTOM box: θ1 ∈ [−0.98, 0.98], θ2 ∈ [0, 1.75], θ3 ∈ [−0.81, π]. Before, every such row
    was accepted and the IK then had an empty feasible set."""
    path = _with_rows(tmp_path, [("far", [0, 1, 1], 5.0, 6.0)])  # θ2 + θ3 ≤ 1.75 + π = 4.89 < 5
    with pytest.raises(toolkit.RobotFileError, match=r"joint_constraints\[0\]: no configuration .* 'far'"):
        toolkit.load_robot(path)
    _one_line_exit_2(_cli("check", str(path)), "joint_constraints[0]", "ranges over [-0.81, 4.89159]")
    # each row can be met, not both: θ1 + θ2 ≥ 2.5 and θ1 − θ2 ≥ 0.5 need θ1 ≥ 1.5 > 0.98
    both = _with_rows(tmp_path, [("sum", [1, 1, 0], 2.5, ".inf"), ("gap", [1, -1, 0], 0.5, ".inf")])
    with pytest.raises(toolkit.RobotFileError, match="'sum' and 'gap': together"):
        toolkit.load_robot(both)
    # feasible sets are kept, even a single point (θ1 = 0.98, θ2 = 1.75) and rows on other joints
    point = _with_rows(
        tmp_path,
        [("sum", [1, 1, 0], 2.73, ".inf"), ("gap", [1, -1, 0], -0.77, -0.77), ("el", [0, 0, 1], 0, 1)],
    )
    robot = toolkit.load_robot(point)
    assert len(robot.joint_constraints) == 3 and robot.within_limits([0.98, 1.75, 0.5], tol=1e-12)
    assert toolkit.load_robot("omni").joint_constraints  # the bundled coupled row still loads


def _problem(tmp_path, text: str) -> Path:
    path = tmp_path / "problem.yaml"
    path.write_text("title: t\nrobot: phantom\n" + text)
    return path


Q = "[0.1, 0.6, 0.9]"
WORK_CASES = [
    # 500 configurations of a 100 s circle: 50 million steps, each run within its own bound
    (
        "kind: tracking\ninputs: {q0: " + Q + ", circle: {radius: 0.01}, duration: 100, dt: 0.001}\n"
        "configurations: ["
        + ", ".join(f"{{q0: [0.1, 0.6, {0.5 + k * 1e-3:.3f}]}}" for k in range(500))
        + "]\n",
        "configurations: asks for 50,000,000 tracking steps in all (500 configurations",
    ),
    # a 1,000-value sweep of a 1.5 s wall at 1 kHz: 1.5 million servo periods
    (
        "kind: force_servo\ninputs: {q0: "
        + Q
        + "}\noptions: {sweep: ["
        + ", ".join(str(100 + k) for k in range(1000))
        + "]}\n",
        "options.sweep: asks for 1,501,500 servo periods in all (one run",
    ),
    # a 200 x 200 capability slice and 5,000 directions, at each of 20 configurations
    (
        "kind: force_capability\ninputs: {q: "
        + Q
        + ", slice: {resolution: 200}, directions: ["
        + ", ".join(f"[1, {k * 1e-4:.4f}, 0]" for k in range(5000))
        + "]}\n"
        "configurations: ["
        + ", ".join(f"{{q: [0.1, 0.6, {0.5 + k * 1e-2:.2f}]}}" for k in range(20))
        + "]\n",
        "configurations: asks for 900,000 capability evaluations in all (20 configurations",
    ),
    (
        "kind: workspace\ninputs: {centre: [0, 0, 0.1], samples: 1000000}\n"
        "configurations: [" + ", ".join("{}" for _ in range(6)) + "]\n",
        "configurations: asks for 6,000,000 workspace samples",
    ),
    ("kind: singular_set\nconfigurations: [{}, {}, {}, {}, {}, {}]\n", "6 symbolic singular-set analyses"),
]


@pytest.mark.parametrize(
    "text, words", WORK_CASES, ids=["tracking", "servo", "capability", "workspace", "sset"]
)
def test_a_problem_file_is_bounded_as_a_whole(tmp_path, text, words):
    """Each run was within its own bounds, the file was not: these ran for minutes to hours
    (at the rates of toolkit.problem.work). Now refused at load, before anything runs."""
    path = _problem(tmp_path, text)
    with pytest.raises(toolkit.ProblemFileError) as error:
        toolkit.load_problem(path)
    assert str(error.value).startswith(f"{path}: ") and words in str(error.value), str(error.value)
    assert "at most" in str(error.value) and "per file" in str(error.value)


def test_the_bundled_problems_are_far_within_the_file_bounds():
    from toolkit.problem.work import MAX_RUNS, WORK, check_work

    for name in toolkit.bundled_problems():
        problem = toolkit.load_problem(DATA / "problems" / f"{name}.yaml")
        _, _, bound, count = WORK.get(problem.kind, ("", "", MAX_RUNS, lambda i, o, p: 1))
        total = sum(count(run, problem.options, problem.robot.description.params) for run in problem.runs)
        assert total <= bound / 4, (name, total, bound)
        check_work(
            problem.file, problem.kind, problem.runs, problem.options, problem.robot.description.params
        )


@pytest.mark.parametrize("value", ["3", "true", "null", "[1, 2]"])
def test_a_contains_check_of_another_type_than_the_result_is_one_line(tmp_path, value):
    """``status contains 3`` (or true, null, a list) subtracted a float from a string: numpy's
    UFuncNoLoopError as a traceback."""
    path = _problem(
        tmp_path,
        "kind: ik_qp\ninputs: {p: [0.1, 0.1, 0.2]}\nexpect:\n"
        f"  - {{quantity: q, op: contains, value: [0, 0, 0], tol: 10}}\n"
        f"  - {{quantity: status, op: contains, value: {value}}}\n",
    )
    _one_line_exit_2(_cli("run", str(path)), f"{path}: expect[1].value: status holds str: it cannot contain")


def test_contains_still_finds_text_and_numbers(tmp_path, phantom):
    q = [0.1, 0.6, 0.9]
    p = ", ".join(repr(float(x)) for x in phantom.position(q))
    path = _problem(
        tmp_path,
        f"kind: ik_closed_form\ninputs: {{p: [{p}]}}\nexpect:\n"
        f"  - {{quantity: solutions, op: contains, value: {q}, tol: 1e-9}}\n"
        "  - {quantity: solutions, op: contains, value: [0.1, 0.6, 0.8], tol: 1e-9}\n",
    )
    result = toolkit.run_problem(toolkit.load_problem(path))
    assert [c.passed for c in result.checks] == [True, False], str(result)


def _dh_robot(n: int) -> str:
    joints = "".join(
        f"  - {{name: j{k}, type: revolute, theta: 0, d: 0, a: 0.1, alpha: {(-1) ** k * 1.5707963267948966},"
        " limits: {lower: -2, upper: 2, velocity: 2, effort: 50}}\n"
        for k in range(n)
    )
    bodies = "".join("  - {mass: 0.5, com: [-0.05, 0, 0]}\n" for _ in range(n))
    base = "[[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]"
    return f"name: arm{n}\nparams: {{g: 9.81}}\nbase: {base}\njoints:\n{joints}bodies:\n{bodies}"


def _urdf_chain(n: int) -> str:
    links = "".join(f'<link name="l{k}"/>' for k in range(n + 1))
    joints = "".join(
        f'<joint name="j{k}" type="revolute"><parent link="l{k}"/><child link="l{k + 1}"/>'
        '<origin xyz="0 0 0.05"/><axis xyz="0 1 0"/>'
        '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        for k in range(n)
    )
    return f'<robot name="chain">{links}{joints}</robot>'


def test_a_robot_of_more_joints_than_max_joints_is_refused_at_load(tmp_path):
    """A 50-joint robot's DifferentialIK took over 120 s to build, a 1,000-joint one (350 kB,
    under the file-size bound) spent over 100 s in allocate_force: MAX_JOINTS (16) refuses them
    at load, YAML and URDF alike; 16 joints load."""
    for n in (17, 1000):
        path = tmp_path / f"arm{n}.yaml"
        path.write_text(_dh_robot(n))
        with pytest.raises(toolkit.RobotFileError, match=rf"{path}: joints: {n:,} joints; at most 16"):
            toolkit.load_robot(path)
        urdf = tmp_path / f"arm{n}.urdf"
        urdf.write_text(_urdf_chain(n))
        with pytest.raises(toolkit.RobotFileError, match=rf"tool: {n:,} movable joints from 'l0' to 'l{n}'"):
            toolkit.load_robot(urdf)
    _one_line_exit_2(_cli("check", str(tmp_path / "arm1000.urdf")), "at most 16")
    from toolkit.description import MAX_JOINTS

    assert MAX_JOINTS == 16
    path = tmp_path / "arm16.yaml"
    path.write_text(_dh_robot(MAX_JOINTS))
    assert toolkit.load_robot(path).dof == 16
    urdf = tmp_path / "arm16.urdf"
    urdf.write_text(_urdf_chain(MAX_JOINTS))
    assert toolkit.load_robot(urdf).dof == 16


@pytest.mark.parametrize("key, value", [("urdf", '"a\\0b.urdf"'), ("tool", '"t\\nip"'), ("urdf", '""')])
def test_a_yaml_over_a_urdf_refuses_a_path_or_tool_with_control_characters(tmp_path, key, value):
    """``urdf: "a\\0b"`` reached Path.resolve(): ValueError "embedded null byte" (found by
    tests/test_fuzz.py)."""
    shutil.copy(DATA / "robots" / "omni.urdf", tmp_path / "omni.urdf")
    text = (DATA / "robots" / "omni.yaml").read_text()
    path = tmp_path / "omni.yaml"
    path.write_text(re.sub(rf"^{key}: .*$", lambda _: f"{key}: {value}", text, count=1, flags=re.M))
    with pytest.raises(toolkit.RobotFileError, match=rf"{path}: {key}: must "):
        toolkit.load_robot(path)


def test_a_raw_control_character_in_a_yaml_file_is_one_line(tmp_path):
    """PyYAML's reader error spans two lines ("unacceptable character #x0000 ... in <unicode
    string>, position 11"): the CLI printed both."""
    path = tmp_path / "problem.yaml"
    path.write_bytes(b"title: t\nrobot: phan\x00tom\nkind: jacobian\n")
    _one_line_exit_2(_cli("run", str(path)), f"{path}: line 2: not valid YAML: the character #x0000")


def test_a_name_too_long_for_the_file_system_is_one_line(tmp_path):
    """``robot: xxx…`` (300 characters) made pathlib raise OSError ENAMETOOLONG (found by
    tests/test_fuzz.py); so did the same name on the command line."""
    long = "x" * 300
    path = tmp_path / "problem.yaml"
    path.write_text(f"title: t\nrobot: {long}\nkind: jacobian\ninputs: {{q: [0, 0, 0]}}\n")
    with pytest.raises(toolkit.ProblemFileError, match=f"{path}: robot: unknown robot 'x"):
        toolkit.load_problem(path)
    _one_line_exit_2(_cli("run", long), "no such problem file or directory")
    _one_line_exit_2(_cli("check", long), "unknown robot")
    _one_line_exit_2(_cli("check", long + ".yaml"), "no such robot file")


def test_export_urdf_writes_nothing_that_does_not_load_back(tmp_path, monkeypatch, capsys):
    """The names' rules make every export load back (tests/test_fuzz.py checks each robot it
    loads); the command also reads its URDF back with our reader and Pinocchio's before writing,
    so that a future slip cannot write a broken file. Here a NUL slipped into the text."""
    from toolkit import cli

    out = tmp_path / "out.urdf"
    broken = toolkit.load_robot("phantom").to_urdf().replace('name="theta2"', 'name="the\x00ta2"')
    monkeypatch.setattr(toolkit.Robot, "to_urdf", lambda self: broken)
    assert cli.main(["export-urdf", "phantom", "-o", str(out)]) == 2
    assert not out.exists()
    err = capsys.readouterr().err
    assert err.startswith(f"toolkit: error: {out}: ") and err.count("\n") == 1, err


@pytest.mark.parametrize(
    "old, new",
    [
        ('<robot name="one">', "<robot>"),  # urdfdom: "No name given for the robot"
        ('<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/>', ""),  # no <inertia>
        (' ixy="0"', ""),  # urdfdom: "inertia element missing ixy attribute"
        (  # a joint off the chain without a <limit>: urdfdom refuses the whole file
            "</robot>",
            '<link name="x"/><joint name="jx" type="prismatic"><parent link="l0"/><child link="x"/></joint>'
            "</robot>",
        ),
    ],
)
def test_what_our_urdf_reader_defaults_pinocchio_gets_written_in(tmp_path, old, new):
    """Our reader accepted these (a default name, zero inertia, a locked joint), Pinocchio's
    (urdfdom) refused the same text: robot.pinocchio() and toolkit check raised "The XML stream
    does not contain a valid URDF model" (22 of 2,000 mutated URDFs of tests/test_fuzz.py)."""
    text = _urdf()
    assert old in text
    path = tmp_path / "arm.urdf"
    path.write_text(text.replace(old, new, 1))
    robot = toolkit.load_robot(path, tool="tip")
    assert robot.pinocchio().nq == 1
    assert toolkit.check_consistency(robot, samples=3).ok


def test_an_is_check_against_a_vector_is_one_line(tmp_path):
    """``saturated is [1, 2]``: bool(True == array) raised numpy's "truth value of an array is
    ambiguous" (found by tests/test_fuzz.py); lists of booleans keep working."""
    path = _problem(
        tmp_path,
        "kind: statics\ninputs: {q: [0, 0.5, 0.5], F: [1, 0, 0]}\n"
        "expect:\n  - {quantity: saturated, op: is, value: [1, 2]}\n",
    )
    _one_line_exit_2(_cli("run", str(path)), f"{path}: expect[0].value: op 'is' compares one value")


@pytest.mark.parametrize("scale", [1e200, 1e-160, 3.0])
def test_a_scaled_normal_or_direction_is_the_unit_one(scale):
    """‖v‖ of a normal or a direction is taken without overflow or underflow (before, 1e200
    gave a zero normal, a half-space silently ignored, an infinite force; 1e-160 a normal of
    length 1.0000056)."""
    from toolkit import haptics
    from toolkit.ik.limits import HalfSpace

    unit = np.array([0.0, 0.0, 1.0])
    plane = haptics.Plane(scale * unit, 0.1 * scale)  # n · p < offset: the same plane at any scale
    np.testing.assert_array_equal(plane.normal, unit)
    assert plane.offset == pytest.approx(0.1, rel=1e-15)
    half = HalfSpace("tool", scale * unit, 0.2 * scale)
    np.testing.assert_array_equal(half.normal, unit)
    assert half.offset == pytest.approx(0.2, rel=1e-15)
    robot = toolkit.load_robot("phantom")
    cap = toolkit.force_capability(robot, [0.1, 0.5, 0.3])
    assert cap.max_force(scale * np.array([0.0, 1.0, 0.0])) == pytest.approx(
        cap.max_force([0, 1, 0]), rel=1e-14
    )


@pytest.mark.parametrize("name", [None, 3, 2.5, b"phantom"])
def test_load_robot_of_something_not_a_name_is_one_line(name):
    with pytest.raises(toolkit.InputError, match="expected a bundled robot's name or a file's path"):
        toolkit.load_robot(name)


@pytest.mark.parametrize("length", ["L2", "L3"])
def test_a_zero_link_length_under_a_closed_form_is_refused_at_load(length):
    """The PHANTOM's closed form divides by L2 L3: a zero length was a ZeroDivisionError at the
    first robot.ik (and a traceback from toolkit check)."""
    with pytest.raises(toolkit.RobotFileError, match="closed_form.*does not fit this arm"):
        toolkit.load_robot("phantom", params={length: 0.0})


class _Unreadable(list):
    """A list that cannot be iterated (going through its entries is the failure)."""

    def __iter__(self):
        raise AssertionError("the entries were read")


def test_a_vector_of_another_length_is_refused_without_reading_it():
    """A q of 10⁷ entries took 16 s to be refused (each entry checked, then the length): the
    length of a list or an array is now checked first."""
    robot = toolkit.load_robot("phantom")
    with pytest.raises(toolkit.InputError, match="expected 3 values, got 10000000"):
        robot.position(_Unreadable([0.0] * 10**7))
    with pytest.raises(toolkit.InputError, match="expected 3 values, got 7"):
        toolkit.solve_ik(robot, [0.1, 0.1, 0.2], np.zeros(7))
