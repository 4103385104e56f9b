"""``Robot``: one arm, built once from its description file.

Every number a ``Robot`` gives comes from the CasADi functions of
:mod:`toolkit.symbolic` (built once); the Pinocchio model and the closed forms
are kept as independent checks (:mod:`toolkit.consistency`).
"""

from __future__ import annotations

import itertools
import math
import os
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np
from numpy.typing import ArrayLike

from .cache import compile_function
from .closed_form import ClosedForm, PoseClosedForm, detect, family, target_of
from .closed_form.compiled import TURN_TIE, SymbolicFamily, pose_ik_function
from .errors import InputError, RobotFileError
from .fast import BufferedFunction, Memo, PerThread, PerThreadFunction
from .ik.limits import LinearJointLimit
from .symbolic import ParametricModel, SymbolicModel, build_parametric, build_symbolic
from .validation import as_positive, as_transform, as_vector

if TYPE_CHECKING:
    from .description import RobotDescription
    from .ik.limits import LinearJointLimit

_IDENTITIES = itertools.count(1)
LIMIT_SNAP = 1e-10
"""Closed-form solutions this close outside a joint limit [rad or m] are put on the limit
(the round-off of a boundary configuration); farther ones are not solutions."""
TWO_PI = 2 * math.pi
REACHED_TOL = 1e-9
"""A closed-form solution's tool point is within this of the target [m] (by the forward model)."""
ROTATION_TOL = 1e-9
"""A closed-form solution's tool rotation is within this of the target's (largest entry of the
difference of the two rotation matrices, about the angle between them [rad])."""


class Robot:
    """A serial arm: description, CasADi model, Pinocchio model, closed forms.

    Frames and units: the world frame is the base frame of the figure (z up), or a URDF's
    root link; the tool point is the origin of the ``tool`` frame (the last DH frame, times
    the file's ``tool`` transform if it has one; or the URDF's tool link); Jacobians are
    3 × dof, of the tool point, in world axes [m/rad or m/m].

    Thread-safe: a ``Robot`` may be shared by threads (each thread evaluates through its
    own buffers; the solvers' engines built on it are shared, built once, and keep
    per-thread buffers too).
    """

    def __init__(self, description: RobotDescription) -> None:
        self.description = description
        self.casadi: SymbolicModel = build_symbolic(description)
        self.memo = Memo()
        """Objects built once per robot (default problems, frame functions), by key."""
        self.identity = next(_IDENTITIES)
        """A number no other Robot of this process has (the solvers' engine cache keys on it)."""
        self._buffers: PerThread[dict[str, BufferedFunction]] = PerThread(dict)
        self._lower = [j.lower for j in description.joints]  # plain floats, for the checks
        self._upper = [j.upper for j in description.joints]
        self._joint_ranges = [
            (j.revolute, j.lower, j.upper, j.lower - LIMIT_SNAP, j.upper + LIMIT_SNAP)
            for j in description.joints
        ]
        self._closed_form: ClosedForm | PoseClosedForm | None = (
            family(description.closed_form) if description.closed_form else detect(description)
        )
        self._check_finite()

    def _check_finite(self) -> None:
        """Refuse a file whose models give NaN or inf (finite but absurd numbers) at the limits,
        the middle of the limits and a few random configurations."""
        rng = np.random.default_rng(0)
        samples = [self.lower, self.upper, (self.lower + self.upper) / 2]
        samples += list(rng.uniform(self.lower, self.upper, (3, self.dof)))
        for q in samples:
            for name in ("fk", "jacobian", "gravity"):
                if not np.all(np.isfinite(self._eval(name, q))):
                    raise RobotFileError(
                        f"the model's {name} is not finite at q = {np.array2string(q, precision=4)}: "
                        "are some numbers absurdly large?",
                        file=self.description.source,
                    )
        if self._closed_form is not None and target_of(self._closed_form) == "position":
            family, params = self._closed_form, self.description.params
            for name in ("position", "jacobian", "gravity", "solve"):
                try:  # solve at the tool point of the sample: a zero length divides by zero
                    x = np.ravel(self._eval("position", samples[2])) if name == "solve" else samples[2]
                    getattr(family, name)(params, x)
                except (IndexError, ValueError, KeyError, ArithmeticError) as exc:
                    raise RobotFileError(
                        f"the closed form {self.description.closed_form!r} does not fit this arm ({exc})",
                        file=self.description.source,
                        field="closed_form",
                    ) from None
        if not np.isfinite(self.characteristic_length**2):
            raise RobotFileError("the arm's lengths are absurdly large", file=self.description.source)

    # -- description -----------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.description.name

    @property
    def dof(self) -> int:
        return self.description.dof

    @property
    def params(self) -> dict[str, float]:
        return dict(self.description.params)

    @property
    def joint_names(self) -> list[str]:
        return [j.name for j in self.description.joints]

    @property
    def joint_types(self) -> list[str]:
        return [j.type for j in self.description.joints]

    @cached_property
    def lower(self) -> np.ndarray:
        """Lower joint position limits [rad or m]."""
        return _read_only([j.lower for j in self.description.joints])

    @cached_property
    def upper(self) -> np.ndarray:
        """Upper joint position limits [rad or m]."""
        return _read_only([j.upper for j in self.description.joints])

    @cached_property
    def velocity_limit(self) -> np.ndarray:
        """Joint speed limits [rad/s or m/s]."""
        return _read_only([j.velocity for j in self.description.joints])

    @cached_property
    def effort_limit(self) -> np.ndarray:
        """Joint effort limits [N·m or N]."""
        return _read_only([j.effort for j in self.description.joints])

    @cached_property
    def characteristic_length(self) -> float:
        """A length scale of the arm [m]: the sum of its DH |a| and |d| (of a URDF: of its joint
        offsets and the tool's) and prismatic strokes."""
        joints = self.description.joints
        links: float
        if all(j.a is not None for j in joints):
            links = sum(abs(j.a or 0.0) + abs(j.d or 0.0) for j in joints)  # DH: a and d of each
        else:
            offsets = [j.placement.matrix[:3, 3] for j in joints[1:]] + [
                self.description.tool_placement.matrix[:3, 3]
            ]
            links = sum(float(np.linalg.norm(t)) for t in offsets)
        total = links + sum(j.upper - j.lower for j in joints if not j.revolute)
        return total if total > 0 else 1.0

    @cached_property
    def moving_joints(self) -> tuple[int, ...]:
        """Indices of the joints whose Jacobian column is not identically zero (checked at five
        random configurations): the others (the RRPR's θ4) do not move the tool point."""
        rng = np.random.default_rng(0)
        norms = np.sum(
            [
                np.abs(self.jacobian(q)).sum(axis=0)
                for q in rng.uniform(self.lower, self.upper, (5, self.dof))
            ],
            axis=0,
        )
        return tuple(k for k in range(self.dof) if norms[k] > 0)

    @property
    def closed_form(self) -> ClosedForm | PoseClosedForm | None:
        """The closed forms of the arm: the family its file names (``closed_form:``, of the tool
        point), else the one found from its kinematics (``spherical_wrist`` or ``parallel_axes``,
        of the tool pose: :func:`toolkit.closed_form.detect`), or None."""
        return self._closed_form

    @property
    def closed_form_target(self) -> str | None:
        """What :meth:`ik` solves for: ``"position"`` (a tool point), ``"pose"`` (a 4 × 4 tool
        transform) or None (no closed form)."""
        return None if self._closed_form is None else target_of(self._closed_form)

    @property
    def parametric(self) -> ParametricModel:
        """The model's functions of (q, r), r the file's numbers (built on first use): what the
        solvers compile, so that robots of one :attr:`structure` share their compiled code."""
        return self.memo.get(("parametric",), lambda: build_parametric(self.description))

    @property
    def structure(self) -> tuple:
        """What the solvers' compiled code depends on in this robot: the expressions of its
        :attr:`parametric` model and the joints that move the tool. Two robots of one file with
        other parameter values (``load_robot(..., params=...)``) or joint ranges share it."""
        return (self.parametric.structure, self.moving_joints)

    @property
    def frame_names(self) -> list[str]:
        """Every frame a task may name: the DH frames ``frame0``..``frameN`` (or the URDF's
        links), then ``tool``."""
        return list(self.casadi.frame_names)

    def frame(self, name: str, q: ArrayLike) -> np.ndarray:
        """``T_world_<name>`` (4 × 4) of a named frame at joint values ``q``.

        Raises:
            InputError: for an unknown frame name (the message lists the valid ones) or a bad q.
        """
        f = self.casadi.frame(name)
        return np.array(f(self.checked_q(q)), dtype=float)

    @cached_property
    def joint_constraints(self) -> list[LinearJointLimit]:
        """The file's coupled joint limits (``joint_constraints:``), each ``lower ≤ G q ≤ upper``."""

        return [
            LinearJointLimit(row.coefficients, row.lower, row.upper, name=row.name, source=row.source)
            for row in self.description.joint_constraints
        ]

    def __repr__(self) -> str:
        return f"Robot({self.name!r}, dof={self.dof}, joints={self.joint_names})"

    # -- kinematics and statics --------------------------------------------------------
    def checked_q(self, q: object, name: str = "q") -> np.ndarray:
        """q as a float vector of this arm's joint count, or an InputError naming ``name``."""
        return as_vector(q, self.dof, name)

    def _eval(self, name: str, q: np.ndarray) -> np.ndarray:
        """Output of the CasADi function ``name`` at q (validated), through this thread's buffer."""
        buffers = self._buffers.get()
        f = buffers.get(name)
        if f is None:
            f = buffers[name] = BufferedFunction(self.casadi[name])
        f.flat_inputs[0][:] = q
        f.evaluate()
        return f.outputs[0].copy()

    def fk(self, q: ArrayLike) -> np.ndarray:
        """``T_world_tool`` (4 × 4) at joint values ``q``."""
        return self._eval("fk", self.checked_q(q))

    def position(self, q: ArrayLike) -> np.ndarray:
        """Tool point in world axes, shape (3,) [m]."""
        return self._eval("position", self.checked_q(q)).reshape(3)

    def jacobian(self, q: ArrayLike, method: str = "analytic") -> np.ndarray:
        """Position Jacobian of the tool point in world axes, (3, dof).

        Args:
            q: Joint values.
            method: ``"analytic"`` (symbolic ∂p/∂q) or ``"geometric"``
                (``z_{i−1} × O_{i−1}O_n``, ``z_{i−1}`` for a prismatic joint).
        """
        if method == "analytic":
            return self._eval(self.casadi.jacobian.name(), self.checked_q(q))
        if method == "geometric":
            return self._eval(self.casadi.jacobian_geometric.name(), self.checked_q(q))
        raise InputError(f"unknown method {method!r} (use 'analytic' or 'geometric')", field="method")

    def jacobian_pose(self, q: ArrayLike) -> np.ndarray:
        """Jacobian of the tool frame, (6, dof): the tool point's velocity then the angular
        velocity, both in world axes (Pinocchio's ``LOCAL_WORLD_ALIGNED``) [m/rad, rad/rad or m/m]."""
        return self._eval("jacobian_pose", self.checked_q(q))

    def gravity(self, q: ArrayLike) -> np.ndarray:
        """Gravity torques ``g(q) = ∂V/∂q``, shape (dof,) [N·m or N]."""
        return self._eval("gravity", self.checked_q(q)).reshape(self.dof)

    def com_positions(self, q: ArrayLike) -> np.ndarray:
        """Each body's centre of mass in world axes, (bodies, 3) [m]."""
        return self._eval("com_positions", self.checked_q(q)).T.copy()

    def frames(self, q: ArrayLike) -> list[np.ndarray]:
        """The frames to draw the arm, in world, 4 × 4 each: for each joint k its frame, z along its
        axis and origin on it, then the tool frame (dof + 1 frames). For standard DH these are the
        DH frames 0..n; for modified DH, frames 1..n (turned by their joint) and the tool; any
        named frame is :meth:`frame`."""
        stacked = self._eval("frames", self.checked_q(q))
        return [stacked[:, 4 * i : 4 * i + 4] for i in range(self.dof + 1)]

    def within_limits(self, q: ArrayLike, tol: float = 0.0) -> bool:
        """Whether ``lower − tol ≤ q ≤ upper + tol`` and every joint constraint holds within ``tol``."""
        q = self.checked_q(q)
        if not (type(tol) is float and 0.0 <= tol < math.inf):
            tol = as_positive(tol, "tol", allow_zero=True)
        values = q.tolist()
        if not all(lo - tol <= x <= hi + tol for x, lo, hi in zip(values, self._lower, self._upper)):
            return False
        return all(c.violation(self, q) <= tol for c in self.joint_constraints)

    # -- closed-form inverse kinematics ------------------------------------------------
    def ik(self, target: ArrayLike, q_hint: ArrayLike | None = None) -> list[np.ndarray]:
        """Every closed-form solution within the joint limits: of ``position(q) = p`` for a family
        of the tool point, of ``fk(q) = T`` for a family of the tool pose (:attr:`closed_form_target`).

        Args:
            target: The tool point p in world axes [m] (3,), or the world ← tool transform T
                (4 × 4) [m].
            q_hint: Values for free joints (the RRPR's θ4, a wrist at a singular pose) and a
                reference for revolute angles; defaults to 0.

        Returns:
            The solutions, each within the limits and verified by the forward model to
            1e-9 m (and 1e-9 in rotation); coincident ones (on a boundary) once; ``[]`` when the
            target is unreachable. Each is one angle modulo 2π per joint: the nearest to
            ``q_hint`` where a joint's range spans more than a turn (the Puma's q6). A family
            of the pose is solved by its compiled form (:attr:`pose_ik_function`, tens of µs),
            whose answers are the numpy family's to round-off.

        Raises:
            InputError: for a bad target (``p``, ``T``) or ``q_hint``, a target of the other kind
                than the family's, or a robot with no closed form.
        """
        kind = self.closed_form_target
        if kind is None:
            raise InputError(
                f"robot {self.name!r} has no closed-form IK (set closed_form in its file, "
                "or use toolkit.solve_ik)",
                field="closed_form",
            )
        family = self._closed_form
        assert family is not None  # it has a target kind
        try:
            shape = np.shape(target)
        except ValueError:  # a ragged list: as_vector names it
            shape = None
        if kind == "pose":
            if shape == (3,):
                raise InputError(
                    f"robot {self.name!r} has a closed form of the tool pose "
                    f"({family.name}): give a 4 × 4 transform",
                    field="T",
                )
            target = as_transform(target, "T")
        elif shape == (4, 4):
            raise InputError(
                f"robot {self.name!r} has a closed form of the tool point ({family.name}): give a point (3,)",
                field="p",
            )
        else:
            target = as_vector(target, 3, "p")
        hint = None if q_hint is None else self.checked_q(q_hint, "q_hint")
        if kind == "pose" and hasattr(family, "symbolic_candidates"):
            return self._pose_solutions(target, hint)
        with np.errstate(all="ignore"):  # an overflowing candidate is dropped below, not warned of
            candidates = family.solve(self.description.params, target, hint)
        return self._solutions(candidates, target, hint)

    @property
    def pose_ik_function(self) -> PerThreadFunction:
        """The pose family's compiled IK (:func:`toolkit.closed_form.compiled.pose_ik_function`:
        every branch polished, wrapped into the limits and checked by ``fk``), made on first use
        and interpreted until its C code is ready; per-thread buffers."""

        def build() -> PerThreadFunction:
            family = cast(SymbolicFamily, self._closed_form)  # a family of the pose (the callers')
            f = pose_ik_function(family, self.casadi["fk"], self._joint_ranges, REACHED_TOL, ROTATION_TOL)
            return PerThreadFunction(compile_function(f))

        return self.memo.get(("pose_ik",), build)

    def _pose_solutions(self, T: np.ndarray, hint: np.ndarray | None) -> list[np.ndarray]:
        """:meth:`ik` of a pose through :attr:`pose_ik_function`: its verified candidates (each
        once) that hold the joint constraints."""
        f = self.pose_ik_function.get()
        f.inputs[0][:] = T
        f.flat_inputs[1][:] = 0.0 if hint is None else hint
        f.flat_inputs[2][0] = 0.0 if hint is None else 1.0
        f.evaluate()
        Q, ok = f.outputs[2], f.flat_outputs[3].tolist()
        solutions = [Q[:, k].copy() for k in range(len(ok)) if ok[k]]
        constraints = self.joint_constraints
        if constraints:
            return [q for q in solutions if all(c.violation(self, q) <= LIMIT_SNAP for c in constraints)]
        return solutions

    def _solutions(
        self, candidates: list[np.ndarray], target: np.ndarray, reference: np.ndarray | None
    ) -> list[np.ndarray]:
        """The candidates wrapped into the limits (nearest ``reference`` where a joint turns more
        than 2π), reaching ``target`` (a point or a transform) by the forward model and holding
        the joint constraints, each once."""
        solutions: list[np.ndarray] = []
        kept: list[list[float]] = []
        pose = target.shape == (4, 4)
        point = (target[:3, 3] if pose else target).tolist()
        for q in candidates:
            wrapped = self.wrap_into_limits(q, reference)
            if wrapped is None:
                continue
            q = wrapped
            if pose:
                T = self._eval("fk", q)
                if math.dist(T[:3, 3].tolist(), point) > REACHED_TOL:
                    continue
                if not float(np.abs(T[:3, :3] - target[:3, :3]).max()) <= ROTATION_TOL:
                    continue
            elif math.dist(self._eval("position", q).reshape(-1).tolist(), point) > REACHED_TOL:
                continue
            # within the box by wrap_into_limits: only the joint constraints are left to check
            if not all(c.violation(self, q) <= LIMIT_SNAP for c in self.joint_constraints):
                continue
            values = q.tolist()
            if not any(max(abs(x - y) for x, y in zip(values, other)) <= 1e-9 for other in kept):
                solutions.append(q)
                kept.append(values)
        return solutions

    def wrap_into_limits(self, q: np.ndarray, reference: np.ndarray | None = None) -> np.ndarray | None:
        """q (dof,) with revolute angles wrapped by 2π into the limits and round-off
        (LIMIT_SNAP) snapped onto them, within the box (as :meth:`ik` does to its solutions);
        None if a joint cannot be brought inside. A joint whose range spans more than 2π has
        several such angles: the lowest, or with ``reference`` (dof,) the one nearest it."""
        values = q.tolist()  # plain floats: a few scalar operations per joint
        near = None if reference is None else reference.tolist()
        for i, (revolute, lower, upper, low, high) in enumerate(self._joint_ranges):
            x = values[i]
            if not math.isfinite(x):  # a closed form overflowed (an absurd target)
                return None
            if revolute:
                x += TWO_PI * math.ceil((low - x) / TWO_PI)
                if near is not None and x + TWO_PI <= high:  # more than one turn fits
                    turns = math.floor((near[i] - x) / TWO_PI + (0.5 - TURN_TIE))  # the nearest; ties: lower
                    x += TWO_PI * min(max(turns, 0), math.floor((high - x) / TWO_PI))
            if x < low or x > high:
                return None
            values[i] = min(max(x, lower), upper)
        return np.array(values)

    def wrap_into_limits_rows(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`wrap_into_limits` for many rows at once: q (..., dof) wrapped, and whether
        each row could be brought inside (...,); the same arithmetic."""
        out = np.array(q, dtype=float)
        inside = np.all(np.isfinite(out), axis=-1)
        with np.errstate(invalid="ignore"):
            for i, (revolute, lower, upper, low, high) in enumerate(self._joint_ranges):
                x = out[..., i]
                if revolute:
                    x += TWO_PI * np.ceil((low - x) / TWO_PI)
                inside &= (x >= low) & (x <= high)
                np.clip(x, lower, upper, out=x)
        return out, inside

    # -- other models of the same file -------------------------------------------------
    def pinocchio(self):
        """A new Pinocchio ``Model`` of the same file, with its named frames and ``tool``
        (for a URDF robot: Pinocchio's own reading of the URDF)."""
        from .pinocchio_bridge import build_pinocchio  # noqa: PLC0415 - Pinocchio on use: a light import

        return build_pinocchio(self.description)

    def distances(self, q: ArrayLike, pairs: object = "self"):
        """Distances and witness points of geometry pairs at ``q``, through Pinocchio's geometry
        model and coal (:mod:`toolkit.geometry.scene`).

        Args:
            q: Joint values [rad or m].
            pairs: ``"self"`` (links not adjacent), and pairs ``(a, b)`` of link names, obstacles
                (``toolkit.geometry.Sphere``, …), ``"robot"`` or lists of those.

        Returns:
            A ``toolkit.geometry.Distances``: per geometry pair, the signed distance [m], the
            witness points and the unit normal from a to b, world axes.

        Raises:
            InputError: for a bad q or pair list (a link without shape, adjacent links named).
        """
        from .geometry.scene import scene_for  # noqa: PLC0415 - coal and Pinocchio on use: a light import

        return scene_for(self, pairs).distances(self.checked_q(q))

    def to_urdf(self) -> str:
        """URDF text of the robot (end frame ``tool``)."""
        from .pinocchio_bridge import to_urdf  # noqa: PLC0415 - Pinocchio on use: a light import

        return to_urdf(self.description)


def _read_only(values: ArrayLike) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array


def load_robot(
    name_or_path: str | Path, params: dict[str, float] | None = None, tool: str | None = None
) -> Robot:
    """Load a bundled robot by name (see :func:`toolkit.bundled_robots`), a robot YAML file or a URDF.

    Args:
        name_or_path: Bundled name, or path to a ``.yaml`` or ``.urdf`` file.
        params: Parameter overrides, e.g. ``{"L1": 0.0, "L3": 0.0}``.
        tool: For a URDF: the link that ends the chain (default: its only leaf link).

    Raises:
        RobotFileError: naming the file and the field (or URDF element) when the file is not valid.
    """
    from .description import load_description  # noqa: PLC0415 - pydantic on use: a light import

    if not isinstance(name_or_path, (str, os.PathLike)):
        raise InputError(
            f"expected a bundled robot's name or a file's path, got {type(name_or_path).__name__}",
            field="name_or_path",
        )
    return Robot(load_description(name_or_path, params, tool))
