"""Batch forms of the hot calls, in-process on threads or on a Dask ``distributed`` cluster.

========================  ==========================================================
module                    what
========================  ==========================================================
``chunks``                compiled CasADi maps over chunks, per-thread buffers, ordered
                          thread pools, the memory budget
``payload``               the robot as text and numbers, rebuilt on workers
``distribute``            the same chunk tasks on threads or on a Dask cluster
``kinematics``            tool points, Jacobians, gravity over (N, dof) arrays
``dexterity``             σ, σ_min, manipulability, σ_min/σ_max; the GCI
``capability``            isotropic force and the largest force along a direction
``workspace``             streaming workspace maps (voxels), memory bounded
``ik``                    ``solve_ik_batch``
``sweep``                 design sweeps from YAML files (``toolkit sweep FILE``)
========================  ==========================================================
"""

from .capability import capability_map, isotropic_forces, max_forces
from .dexterity import dexterity_map, gci
from .distribute import dask_client
from .ik import STATUS_NAMES, IKBatchResult, solve_ik_batch
from .kinematics import gravities, jacobians, kinematics_batch, positions
from .payload import RobotPayload, payload_of, robot_from
from .workspace import WorkspaceMap, workspace_map

__all__ = [
    "STATUS_NAMES",
    "IKBatchResult",
    "RobotPayload",
    "WorkspaceMap",
    "capability_map",
    "dask_client",
    "dexterity_map",
    "gci",
    "gravities",
    "isotropic_forces",
    "jacobians",
    "kinematics_batch",
    "max_forces",
    "payload_of",
    "positions",
    "robot_from",
    "solve_ik_batch",
    "workspace_map",
]
