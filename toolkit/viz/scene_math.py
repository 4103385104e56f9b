"""Rotations and transforms that place meshcat shapes (numpy only, no meshcat): meshcat's
cylinders run along their local y axis, so a segment from a to b is a cylinder rotated by
:func:`align_y` and centred between them (:func:`segment_transform`). Shared by the scene, the
arm's, the problems', the haptics' and the collision shapes' drawing, below them all."""

from __future__ import annotations

import numpy as np


def align_y(direction: np.ndarray) -> np.ndarray:
    """A rotation (3 × 3) taking the y axis (meshcat cylinders' axis) to ``direction``."""
    y = np.array([0.0, 1.0, 0.0])
    d = direction / np.linalg.norm(direction)
    v, c = np.cross(y, d), float(y @ d)
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + K + K @ K / (1 + c)


def segment_transform(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The pose (4 × 4) of a y-axis cylinder from point a to point b [m]: centred between them,
    its axis along b − a (identity rotation for a zero-length segment)."""
    T = np.eye(4)
    if np.linalg.norm(b - a) > 1e-12:
        T[:3, :3] = align_y(b - a)
    T[:3, 3] = (a + b) / 2
    return T
