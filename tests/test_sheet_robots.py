"""The bundled robots are the sheet's arms: the PHANTOM's limits hold every configuration the
sheet uses, the RRPR has the sheet's three bodies; the forward_model and gravity runners' DH
transforms and centres of mass against independent derivations."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import toolkit
from toolkit.problem import load_problem, run_problem

from .conftest import random_q

ROOT = Path(__file__).resolve().parent.parent


def test_the_phantom_holds_every_configuration_of_the_sheet(phantom):
    """The figure θ = (0, 0, π/2) (Q1), θ = 0 (Q4), θ3 = 0 and θ3 = π (Q3)."""
    for q in ([0, 0, np.pi / 2], [0, 0, 0], [0.3, 0.5, 0], [0.3, 0.5, np.pi], [0, 0, np.pi]):
        assert phantom.within_limits(q), q


def test_the_rrpr_has_the_sheets_three_bodies(rrpr):
    """SPEC §4's τ_gravity (three bodies), written out here, at random configurations; a wrist
    m4 at O4 adds m4 g ∂Pz/∂q, by central differences of the tool height."""
    assert rrpr.params["m4"] == 0.0
    P = rrpr.params
    g, L2, L3, m2, m3, l2, l3 = (P[k] for k in ("g", "L2", "L3", "m2", "m3", "lambda2", "lambda3"))
    wrist = toolkit.load_robot("rrpr", params={"m4": 0.3})
    for q in random_q(rrpr, 20, seed=11):
        c1, s1, c2, s2, d3 = np.cos(q[0]), np.sin(q[0]), np.cos(q[1]), np.sin(q[1]), q[2]
        sheet = np.array(
            [
                g * ((m2 * l2 + m3 * L2) * c1 + m3 * s1 * (L3 * c2 + (d3 - l3) * s2)),
                m3 * g * c1 * (L3 * s2 - (d3 - l3) * c2),
                -m3 * g * c1 * s2,
                0.0,
            ]
        )
        np.testing.assert_allclose(rrpr.gravity(q), sheet, atol=1e-13)
        h = 1e-6
        dz = np.array(
            [(rrpr.position(q + h * e)[2] - rrpr.position(q - h * e)[2]) / (2 * h) for e in np.eye(4)]
        )
        np.testing.assert_allclose(wrist.gravity(q) - sheet, 0.3 * g * dz, atol=1e-8)


def _dh(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Rz(θ) Tz(d) Tx(a) Rx(α), written out (standard DH)."""
    ct, st, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array(
        [[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]]
    )


def _problem(tmp_path, robot: str, kind: str, q) -> Path:
    path = tmp_path / f"{robot}_{kind}.yaml"
    path.write_text(f"# t\ntitle: t\nrobot: {robot}\nkind: {kind}\ninputs: {{q: {list(map(float, q))}}}\n")
    return path


@pytest.mark.parametrize("name", ["phantom", "rrpr"])
@pytest.mark.slow
def test_each_dh_transform_against_its_row(tmp_path, name):
    robot = toolkit.load_robot(name)
    joints = robot.description.joints
    for q in random_q(robot, 5, seed=4):
        results = run_problem(load_problem(_problem(tmp_path, name, "forward_model", q))).outcome.results
        rows = [
            _dh(j.theta + (v if j.revolute else 0.0), j.d + (0.0 if j.revolute else v), j.a, j.alpha)
            for j, v in zip(joints, q)
        ]
        np.testing.assert_allclose(results["T_world_0"], robot.description.base, atol=1e-15)
        product = np.eye(4)
        for i, row in enumerate(rows, start=1):
            np.testing.assert_allclose(results[f"T_{i - 1}_{i}"], row, atol=1e-15)
            product = product @ row
            if i > 1:
                np.testing.assert_allclose(results[f"T_0_{i}"], product, atol=1e-15)
            np.testing.assert_allclose(results[f"R_0_{i}"], product[:3, :3], atol=1e-15)
        np.testing.assert_allclose(robot.description.base @ product, results["T"], atol=1e-15)


@pytest.mark.parametrize("name", ["phantom", "rrpr"])
@pytest.mark.slow
def test_centre_of_mass_heights_give_the_potential_and_pinocchios_gravity(tmp_path, name):
    """Σ m g h = V (the CasADi model), and ∂(Σ m g h)/∂q by central differences = Pinocchio's
    computeGeneralizedGravity; the whole centre of mass against Pinocchio's."""
    robot = toolkit.load_robot(name, params={"m4": 0.3} if name == "rrpr" else None)
    model = robot.pinocchio()
    data = model.createData()
    masses = np.array([b.mass for b in robot.description.bodies])
    g = robot.description.params["g"]

    def heights(q):
        path = _problem(tmp_path, name, "gravity", q)
        text = path.read_text().replace(f"robot: {name}\n", f"robot: {name}\nparams: {dict(robot.params)}\n")
        path.write_text(text)
        return run_problem(load_problem(path)).outcome.results

    for q in random_q(robot, 3, seed=8):
        r = heights(q)
        assert np.isclose(g * masses @ r["com_heights"], r["potential"], rtol=0, atol=1e-13)
        np.testing.assert_allclose(
            masses @ r["com_positions"] / masses.sum(), pin.centerOfMass(model, data, q), atol=1e-15
        )
        h = 1e-6
        grad = [
            g * masses @ (heights(q + h * e)["com_heights"] - heights(q - h * e)["com_heights"]) / (2 * h)
            for e in np.eye(robot.dof)
        ]
        np.testing.assert_allclose(grad, pin.computeGeneralizedGravity(model, data, q), atol=1e-8)
