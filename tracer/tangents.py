"""Tangent frames from texture coordinates, for tangent-space normal maps (docs/shading.md, Textures).

MikkTSpace's construction (Mikkelsen 2008, "Simulation of Wrinkled Surfaces Revisited", and the
reference mikktspace.c): per triangle, the directions of increasing s and t from its edges and uv
deltas; normalised, weighted by the corner's angle and summed over the corners that share a vertex,
its normal and its uv; then at each corner made orthogonal to the corner's normal (Gram-Schmidt),
with the bitangent's handedness kept as a sign: B = sign * (N x T). A triangle whose uvs are
degenerate (zero uv area) adds nothing. Plain numpy: `tracer.texture_data` calls it per mesh.
"""

from __future__ import annotations

import numpy as np

from tracer.scene import MAP_NORMAL, MeshPrototype, Scene


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return np.divide(v, n, out=np.zeros_like(v), where=n > 0)


def corner_normals(proto: MeshPrototype) -> np.ndarray:
    """(T,3,3) the shading normal at each corner: the mesh's own, else the face normal."""
    if proto.smooth:
        return _unit(np.asarray(proto.corner_normals))
    p = proto.points[proto.triangles]
    face = _unit(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]))
    return np.repeat(face[:, None, :], 3, axis=1)


def corner_tangents(proto: MeshPrototype) -> np.ndarray:
    """(T,3,6) object-space unit tangent T and bitangent B at each corner (zeros where undefined)."""
    p = proto.points[proto.triangles]                  # (T,3,3)
    uv = np.asarray(proto.corner_uvs)                  # (T,3,2)
    n = corner_normals(proto)
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    d1, d2 = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    det = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    ok = np.abs(det) > 0
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=ok)[:, None]
    face_t = _unit((e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * inv)
    face_b = _unit((e2 * d1[:, 0:1] - e1 * d2[:, 0:1]) * inv)
    # the angle of each corner: MikkTSpace's weight
    angle = np.zeros((len(p), 3))
    for c in range(3):
        a = _unit(p[:, (c + 1) % 3] - p[:, c])
        b = _unit(p[:, (c + 2) % 3] - p[:, c])
        angle[:, c] = np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0))
    # corners that share a vertex, its normal and its uv share one frame
    keys = np.concatenate([proto.triangles[:, :, None].astype(np.float64), n, uv], axis=2).reshape(-1, 6)
    _, group = np.unique(keys, axis=0, return_inverse=True)
    group = group.reshape(-1)
    w = (angle * ok[:, None]).reshape(-1, 1)
    sum_t = np.zeros((group.max() + 1, 3))
    sum_b = np.zeros_like(sum_t)
    np.add.at(sum_t, group, w * np.repeat(face_t, 3, axis=0))
    np.add.at(sum_b, group, w * np.repeat(face_b, 3, axis=0))
    t, b, nn = sum_t[group], sum_b[group], n.reshape(-1, 3)
    t = _unit(t - nn * np.sum(nn * t, axis=-1, keepdims=True))
    sign = np.where(np.sum(np.cross(nn, t) * b, axis=-1) < 0.0, -1.0, 1.0)[:, None]
    b = sign * np.cross(nn, t)
    return np.concatenate([t, b], axis=1).reshape(-1, 3, 6)


def world_tangents(scene: Scene, k: int) -> np.ndarray:
    """(T,3,6) prototype k's corner frames turned into the world by its first instance's linear part
    (tangents are directions: they transform with the matrix itself). The kernel knows a hit's
    triangle, not its instance: instances that rotate or shear a normal-mapped prototype differently
    share the first one's frames (docs/shading.md)."""
    frames = corner_tangents(scene.meshes.prototypes[k])
    first = np.flatnonzero(np.asarray(scene.meshes.prototype) == k)
    if len(first) == 0:
        return frames
    lin = np.asarray(scene.meshes.xform[first[0]])[:3, :3]
    t = _unit(frames[:, :, :3] @ lin.T)
    b = _unit(frames[:, :, 3:] @ lin.T)
    return np.concatenate([t, b], axis=2)


def frame_warnings(scene: Scene) -> list[str]:
    """One message per normal-mapped prototype whose drawn copies turn it differently (linear parts that
    differ beyond a uniform scale): they all shade with the first copy's tangent frames."""
    normal_mapped = scene.materials.maps[:, MAP_NORMAL] >= 0
    out = []
    for k, proto in enumerate(scene.meshes.prototypes):
        if not (len(proto.corner_uvs) and normal_mapped[np.unique(proto.material)].any()):
            continue
        lin = np.asarray(scene.meshes.xform)[np.asarray(scene.meshes.prototype) == k][:, :3, :3]
        if len(lin) < 2:
            continue
        unit = lin / np.cbrt(np.abs(np.linalg.det(lin)))[:, None, None]
        turned = int(np.sum(~np.all(np.isclose(unit, unit[0], rtol=0.0, atol=1e-9), axis=(1, 2))))
        if turned:
            out.append(f"mesh {proto.name}: {turned} of its {len(lin)} copies turn its normal-mapped surface "
                       "differently from the first; they are shaded with the first copy's tangents")
    return out
