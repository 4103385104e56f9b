"""The problem-file schema: what a problem file may say, validated with pydantic.

A problem file (YAML)::

    title: PHANTOM Q4 — statics at θ = 0
    source: sheet PHANTOM Q4
    question: With θ = (0, 0, 0), write τ = Jᵀ F ...   # the sheet's question, in English
    robot: phantom              # bundled name, or a path relative to this file
    params: {L1: 0.0}           # optional overrides of the robot file's parameters
    kind: statics               # see KINDS
    inputs: {q: [0, 0, 0], F: [0.3, -0.2, 0.5]}
    options: {gravity: false}
    expect:                     # checks; values may be expressions over the robot's
      - {quantity: tau, value: ["-(L2+L3)*0.3 - L1*(-0.2)", "(L2+L3)*0.5", "L3*0.5"], tol: 1e-12}

Numbers anywhere may be expressions over the robot's parameters (``pi/2``, ``L2 + L3``,
``L2*cos(0.5)``). Unknown keys are errors, in every section.

A general formula is checked at several configurations with ``configurations``: a list of
mappings, each merged over ``inputs`` (its keys replace those of ``inputs``); the problem is
run once per configuration and every check must hold at each. Expected values may then be
written over the inputs' variables: the joint names (``theta1``, ``d3``...) bound to ``q``,
``Fx, Fy, Fz`` to a force ``F``, ``px, py, pz`` to a point ``p``, and the recorded signals of
a force servo (see :mod:`toolkit.problem.runners`)::

    configurations: [{q: [0, 0, pi/2]}, {q: [0.3, 0.5, 0.4]}, {q: [-0.4, 1.1, 2.0]}]
    expect:
      - {quantity: "T_0_1[0][2]", value: sin(theta1)}

A ``quantity`` may itself be an expression over the results (``position[0]**2 +
position[1]**2``). Configurations outside the joint limits are refused unless
``options: {outside_limits: true}``.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, PlainValidator, StrictBool, StrictInt, StrictStr


def _scalar(value: object) -> object:
    if isinstance(value, bool) or not isinstance(value, (int, float, str)):
        raise ValueError(f"expected a number or an expression string, got {value!r}")
    return value


def _vector(value: object) -> list:
    if not isinstance(value, list):
        raise ValueError(f"expected a list of numbers, got {value!r}")
    return [_scalar(v) for v in value]


Scalar = Annotated[Any, PlainValidator(_scalar)]
Vector = Annotated[list, PlainValidator(_vector)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class CheckSpec(Strict):
    """One expectation on a result: ``quantity op value`` within ``tol``."""

    quantity: StrictStr
    op: Literal["==", "<=", ">=", "contains", "parallel", "is"] = "=="
    value: Any
    tol: Annotated[float, Field(ge=0)] = 1e-9
    note: StrictStr = ""


class ProblemSpec(Strict):
    title: StrictStr
    source: StrictStr = ""
    question: StrictStr = ""
    robot: StrictStr
    params: dict[StrictStr, float] = {}
    kind: StrictStr
    inputs: dict[StrictStr, Any] = {}
    options: dict[StrictStr, Any] = {}
    configurations: list[dict[StrictStr, Any]] = []
    expect: list[CheckSpec] = []


# -- per-kind inputs and options ----------------------------------------------------------


class QInputs(Strict):
    q: Vector


class NoInputs(Strict):
    pass


class CommonOptions(Strict):
    """Options every kind takes.

    ``outside_limits``: run configurations outside the robot's joint limits (refused
    otherwise, naming the field and the joint).
    """

    outside_limits: StrictBool = False


class NoOptions(CommonOptions):
    pass


class SingularityOptions(CommonOptions):
    tol: Annotated[float, Field(gt=0)] = 1e-6


class ClosedFormInputs(Strict):
    p: Vector | None = None
    q: Vector | None = None
    q_hint: Vector | None = None


class TargetSpec(Strict):
    """A target 'offset' metres along the lost direction of the Jacobian at q: towards the origin
    of DH frame 1 (``inward``), away from it (``outward``), or the side with a solution."""

    q: Vector
    offset: Scalar
    side: Literal["inward", "outward", "reachable"] = "inward"


class LinearJointLimitSpec(Strict):
    """``lower ≤ Σ coefficients · q ≤ upper`` (a ``LinearJointLimit`` row; ±inf as ``.inf``)."""

    type: Literal["linear_joint_limit"]
    coefficients: Vector
    lower: Scalar = "-inf"
    upper: Scalar = "inf"
    name: StrictStr | None = None


class HalfSpaceSpec(Strict):
    """``normal · p_frame ≤ offset`` [m, world] (a ``HalfSpace``: a keep-out plane)."""

    type: Literal["half_space"]
    frame: StrictStr = "tool"
    normal: Vector
    offset: Scalar
    name: StrictStr | None = None


ConstraintSpec = Annotated[LinearJointLimitSpec | HalfSpaceSpec, Field(discriminator="type")]
"""Constraints a file adds to the robot's own limits (``options.constraints``)."""


class IKInputs(Strict):
    p: Vector | None = None
    T: list[Vector] | None = None
    target: TargetSpec | None = None
    q0: Vector | None = None


class IKOptions(CommonOptions):
    tol: Annotated[float, Field(gt=0)] = 1e-9
    tol_rotation: Annotated[float, Field(gt=0)] = 1e-8
    constraints: list[ConstraintSpec] = []
    solver: StrictStr = "auto"
    use_closed_form: StrictBool = True
    restarts: Annotated[int, Field(ge=0, le=1000)] = 50
    max_iterations: Annotated[int, Field(ge=1, le=100_000)] = 1000  # solve_ik's DEFAULT_MAX_ITERATIONS


class CircleSpec(Strict):
    """A circle of targets: centre ``p(centre_q) + offset``, the first target one ``radius``
    from the centre (along ``normal × x``, or ``normal × y`` when the normal is near x). Without
    ``centre_q`` the circle starts at the tool point of ``q0`` (its centre one radius away), so
    the tracking starts on it; ``start_error`` (a result) says how far the start is from the first
    target."""

    centre_q: Vector | None = None
    radius: Scalar
    normal: Vector = [0, 0, 1]
    period: Scalar = 2.0
    offset: Vector = [0, 0, 0]


class TrackingInputs(Strict):
    q0: Vector
    circle: CircleSpec
    duration: Scalar = 2.0
    dt: Scalar = 0.001


class DIKOptions(CommonOptions):
    constraints: list[ConstraintSpec] = []
    solver: StrictStr = "auto"
    gain: Annotated[float, Field(gt=0, le=1)] = 1.0
    damping: Annotated[float, Field(ge=0)] | None = None
    sigma_threshold: Annotated[float, Field(gt=0)] | None = None
    escape: StrictBool = True


class StaticsInputs(Strict):
    q: Vector
    F: Vector


class StaticsOptions(CommonOptions):
    force_on: Literal["environment", "robot"] = "environment"
    weights: Vector | None = None
    gravity: StrictBool = True
    keep_direction: StrictBool = False
    solver: StrictStr = "auto"


class WallSpec(Strict):
    offset: Vector = [0, 0, -0.01]
    normal: Vector = [0, 0, 1]
    stiffness: Scalar = 400.0
    damping: Scalar = 0.0


class HandSpec(Strict):
    stiffness: Scalar = 300.0
    damping: Scalar = 3.0
    push: Vector = [0, 0, -0.015]
    push_time: Scalar = 0.5


class ServoInputs(Strict):
    q0: Vector
    wall: WallSpec = WallSpec()
    hand: HandSpec = HandSpec()
    duration: Scalar = 1.5


class ServoOptions(CommonOptions):
    torque_loop_gain: Annotated[float, Field(gt=0)] = 20.0
    encoder_counts: Annotated[int, Field(gt=0)] | None = 15000
    period: Annotated[float, Field(gt=0)] = 1e-3
    sweep: Vector | None = None
    nominal_maximum: Annotated[float, Field(gt=0)] = 700.0


class WorkspaceInputs(Strict):
    """Sampled domain about ``centre``; ``probes`` (points) tested for reachability;
    ``boundary_q`` (configurations) whose tool points are tested as boundary points: their
    distance from ``centre``, and whether the points ``boundary_step`` [m] farther from and
    nearer to ``centre`` have a closed-form solution (joint limits not applied)."""

    centre: Vector
    samples: Annotated[StrictInt, Field(ge=10, le=1_000_000)] = 20000
    probes: list[Vector] = []
    boundary_q: list[Vector] = []
    boundary_step: Scalar = 1e-4


class WorkspaceOptions(CommonOptions):
    seed: StrictInt = 0


class SliceSpec(Strict):
    """A square slice of the workspace for the capability map: centred ``offset`` [m] from the
    tool point at ``q``, spanned by ``axis_u`` and ``axis_v``, ``extent`` [m] each side."""

    offset: Vector = [0, 0, 0]
    axis_u: Vector = [0, 1, 0]
    axis_v: Vector = [0, 0, 1]
    extent: Scalar = 0.08
    resolution: Annotated[StrictInt, Field(ge=2, le=200)] = 31


class CapabilityInputs(Strict):
    """``directions``: unit directions (normalised) for ``max_force``; ``slice``: a map."""

    q: Vector
    directions: list[Vector] = []
    slice: SliceSpec | None = None


class HapticShapeSpec(Strict):
    """One item of a haptic scene. Positions are offsets [m] from the tool point at ``q0``
    (world axes): ``plane`` (normal, offset: its point), ``sphere`` (centre, radius), ``box``
    (centre, half_sizes), ``half_space`` (the open core's HalfSpace: normal of the forbidden
    side, offset: a point on its plane; rendered as a plane), ``guidance_line`` (point,
    direction), ``guidance_path`` (points)."""

    type: Literal["plane", "sphere", "box", "half_space", "guidance_line", "guidance_path"]
    name: StrictStr | None = None
    normal: Vector | None = None
    offset: Vector | None = None
    centre: Vector | None = None
    radius: Scalar | None = None
    half_sizes: Vector | None = None
    point: Vector | None = None
    direction: Vector | None = None
    points: list[Vector] | None = None
    stiffness: Scalar = 700.0
    damping: Scalar = 0.0
    friction: Scalar = 0.0
    max_force: Scalar = 1.0


class HapticHandSpec(Strict):
    """The user's hand: mass [kg], stiffness [N/m], damping [N·s/m], and its reference path,
    waypoints ``[t, dx, dy, dz]`` [s, m] from the start tool point."""

    mass: Scalar = 0.1
    stiffness: Scalar = 300.0
    damping: Scalar = 3.0
    path: list[Vector] = [[0, 0, 0, 0]]


class HapticInputs(Strict):
    q0: Vector
    scene: list[HapticShapeSpec] = []
    hand: HapticHandSpec = HapticHandSpec()
    duration: Scalar = 1.0


class HapticOptions(CommonOptions):
    """The loop and the simulated device. ``sweep``: stiffnesses [N/m] of a horizontal wall
    (:func:`toolkit.haptics.stiffness_sweep`, the protocol of its docstring) run with and
    without the passivity controller; ``seconds``: the realtime run of ``toolkit haptics``."""

    rate: Annotated[float, Field(ge=1, le=20_000)] = 1000.0
    encoder_counts: Annotated[int, Field(gt=0)] | None = 15000
    velocity_cutoff: Annotated[float, Field(gt=0)] | None = None
    substep: Annotated[float, Field(gt=0, le=1e-3)] = 2.5e-4
    passivity: StrictBool = False
    max_damping: Annotated[float, Field(gt=0)] = 5.0
    sweep: Vector | None = None
    seconds: Annotated[float, Field(gt=0, le=600)] = 10.0


KINDS: dict[str, tuple[type[Strict], type[Strict], str]] = {
    "forward_model": (QInputs, NoOptions, "tool transform, DH frames, and the closed forms"),
    "jacobian": (QInputs, NoOptions, "Jacobian by differentiation and by the geometric rule"),
    "singularity": (QInputs, SingularityOptions, "singularity report at a configuration"),
    "singular_set": (NoInputs, NoOptions, "the symbolic singular set, det J factored"),
    "ik_closed_form": (ClosedFormInputs, NoOptions, "every closed-form IK solution within the limits"),
    "ik_qp": (IKInputs, IKOptions, "full IK by iterated QPs, with escapes"),
    "tracking": (TrackingInputs, DIKOptions, "tracking a circle with the differential IK"),
    "statics": (StaticsInputs, StaticsOptions, "τ = Jᵀ F + g(q), force allocation under effort limits"),
    "gravity": (QInputs, NoOptions, "gravity torques and potential energy"),
    "force_servo": (ServoInputs, ServoOptions, "1 kHz force servo rendering a virtual wall"),
    "workspace": (WorkspaceInputs, WorkspaceOptions, "reachable and non-reachable domain"),
    "force_capability": (CapabilityInputs, NoOptions, "the exact polytope of forces the tool can apply"),
    "haptic_rendering": (
        HapticInputs,
        HapticOptions,
        "a scene rendered by the proxy on the simulated device",
    ),
}
