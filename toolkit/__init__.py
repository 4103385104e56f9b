"""toolkit: IK, singularity handling and force control of small serial arms."""

from .errors import InputError, ProblemFileError, RobotFileError, SolverError, ToolkitError
from .consistency import ConsistencyReport, check_consistency
from .robot import Robot, load_robot

__all__ = sorted([
    "ConsistencyReport", "InputError", "ProblemFileError", "Robot", "RobotFileError", "SolverError", "ToolkitError",
    "check_consistency", "load_robot",
])
