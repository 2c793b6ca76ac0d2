"""Axis-aligned bounds of shapes and meshes: object-space boxes and their world boxes.

Both renderers bound geometry the same way: the tracer's TLAS (padded outward for rounding) and
the exporter's scene box (exact: it places parallel lights and finds overlapping glass).
"""

from __future__ import annotations

import numpy as np

from tracer.scene import BOX, CAPSULE, FRUSTUM, SPHERE


def shape_bounds(kind: int, params) -> tuple[np.ndarray, np.ndarray]:
    """Object-space (lo, hi) of a canonical analytic shape (`tracer.scene`: centred, axis +Z)."""
    p = np.asarray(params, dtype=np.float64)
    if kind == SPHERE:
        h = np.array([p[0], p[0], p[0]])
    elif kind == BOX:
        h = p[:3].copy()
    elif kind == FRUSTUM:
        r = max(p[0], p[1])
        h = np.array([r, r, p[2]])
    elif kind == CAPSULE:
        h = np.array([p[0], p[0], p[1] + p[0]])
    else:
        raise ValueError(f"unknown shape kind {kind}")
    return -h, h


def triangle_bounds(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) of triangles v (T,3,3): the corners they use, not every point of the mesh."""
    corners = np.asarray(v, dtype=np.float64).reshape(-1, 3)
    return corners.min(axis=0), corners.max(axis=0)


def mesh_bounds(points: np.ndarray, triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) of the points `triangles` use: `triangle_bounds` of their corners, without gathering
    three corners per triangle (a 2 M-triangle mesh's 6 M)."""
    used = np.zeros(len(points), dtype=bool)
    used[np.asarray(triangles).ravel()] = True
    return triangle_bounds(np.asarray(points)[used])


def world_box(xform: np.ndarray, lo, hi) -> tuple[np.ndarray, np.ndarray]:
    """Exact world (lo, hi) of the object-space box [lo, hi] under the 4x4 `xform` (its 8 corners)."""
    corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    w = (corners @ np.asarray(xform, dtype=np.float64).T)[:, :3]
    return w.min(axis=0), w.max(axis=0)


def padded(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """[lo, hi] grown outward by 1e-12 of its magnitude: a box that still contains its contents after
    the rounding of the transform that made it (docs/robustness.md)."""
    pad = 1e-12 * (np.abs(lo) + np.abs(hi) + (hi - lo)) + 1e-300
    return lo - pad, hi + pad
