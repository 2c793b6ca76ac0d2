"""World-space bounding boxes of shapes and mesh instances (transformed object-space boxes)."""

from __future__ import annotations

import numpy as np

from pov_export.materials import MaterialRef
from pov_export.meshes import mesh_interior
from tracer.scene import BOX, FRUSTUM, SPHERE, Scene


def _shape_local_bounds(kind: int, p) -> tuple[np.ndarray, np.ndarray]:
    if kind == SPHERE:
        h = np.full(3, p[0])
    elif kind == BOX:
        h = np.asarray(p[:3], dtype=np.float64)
    elif kind == FRUSTUM:
        r = max(p[0], p[1])
        h = np.array([r, r, p[2]])
    else:
        h = np.array([p[0], p[0], p[1] + p[0]])
    h = np.abs(h)
    return -h, h


def _corners(lo, hi) -> np.ndarray:
    return np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])


def _world_box(local_lo, local_hi, xform) -> tuple[np.ndarray, np.ndarray]:
    pts = (_corners(local_lo, local_hi) @ np.asarray(xform).T)[:, :3]
    return pts.min(axis=0), pts.max(axis=0)


def shape_boxes(scene: Scene) -> list[tuple[np.ndarray, np.ndarray]]:
    """World (lo, hi) of every analytic shape."""
    s = scene.shapes
    return [_world_box(*_shape_local_bounds(int(s.kind[i]), s.params[i]), s.xform[i]) for i in range(len(s))]


def instance_boxes(scene: Scene) -> list[tuple[np.ndarray, np.ndarray]]:
    """World (lo, hi) of every mesh instance."""
    m = scene.meshes
    local = [(p.points.min(axis=0), p.points.max(axis=0)) for p in m.prototypes]
    return [_world_box(*local[int(m.prototype[i])], m.xform[i]) for i in range(len(m))]


def scene_bounds(scene: Scene) -> tuple[np.ndarray, np.ndarray] | None:
    """World-space axis-aligned bounds of all geometry (transformed object-space boxes), None if empty."""
    boxes = shape_boxes(scene) + instance_boxes(scene)
    if not boxes:
        return None
    return np.min([b[0] for b in boxes], axis=0), np.max([b[1] for b in boxes], axis=0)


def overlapping_transparent(scene: Scene, materials: list[MaterialRef]) -> list[tuple[str, str]]:
    """(name, other name) for each transparent object whose bounds overlap another transparent one's."""
    s, m = scene.shapes, scene.meshes
    glassy_protos = [mesh_interior(p, materials) is not None for p in m.prototypes]
    glass = [(s.names[i], box) for i, box in enumerate(shape_boxes(scene)) if materials[int(s.material[i])].interior]
    glass += [(m.names[i], box) for i, box in enumerate(instance_boxes(scene)) if glassy_protos[int(m.prototype[i])]]
    if len(glass) < 2:
        return []
    lo = np.array([g[1][0] for g in glass])
    hi = np.array([g[1][1] for g in glass])
    overlap = np.all((lo[:, None] < hi[None]) & (lo[None] < hi[:, None]), axis=-1)
    np.fill_diagonal(overlap, False)
    return [(glass[i][0], glass[int(np.argmax(overlap[i]))][0]) for i in range(len(glass)) if overlap[i].any()]
