"""Streaming workspace maps: reached voxels of configurations drawn in chunks, memory bounded.

:func:`workspace_map` draws configurations uniformly within the joint limits (those outside
the robot file's coupled limits dropped), chunk k from ``numpy.random.default_rng([seed, k])``,
so the same (seed, chunk) gives the same samples in-process and on any Dask worker. Each chunk's
tool points go to a grid of cubic voxels covering a ball that holds every tool point (:func:`reach_ball`);
a chunk returns only the voxels it reached (their indices, counts, and optionally the best σ_min
there), which are added into the grid in chunk order. Nothing of size ``samples`` is ever held:
at most ``window`` chunks in flight plus the grid, checked against ``memory_budget``.

The volume is the occupied voxels' count × voxel³ [m³]: it converges from below as samples
grow (voxels not yet hit) and over-counts the boundary by up to one voxel layer.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..progress import Progress
from ..robot import Robot
from ..validation import as_count, as_positive
from .chunks import MAX_ITEMS, as_budget, as_workers, chunk_counts
from .dexterity import dexterity_rows, uniform_configurations
from .distribute import run_tasks
from .kinematics import evaluate_rows

BYTES_PER_SAMPLE = 8 * 40
"""Bytes a chunk holds per sample while it is processed (q, p, J, voxel indices, σ) [B]."""
MAX_VOXELS = 10**9


@dataclass
class WorkspaceMap:
    """The voxels a robot's tool point reaches.

    Attributes:
        origin: The grid's lowest corner [m, world].
        voxel: Edge of a voxel [m].
        shape: Voxels along x, y, z.
        counts: Samples per voxel, ``shape``.
        sigma_min: The largest σ_min [m/rad] seen in each voxel (0 where none), or None.
        samples: Configurations drawn.
        kept: Those within the coupled limits (the ones mapped).
        volume: Occupied voxels × voxel³ [m³].
        lower, upper: Corners of the box of the tool points reached [m].
        peak_bytes: The most bytes the chunks in flight and the grid could hold [B].
    """

    origin: np.ndarray
    voxel: float
    shape: tuple[int, int, int]
    counts: np.ndarray
    sigma_min: np.ndarray | None
    samples: int
    kept: int
    volume: float
    lower: np.ndarray
    upper: np.ndarray
    peak_bytes: int

    def centres(self) -> np.ndarray:
        """Centres of the occupied voxels, (k, 3) [m]."""
        idx = np.argwhere(self.counts > 0)
        return self.origin + (idx + 0.5) * self.voxel

    def __str__(self) -> str:
        return (
            f"workspace: {self.kept:,} of {self.samples:,} samples, "
            f"{int((self.counts > 0).sum()):,} voxels of {self.voxel * 1e3:.3g} mm, "
            f"volume {self.volume * 1e6:.5g} cm³, box "
            f"{np.array2string(self.lower, precision=4)} .. {np.array2string(self.upper, precision=4)} m"
        )


def reach_ball(robot: Robot) -> tuple[np.ndarray, float]:
    """A ball holding every tool point: about the base frame's origin, of radius the sum of the
    chain's joint offsets, the tool's offset and the prismatic strokes [m] (any chain, DH or URDF)."""
    desc = robot.description
    offsets = [j.placement.matrix[:3, 3] for j in desc.joints] + [desc.tool_placement.matrix[:3, 3]]
    strokes = sum(max(abs(j.lower), abs(j.upper)) for j in desc.joints if not j.revolute)
    radius = float(sum(np.linalg.norm(t) for t in offsets) + strokes)
    return np.asarray(desc.base, dtype=float)[:3, 3].copy(), max(radius, 1e-3)


def _workspace_task(
    robot: Robot, count: int, seed: int, index: int, grid: tuple, dexterity: bool, compiled: bool
) -> tuple:
    origin, voxel, shape = grid
    q = uniform_configurations(robot, count, seed, index)
    names = ("position", "jacobian") if dexterity else ("position",)
    out = (
        evaluate_rows(robot, names, q, compiled)
        if len(q)
        else [np.zeros((0, 3)), np.zeros((0, 3, robot.dof))]
    )
    p = out[0]
    cells = np.clip(np.floor((p - origin) / voxel).astype(np.int64), 0, np.asarray(shape) - 1)
    flat = (cells[:, 0] * shape[1] + cells[:, 1]) * shape[2] + cells[:, 2]
    ids, inverse = np.unique(flat, return_inverse=True)
    counts = np.bincount(inverse, minlength=len(ids))
    best = None
    if dexterity:
        best = np.zeros(len(ids))
        np.maximum.at(best, inverse, dexterity_rows(out[1])["sigma_min"])
    low = p.min(axis=0) if len(p) else np.full(3, np.inf)
    high = p.max(axis=0) if len(p) else np.full(3, -np.inf)
    return ids, counts, best, low, high, len(q)


def workspace_map(
    robot: Robot,
    samples: int = 1_000_000,
    *,
    voxel: float = 0.005,
    seed: int = 0,
    chunk: int = 65_536,
    dexterity: bool = False,
    memory_budget: int | None = None,
    workers: int | None = None,
    client: object = None,
    compiled: bool = True,
    progress: Progress | None = None,
) -> WorkspaceMap:
    """The voxels reached by ``samples`` random configurations, streamed in chunks.

    Args:
        robot: The arm.
        samples: Configurations drawn, at most 10⁹.
        voxel: Voxel edge [m].
        seed: Seed of the draws (chunk k draws from ``default_rng([seed, k])``).
        chunk: Samples per task (the samples depend on it: keep it to repeat a map).
        dexterity: Also keep the best σ_min per voxel (an SVD per sample: slower).
        memory_budget: Bytes the grid and the chunks in flight may hold [B] (default 512 MiB).
        workers: In-process threads (default: one per core).
        client: None, a ``distributed.Client``, a scheduler address or ``"local"``.
        compiled: Compile the maps to C when a compiler exists.
        progress: Called with (chunks done, chunks) after each chunk.

    Raises:
        InputError: for a bad argument, or a grid and chunk that do not fit the budget (the
            message gives the sizes).
    """
    samples = as_count(samples, "samples", minimum=1, maximum=MAX_ITEMS)
    voxel = as_positive(voxel, "voxel")
    chunk = as_count(chunk, "chunk", minimum=1, maximum=10**7)
    seed = as_count(seed, "seed", maximum=2**63 - 1)
    workers = as_workers(workers)
    g = _Grid.of(robot, voxel, dexterity, min(chunk, samples), as_budget(memory_budget), workers)
    sizes = chunk_counts(samples, chunk)
    results = run_tasks(
        robot,
        _workspace_task,
        len(sizes),
        lambda k: (sizes[k], seed, k, (g.origin, voxel, g.shape), dexterity, compiled),
        client=client,
        workers=workers,
        window=g.window,
        progress=progress,
    )
    counts, best, lower, upper, kept = _accumulate(results, g.cells, dexterity)
    return WorkspaceMap(
        origin=g.origin,
        voxel=voxel,
        shape=g.shape,
        counts=counts.reshape(g.shape),
        sigma_min=None if best is None else best.reshape(g.shape),
        samples=samples,
        kept=kept,
        volume=int(np.count_nonzero(counts)) * voxel**3,
        lower=lower,
        upper=upper,
        peak_bytes=int(g.grid_bytes + g.window * g.task_bytes),
    )


@dataclass(frozen=True)
class _Grid:
    """The voxel grid over the reach ball and how many chunks may be in flight within the budget."""

    origin: np.ndarray
    shape: tuple[int, int, int]
    cells: int
    grid_bytes: int
    task_bytes: int
    window: int

    @classmethod
    def of(cls, robot: Robot, voxel: float, dexterity: bool, chunk: int, budget: int, workers: int) -> _Grid:
        centre, radius = reach_ball(robot)
        n_side = int(math.ceil((2 * radius + voxel) / voxel))
        if n_side**3 > MAX_VOXELS:
            raise InputError(
                f"{n_side**3:,} voxels: more than {MAX_VOXELS:,}; use a larger voxel", field="voxel"
            )
        grid_bytes = n_side**3 * (16 if dexterity else 8)
        task_bytes = chunk * BYTES_PER_SAMPLE
        room = budget - grid_bytes
        if room < task_bytes:
            raise InputError(
                f"a grid of {grid_bytes / 2**20:,.1f} MiB and a chunk of {task_bytes / 2**20:,.1f} MiB "
                f"do not fit the memory budget of {budget / 2**20:,.0f} MiB: use a larger voxel, "
                "a smaller chunk or a larger memory_budget",
                field="memory_budget",
            )
        window = int(max(1, min(2 * workers, room // task_bytes)))
        return cls(centre - radius - voxel / 2, (n_side,) * 3, n_side**3, grid_bytes, task_bytes, window)


def _accumulate(results: Iterable[tuple], cells: int, dexterity: bool):
    """The chunks' voxel counts (and best σ_min) summed into the grid: (counts, best or None,
    lower and upper corners of the points reached, points kept)."""
    counts_grid = np.zeros(cells, dtype=np.int64)
    best_grid = np.zeros(cells) if dexterity else None
    lower, upper = np.full(3, np.inf), np.full(3, -np.inf)
    kept = 0
    for ids, counts, best, low, high, n in results:
        counts_grid[ids] += counts
        if best_grid is not None:
            best_grid[ids] = np.maximum(best_grid[ids], best)
        lower, upper = np.minimum(lower, low), np.maximum(upper, high)
        kept += n
    return counts_grid, best_grid, lower, upper, kept
