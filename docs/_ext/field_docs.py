"""What each field of the robot-, problem- and sweep-file schemas means, with its unit.

The schemas (pydantic models) give the names, types and defaults; this table gives the meaning
and the unit. ``toolkit_docs`` stops the build when a schema field has no entry here, or an
entry names no field, so the two stay in step. Units: SI; "[rad or m]" follows the joint's type.
"""

# ruff: noqa: E501  (a table of sentences: one field a line reads better than wrapped strings)

from __future__ import annotations

# model name -> field name (as written in the file) -> (unit, meaning)
FIELDS: dict[str, dict[str, tuple[str, str]]] = {
    # -- robot files (toolkit/description/schema.py) --------------------------------------------------
    "RobotSpec": {
        "name": ("", "The robot's name (printable characters): what `load_robot` and the CLI show."),
        "description": ("", "One line saying what the arm is."),
        "closed_form": (
            "",
            "A closed-form IK family of `toolkit/closed_form/` by name; found from the kinematics when omitted.",
        ),
        "convention": (
            "",
            "`dh`: standard DH, T = Rz(θ)·Tz(d)·Tx(a)·Rx(α); `mdh`: modified DH after Craig, T = Rx(α)·Tx(a)·Rz(θ)·Tz(d).",
        ),
        "params": (
            "SI",
            "Named numbers the other fields may use in expressions (`L1 / 2`, `pi/2`); `g` [m/s²], gravity along −z of the world, is required.",
        ),
        "base": ("m", "World ← frame 0, a 4 × 4 homogeneous transform (rows)."),
        "tool": (
            "m",
            "Last DH frame ← tool frame, a 4 × 4 transform; the tool point is its origin (identity when omitted).",
        ),
        "joints": ("", "One DH row per joint, from the base outwards (at most 16)."),
        "bodies": ("", "One body per joint, carried by that joint's DH frame."),
        "joint_constraints": (
            "",
            "Coupled joint limits, lower ≤ Σ coefficients · q ≤ upper (`LinearJointLimit` rows, always active).",
        ),
        "collision": (
            "",
            "Collision shapes on the links (optional): what `robot.distances` and `CollisionAvoidance` use.",
        ),
    },
    "CollisionSpec": {
        "source": ("", "Where the shapes' sizes come from (a model, a datasheet, an estimate)."),
        "shapes": (
            "",
            "The shapes, each on one link (a DH frame `frameK`, a URDF link, or `tool`), in that link's frame.",
        ),
        "ignore": (
            "",
            "Pairs of link names left out of self-collision (beside adjacent links, always left out).",
        ),
    },
    "CollisionShapeSpec": {
        "link": ("", "The link (frame) the shape is fixed to."),
        "capsule": ("", "A capsule: the points within `radius` of the segment from `from` to `to`."),
        "sphere": ("", "A ball of `radius` about `centre`."),
        "box": ("", "A box of `half_sizes` about `centre`, turned by `rpy`."),
        "cylinder": ("", "A cylinder of `radius` along the segment from `from` to `to`."),
        "mesh": ("", "A triangle mesh read from `file` (STL, OBJ, DAE through coal's loader)."),
        "source": ("", "Where this shape's sizes come from, when not the section's."),
    },
    "CollisionSegmentSpec": {
        "from": ("m", "One end of the segment, in the link's frame."),
        "to": ("m", "The other end, in the link's frame."),
        "radius": ("m", "Radius about the segment (> 0)."),
    },
    "CollisionSphereSpec": {
        "centre": ("m", "Centre in the link's frame (default its origin)."),
        "radius": ("m", "Radius (> 0)."),
    },
    "CollisionBoxSpec": {
        "centre": ("m", "Centre in the link's frame."),
        "half_sizes": ("m", "Half-sizes along the box's axes (each > 0)."),
        "rpy": ("rad", "The box's axes in the link's frame: URDF's fixed-axis roll, pitch, yaw."),
    },
    "CollisionMeshSpec": {
        "file": ("", "The mesh file, relative to this robot file."),
        "scale": ("", "Factors on the file's x, y, z (1e-3 for a file in mm)."),
        "xyz": ("m", "The mesh's origin in the link's frame."),
        "rpy": ("rad", "Its axes in the link's frame: roll, pitch, yaw."),
    },
    "JointSpec": {
        "name": ("", "The joint's name: the variable problem files bind to its value."),
        "type": ("", "`revolute` (the joint value adds to θ) or `prismatic` (it adds to d)."),
        "theta": ("rad", "DH θ, the offset about z (the whole angle of a revolute joint is θ + q)."),
        "d": ("m", "DH d, the offset along z (of a prismatic joint: d + q)."),
        "a": ("m", "DH a, the length along x."),
        "alpha": ("rad", "DH α, the twist about x."),
        "limits": ("", "Position, velocity and effort limits."),
        "actuator": (
            "",
            "The motor behind the joint (optional): what the force servo and the simulated device model.",
        ),
        "damping": ("N·m·s/rad or N·s/m", "Viscous friction of the joint."),
    },
    "LimitsSpec": {
        "lower": ("rad or m", "Lower position limit."),
        "upper": ("rad or m", "Upper position limit (not below `lower`)."),
        "velocity": ("rad/s or m/s", "Largest speed, either way (> 0)."),
        "effort": ("N·m or N", "Largest torque or force, either way (> 0)."),
    },
    "ActuatorSpec": {
        "torque_constant": ("N·m/A", "Motor torque constant kt."),
        "gear_ratio": ("", "Reduction N between motor and joint (joint torque = N kt i)."),
        "current_limit": ("A", "Largest motor current."),
    },
    "BodySpec": {
        "mass": ("kg", "Mass of the body."),
        "com": ("m", "Centre of mass in the joint's DH frame (3 numbers)."),
        "inertia": (
            "kg·m²",
            "Principal moments about the centre of mass, in the DH frame's axes (3 numbers, or 6: xx, yy, zz, xy, xz, yz); positive semi-definite.",
        ),
    },
    "ConstraintSpec": {
        "name": ("", "The row's name, shown when it binds."),
        "coefficients": (
            "",
            "One coefficient per joint: a list in joint order, or a mapping by joint name (missing joints 0).",
        ),
        "lower": ("rad or m", "Lower bound of Σ coefficients · q (`-.inf` for none)."),
        "upper": ("rad or m", "Upper bound of Σ coefficients · q (`.inf` for none)."),
        "source": ("", "Where the numbers come from (a datasheet, a paper)."),
    },
    "UrdfRobotSpec": {
        "name": ("", "The robot's name."),
        "description": ("", "One line saying what the arm is."),
        "closed_form": ("", "A closed-form IK family by name; found from the kinematics when omitted."),
        "urdf": ("", "The URDF file, relative to this YAML file."),
        "tool": (
            "",
            "The URDF link whose origin is the tool point: the chain runs from the root to it (default: the last link).",
        ),
        "params": ("SI", "Named numbers for the fields below; `g` [m/s²] defaults to 9.81."),
        "joints": ("", "Per-joint additions by URDF joint name: what a URDF lacks or states otherwise."),
        "joint_constraints": ("", "Coupled joint limits, as in a DH file."),
        "collision": (
            "",
            "Collision shapes on the URDF's links, as in a DH file; replaces the URDF's `<collision>` elements.",
        ),
    },
    "UrdfJointSpec": {
        "limits": ("", "Overrides of the URDF's limits (each field optional)."),
        "actuator": ("", "The motor behind the joint."),
        "damping": ("N·m·s/rad or N·s/m", "Viscous friction (replaces the URDF's)."),
    },
    "LimitsOverride": {
        "lower": ("rad or m", "Lower position limit."),
        "upper": ("rad or m", "Upper position limit."),
        "velocity": ("rad/s or m/s", "Largest speed."),
        "effort": ("N·m or N", "Largest torque or force."),
    },
    # -- problem files (toolkit/problem/schema.py) --------------------------------------------
    "ProblemSpec": {
        "title": ("", "One line naming the problem."),
        "source": ("", "Where the question comes from (`sheet PHANTOM Q4`)."),
        "question": ("", "The question, in words."),
        "robot": ("", "A bundled robot name, or a robot file's path relative to this file."),
        "params": ("SI", "Overrides of the robot file's parameters."),
        "kind": (
            "",
            "What to compute: one of the [problem kinds](problem-kinds.md); it fixes what `inputs` and `options` take.",
        ),
        "inputs": ("", "The kind's inputs (see its table)."),
        "options": ("", "The kind's options (see its table)."),
        "configurations": (
            "",
            "Mappings merged over `inputs`: the problem runs once per entry and every check must hold at each.",
        ),
        "expect": ("", "The checks."),
    },
    "CheckSpec": {
        "quantity": ("", "A result's name, indexed (`solutions[0][2]`) or an expression over the results."),
        "op": (
            "",
            "`==` within `tol`, `<=`, `>=`, `parallel` (vectors, up to sign), `is` (booleans, strings, lists), `contains`.",
        ),
        "value": (
            "the quantity's",
            "The expected value: numbers or expressions over the robot's parameters and the inputs' variables.",
        ),
        "tol": ("the quantity's", "Absolute tolerance of `==` and `parallel`."),
        "note": ("", "Shown beside the check's result."),
    },
    "CommonOptions": {
        "outside_limits": (
            "",
            "Run configurations outside the joint limits (refused otherwise, naming the joint).",
        ),
    },
    "QInputs": {"q": ("rad or m", "The configuration, one value per joint.")},
    "NoInputs": {},
    "NoOptions": {"outside_limits": ("", "As for every kind.")},
    "SingularityOptions": {
        "outside_limits": ("", "As for every kind."),
        "tol": ("", "Relative rank tolerance: singular values below tol · σ_max count as zero."),
    },
    "ClosedFormInputs": {
        "p": ("m", "A tool position to solve for."),
        "q": ("rad or m", "A configuration whose tool point is solved for (instead of `p`)."),
        "q_hint": ("rad or m", "Sort the solutions by their distance from this configuration."),
    },
    "TargetSpec": {
        "q": ("rad or m", "The configuration whose lost direction is followed."),
        "offset": ("m", "How far along it the target lies."),
        "side": (
            "",
            "`inward` (towards the origin of DH frame 1), `outward`, or `reachable` (the side with a solution).",
        ),
    },
    "LinearJointLimitSpec": {
        "type": ("", "`linear_joint_limit`."),
        "coefficients": ("", "One per joint."),
        "lower": ("rad or m", "Lower bound of Σ coefficients · q."),
        "upper": ("rad or m", "Upper bound of Σ coefficients · q."),
        "name": ("", "The row's name."),
    },
    "HalfSpaceSpec": {
        "type": ("", "`half_space`."),
        "frame": (
            "",
            "The frame whose origin is kept on the allowed side (`tool`, or a name of `Robot.frame_names`).",
        ),
        "normal": ("", "Outward normal of the allowed side, world axes."),
        "offset": ("m", "normal · p_frame ≤ offset."),
        "name": ("", "The constraint's name."),
    },
    "IKInputs": {
        "p": ("m", "A tool position target."),
        "T": ("m", "A 4 × 4 tool pose target (pose IK)."),
        "target": ("", "A target along the lost direction of a (singular) configuration."),
        "q0": ("rad or m", "The start (default: the middle of the limits)."),
    },
    "IKOptions": {
        "outside_limits": ("", "As for every kind."),
        "tol": ("m", "Position tolerance."),
        "tol_rotation": ("rad", "Orientation tolerance of a pose target."),
        "constraints": ("", "Constraints added to the robot's own limits."),
        "solver": (
            "",
            "The QP solver: `auto`, `enumerate`, `active_set`, `qrqp`, `proxqp` or a qpsolvers name.",
        ),
        "use_closed_form": ("", "Restart from the closed-form solutions on a stall."),
        "restarts": ("", "Most restarts (≤ 1,000)."),
        "max_iterations": ("", "Most iterations per attempt."),
    },
    "CircleSpec": {
        "centre_q": ("rad or m", "The configuration whose tool point is the centre (see above)."),
        "radius": ("m", "Radius of the circle."),
        "normal": ("", "Normal of the circle's plane, world axes."),
        "period": ("s", "Time for one turn."),
        "offset": ("m", "Added to the centre."),
    },
    "TrackingInputs": {
        "q0": ("rad or m", "The start."),
        "circle": ("", "The circle of targets."),
        "duration": ("s", "Length of the run."),
        "dt": ("s", "Step period."),
    },
    "DIKOptions": {
        "outside_limits": ("", "As for every kind."),
        "constraints": ("", "Constraints added to the robot's own limits."),
        "solver": ("", "The step's QP solver (as for `ik_qp`)."),
        "gain": ("", "Fraction of the error corrected per step (0 < gain ≤ 1)."),
        "damping": ("m²", "Largest Chiaverini damping λ² (default: the solver's)."),
        "sigma_threshold": ("m", "σ_min below which the damping starts (default: the solver's)."),
        "escape": ("", "Step along the null motion at an exact singularity."),
    },
    "StaticsInputs": {
        "q": ("rad or m", "The configuration."),
        "F": ("N", "The force, world axes."),
    },
    "StaticsOptions": {
        "outside_limits": ("", "As for every kind."),
        "force_on": (
            "",
            "`environment`: F is what the tool applies, τ = Jᵀ F + g; `robot`: the sheet's contact form τ = g − Jᵀ F.",
        ),
        "weights": ("", "Weights of the force error's axes when saturated."),
        "gravity": ("", "Add g(q)."),
        "keep_direction": ("", "When saturated, scale the request (α F) instead of the nearest force."),
        "solver": ("", "`auto` (exact enumeration) or `proxqp`."),
    },
    "WallSpec": {
        "offset": ("m", "The wall's point, from the tool point at q0."),
        "normal": ("", "The wall's outward normal, world axes."),
        "stiffness": ("N/m", "Wall stiffness K."),
        "damping": ("N·s/m", "Wall damping."),
    },
    "HandSpec": {
        "stiffness": ("N/m", "The hand's stiffness."),
        "damping": ("N·s/m", "The hand's damping."),
        "push": ("m", "How far the hand's reference moves, world axes."),
        "push_time": ("s", "Time to move it."),
    },
    "ServoInputs": {
        "q0": ("rad", "The start."),
        "wall": ("", "The virtual wall."),
        "hand": ("", "The user's hand."),
        "duration": ("s", "Length of the run."),
    },
    "ServoOptions": {
        "outside_limits": ("", "As for every kind."),
        "torque_loop_gain": ("V/(N·m)", "k of u = k (τd − τmeasured)."),
        "encoder_counts": ("", "Counts per turn (none: exact encoders)."),
        "period": ("s", "Servo period."),
        "sweep": ("N/m", "Wall stiffnesses to sweep for the largest stable one."),
        "nominal_maximum": ("N/m", "The device's nominal stiffness, reported beside the sweep."),
    },
    "WorkspaceInputs": {
        "centre": ("m", "Centre of the sampled domain."),
        "samples": ("", "Random configurations (10 to 10⁶)."),
        "probes": ("m", "Points tested for reachability."),
        "boundary_q": ("rad or m", "Configurations whose tool points are tested as boundary points."),
        "boundary_step": ("m", "Step beyond and within a boundary point."),
    },
    "WorkspaceOptions": {
        "outside_limits": ("", "As for every kind."),
        "seed": ("", "Random seed of the samples."),
    },
    "SliceSpec": {
        "offset": ("m", "Centre of the slice from the tool point at q."),
        "axis_u": ("", "First axis of the slice, world axes."),
        "axis_v": ("", "Second axis."),
        "extent": ("m", "Half-width of the slice."),
        "resolution": ("", "Points per side (2 to 200)."),
    },
    "CapabilityInputs": {
        "q": ("rad or m", "The configuration."),
        "directions": ("", "Directions of `max_force` (normalised)."),
        "slice": ("", "A map of the isotropic force on a slice."),
    },
    "HapticShapeSpec": {
        "type": ("", "`plane`, `sphere`, `box`, `half_space`, `guidance_line` or `guidance_path`."),
        "name": ("", "The item's name."),
        "normal": ("", "Plane or half-space normal (world axes)."),
        "offset": ("m", "Plane or half-space point, from the start tool point."),
        "centre": ("m", "Sphere or box centre, from the start tool point."),
        "radius": ("m", "Sphere radius."),
        "half_sizes": ("m", "Box half sizes."),
        "point": ("m", "A point of a guidance line."),
        "direction": ("", "A guidance line's direction."),
        "points": ("m", "The waypoints of a guidance path."),
        "stiffness": ("N/m", "Contact stiffness."),
        "damping": ("N·s/m", "Contact damping."),
        "friction": ("", "Coulomb friction coefficient."),
        "max_force": ("N", "Largest force of a guidance fixture."),
    },
    "HapticHandSpec": {
        "mass": ("kg", "The hand's mass."),
        "stiffness": ("N/m", "The hand's stiffness."),
        "damping": ("N·s/m", "The hand's damping."),
        "path": ("s, m", "Waypoints [t, dx, dy, dz] of the hand's reference from the start tool point."),
    },
    "HapticInputs": {
        "q0": ("rad", "The start."),
        "scene": ("", "The shapes and fixtures."),
        "hand": ("", "The user's hand."),
        "duration": ("s", "Length of the run."),
    },
    "HapticOptions": {
        "outside_limits": ("", "As for every kind."),
        "rate": ("Hz", "Loop rate (1 to 20,000)."),
        "encoder_counts": ("", "Counts per turn (none: exact)."),
        "velocity_cutoff": ("Hz", "Low-pass cut-off of the speeds (none: raw differences)."),
        "substep": ("s", "Integration step of the simulated device (≤ 1 ms)."),
        "passivity": ("", "Run the passivity observer and controller."),
        "max_damping": ("N·s/m", "Cap of the passivity controller's damper."),
        "sweep": ("N/m", "Stiffnesses of a horizontal wall, with and without the controller."),
        "seconds": ("s", "Length of `toolkit haptics`' realtime run."),
    },
    # -- sweep files (toolkit/batch/sweep.py) --------------------------------------------------
    "SweepSpec": {
        "title": ("", "One line naming the sweep."),
        "robot": ("", "A bundled robot name, or a robot file's path relative to this file."),
        "params": ("SI", "Fixed overrides of the robot file's parameters."),
        "parameters": ("", "The swept ones, by name: a robot parameter, or `JOINT.lower` / `JOINT.upper`."),
        "criterion": ("", "What is measured for each design (larger is better)."),
        "samples": ("", "Configurations per design (`workspace_volume`, `gci`)."),
        "seed": ("", "Random seed of the samples."),
    },
    "RangeSpec": {
        "from": ("the parameter's", "First value (with `to` and `steps`)."),
        "to": ("the parameter's", "Last value."),
        "steps": ("", "Number of values, `from` to `to` inclusive (≤ 1,000)."),
        "values": ("the parameter's", "Explicit values (instead of `from`/`to`/`steps`)."),
    },
    "CriterionSpec": {
        "kind": ("", "`isotropic_force` [N], `workspace_volume` [m³] or `gci`."),
        "box": ("", "The box the isotropic force is taken over (`isotropic_force` only)."),
        "points": ("", "Grid points per edge of the box (≤ 100)."),
        "voxel": ("m", "Voxel edge (`workspace_volume`)."),
    },
    "BoxSpec": {
        "centre": ("m", "Centre of the box, world axes."),
        "half_sizes": ("m", "Half sizes along x, y, z."),
    },
}
