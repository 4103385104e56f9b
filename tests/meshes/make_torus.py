"""Write ``torus.stl`` beside this file: the test mesh of the haptic ``Mesh`` (issue 23).

A torus of centre radius R = 40 mm and tube radius r = 15 mm about the z axis, 24 × 12 quads
cut in 576 triangles, faces anticlockwise seen from outside, as a binary STL. Made here, under
this repository's MIT licence. Run: ``python tests/meshes/make_torus.py``.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

R, TUBE, AROUND, ACROSS = 0.04, 0.015, 24, 12


def torus(
    radius: float = R, tube: float = TUBE, around: int = AROUND, across: int = ACROSS
) -> tuple[np.ndarray, np.ndarray]:
    """(vertices (around·across, 3) [m], faces (2·around·across, 3)), outward winding."""
    u = np.linspace(0.0, 2 * np.pi, around, endpoint=False)
    v = np.linspace(0.0, 2 * np.pi, across, endpoint=False)
    U, V = np.meshgrid(u, v, indexing="ij")
    ring = radius + tube * np.cos(V)
    vertices = np.stack([ring * np.cos(U), ring * np.sin(U), tube * np.sin(V)], axis=-1).reshape(-1, 3)
    faces = []
    for i in range(around):
        for j in range(across):
            a, b = i * across + j, ((i + 1) % around) * across + j
            c, d = ((i + 1) % around) * across + (j + 1) % across, i * across + (j + 1) % across
            faces += [[a, b, c], [a, c, d]]
    return vertices, np.array(faces)


def write_stl(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    """A binary STL: an 80-byte header, the count, then per face its normal and corners (float32)."""
    with open(path, "wb") as out:
        out.write(b"toolkit test torus (tests/meshes/make_torus.py)".ljust(80, b" "))
        out.write(struct.pack("<I", len(faces)))
        for face in faces:
            a, b, c = vertices[face]
            n = np.cross(b - a, c - a)
            n /= np.linalg.norm(n)
            out.write(struct.pack("<12fH", *n, *a, *b, *c, 0))


if __name__ == "__main__":
    write_stl(Path(__file__).with_name("torus.stl"), *torus())
