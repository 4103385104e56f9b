"""Singularities: a numeric report at one configuration, and the symbolic singular set.

At a configuration q, the position Jacobian J (3 × n) has singular values
σ1 ≥ σ2 ≥ σ3. The arm is *singular* when σ3 ≤ ``tol`` · σ1 (``tol`` is relative,
so it is free of units and of the arm's size; default 1e-6). Then:

- the *lost directions* are the left singular vectors u with σ ≤ tol · σ1: the
  tool cannot move along them to first order;
- the *forces held for free* are the same vectors: Jᵀ u = 0, so a force along u
  costs no motor torque (τ = Jᵀ F), the structure carries it;
- the *null motions* are the right singular vectors with σ ≤ tol · σ1, and those
  beyond the rank (n > 3, e.g. the RRPR's θ4): joint motions that do not move
  the tool; each one, n, also says which torques cannot be made: nᵀ τ = 0 for
  every τ = Jᵀ F.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from . import dh
from .expressions import evaluate
from .robot import Robot
from .validation import as_positive

DEFAULT_TOL = 1e-6


@dataclass
class SingularityReport:
    """What the position Jacobian says at one configuration (units of J: m/rad or m/m)."""

    q: np.ndarray
    singular: bool
    sigma: np.ndarray
    sigma_min: float
    det: float | None
    manipulability: float
    lost_directions: np.ndarray
    null_motions: np.ndarray
    free_forces: np.ndarray
    tol: float
    findings: list[str] = field(default_factory=list)

    def __str__(self) -> str:
        lines = [
            f"q = {np.array2string(self.q, precision=4)}: "
            f"{'SINGULAR' if self.singular else 'regular'} (σ = {np.array2string(self.sigma, precision=3)}, "
            f"σ_min/σ_max = {self.sigma_min / self.sigma[0]:.2e}, tol {self.tol:.0e})"
        ]
        if self.det is not None:
            lines.append(f"  det J = {self.det:.3e}")
        lines.append(f"  manipulability √det(J Jᵀ) = {self.manipulability:.3e}")
        lines += [f"  {f}" for f in self.findings]
        return "\n".join(lines)


def _canonical(v: np.ndarray) -> np.ndarray:
    """A unit vector with its largest entry positive and round-off zeros cleared."""
    v = np.where(np.abs(v) < 1e-12, 0.0, v)
    return v * np.sign(v[np.argmax(np.abs(v))]) + 0.0


def _fmt(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.4g}" for x in v) + ")"


def singularity(robot: Robot, q, tol: float = DEFAULT_TOL) -> SingularityReport:
    """Singularity report of ``robot`` at ``q`` (see the module docstring for ``tol``)."""
    q = robot._q(q)
    tol = as_positive(tol, "tol")
    J = robot.jacobian(q)
    U, sigma, Vt = np.linalg.svd(J)
    sigma_max = sigma[0] if sigma[0] > 0 else 1.0
    small = sigma <= tol * sigma_max
    lost = U[:, : len(sigma)][:, small].T
    rank = int(np.sum(~small))
    null = Vt[rank:]
    null = np.array([_canonical(v) for v in null]).reshape(-1, robot.dof)
    lost = np.array([_canonical(u) for u in lost]).reshape(-1, 3)
    det = float(np.linalg.det(J)) if J.shape[0] == J.shape[1] else None
    manip = float(np.prod(sigma)) if len(sigma) == 3 else 0.0
    findings = []
    names = robot.joint_names
    scale = np.abs(J).max()
    for i, column in enumerate(J.T):
        big = np.abs(column) > 1e-12 * scale
        if big.sum() == 1:
            axis = "xyz"[int(np.flatnonzero(big)[0])]
            findings.append(f"τ[{names[i]}] = {column[big][0]:.4g}·F_{axis}: it depends on F_{axis} alone")
    for u in lost:
        findings.append(f"lost direction (world): {_fmt(u)}; a force along it costs no torque")
    for v in null:
        moving = [names[i] for i in np.flatnonzero(np.abs(v) > 1e-9)]
        coupled = " + ".join(f"{c:.4g}·τ[{names[i]}]" for i, c in enumerate(v) if abs(c) > 1e-9)
        findings.append(
            f"null motion {_fmt(v)} ({', '.join(moving)}): torques are tied, {coupled} = 0 for every τ = Jᵀ F"
        )
    return SingularityReport(
        q=q,
        singular=bool(small.any() or robot.dof < 3),
        sigma=sigma,
        sigma_min=float(sigma[-1]) if len(sigma) == 3 else 0.0,
        det=det,
        manipulability=manip,
        lost_directions=lost,
        null_motions=null,
        free_forces=lost.copy(),
        tol=tol,
        findings=findings,
    )


# -- the symbolic singular set ------------------------------------------------------------


@dataclass
class SingularFactor:
    """One factor of det J (or of det J Jᵀ) that vanishes on a part of the singular set."""

    expression: sp.Expr
    equation: str
    joints: list[str]
    meaning: str

    def __str__(self) -> str:
        return f"{self.equation}  [{', '.join(self.joints)}]\n    {self.meaning}"


@dataclass
class SingularSet:
    """The singular set of a robot: det J factored (parameters kept as symbols)."""

    robot: str
    determinant: sp.Expr
    factors: list[SingularFactor]
    parameter_factors: list[sp.Expr]
    of: str

    def __str__(self) -> str:
        lines = [
            f"singular set of {self.robot!r}: {self.of} = {self.determinant}",
            "singular where any of these vanishes:",
        ]
        lines += [f"  {f}" for f in self.factors]
        if self.parameter_factors:
            lines.append(
                "  (and everywhere if a parameter factor is zero: "
                + ", ".join(str(p) for p in self.parameter_factors)
                + ")"
            )
        return "\n".join(lines)


def _exact(value):
    return sp.nsimplify(value, rational=True) if isinstance(value, float) else value


def _symbolic_position(robot: Robot):
    """Tool position as polynomials in (c_i, s_i) of revolute joints and the prismatic values."""
    desc = robot.description
    P = {k: sp.Symbol(k, real=True) for k in desc.params}
    ev = lambda v: _exact(evaluate(v, P, pi=sp.pi))  # noqa: E731
    base = [[ev(v) for v in row] for row in desc.base_expressions]
    rows, variables = [], []
    for i, joint in enumerate(desc.joints, start=1):
        E = {k: ev(v) for k, v in joint.expressions.items()}
        if joint.revolute:
            c, s = sp.symbols(f"c{i} s{i}", real=True)
            ct = sp.cos(E["theta"]) * c - sp.sin(E["theta"]) * s
            st = sp.sin(E["theta"]) * c + sp.cos(E["theta"]) * s
            d = E["d"]
            variables.append((joint, sp.Symbol(joint.name, real=True), c, s))
        else:
            x = sp.Symbol(joint.name, real=True)
            ct, st, d = sp.cos(E["theta"]), sp.sin(E["theta"]), E["d"] + x
            variables.append((joint, x, None, None))
        rows.append(dh.dh_transform(ct, st, d, E["a"], sp.cos(E["alpha"]), sp.sin(E["alpha"])))
    frames = dh.chain(base, rows)
    return [sp.expand(frames[-1][k][3]) for k in range(3)], variables, P


def singular_set(robot: Robot) -> SingularSet:
    """Derive the singular set of ``robot`` symbolically: det J factored, each factor explained.

    det J is of the tool-point Jacobian (columns that are identically zero, such as the
    RRPR's θ4, left out); with more than three moving joints it is det(J Jᵀ). Factors
    that are identically 1 (cos² + sin²) are dropped; factors of parameters only are listed
    apart. Each factor's meaning comes from the arm family's known factors where it
    matches one, else from the Jacobian at a point of the set.

    The expression is built by the same DH code as the CasADi model (:mod:`toolkit.dh`),
    with SymPy symbols where the CasADi model has numbers: the parameters stay symbolic
    (the CasADi model bakes their values in), and cos θ, sin θ are polynomial variables,
    so that det J factors exactly. ``SingularSet.determinant`` agrees with the CasADi
    Jacobian's determinant at the file's parameter values (tested).
    """
    p, variables, P = _symbolic_position(robot)
    columns, kept = [], []
    for joint, x, c, s in variables:
        if joint.revolute:
            col = [sp.expand(-s * sp.diff(pk, c) + c * sp.diff(pk, s)) for pk in p]
        else:
            col = [sp.expand(sp.diff(pk, x)) for pk in p]
        if any(v != 0 for v in col):
            columns.append(col)
            kept.append((joint, x, c, s))
    J = sp.Matrix(columns).T
    if J.shape[1] < 3:
        raise ValueError(f"{robot.name}: fewer than 3 joints move the tool point; J is singular everywhere")
    of = "det J" if J.shape[1] == 3 else "det(J Jᵀ)"
    det = sp.expand(J.det() if J.shape[1] == 3 else (J * J.T).det())
    to_trig = {}
    for joint, x, c, s in kept:
        if joint.revolute:
            to_trig[c], to_trig[s] = sp.cos(x), sp.sin(x)
    unit = {sp.expand(c**2 + s**2) for _, _, c, s in variables if c is not None}
    _, factor_list = sp.factor_list(det)
    factors, param_factors = [], []
    joint_symbols = (
        {x for _, x, _, _ in variables}
        | {c for _, _, c, _ in variables if c is not None}
        | {s for _, _, _, s in variables if s is not None}
    )
    for base_factor, _power in factor_list:
        if sp.expand(base_factor) in unit:
            continue
        if not (base_factor.free_symbols & joint_symbols):
            param_factors.append(base_factor)
            continue
        trig = sp.trigsimp(base_factor.subs(to_trig))
        lead = sp.Poly(base_factor, *sorted(base_factor.free_symbols, key=str)).coeffs()[0]
        if lead.is_number and lead < 0:
            trig = -trig
        trig = sp.simplify(trig)
        joints = sorted(
            {str(x) for x in trig.free_symbols if str(x) in robot.joint_names}, key=robot.joint_names.index
        )
        factors.append(SingularFactor(trig, f"{trig} = 0", joints, _meaning(robot, trig)))
    factors.sort(key=lambda f: (len(f.joints), f.equation))
    det_trig = sp.factor(sp.trigsimp(sp.factor(det).subs(to_trig)))
    return SingularSet(robot.name, det_trig, factors, param_factors, of)


def _meaning(robot: Robot, factor: sp.Expr) -> str:
    names = robot.joint_names
    symbols = [sp.Symbol(n, real=True) for n in names]
    params = robot.description.params
    values = factor.subs({sp.Symbol(k, real=True): v for k, v in params.items()})
    f = sp.lambdify(symbols, values, "numpy")
    rng = np.random.default_rng(0)
    samples = rng.uniform(robot.lower, robot.upper, size=(20, robot.dof))
    ours = np.array([float(f(*q)) for q in samples])
    family = robot.closed_form
    for _label, known, meaning in getattr(family, "SINGULAR_FACTORS", ()):
        theirs = np.array([known(params, q) for q in samples])
        scale = np.dot(ours, theirs) / max(np.dot(theirs, theirs), 1e-300)
        if np.allclose(ours, scale * theirs, atol=1e-12 * max(1.0, np.abs(ours).max())):
            return meaning
    q = _point_on(f, samples[0], robot)
    if q is None:
        return "no configuration within the joint limits was found on this set"
    report = singularity(robot, q, tol=1e-6)
    return (
        (f"at q = {_fmt(q)} on this set: " + "; ".join(report.findings))
        if report.findings
        else f"at q = {_fmt(q)} on this set"
    )


def _point_on(f, q0: np.ndarray, robot: Robot) -> np.ndarray | None:
    """A configuration where ``f`` vanishes, by Newton on one coordinate at a time."""
    for k in range(robot.dof):
        q = q0.copy()
        for _ in range(60):
            h = 1e-7
            value = float(f(*q))
            if abs(value) < 1e-13:
                return q
            e = np.zeros_like(q)
            e[k] = h
            slope = (float(f(*(q + e))) - float(f(*(q - e)))) / (2 * h)
            if slope == 0:
                break
            q[k] -= value / slope
    return None
