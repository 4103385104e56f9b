"""toolkit: IK, singularity handling and force control of small serial arms.

Built on Pinocchio, CasADi, ProxSuite, qpsolvers and meshcat. Start with
``toolkit.load_robot("phantom")``; see the README for a tour.
"""

from . import haptics
from .batch import IKBatchResult, solve_ik_batch
from .bundled import bundled_problems, bundled_robots
from .cache import CacheInfo, cache_info
from .consistency import ConsistencyReport, check_consistency
from .errors import (
    DeviceError,
    HapticFault,
    InputError,
    ProblemFileError,
    RobotFileError,
    SolverError,
    ToolkitError,
)
from .forces import ForceResult, allocate_force, contact_torques, gravity_compensation
from .haptics import ForceCapability, HapticLoop, SimulatedDevice, force_capability
from .ik import DifferentialIK, IKResult, StepResult, solve_ik
from .ik.limits import HalfSpace, JointLimits, LinearJointLimit, VelocityLimits
from .ik.tasks import OrientationTask, PoseTask, PositionTask, PostureTask
from .problem import Problem, ProblemResult, load_problem, run_problem
from .robot import Robot, load_robot
from .servo import ForceServo, Hand, MotorModel, VirtualWall, simulate_wall, sweep_wall_stiffness
from .singularity import SingularityReport, SingularSet, singular_set, singularity
from .viewer import Scene, show

__all__ = [
    "CacheInfo",
    "ConsistencyReport",
    "DeviceError",
    "DifferentialIK",
    "ForceCapability",
    "ForceResult",
    "ForceServo",
    "HalfSpace",
    "Hand",
    "HapticFault",
    "HapticLoop",
    "IKBatchResult",
    "IKResult",
    "InputError",
    "JointLimits",
    "LinearJointLimit",
    "MotorModel",
    "OrientationTask",
    "PoseTask",
    "PositionTask",
    "PostureTask",
    "Problem",
    "ProblemFileError",
    "ProblemResult",
    "Robot",
    "RobotFileError",
    "Scene",
    "SimulatedDevice",
    "SingularSet",
    "SingularityReport",
    "SolverError",
    "StepResult",
    "ToolkitError",
    "VelocityLimits",
    "VirtualWall",
    "allocate_force",
    "bundled_problems",
    "bundled_robots",
    "cache_info",
    "check_consistency",
    "contact_torques",
    "force_capability",
    "gravity_compensation",
    "haptics",
    "load_problem",
    "load_robot",
    "run_problem",
    "show",
    "simulate_wall",
    "singular_set",
    "singularity",
    "solve_ik",
    "solve_ik_batch",
    "sweep_wall_stiffness",
]
