"""Batch maps and solve_ik_batch equal the one-by-one calls; closed forms and LPs as references."""

from __future__ import annotations

import dataclasses
import importlib
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

import toolkit
from toolkit.batch import (
    capability_map,
    dexterity_map,
    gci,
    kinematics_batch,
    payload_of,
    robot_from,
    solve_ik_batch,
    workspace_map,
)
from toolkit.batch.ik_loop import flat_targets
from toolkit.batch.payload import with_limits
from toolkit.ik.solve import default_problem
from toolkit.ik.tasks import ROTATION_TOL

from .conftest import random_q


def test_kinematics_equal_one_by_one(robot):
    q = random_q(robot, 2500, seed=3)  # more than one compiled chunk, the last one padded
    out = kinematics_batch(robot, q, ("position", "jacobian", "gravity", "fk"), workers=2)
    for k in range(0, len(q), 97):
        assert np.abs(out["position"][k] - robot.position(q[k])).max() <= 1e-12
        assert np.abs(out["jacobian"][k] - robot.jacobian(q[k])).max() <= 1e-12
        assert np.abs(out["gravity"][k] - robot.gravity(q[k])).max() <= 1e-12
        assert np.abs(out["fk"][k] - robot.fk(q[k])).max() <= 1e-12


def test_kinematics_against_the_sheets_closed_form(phantom):
    P = phantom.params
    q = random_q(phantom, 300, seed=4)
    out = kinematics_batch(phantom, q, ("position", "jacobian"))
    t1, t2, t3 = q.T
    A = P["L2"] * np.cos(t2) + P["L3"] * np.cos(t2 + t3)
    B = P["L2"] * np.sin(t2) + P["L3"] * np.sin(t2 + t3)
    p = np.stack(
        [-P["L1"] * np.cos(t1) - A * np.sin(t1), -P["L1"] * np.sin(t1) + A * np.cos(t1), P["L0"] + B], 1
    )
    assert np.abs(out["position"] - p).max() <= 1e-14
    assert np.abs(out["jacobian"][:, 2, 1] - A).max() <= 1e-14  # ∂z/∂θ2 = A (SPEC §3)


def test_threads_do_not_change_the_numbers(phantom):
    q = random_q(phantom, 5000, seed=5)
    one = kinematics_batch(phantom, q, ("position", "jacobian"), workers=1)
    two = kinematics_batch(phantom, q, ("position", "jacobian"), workers=2)
    assert all(np.array_equal(one[k], two[k]) for k in one)


def test_bad_arrays_are_refused_in_one_line(phantom):
    with pytest.raises(toolkit.InputError, match="q: expected shape"):
        kinematics_batch(phantom, np.zeros((4, 2)))
    with pytest.raises(toolkit.InputError, match="q: row 1 is not finite"):
        kinematics_batch(phantom, [[0, 0, 0], [0, np.nan, 0]])
    with pytest.raises(toolkit.InputError, match="outputs: unknown output 'speed'"):
        kinematics_batch(phantom, np.zeros((1, 3)), "speed")
    with pytest.raises(toolkit.InputError, match="memory budget of 1 MiB"):
        kinematics_batch(phantom, np.zeros((100_000, 3)), ("fk",), memory_budget=2**20)


def test_a_solver_not_installed_is_refused_before_any_row_is_solved(phantom, monkeypatch):
    """As solve_ik refuses it, and without solving row 0 to find out (it did, once)."""
    import toolkit.batch.ik as batch_ik

    calls = []
    monkeypatch.setattr(batch_ik, "solve_ik", lambda *a, **k: calls.append(a))
    with pytest.raises(toolkit.SolverError, match="'nosuchsolver' is not installed") as info:
        toolkit.solve_ik_batch(phantom, np.full((5, 3), 0.1), solver="nosuchsolver")
    assert info.value.field == "solver" and calls == []


def test_dexterity_equals_singularity(robot):
    q = random_q(robot, 400, seed=6)
    q[0, :] = 0.0 if robot.name == "phantom" else q[0, :]  # the PHANTOM's θ = 0 is singular
    d = dexterity_map(robot, q)
    for k in range(0, len(q), 13):
        report = toolkit.singularity(robot, q[k])
        assert np.abs(d["sigma"][k] - report.sigma).max() <= 1e-12
        assert abs(d["manipulability"][k] - report.manipulability) <= 1e-12
        assert abs(d["sigma_min"][k] - report.sigma_min) <= 1e-12
    assert d["inverse_condition"].min() >= 0 and d["inverse_condition"].max() <= 1


def test_gci_is_the_mean_inverse_condition(phantom):
    value = gci(phantom, 3000, seed=2, chunk=1000)
    draws = np.concatenate(
        [np.random.default_rng([2, k]).uniform(phantom.lower, phantom.upper, (1000, 3)) for k in range(3)]
    )
    ratios = [np.linalg.svd(phantom.jacobian(q), compute_uv=False) for q in draws]
    assert value == pytest.approx(np.mean([s[-1] / s[0] for s in ratios]), rel=1e-12)
    assert 0 < value < 1


def _max_force_lp(J, g, tau, u):
    """max α s.t. −τ ≤ α Jᵀu + g ≤ τ, by linear programming (independent of the closed form)."""
    c = J.T @ u
    res = linprog([-1.0], A_ub=np.r_[c, -c].reshape(-1, 1), b_ub=np.r_[tau - g, tau + g], bounds=[(0, 1e6)])
    assert res.status == 0
    return res.x[0]


@pytest.mark.slow
def test_capability_against_linear_programs_and_the_sheet(phantom):
    q = random_q(phantom, 60, seed=7)
    q[0] = 0.0
    u = np.array([0.3, -0.5, 0.8])
    u = u / np.linalg.norm(u)
    cap = capability_map(phantom, q, direction=u)
    tau = phantom.effort_limit
    for k in range(len(q)):
        J, g = phantom.jacobian(q[k]), phantom.gravity(q[k])
        assert cap["max_force"][k] == pytest.approx(_max_force_lp(J, g, tau, u), rel=1e-7, abs=1e-9)
        # the isotropic force is the least of the largest forces over all directions
        directions = np.random.default_rng(k).normal(size=(200, 3))
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        worst = min(_max_force_lp(J, g, tau, d) for d in directions[:20])
        assert cap["isotropic"][k] <= worst + 1e-9
        # and the same number as the haptics module's capability of one configuration
        single = toolkit.haptics.force_capability(phantom, q[k]).isotropic
        assert cap["isotropic"][k] == pytest.approx(single, rel=1e-12, abs=1e-12)
    # at θ = 0 (SPEC §3: J = [[−(L2+L3), 0, 0], [−L1, 0, 0], [0, L2+L3, L3]], g from Q5)
    P = phantom.params
    g2 = P["g"] * (P["m2"] * P["d2"] + P["m3"] * P["L2"]) + P["m3"] * P["g"] * P["d3"]
    g3 = P["m3"] * P["g"] * P["d3"]
    expected = min(
        tau[0] / np.hypot(P["L2"] + P["L3"], P["L1"]),
        (tau[1] - g2) / (P["L2"] + P["L3"]),
        (tau[2] - g3) / P["L3"],
    )
    assert cap["isotropic"][0] == pytest.approx(expected, rel=1e-12)
    assert cap["feasible"].all()


def test_capability_map_takes_any_per_configuration_measure(phantom):
    q = random_q(phantom, 30, seed=8)
    out = capability_map(phantom, q, measure=lambda robot, qk: float(np.linalg.det(robot.jacobian(qk))))
    assert np.allclose(out["measure"], [np.linalg.det(phantom.jacobian(x)) for x in q], rtol=0, atol=1e-15)


def test_workspace_map_voxels_are_those_of_the_samples(phantom):
    m = workspace_map(phantom, 3000, chunk=1000, voxel=0.01, seed=4, workers=2)
    draws = np.concatenate(
        [np.random.default_rng([4, k]).uniform(phantom.lower, phantom.upper, (1000, 3)) for k in range(3)]
    )
    p = np.array([phantom.position(q) for q in draws])
    cells = np.floor((p - m.origin) / m.voxel).astype(int)
    expected = np.zeros(m.shape, int)
    np.add.at(expected, tuple(cells.T), 1)
    assert np.array_equal(m.counts, expected)
    assert m.kept == m.samples == 3000 and m.volume == pytest.approx((expected > 0).sum() * 1e-6)
    assert np.allclose(m.lower, p.min(0)) and np.allclose(m.upper, p.max(0))
    again = workspace_map(phantom, 3000, chunk=1000, voxel=0.01, seed=4, workers=1)
    assert np.array_equal(again.counts, m.counts)


def test_workspace_map_drops_samples_outside_coupled_limits_and_keeps_to_its_budget():
    omni = toolkit.load_robot("omni")
    m = workspace_map(omni, 4000, chunk=2000, voxel=0.01, dexterity=True)
    assert 0 < m.kept < m.samples and m.counts.sum() == m.kept
    assert m.sigma_min is not None and m.sigma_min.max() > 0 and m.peak_bytes < 512 * 2**20
    with pytest.raises(
        toolkit.InputError, match="memory_budget: a grid of .* do not fit the memory budget of 1 MiB"
    ):
        workspace_map(omni, 10**6, voxel=0.001, memory_budget=2**20)
    with pytest.raises(toolkit.InputError, match="samples: must be between 1 and 1,000,000,000"):
        workspace_map(omni, 10**10)


def _reference(robot, targets, starts, **options):
    return [toolkit.solve_ik(robot, p, q0, **options) for p, q0 in zip(targets, starts)]


def _same(batch, reference):
    for k, r in enumerate(reference):
        assert np.abs(batch.q[k] - r.q).max() <= 1e-12, k
        assert batch.converged[k] == r.converged and batch.status_names()[k] == r.status, k
        assert batch.iterations[k] == r.iterations and abs(batch.error[k] - r.error) <= 1e-12, k
        assert np.abs(batch.position[k] - r.position).max() <= 1e-12, k


@pytest.mark.slow
def test_solve_ik_batch_equals_solve_ik(phantom):
    rng = np.random.default_rng(11)
    q_targets = random_q(phantom, 400, seed=12)
    starts = rng.uniform(phantom.lower, phantom.upper, (400, 3))
    targets = kinematics_batch(phantom, q_targets, "position")["position"]
    targets[:3] = [
        [0.5, 0.5, 0.5],
        [0.0, 0.0, 0.125],
        [0.0, 0.2, 0.6],
    ]  # out of reach (shell), at the shoulder
    batch = solve_ik_batch(phantom, targets, starts, workers=2)
    _same(batch, _reference(phantom, targets, starts))
    assert batch.converged[3:].all() and batch.error[3:].max() <= 1e-9
    assert batch.status_names()[0] == "unreachable"
    assert 0 < batch.escaped.sum() < len(batch)  # both paths ran
    assert str(batch).startswith("400 targets: ") and "needed solve_ik's escapes" in str(batch)


@pytest.mark.slow
def test_solve_ik_batch_on_an_arm_with_a_joint_that_does_not_move_the_tool(rrpr):
    q_targets = random_q(rrpr, 40, seed=13)
    targets = kinematics_batch(rrpr, q_targets, "position")["position"]
    starts = random_q(rrpr, 40, seed=14)
    _same(solve_ik_batch(rrpr, targets, starts), _reference(rrpr, targets, starts))


@pytest.mark.slow
def test_solve_ik_batch_makes_solve_iks_unbounded_first_attempts():
    """Pose targets without the closed form: the unbounded attempt answers most rows, the
    bounded lead the others, the escapes the stalls; every row is solve_ik's."""
    puma = toolkit.load_robot("puma560")
    q_targets, starts = random_q(puma, 60, seed=51), random_q(puma, 60, seed=52)
    poses = np.array([puma.fk(q) for q in q_targets])
    batch = solve_ik_batch(puma, poses, starts, use_closed_form=False)
    _same(batch, _reference(puma, poses, starts, use_closed_form=False))
    assert 0 < batch.escaped.sum() < len(batch) and batch.converged.mean() >= 0.95
    points = kinematics_batch(puma, q_targets, "position")["position"]  # a position task too
    _same(solve_ik_batch(puma, points[:30], starts[:30]), _reference(puma, points[:30], starts[:30]))


ROBOTS = Path(__file__).parent / "robots"


def _serial_calls(monkeypatch) -> list:
    """The rows ``solve_ik_batch`` hands to ``solve_ik`` itself (its stragglers), recorded."""
    module = importlib.import_module("toolkit.batch.ik")
    stragglers, calls = module._stragglers, []

    def recorded(robot, targets, q0, options, out, rows):
        calls.extend(np.flatnonzero(rows))
        return stragglers(robot, targets, q0, options, out, rows)

    monkeypatch.setattr(module, "_stragglers", recorded)
    return calls


def test_solve_ik_batch_makes_the_ur5s_escapes_on_arrays(monkeypatch):
    """UR5 poses (the closed form first) and tool points (stalls escaped by null motions and
    the closed-form restart): every row is solve_ik's and none is left to solve_ik."""
    ur5 = toolkit.load_robot(ROBOTS / "ur5.urdf", tool="tool0")
    q_targets, starts = random_q(ur5, 60, seed=61), random_q(ur5, 60, seed=62)
    poses = kinematics_batch(ur5, q_targets, "fk")["fk"]
    points = poses[:, :3, 3].copy()
    references = _reference(ur5, poses, starts), _reference(ur5, points, starts)
    serial = _serial_calls(monkeypatch)
    for targets, reference in zip((poses, points), references):
        batch = solve_ik_batch(ur5, targets, starts)
        _same(batch, reference)
        assert batch.converged.all()
    assert batch.escaped.sum() > 0 and serial == []


def test_solve_ik_batch_makes_spread_restarts_of_pose_targets_on_arrays(monkeypatch):
    """Panda poses (no closed form): stalls escaped by spread restarts, each with its unbounded
    attempt; every row is solve_ik's, few (a failed KKT check) left to solve_ik."""
    panda = toolkit.load_robot(ROBOTS / "panda.urdf", tool="panda_hand")
    q_targets, starts = random_q(panda, 40, seed=63), random_q(panda, 40, seed=64)
    poses = kinematics_batch(panda, q_targets, "fk")["fk"]
    reference = _reference(panda, poses, starts)
    serial = _serial_calls(monkeypatch)
    batch = solve_ik_batch(panda, poses, starts)
    _same(batch, reference)
    assert batch.escaped.sum() >= 5 and len(serial) <= 2
    assert max(r.restarts for r in reference) >= 1


def test_flat_pose_targets_are_write_targets_row_by_row():
    """The batch's flat pose targets equal Problem.write_targets' bit for bit, a rotation off by
    0.3 ROTATION_TOL (accepted) among them; a row that is not a rotation is refused as there."""
    puma = toolkit.load_robot("puma560")
    problem = default_problem(puma, "pose")
    poses = kinematics_batch(puma, random_q(puma, 50, seed=71), "fk")["fk"]
    poses[3, :3, :3] *= 1 + 0.3 * ROTATION_TOL
    flat = flat_targets(problem, poses)
    for k, T in enumerate(poses):
        expected = np.empty(problem.target_size)
        problem.write_targets(T, expected)
        assert np.array_equal(flat[k], expected), k
    poses[7, :3, :3] *= 1.001
    with pytest.raises(toolkit.InputError, match="not a rotation"):
        flat_targets(problem, poses)


def test_solve_ik_batch_default_and_shared_starts(phantom):
    targets = kinematics_batch(phantom, random_q(phantom, 20, seed=15), "position")["position"]
    _same(solve_ik_batch(phantom, targets), _reference(phantom, targets, [None] * 20))
    q0 = np.array([0.1, 0.5, 0.4])
    _same(solve_ik_batch(phantom, targets, q0), _reference(phantom, targets, [q0] * 20))


def test_solve_ik_batch_refuses_bad_input(phantom):
    with pytest.raises(toolkit.InputError, match="targets: row 0 is not finite"):
        solve_ik_batch(phantom, [[np.nan, 0, 0]])
    with pytest.raises(toolkit.InputError, match="q0s: expected 2 starts"):
        solve_ik_batch(phantom, np.zeros((2, 3)), np.zeros((3, 3)))
    with pytest.raises(toolkit.InputError, match="targets: expected shape"):
        solve_ik_batch(phantom, np.zeros((2, 5)))
    with pytest.raises(toolkit.InputError, match="restarts: must be between 0 and 1,000"):
        solve_ik_batch(phantom, np.zeros((1, 3)), restarts=10**6)


def test_payload_rebuilds_the_same_robot_and_refuses_a_changed_one(phantom):
    omni = toolkit.load_robot("omni")  # a YAML that points at a URDF: both files travel
    for robot in (phantom, omni, toolkit.load_robot("phantom", params={"L2": 0.15})):
        payload = payload_of(robot)
        rebuilt = robot_from(payload)
        assert rebuilt.params == robot.params and payload.size < 50_000
        q = random_q(robot, 5, seed=16)
        assert all(np.array_equal(rebuilt.fk(x), robot.fk(x)) for x in q)
    narrow = with_limits(phantom, {2: (0.1, 2.0)})
    payload = payload_of(narrow)
    assert payload.limits == ((2, 0.1, 2.0),)
    assert np.array_equal(robot_from(payload).lower, narrow.lower)
    tampered = dataclasses.replace(
        payload, params=tuple((k, v * 1.01 if k == "L2" else v) for k, v in payload.params)
    )
    with pytest.raises(toolkit.ToolkitError, match="the rebuilt robot differs"):
        robot_from(tampered)


def test_a_bad_pose_among_many_is_named_by_its_row():
    puma = toolkit.load_robot("puma560")
    poses = np.array([puma.fk(q) for q in random_q(puma, 3, seed=7)])
    poses[1, :3, :3] *= 1.01  # not a rotation
    with pytest.raises(toolkit.InputError, match="row 1: not a rotation") as info:
        solve_ik_batch(puma, poses, random_q(puma, 3, seed=8))
    assert info.value.field == "targets"
