"""The per-step rows of a :class:`~toolkit.geometry.scene.CollisionScene` for the velocity damper
of :mod:`toolkit.ik.avoidance`: the closest pairs' distances, witness points and normals, and
the ends of capsules that lie along the other shape.

A capsule lying parallel to a face, a plane or another capsule has no single witness point: its
whole segment is (nearly) as close, coal returns one point of it, and the next step's rotation
may bring the other end closer at first order — faster than a row at the returned point says.
The distance to the segment is the least over its points of a convex function; where the
minimum is flat, it is at the ends too. So for each capsule of a close pair (not against a
sphere: there the witness is unique), each end whose height above the witness along the normal
is within ``reach`` (the detection distance) and whose own distance is within ``reach`` of the
pair's gets a row of its own: its end sphere's distance to the other shape (coal), witness
points and normal. Against another capsule, only when the two lie within ``reach`` of parallel
over their length. The rows go to the closest entries, ``k`` in all.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import coal
import numpy as np

from ..ik.pair_rows import unused_rows
from .scene import GJK_TOLERANCE

if TYPE_CHECKING:
    import pinocchio as pin

    from .scene import CollisionScene


@dataclass(frozen=True)
class End:
    """One end of a capsule of a pair: its side (0: a, 1: b), the capsule's geometry index, half
    its segment length and its radius [m], its end sphere, and the other shape's index and
    coal geometry."""

    side: int
    geometry: int
    half: float
    radius: float
    sphere: object
    other: int
    other_geometry: object


def capsule_ends(scene: CollisionScene) -> dict[int, list[End]]:
    """The capsule ends of each pair of ``scene`` (by pair index), built once per scene."""
    found = scene.__dict__.get("_ends")
    if found is not None:
        return found
    objects = scene.geometry_model.geometryObjects
    found = {}
    for k, (ia, ib) in enumerate(scene.indices):
        for side, (mine, other) in enumerate(((ia, ib), (ib, ia))):
            g, h = objects[mine].geometry, objects[other].geometry
            if isinstance(g, coal.Capsule) and g.halfLength > 0 and not isinstance(h, coal.Sphere):
                end = End(
                    side, mine, g.halfLength, g.radius, coal.Sphere(g.radius), other, objects[other].geometry
                )
                found.setdefault(k, []).append(end)
    scene.__dict__["_ends"] = found
    return found


def _transform(M: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(M.rotation, M.translation)


class _Query:
    """coal's request and result for the end spheres' queries (one per thread's state)."""

    def __init__(self) -> None:
        self.request = coal.DistanceRequest()
        self.request.gjk_tolerance = GJK_TOLERANCE
        self.request.enable_signed_distance = True
        self.result = coal.DistanceResult()


def _end_rows(state, end: End, row: list, reach: float) -> list[list]:
    """Rows of the ends of ``end``'s capsule that lie within ``reach`` of the witness along the
    normal and of the pair's distance (``row``: the pair's own row)."""
    placement, other_placement = state.geometry_data.oMg[end.geometry], state.geometry_data.oMg[end.other]
    if isinstance(end.other_geometry, coal.Capsule):  # crossing capsules: their ends rise fast
        spread = np.linalg.norm(np.cross(placement.rotation[:, 2], other_placement.rotation[:, 2]))
        if spread * end.half > reach:
            return []
    axis, centre = placement.rotation[:, 2] * end.half, placement.translation
    n = np.asarray(row[6:9]) * (1.0 if end.side == 0 else -1.0)  # outward from this capsule
    witness = np.asarray(row[0:3] if end.side == 0 else row[3:6]) - end.radius * n
    query = state.__dict__.setdefault("_query", _Query())
    other = _transform(other_placement)
    out = []
    for tip in (centre + axis, centre - axis):
        height = float((tip - witness) @ n)
        if height > reach or np.allclose(tip, witness, rtol=0, atol=1e-12):
            continue
        result = query.result
        result.clear()
        d = coal.distance(
            end.sphere, coal.Transform3s(np.eye(3), tip), end.other_geometry, other, query.request, result
        )
        if d - row[9] > reach:  # this end stays well behind the witness
            continue
        p_end, p_other, normal = result.getNearestPoint1(), result.getNearestPoint2(), result.normal
        if end.side == 0:
            out.append([*p_end.tolist(), *p_other.tolist(), *normal.tolist(), d, *row[10:13]])
        else:
            out.append([*p_other.tolist(), *p_end.tolist(), *(-normal).tolist(), d, *row[10:13]])
    return out


def fill(scene: CollisionScene, q: np.ndarray, out: np.ndarray, reach: float) -> int:
    """Write the rows at q into ``out`` (k, LIVE): the closest pairs' and their parallel
    capsule ends', the k closest of them, the rest unused. Returns the rows filled."""
    results = scene.query(q)
    state = scene.state()
    k, m = out.shape[0], len(results)
    chosen = range(m) if m <= k else sorted(range(m), key=[r.min_distance for r in results].__getitem__)[:k]
    ends = capsule_ends(scene)
    rows = []
    chains = scene.chain_rows
    for i in chosen:
        r = results[i]
        row = r.getNearestPoint1().tolist() + r.getNearestPoint2().tolist() + r.normal.tolist()
        row.append(r.min_distance)
        row.extend(chains[i])
        rows.append(row)
        if i in ends and r.min_distance < reach:
            for end in ends[i]:
                rows.extend(_end_rows(state, end, row, reach))
    if len(rows) > k:
        rows = sorted(rows, key=lambda row: row[9])[:k]
    if rows:
        out[: len(rows)] = rows
    if len(rows) < k:
        out[len(rows) :] = unused_rows(k - len(rows))
    return len(rows)
