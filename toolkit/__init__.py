"""toolkit: IK, singularity handling and force control of small serial arms.

Built on Pinocchio, CasADi, ProxSuite, qpsolvers and meshcat. Start with
``toolkit.load_robot("phantom")``; the documentation (``docs/``, built by ``make docs``)
has the tutorials and the reference. "The sheet" in the docstrings is the exercise sheet the
toolkit began from (two arms, the PHANTOM and an RRPR): ``docs/tutorials/sheet.md`` gives its
questions, its formulas and where the code corrects them.
"""

import importlib
import importlib.util

from .bundled import bundled_problems, bundled_robots
from .cache import CacheInfo, cache_info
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
from .ik import DifferentialIK, IKResult, StepResult, solve_ik
from .ik.avoidance import CollisionAvoidance
from .ik.limits import HalfSpace, JointLimits, LinearJointLimit, VelocityLimits
from .ik.tasks import OrientationTask, PoseTask, PositionTask, PostureTask
from .robot import Robot, load_robot
from .singularity import SingularityReport, singularity

_LAZY = {
    # imported on first use, so that ``import toolkit`` loads no SymPy, matplotlib, meshcat, Dask
    # or pydantic (measured in benchmarks/bench_startup.py, checked in tests/test_api.py)
    "ForceCapability": ("toolkit.haptics", "ForceCapability"),
    "HapticLoop": ("toolkit.haptics", "HapticLoop"),
    "SimulatedDevice": ("toolkit.haptics", "SimulatedDevice"),
    "force_capability": ("toolkit.haptics", "force_capability"),
    "IKBatchResult": ("toolkit.batch", "IKBatchResult"),
    "solve_ik_batch": ("toolkit.batch", "solve_ik_batch"),
    "ConsistencyReport": ("toolkit.consistency", "ConsistencyReport"),
    "check_consistency": ("toolkit.consistency", "check_consistency"),
    "Problem": ("toolkit.problem", "Problem"),
    "ProblemResult": ("toolkit.problem", "ProblemResult"),
    "load_problem": ("toolkit.problem", "load_problem"),
    "run_problem": ("toolkit.problem", "run_problem"),
    "SingularSet": ("toolkit.singular_sets", "SingularSet"),
    "singular_set": ("toolkit.singular_sets", "singular_set"),
    "Scene": ("toolkit.viz.scene", "Scene"),
    "show": ("toolkit.viz.robot_drawing", "show"),
}


def __getattr__(name: str):
    """The names of ``_LAZY`` and the submodules, imported when first asked for (PEP 562)."""
    if name in _LAZY:
        module, attribute = _LAZY[name]
    elif not name.startswith("_") and importlib.util.find_spec(f"{__name__}.{name}") is not None:
        module, attribute = f"{__name__}.{name}", None
    else:
        raise AttributeError(f"module 'toolkit' has no attribute {name!r}")
    value = importlib.import_module(module)
    if attribute is not None:
        value = getattr(value, attribute)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__all__ = [
    "CacheInfo",
    "CollisionAvoidance",
    "ConsistencyReport",
    "DeviceError",
    "DifferentialIK",
    "ForceCapability",
    "ForceResult",
    "HalfSpace",
    "HapticFault",
    "HapticLoop",
    "IKBatchResult",
    "IKResult",
    "InputError",
    "JointLimits",
    "LinearJointLimit",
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
    "singular_set",
    "singularity",
    "solve_ik",
    "solve_ik_batch",
]
