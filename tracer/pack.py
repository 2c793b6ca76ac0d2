"""Scene -> the flat arrays the kernel reads (`Packed`), with the two-level BVH built.

Objects are the top level: every analytic shape and every mesh instance, each
with its object-to-world matrix and world bounds, under one BVH (the TLAS).
Each mesh prototype has its own BVH (a BLAS) over its triangles, stored once
however many instances draw it; triangles are reordered so that a BLAS leaf's
range is a range of triangle indices.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from tracer import bvh
from tracer.light_terms import light_terms
from tracer.material_terms import material_terms
from tracer.scene import BOX, CAPSULE, FRUSTUM, SPHERE, Scene

MESH_OBJECT = 4  # object kind of a mesh instance (analytic kinds are tracer.scene's)

Packed = namedtuple("Packed", [
    # objects (top level)
    "obj_kind", "obj_ref", "obj_params", "obj_xform", "obj_inv", "obj_material",
    "tlas_min", "tlas_max", "tlas_a", "tlas_n", "tlas_order",
    # triangles of all prototypes, concatenated; per-prototype offsets
    "tri_v", "tri_n", "tri_smooth", "tri_mat", "proto_tri_off", "proto_node_off",
    "blas_min", "blas_max", "blas_a", "blas_n",
    # materials (docs/shading.md coefficients)
    "m_albedo", "m_f0", "m_f90", "m_gloss", "m_ks", "m_exp", "m_opacity", "m_ior", "m_emission",
    "m_transparent",
    # lights
    "l_kind", "l_pos", "l_dir", "l_intensity", "l_irradiance", "l_fade",
    # camera: eye, right, up, forward (4,3) and focal, h_ap, v_ap, h_off, v_off, projection
    "cam_vecs", "cam_params",
])


def _object_bounds(kind: int, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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


def _world_bounds(xform: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World AABB of the object-space box [lo, hi] under `xform`, padded outward for rounding."""
    corners = np.array([[x, y, z, 1.0] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    w = corners @ xform.T
    wlo, whi = w[:, :3].min(axis=0), w[:, :3].max(axis=0)
    pad = 1e-12 * (np.abs(wlo) + np.abs(whi) + (whi - wlo)) + 1e-300
    return wlo - pad, whi + pad


def pack(scene: Scene) -> Packed:
    shapes, meshes = scene.shapes, scene.meshes
    kinds, refs, params, xf, inv, mats, blo, bhi = [], [], [], [], [], [], [], []
    for i in range(len(shapes)):
        k = int(shapes.kind[i])
        lo, hi = _object_bounds(k, shapes.params[i])
        wlo, whi = _world_bounds(shapes.xform[i], lo, hi)
        kinds.append(k), refs.append(i), params.append(shapes.params[i])
        xf.append(shapes.xform[i]), inv.append(shapes.inverse[i]), mats.append(int(shapes.material[i]))
        blo.append(wlo), bhi.append(whi)

    # prototypes: a BLAS each, triangles reordered into leaf order
    tri_v, tri_n, tri_s, tri_m = [], [], [], []
    proto_tri_off, proto_node_off = [], []
    bl_min, bl_max, bl_a, bl_n = [], [], [], []
    proto_bounds = []
    t_off = n_off = 0
    for proto in meshes.prototypes:
        v = proto.points[proto.triangles]                        # (T,3,3)
        tree = bvh.build(v.min(axis=1), v.max(axis=1))
        o = tree.order
        tri_v.append(v[o])
        tri_n.append(proto.corner_normals[o] if proto.smooth else np.zeros_like(v))
        tri_s.append(np.full(len(o), 1 if proto.smooth else 0, dtype=np.uint8))
        tri_m.append(proto.material[o])
        proto_tri_off.append(t_off), proto_node_off.append(n_off)
        bl_min.append(tree.node_min), bl_max.append(tree.node_max)
        bl_a.append(tree.node_a), bl_n.append(tree.node_n)
        proto_bounds.append((tree.node_min[0], tree.node_max[0]))
        t_off += len(o)
        n_off += len(tree.node_a)
    for j in range(len(meshes)):
        p = int(meshes.prototype[j])
        wlo, whi = _world_bounds(meshes.xform[j], *proto_bounds[p])
        kinds.append(MESH_OBJECT), refs.append(p), params.append(np.zeros(4))
        xf.append(meshes.xform[j]), inv.append(meshes.inverse[j]), mats.append(-1)
        blo.append(wlo), bhi.append(whi)

    n_obj = len(kinds)
    blo_a = np.array(blo).reshape(n_obj, 3)
    bhi_a = np.array(bhi).reshape(n_obj, 3)
    tlas = bvh.build(blo_a, bhi_a, max_leaf=2)

    def cat(parts, shape, dtype):
        return np.ascontiguousarray(np.concatenate(parts) if parts else np.zeros(shape, dtype=dtype), dtype=dtype)

    mt = material_terms(scene.materials)
    lt = light_terms(scene.lights)
    lights = scene.lights
    cam = scene.camera
    return Packed(
        obj_kind=np.array(kinds, dtype=np.int32), obj_ref=np.array(refs, dtype=np.int32),
        obj_params=np.array(params, dtype=np.float64).reshape(n_obj, 4),
        obj_xform=np.array(xf, dtype=np.float64).reshape(n_obj, 4, 4),
        obj_inv=np.array(inv, dtype=np.float64).reshape(n_obj, 4, 4),
        obj_material=np.array(mats, dtype=np.int32),
        tlas_min=tlas.node_min, tlas_max=tlas.node_max, tlas_a=tlas.node_a, tlas_n=tlas.node_n,
        tlas_order=tlas.order,
        tri_v=cat(tri_v, (0, 3, 3), np.float64), tri_n=cat(tri_n, (0, 3, 3), np.float64),
        tri_smooth=cat(tri_s, (0,), np.uint8), tri_mat=cat(tri_m, (0,), np.int32),
        proto_tri_off=np.array(proto_tri_off, dtype=np.int64),
        proto_node_off=np.array(proto_node_off, dtype=np.int64),
        blas_min=cat(bl_min, (0, 3), np.float64), blas_max=cat(bl_max, (0, 3), np.float64),
        blas_a=cat(bl_a, (0,), np.int32), blas_n=cat(bl_n, (0,), np.int32),
        m_albedo=mt.albedo, m_f0=mt.f0, m_f90=mt.f90, m_gloss=mt.gloss, m_ks=mt.highlight,
        m_exp=mt.exponent, m_opacity=mt.opacity, m_ior=mt.ior, m_emission=mt.emission,
        m_transparent=mt.transparent.astype(np.uint8),
        l_kind=lights.kind.copy(), l_pos=lights.position.copy(), l_dir=lights.direction.copy(),
        l_intensity=lt.intensity, l_irradiance=lt.irradiance, l_fade=lights.fade_distance.copy(),
        cam_vecs=np.array([cam.eye, cam.right, cam.up, cam.forward]),
        cam_params=np.array([cam.focal_length, cam.h_aperture, cam.v_aperture, cam.h_offset,
                             cam.v_offset, float(cam.projection)]),
    )
