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
from tracer.bounds import padded, shape_bounds, triangle_bounds, world_box
from tracer.inside import inside_shape
from tracer.light_terms import light_terms
from tracer.cutouts import cutout_record
from tracer.material_terms import cut_everywhere, material_terms
from tracer.meshpack import gather_rows, kept_boxes
from tracer.scene import MAP_OPACITY
from tracer.tangents import frame_warnings
from tracer.meshfacts import ZERO_AREA, interior_material, is_closed  # noqa: F401  (ZERO_AREA: re-exported)
from tracer.scene import PERSPECTIVE, Scene

MESH_OBJECT = 4  # object kind of a mesh instance (analytic kinds are tracer.scene's)
#: Deepest nesting of transparent objects a ray keeps track of (the kernel's IOR stack).
MAX_MEDIA = 8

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
    # cut-outs with an opacity map (`tracer.cutouts.CutOuts`), or None
    "cut",
])

#: The transparent objects containing the camera rays' origins: K sets (outermost first) of object ids
#: (K, MAX_MEDIA) and their iors, their sizes (K,), and which set each sample uses (H*n, W*n), or
#: (1, 1) when every sample uses set 0. Kept out of `Packed`: the kernel passes Packed by value to
#: every traversal, and each field there costs (4 more fields were 5 % of the demo's trace time).
CameraMedia = namedtuple("CameraMedia", "media mior nmedia map")


def _world_bounds(xform: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World AABB of the object-space box [lo, hi] under `xform`, padded outward for rounding."""
    return padded(*world_box(xform, lo, hi))


def per_packed_triangle(scene: Scene, packed: Packed, sources: list | None, data, shape: tuple):
    """Per-triangle data of the prototypes in packed (BVH) order: (values (T, *shape) float64, has (T,) uint8).

    data(proto, src) gives prototype `proto`'s values for its triangles `src`, or None when it has
    none (zeros, has 0). sources: what `pack(..., sources=...)` recorded (recomputed if None). An empty
    scene gets one zero row, so the kernel's arrays are never empty.
    """
    if sources is None:
        sources = []
        pack(scene, None, sources)
    parts, has = [], []
    for proto, src in zip(scene.meshes.prototypes, sources):
        values = data(proto, src)
        parts.append(np.zeros((len(src), *shape)) if values is None else values)
        has.append(np.full(len(src), values is not None, dtype=np.uint8))
    n_tri = len(packed.tri_v)
    out = np.concatenate(parts) if parts else np.zeros((0, *shape))
    flags = np.concatenate(has) if has else np.zeros(0, dtype=np.uint8)
    if len(out) != n_tri:
        raise ValueError(f"{len(out)} triangles of per-triangle data for {n_tri} packed triangles (stale sources?)")
    if n_tri == 0:
        out, flags = np.zeros((1, *shape)), np.zeros(1, dtype=np.uint8)
    return np.ascontiguousarray(out, dtype=np.float64), np.ascontiguousarray(flags)


def pack(scene: Scene, warnings: list | None = None, sources: list | None = None) -> Packed:
    """The kernel's arrays for `scene`. Degenerate triangles are dropped (the BVH never sees them);
    if `warnings` is a list, one message per mesh that lost triangles is appended to it.
    If `sources` is a list, one (T_k,) array per prototype is appended to it: the prototype's own
    triangle index of each packed triangle, in packed order (per-triangle data of effects, e.g.
    texture coordinates, follows the BVH's reordering through it).
    Cut-outs whose constant opacity is below their threshold (`material_terms.cut_everywhere`) are not
    packed where no opacity map applies: analytic shapes, triangles without uvs or without a map."""
    shapes, meshes = scene.shapes, scene.meshes
    gone = cut_everywhere(scene.materials)
    mapped = scene.materials.maps[:, MAP_OPACITY] >= 0
    sources = [] if sources is None else sources
    kinds, refs, params, xf, inv, mats, blo, bhi = [], [], [], [], [], [], [], []
    for i in range(len(shapes)):
        if gone[int(shapes.material[i])]:
            continue
        k = int(shapes.kind[i])
        lo, hi = shape_bounds(k, shapes.params[i])
        wlo, whi = _world_bounds(shapes.xform[i], lo, hi)
        kinds.append(k), refs.append(i), params.append(shapes.params[i])
        xf.append(shapes.xform[i]), inv.append(shapes.inverse[i]), mats.append(int(shapes.material[i]))
        blo.append(wlo), bhi.append(whi)

    # prototypes: a BLAS each, triangles reordered into leaf order (every tree built, and its boxes
    # freed, before the triangle rows are made: the rows then reuse the boxes' memory)
    trees, kepts = [], []
    for proto in meshes.prototypes:
        dropped = (gone & ~(mapped & (len(proto.corner_uvs) > 0))).astype(np.uint8)
        rows, kept, zero = kept_boxes(proto.points, proto.triangles, proto.material, dropped)
        if zero and warnings is not None:
            warnings.append(f"mesh {proto.name}: {zero} zero-area triangle(s) dropped"
                            + (" (nothing left: not drawn)" if not len(kept) else ""))
        tree = bvh.build_rows(rows) if len(kept) else None
        del rows
        trees.append(tree)
        kepts.append(kept)
    n_tri = sum(len(kept) for kept in kepts)
    tri_v, tri_n = np.empty((n_tri, 3, 3)), np.zeros((n_tri, 3, 3))
    tri_s, tri_m = np.empty(n_tri, dtype=np.uint8), np.empty(n_tri, dtype=np.int32)
    proto_tri_off, proto_node_off = [], []
    bl_min, bl_max, bl_a, bl_n = [], [], [], []
    proto_bounds = []
    t_off = n_off = 0
    for proto, tree, kept in zip(meshes.prototypes, trees, kepts):
        proto_tri_off.append(t_off), proto_node_off.append(n_off)
        if tree is None:
            sources.append(np.zeros(0, dtype=np.int64))
            proto_bounds.append(None)
            continue
        end = t_off + len(kept)
        sources.append(gather_rows(proto, kept, tree.order, tri_v, tri_n, tri_m, t_off))
        tri_s[t_off:end] = 1 if proto.smooth else 0
        bl_min.append(tree.node_min), bl_max.append(tree.node_max)
        bl_a.append(tree.node_a), bl_n.append(tree.node_n)
        proto_bounds.append((tree.node_min[0], tree.node_max[0]))      # the root: every kept triangle's corners
        t_off = end
        n_off += len(tree.node_a)
    for j in range(len(meshes)):
        p = int(meshes.prototype[j])
        if proto_bounds[p] is None:
            continue                     # every triangle was degenerate
        wlo, whi = _world_bounds(meshes.xform[j], *proto_bounds[p])
        kinds.append(MESH_OBJECT), refs.append(p), params.append(np.zeros(4))
        xf.append(meshes.xform[j]), inv.append(meshes.inverse[j]), mats.append(-1)
        blo.append(wlo), bhi.append(whi)

    n_obj = len(kinds)
    blo_a = np.array(blo).reshape(n_obj, 3)
    bhi_a = np.array(bhi).reshape(n_obj, 3)
    tlas = bvh.build(blo_a, bhi_a, max_leaf=1)

    def cat(parts, shape, dtype):
        one = parts[0] if len(parts) == 1 else np.concatenate(parts) if parts else np.zeros(shape, dtype=dtype)
        return np.ascontiguousarray(one, dtype=dtype)

    mt = material_terms(scene.materials)
    lt = light_terms(scene.lights)
    lights = scene.lights
    cam = scene.camera
    packed = Packed(
        obj_kind=np.array(kinds, dtype=np.int32), obj_ref=np.array(refs, dtype=np.int32),
        obj_params=np.array(params, dtype=np.float64).reshape(n_obj, 4),
        obj_xform=np.array(xf, dtype=np.float64).reshape(n_obj, 4, 4),
        obj_inv=np.array(inv, dtype=np.float64).reshape(n_obj, 4, 4),
        obj_material=np.array(mats, dtype=np.int32),
        tlas_min=tlas.node_min, tlas_max=tlas.node_max, tlas_a=tlas.node_a, tlas_n=tlas.node_n,
        tlas_order=tlas.order,
        tri_v=tri_v, tri_n=tri_n, tri_smooth=tri_s, tri_mat=tri_m,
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
        cut=None,
    )
    if warnings is not None:
        warnings.extend(frame_warnings(scene))
    return packed._replace(cut=cutout_record(scene, packed.tri_mat, sources))


# -- transparent objects around the camera -------------------------------------------------

def _triangles(P: Packed, proto: int) -> slice:
    """Prototype `proto`'s range of packed triangles."""
    end = P.proto_tri_off[proto + 1] if proto + 1 < len(P.proto_tri_off) else len(P.tri_v)
    return slice(int(P.proto_tri_off[proto]), int(end))


def transparent_materials(P: Packed) -> list[tuple[int, int]]:
    """(object id, material) of every object with a transparent material (a mesh: its interior material,
    `tracer.meshfacts.interior_material`, as POV-Ray's export gives it)."""
    out = []
    for obj in range(len(P.obj_kind)):
        if P.obj_kind[obj] == MESH_OBJECT:
            p = int(P.obj_ref[obj])
            mat = interior_material(P.tri_mat[_triangles(P, p)], P.m_transparent > 0)
            if mat >= 0:
                out.append((obj, mat))
        elif P.m_transparent[P.obj_material[obj]]:
            out.append((obj, int(P.obj_material[obj])))
    return out


def transparent_objects(P: Packed) -> list[tuple[int, float]]:
    """(object id, ior) of every object with a transparent material (a mesh: its interior material's)."""
    return [(obj, float(P.m_ior[mat])) for obj, mat in transparent_materials(P)]


#: Directions of the parity rays (irrational-looking, so they miss edges and vertices of ordinary meshes).
_PARITY_DIRS = np.array([[0.5773502691896257, 0.5773502691896258, 0.5773502691896258],
                         [-0.2672612419124244, 0.8017837257372732, -0.5345224838248488],
                         [0.8728715609439696, -0.2182178902359924, 0.4364357804719848]])
_PARITY_DIRS = _PARITY_DIRS + np.array([[1.3e-3, -2.9e-3, 0.7e-3], [3.1e-3, 1.7e-3, -2.3e-3],
                                        [-1.1e-3, 2.3e-3, 1.9e-3]])


def inside_object(P: Packed, obj: int, points: np.ndarray, closed_cache: dict | None = None) -> np.ndarray:
    """(N,) whether world points (N,3) are strictly inside object `obj`: the implicit inside test of an
    analytic shape in object space; for a mesh, the parity of crossings along three rays (majority),
    and only if the mesh is closed (an open mesh contains nothing)."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if P.obj_kind[obj] != MESH_OBJECT:
        return inside_shape(int(P.obj_kind[obj]), P.obj_params[obj], P.obj_inv[obj], points)
    proto = int(P.obj_ref[obj])
    cache = {} if closed_cache is None else closed_cache
    if proto not in cache:
        cache[proto] = is_closed(P.tri_v[_triangles(P, proto)])
    if not cache[proto]:
        return np.zeros(len(points), dtype=bool)
    from tracer.trace import count_crossings   # (trace imports this module)
    odd = np.zeros(len(points), dtype=np.int64)
    for d in _PARITY_DIRS:
        odd += count_crossings(P, obj, points, d / np.linalg.norm(d)) % 2
    return odd >= 2


def containing(P: Packed, point) -> list[tuple[int, float]]:
    """The transparent objects (id, ior) that contain the world point, outermost (largest) first."""
    found = [(obj, ior) for obj, ior in transparent_objects(P) if inside_object(P, obj, point)[0]]
    return sorted(found, key=lambda o: -_volume(P, o[0]))


def _object_world_bounds(P: Packed, obj: int) -> tuple[np.ndarray, np.ndarray]:
    if P.obj_kind[obj] == MESH_OBJECT:
        proto = int(P.obj_ref[obj])
        lo, hi = triangle_bounds(P.tri_v[_triangles(P, proto)])
    else:
        lo, hi = shape_bounds(int(P.obj_kind[obj]), P.obj_params[obj])
    return _world_bounds(P.obj_xform[obj], lo, hi)


def _volume(P: Packed, obj: int) -> float:
    """World bounding-box volume of an object (orders nested media, outermost first)."""
    wlo, whi = _object_world_bounds(P, obj)
    return float(np.prod(whi - wlo))


def no_camera_media() -> CameraMedia:
    """Camera rays that start outside every object."""
    return CameraMedia(np.zeros((1, MAX_MEDIA)), np.ones((1, MAX_MEDIA)), np.zeros(1, dtype=np.int64),
                       np.zeros((1, 1), dtype=np.int32))


def camera_media(P: Packed, scene: Scene) -> CameraMedia:
    """The transparent objects that contain each camera ray's origin (POV-Ray's camera-ray container
    state). Perspective: the eye. Orthographic: every sample origin on the film, with one set per
    sample only if they differ."""
    candidates = transparent_objects(P)
    out = no_camera_media()
    if not candidates:
        return out
    cam, s = scene.camera, scene.settings
    if cam.projection == PERSPECTIVE:
        origins = cam.eye.reshape(1, 3)
    else:
        n = s.samples_per_axis
        x = np.arange(s.width)[None, :, None]
        i = np.arange(n)[None, None, :]
        x0 = ((x + (i + 0.5) / n) / s.width - 0.5).reshape(1, -1)            # (1, W*n)
        y = np.arange(s.height)[:, None, None]
        j = np.arange(n)[None, :, None]
        y0 = (0.5 - (y + (j + 0.5) / n) / s.height).reshape(-1, 1)          # (H*n, 1)
        sx = cam.h_offset + x0 * cam.h_aperture
        sy = cam.v_offset + y0 * cam.v_aperture
        origins = np.stack([cam.eye[k] + cam.right[k] * sx + cam.up[k] * sy for k in range(3)], axis=-1)
        origins = origins.reshape(-1, 3)
    order = sorted(candidates, key=lambda o: -_volume(P, o[0]))
    inside = np.zeros((len(origins), len(order)), dtype=bool)
    cache = {}
    for k, (obj, _) in enumerate(order):
        wlo, whi = _object_world_bounds(P, obj)     # prefilter by the object's world bounds
        near = np.flatnonzero(np.all((origins >= wlo) & (origins <= whi), axis=1))
        if len(near):
            inside[near, k] = inside_object(P, obj, origins[near], cache)
    if not inside.any():
        return out
    sets, index = np.unique(inside, axis=0, return_inverse=True)
    k_sets = len(sets)
    media = np.zeros((k_sets, MAX_MEDIA))
    mior = np.ones((k_sets, MAX_MEDIA))
    nmed = np.zeros(k_sets, dtype=np.int64)
    for r, row in enumerate(sets):
        ids = [order[c] for c in np.flatnonzero(row)][:MAX_MEDIA]
        nmed[r] = len(ids)
        for c, (obj, ior) in enumerate(ids):
            media[r, c] = obj
            mior[r, c] = ior
    if k_sets == 1:
        cam_map = np.zeros((1, 1), dtype=np.int32)
    else:
        cam_map = np.ascontiguousarray(index.reshape(s.height * s.samples_per_axis, -1).astype(np.int32))
    return CameraMedia(media, mior, nmed, cam_map)
