"""Facts about triangle meshes: which triangles have no area, whether a mesh is closed, its interior.

usd_io drops zero-area triangles and the tracer's packing drops them again (scenes built in code);
a closed mesh has an inside for the tracer's parity test and POV-Ray's ``inside_vector``; a mesh
gets one interior (IOR) in both renderers.
"""

from __future__ import annotations

import numpy as np

#: A triangle has zero area when |e1 x e2| <= ZERO_AREA * longest_edge^2 (relative, so scale-free).
ZERO_AREA = 1e-12


def zero_area(v: np.ndarray) -> np.ndarray:
    """(T,) mask of the zero-area triangles of v (T,3,3): collinear corners, repeated vertices, needles.
    Written out per component, in the order `tracer.meshpack` evaluates it, so both give the same mask."""
    v = np.asarray(v, dtype=np.float64)
    e0, e1, e2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0], v[:, 2] - v[:, 1]
    x0, y0, z0 = e0.T
    x1, y1, z1 = e1.T
    cx = y0 * z1 - z0 * y1
    cy = z0 * x1 - x0 * z1
    cz = x0 * y1 - y0 * x1
    area2 = np.sqrt(cx * cx + cy * cy + cz * cz)
    longest2 = np.maximum(np.maximum(_length2(e0), _length2(e1)), _length2(e2))
    return ~(area2 > ZERO_AREA * longest2)


def _length2(e: np.ndarray) -> np.ndarray:
    """(T,) squared lengths of edges e (T,3), summed x, y, z in that order."""
    x, y, z = e.T
    return x * x + y * y + z * z


def is_closed(v: np.ndarray) -> bool:
    """Whether triangles v (T,3,3) are watertight by position: every edge, its ends identified by exact
    position (not by vertex index: split vertices for normals or uvs do not open a seam), is used by an
    even number of triangles. That is what a parity test needs (the tracer's crossings, POV-Ray's
    ``inside_vector``): a ray then crosses the surface an odd number of times exactly from inside."""
    if len(v) == 0:
        return False
    pts = np.asarray(v, dtype=np.float64).reshape(-1, 3) + 0.0      # + 0.0: -0.0 and 0.0 are one position
    _, idx = np.unique(pts, axis=0, return_inverse=True)
    tri = idx.reshape(-1, 3)
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    _, counts = np.unique(np.sort(e, axis=1), axis=0, return_counts=True)
    return bool(np.all(counts % 2 == 0))


def interior_material(triangle_material: np.ndarray, transparent: np.ndarray) -> int:
    """The material whose interior (IOR, dispersion) a mesh gets: the lowest-numbered transparent
    material among its triangles' (`transparent`: (M,) mask), or -1 when none is. One interior per
    mesh, as POV-Ray gives one per object; the exporter warns when the mesh has several."""
    used = np.unique(np.asarray(triangle_material))
    glass = used[np.asarray(transparent)[used]]
    return int(glass[0]) if len(glass) else -1
