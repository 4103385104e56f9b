"""Inverse kinematics: the differential-IK step (one QP per step) and full IK."""

from .diffik import DifferentialIK, StepResult
from .solve import IKResult, solve_ik

__all__ = ["DifferentialIK", "IKResult", "StepResult", "solve_ik"]
