"""World-space bounding boxes of shapes and mesh instances (the tracer's, `tracer.bounds`, unpadded)."""

from __future__ import annotations

import numpy as np

from pov_export.materials import MaterialRef
from pov_export.meshes import mesh_interior
from tracer.bounds import mesh_bounds, shape_bounds, world_box
from tracer.scene import Scene


def shape_boxes(scene: Scene) -> list[tuple[np.ndarray, np.ndarray]]:
    """World (lo, hi) of every analytic shape."""
    s = scene.shapes
    return [world_box(s.xform[i], *shape_bounds(int(s.kind[i]), s.params[i])) for i in range(len(s))]


def instance_boxes(scene: Scene) -> list[tuple[np.ndarray, np.ndarray]]:
    """World (lo, hi) of every mesh instance: its triangles' corners, as the tracer bounds it."""
    m = scene.meshes
    local = [mesh_bounds(p.points, p.triangles) for p in m.prototypes]
    return [world_box(m.xform[i], *local[int(m.prototype[i])]) for i in range(len(m))]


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
