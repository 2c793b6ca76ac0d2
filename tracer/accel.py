"""The kernel's geometry record and its two ray queries: closest hit, and shadow visibility (any hit).

`Geometry` (made once per frame by `geometry_record` from `tracer.pack.Packed`), five plain arrays:

  nodes (N, 8) int32    one 32-byte BVH node a row: float32 bounds lo xyz, hi xyz (their bit patterns)
                        and two links. Internal node: (left child, 0), right child = left + 1; leaf:
                        (first, count), TLAS leaves indexing `order`, BLAS leaves indexing triangles.
                        The TLAS comes first (root 0), then every prototype's BLAS, indices absolute.
                        Bounds are rounded outward from the float64 build, so each stored box contains
                        the exact one: a ray that meets the exact box meets the stored one, and the
                        robustness of docs/robustness.md holds (culling loosens by one float32 ulp).
  order (n,) int32      object ids of the TLAS leaves' ranges
  inst  (n, 32) float64 per object: world-to-object 3x4 rows [0:12], object-to-world [12:24],
                        shape params [24:28], kind [28], BLAS root node [29] (-1: analytic shape),
                        material [30] (-1: per triangle), shift flag [31] (1: both 3x3 parts are
                        exactly the identity, a translation only: `moved_point` skips the products)
  tri_v (T, 9) float64  triangle vertices, in BLAS leaf order
  tri_s (T, 11) float64 corner normals [0:9], smooth flag [9], material [10]

Why so few arrays: Numba passes every array member of a record as its own 7-9 machine words, and a
call costs about 8 ns per array passed (measured: 30 arrays 663 ns, 2 arrays 426 ns for one body),
so the first kernel, which passed 39 arrays to every traversal, spent most of its time in calls.

Traversal reads bounds as float64 and tests in float64 (the slab test of `tracer.bvh`, without
branches: `node_entry`), near child first, with a short stack of (node, entry distance) so that a
popped node farther than the best hit is skipped. Shadow rays use an any-hit walk, also near child
first, that stops at the first opaque surface; only a path through transparent surfaces falls back
to the exact closest-hit walk that multiplies (1 - opacity) over every crossing, in order. TLAS
leaves hold one object each (`tracer.pack`). No function here allocates or takes an array view per
ray: rows are read by index.
"""

from collections import namedtuple

import numpy as np
from numba import njit

from tracer.borrow import borrowed, f32_bits, keep_alive
from tracer.bvh import SLAB_SCALE
from tracer.columns import M_OPACITY, M_TRANSPARENT
from tracer.cutouts import CutOuts, cut_out, cut_record
from tracer.geometry_rows import blas_rows, node_rows, shading_rows
from tracer.threads import run_pieces
from tracer.intersect import (INF, component, hit_box, hit_capsule, hit_frustum, hit_sphere, point_on_ray,
                              ray_shear, shape_surface_of, watertight_sheared)
from tracer.scene import BOX, CAPSULE, FRUSTUM, SPHERE
from tracer.vec import HOT, JIT, normalize3

#: Object kind of a mesh instance (analytic kinds are tracer.scene's).
MESH_OBJECT = 4
#: Traversal stack entries (the build's depth bound, `tracer.bvh.MAX_DEPTH`, needs at most 62).
STACK = 64
#: Most surfaces a shadow ray passes through before it is taken as blocked.
MAX_SHADOW_CROSSINGS = 64
#: Columns of `inst` and `tri_s`.
I_INV, I_XF, I_PARAMS, I_KIND, I_ROOT, I_MAT, I_SHIFT, I_COLS = 0, 12, 24, 28, 29, 30, 31, 32
T_NORMALS, T_SMOOTH, T_MAT, T_COLS = 0, 9, 10, 11

Geometry = namedtuple("Geometry", "nodes order inst tri_v tri_s")
#: The geometry of a scene with mapped cut-outs: `Geometry` and `tracer.cutouts.CutOuts`' arrays, flat
#: (so `tracer.borrow` borrows every one); the traversal skips the hits `cutouts.cut_out` cuts.
GeometryCut = namedtuple("GeometryCut", Geometry._fields + CutOuts._fields)


# -- the record from the packed scene (plain numpy) --------------------------------------------

def outward_float32(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """float32 bounds that contain the float64 boxes [lo, hi] (rounded down / up; beyond float32's
    range a bound is infinite, which still contains the box)."""
    with np.errstate(over="ignore"):
        lo32 = lo.astype(np.float32)
        hi32 = hi.astype(np.float32)
    down = lo32.astype(np.float64) > lo
    up = hi32.astype(np.float64) < hi
    lo32[down] = np.nextafter(lo32[down], np.float32(-np.inf))
    hi32[up] = np.nextafter(hi32[up], np.float32(np.inf))
    return lo32, hi32


def _rows34(m: np.ndarray) -> np.ndarray:
    """(n, 4, 4) matrices -> (n, 12) rows of their top 3x4 block."""
    return m[:, :3, :].reshape(len(m), 12)


def geometry_record(P) -> Geometry:
    """The `Geometry` of a `tracer.pack.Packed`: the TLAS and every BLAS in one node table (its rows
    and the triangles' shading rows filled by `tracer.geometry_rows`)."""
    n_tl = len(P.tlas_a)
    nodes = np.zeros((n_tl + len(P.blas_a), 8), dtype=np.int32)
    bounds = nodes.view(np.float32)
    node_rows(P.tlas_min, P.tlas_max, P.tlas_a, P.tlas_n, bounds, nodes, 0, 0, 0, 0, n_tl)
    run_pieces(lambda s, e: blas_rows(P.blas_min, P.blas_max, P.blas_a, P.blas_n, bounds, nodes, n_tl,
                                      P.proto_tri_off, P.proto_node_off, s, e), len(P.blas_a))
    n_obj = len(P.obj_kind)
    inst = np.zeros((n_obj, I_COLS))
    inst[:, I_INV:I_INV + 12] = _rows34(P.obj_inv)
    inst[:, I_XF:I_XF + 12] = _rows34(P.obj_xform)
    inst[:, I_PARAMS:I_PARAMS + 4] = P.obj_params
    inst[:, I_KIND] = P.obj_kind
    mesh = P.obj_kind == MESH_OBJECT
    inst[:, I_ROOT] = -1
    inst[mesh, I_ROOT] = P.proto_node_off[P.obj_ref[mesh]] + n_tl
    inst[:, I_MAT] = P.obj_material
    eye = np.eye(3)
    inst[:, I_SHIFT] = np.all(P.obj_inv[:, :3, :3] == eye, axis=(1, 2)) & np.all(P.obj_xform[:, :3, :3] == eye,
                                                                                  axis=(1, 2))
    n_tri = len(P.tri_v)
    tri_s = np.empty((n_tri, T_COLS))
    run_pieces(lambda s, e: shading_rows(P.tri_n, P.tri_smooth, P.tri_mat, s, e, tri_s), n_tri)
    G = Geometry(nodes=nodes, order=np.ascontiguousarray(P.tlas_order, dtype=np.int32), inst=inst,
                 tri_v=np.ascontiguousarray(P.tri_v.reshape(n_tri, 9), dtype=np.float64), tri_s=tri_s)
    return G if P.cut is None else GeometryCut(*G, *P.cut)


@njit(**JIT)
def new_traversal_stack():
    """Per-thread traversal scratch: (2 STACK, 2) float64 rows of (node, entry distance); the lower
    half for the TLAS walk, the upper half for a BLAS walk inside it."""
    return np.empty((2 * STACK, 2))


# -- the pieces of a walk ----------------------------------------------------------------------

@njit(inline="always", **JIT)
def near_columns(ix, iy, iz):
    """The node columns of the near bound per axis for a ray of inverse direction i: 0 (lo) where the
    ray goes up the axis, 3 (hi) where it goes down; the far bound is in column 3 - near."""
    return (3 if ix < 0.0 else 0), (3 if iy < 0.0 else 0), (3 if iz < 0.0 else 0)


@njit(inline="always", **JIT)
def node_entry(nodes, i, ox, oy, oz, ix, iy, iz, cx, cy, cz, tmax):
    """Entry distance of the ray into node i's box within [0, tmax], or INF: the slab test of
    `tracer.bvh.slab` on the node's float32 bounds (conservative, inclusive, NaN-safe), without
    branches: the near and far bounds are picked by the direction's signs (`near_columns`), so no
    swap is needed, and a NaN end (0 * inf: the origin on a slab plane, the direction in it) fails
    its comparison and leaves [tn, tf] as it was, while the other end of that axis is then an
    infinity on the side that narrows nothing: the same intervals as `tracer.bvh.slab_axis`."""
    tn = 0.0
    tf = tmax
    a = (f32_bits(nodes[i, cx]) - ox) * ix
    b = (f32_bits(nodes[i, 3 - cx]) - ox) * ix * SLAB_SCALE
    tn = a if a > tn else tn
    tf = b if b < tf else tf
    a = (f32_bits(nodes[i, 1 + cy]) - oy) * iy
    b = (f32_bits(nodes[i, 4 - cy]) - oy) * iy * SLAB_SCALE
    tn = a if a > tn else tn
    tf = b if b < tf else tf
    a = (f32_bits(nodes[i, 2 + cz]) - oz) * iz
    b = (f32_bits(nodes[i, 5 - cz]) - oz) * iz * SLAB_SCALE
    tn = a if a > tn else tn
    tf = b if b < tf else tf
    if tn <= tf:
        return tn
    return INF


@njit(inline="always", **JIT)
def xform_row(m, k, c, x, y, z, w):
    """The 3x4 matrix stored at columns [c, c + 12) of row k of m, applied to (x, y, z, w)."""
    return (m[k, c] * x + m[k, c + 1] * y + m[k, c + 2] * z + m[k, c + 3] * w,
            m[k, c + 4] * x + m[k, c + 5] * y + m[k, c + 6] * z + m[k, c + 7] * w,
            m[k, c + 8] * x + m[k, c + 9] * y + m[k, c + 10] * z + m[k, c + 11] * w)


@njit(inline="always", **JIT)
def moved_point(inst, obj, c, shift, x, y, z):
    """The point (x, y, z) through object obj's 3x4 matrix at columns [c, c + 12) of inst (I_INV: world
    to object, I_XF: back). For a translation only (`shift`, the object's `I_SHIFT` flag) that is its
    last column added: 1 x + 0 y + 0 z + c is x + c, the same number but for the sign of a zero (which
    no test of a ray reads), without the 9 multiplies and 6 adds."""
    if shift:
        return x + inst[obj, c + 3], y + inst[obj, c + 7], z + inst[obj, c + 11]
    return xform_row(inst, obj, c, x, y, z, 1.0)


@njit(inline="always", **JIT)
def to_object(inst, obj, ox, oy, oz, dx, dy, dz):
    """The world ray (o, d) in object obj's space; a translation only (`I_SHIFT`) keeps the direction
    (`moved_point`): 18 multiplies and 15 adds fewer an object a ray visits."""
    shift = inst[obj, I_SHIFT] > 0.0
    lox, loy, loz = moved_point(inst, obj, I_INV, shift, ox, oy, oz)
    if shift:
        return lox, loy, loz, dx, dy, dz
    ldx, ldy, ldz = xform_row(inst, obj, I_INV, dx, dy, dz, 0.0)
    return lox, loy, loz, ldx, ldy, ldz


@njit(inline="always", **JIT)
def normal_to_world(inst, obj, shift, x, y, z):
    """An object-space normal in world space, not normalised: the inverse transpose (inv is world to
    object), or the normal itself for a translation only (`moved_point`)."""
    if shift:
        return x, y, z
    return (inst[obj, 0] * x + inst[obj, 4] * y + inst[obj, 8] * z,
            inst[obj, 1] * x + inst[obj, 5] * y + inst[obj, 9] * z,
            inst[obj, 2] * x + inst[obj, 6] * y + inst[obj, 10] * z)


@njit(inline="always", **JIT)
def hit_triangle_row(v, tri, ox, oy, oz, kx, ky, kz, sx, sy, sz, tmin, tmax):
    """`tracer.intersect.watertight_bounded` on row `tri` of v (T, 9): (t, b1, b2, delta_t), t = INF
    for a miss (callers that need no bound drop delta_t, and the compiler with it). The permuted
    coordinates are loaded by column (v[tri, 3 j + kx]) rather than all nine loaded and each picked
    by `component`'s compare-and-select (27 of them a triangle); unsigned columns, so Numba adds no
    negative-index wrap-around to the nine loads. The same values, so the same bits."""
    ux, uy, uz = np.uint64(kx), np.uint64(ky), np.uint64(kz)
    okx, oky, okz = component(ox, oy, oz, kx), component(ox, oy, oz, ky), component(ox, oy, oz, kz)
    return watertight_sheared(v[tri, ux] - okx, v[tri, uy] - oky, v[tri, uz] - okz,
                              v[tri, _U3 + ux] - okx, v[tri, _U3 + uy] - oky, v[tri, _U3 + uz] - okz,
                              v[tri, _U6 + ux] - okx, v[tri, _U6 + uy] - oky, v[tri, _U6 + uz] - okz,
                              sx, sy, sz, tmin, tmax)


#: Column offsets of a triangle row's second and third vertex, unsigned (`hit_triangle_row`).
_U3, _U6 = np.uint64(3), np.uint64(6)


@njit(inline="always", **JIT)
def hit_shape_row(kind, inst, obj, ox, oy, oz, dx, dy, dz, tmin, tmax):
    """`tracer.intersect.hit_shape` for the analytic shape of object `obj`, its params read by index.
    Inlined into the two walks (a dispatch to the shapes' own functions: no compile time measured,
    3-5 % less trace time with `surface` inlined too)."""
    p = I_PARAMS
    if kind == SPHERE:
        return hit_sphere(ox, oy, oz, dx, dy, dz, inst[obj, p], tmin, tmax)
    if kind == BOX:
        return hit_box(ox, oy, oz, dx, dy, dz, inst[obj, p], inst[obj, p + 1], inst[obj, p + 2], tmin, tmax)
    if kind == FRUSTUM:
        return hit_frustum(ox, oy, oz, dx, dy, dz, inst[obj, p], inst[obj, p + 1], inst[obj, p + 2], tmin, tmax)
    if kind == CAPSULE:
        return hit_capsule(ox, oy, oz, dx, dy, dz, inst[obj, p], inst[obj, p + 1], tmin, tmax)
    return INF, -1


@njit(inline="always", **JIT)
def _inv(d):
    return 1.0 / d   # +-inf for a zero component (error_model numpy); the slab test copes


# -- closest hit --------------------------------------------------------------------------------

@njit(inline="always", **JIT)
def _pop(stack, sp, base, tbest):
    """Pop to the next node whose entry distance is within tbest: (node or -1, new sp)."""
    while sp > base:
        sp -= 1
        if stack[sp, 1] <= tbest:
            return int(stack[sp, 0]), sp
    return -1, sp


@njit(inline="always", **JIT)
def _descend(nodes, stack, sp, base, left, ox, oy, oz, ix, iy, iz, cx, cy, cz, tbest):
    """Step from an internal node into its nearer child the ray enters, pushing the farther one with
    its entry distance; with neither entered, pop: (next node or -1, new sp)."""
    tl = node_entry(nodes, left, ox, oy, oz, ix, iy, iz, cx, cy, cz, tbest)
    tr = node_entry(nodes, left + 1, ox, oy, oz, ix, iy, iz, cx, cy, cz, tbest)
    if tl != INF and tr != INF:
        near, far, tfar = (left, left + 1, tr) if tl <= tr else (left + 1, left, tl)
        stack[sp, 0] = far
        stack[sp, 1] = tfar
        return near, sp + 1
    if tl != INF:
        return left, sp
    if tr != INF:
        return left + 1, sp
    return _pop(stack, sp, base, tbest)


@njit(inline="always", **JIT)
def blas_closest(nodes, tri_v, cut, root, ox, oy, oz, dx, dy, dz, tmin, tbest, stack):
    """Closest triangle under BLAS node `root` for an object-space ray: (t, triangle, b1, b2, delta_t),
    delta_t the test's bound on the error of t (`tracer.intersect.watertight_bounded`; `surface`
    places the hit with it), the hits `cut` cuts out skipped (`tracer.cutouts.cut_record`: None
    without cut-outs). Near child first; uses stack rows [STACK, 2 STACK). Inlined into its one
    caller, `closest_hit`: a call per mesh instance visited costs more than the walk of a small mesh."""
    kx, ky, kz, sx, sy, sz = ray_shear(dx, dy, dz)
    ix, iy, iz = _inv(dx), _inv(dy), _inv(dz)
    cx, cy, cz = near_columns(ix, iy, iz)
    best = -1
    bu = 0.0
    bv = 0.0
    bdt = INF
    node = root
    if node_entry(nodes, node, ox, oy, oz, ix, iy, iz, cx, cy, cz, tbest) == INF:
        return tbest, -1, 0.0, 0.0, INF
    sp = STACK
    while node >= 0:
        cnt = nodes[node, 7]
        if cnt > 0:
            first = nodes[node, 6]
            for tri in range(first, first + cnt):
                t, b1, b2, dt = hit_triangle_row(tri_v, tri, ox, oy, oz, kx, ky, kz, sx, sy, sz, tmin, tbest)
                if t < tbest and not cut_out(cut, tri, b1, b2):
                    tbest = t
                    best = tri
                    bu = b1
                    bv = b2
                    bdt = dt
            node, sp = _pop(stack, sp, STACK, tbest)
            continue
        node, sp = _descend(nodes, stack, sp, STACK, nodes[node, 6], ox, oy, oz, ix, iy, iz, cx, cy, cz, tbest)
    return tbest, best, bu, bv, bdt


@njit(**HOT)
def closest_hit(G, ox, oy, oz, dx, dy, dz, tmin, tmax, stack):
    """Closest hit along the world ray in (tmin, tmax): (t, object, part_or_triangle, b1, b2, delta_t);
    object -1 = miss; delta_t bounds the error of a triangle hit's t (INF for an analytic shape).
    Mesh instances move the ray into object space (unnormalised direction, so t is shared) and walk
    their prototype's BLAS. `stack`: `new_traversal_stack()` scratch."""
    nodes, order, inst = G.nodes, G.order, G.inst
    best_t = tmax
    best_obj = -1
    best_part = -1
    bu = 0.0
    bv = 0.0
    bdt = INF
    if inst.shape[0] == 0:
        return INF, -1, -1, 0.0, 0.0, INF
    ix, iy, iz = _inv(dx), _inv(dy), _inv(dz)
    cx, cy, cz = near_columns(ix, iy, iz)
    node = 0
    if node_entry(nodes, 0, ox, oy, oz, ix, iy, iz, cx, cy, cz, best_t) == INF:
        node = -1
    sp = 0
    while node >= 0:
        cnt = nodes[node, 7]
        if cnt > 0:
            first = nodes[node, 6]
            for k in range(first, first + cnt):
                obj = order[k]
                lox, loy, loz, ldx, ldy, ldz = to_object(inst, obj, ox, oy, oz, dx, dy, dz)
                kind = int(inst[obj, I_KIND])
                if kind == MESH_OBJECT:
                    t, tri, b1, b2, dt = blas_closest(nodes, G.tri_v, cut_record(G), int(inst[obj, I_ROOT]), lox,
                                                      loy, loz, ldx, ldy, ldz, tmin, best_t, stack)
                    if tri >= 0 and t < best_t:
                        best_t, best_obj, best_part, bu, bv, bdt = t, obj, tri, b1, b2, dt
                else:
                    t, part = hit_shape_row(kind, inst, obj, lox, loy, loz, ldx, ldy, ldz, tmin, best_t)
                    if t < best_t:
                        best_t, best_obj, best_part, bdt = t, obj, part, INF
            node, sp = _pop(stack, sp, 0, best_t)
            continue
        node, sp = _descend(nodes, stack, sp, 0, nodes[node, 6], ox, oy, oz, ix, iy, iz, cx, cy, cz, best_t)
    if best_obj < 0:
        return INF, -1, -1, 0.0, 0.0, INF
    return best_t, best_obj, best_part, bu, bv, bdt


# -- shadow rays: any hit --------------------------------------------------------------------------

@njit(inline="always", **JIT)
def _transparent(mats, m):
    """Whether material m transmits."""
    return mats[m, M_TRANSPARENT] > 0.0


@njit(inline="always", **JIT)
def _next_leaf(nodes, stack, sp, base, node, ox, oy, oz, ix, iy, iz, cx, cy, cz, tmax):
    """The any-hit walk's next leaf the ray enters within tmax, from `node` (a node the ray enters, or
    -1 to pop one from stack rows [base, sp)): near child first, as the closest-hit walk goes
    (`_descend`), so the nearer child stays in a register instead of a round trip through the
    stack: (leaf or -1 when none is left, sp)."""
    if node < 0:
        node, sp = _pop(stack, sp, base, tmax)
    while node >= 0:
        if nodes[node, 7] > 0:
            return node, sp
        node, sp = _descend(nodes, stack, sp, base, nodes[node, 6], ox, oy, oz, ix, iy, iz, cx, cy, cz, tmax)
    return -1, sp


@njit(inline="always", **JIT)
def _blas_any(nodes, tri_v, tri_s, cut, mats, root, ox, oy, oz, dx, dy, dz, tmax, stack):
    """Any triangle under `root` in (0, tmax), the hits `cut` cuts out skipped: 2 = an opaque one (stop),
    1 = only transparent ones met, 0 = none. Uses stack rows [STACK, 2 STACK). Inlined into its one
    caller, `occlusion` (with the inlined `shadow_transmittance`: about 11 % less trace time on a
    soft-shadow scene over a mesh floor, 2.5 s more compile time for a kernel)."""
    kx, ky, kz, sx, sy, sz = ray_shear(dx, dy, dz)
    ix, iy, iz = _inv(dx), _inv(dy), _inv(dz)
    cx, cy, cz = near_columns(ix, iy, iz)
    seen = 0
    node = root if node_entry(nodes, root, ox, oy, oz, ix, iy, iz, cx, cy, cz, tmax) != INF else -1
    sp = STACK
    while True:
        node, sp = _next_leaf(nodes, stack, sp, STACK, node, ox, oy, oz, ix, iy, iz, cx, cy, cz, tmax)
        if node < 0:
            return seen
        first = nodes[node, 6]
        for tri in range(first, first + nodes[node, 7]):
            t, b1, b2, _ = hit_triangle_row(tri_v, tri, ox, oy, oz, kx, ky, kz, sx, sy, sz, 0.0, tmax)
            if t < INF and not cut_out(cut, tri, b1, b2):
                if not _transparent(mats, int(tri_s[tri, T_MAT])):
                    return 2
                seen = 1
        node = -1


@njit(**HOT)
def occlusion(G, mats, ox, oy, oz, dx, dy, dz, tmax, stack):
    """What the segment (0, tmax) of the ray meets: 2 = an opaque surface (the walk stops there),
    1 = transparent surfaces only, 0 = nothing."""
    nodes, order, inst = G.nodes, G.order, G.inst
    if inst.shape[0] == 0:
        return 0
    ix, iy, iz = _inv(dx), _inv(dy), _inv(dz)
    cx, cy, cz = near_columns(ix, iy, iz)
    seen = 0
    node = 0 if node_entry(nodes, 0, ox, oy, oz, ix, iy, iz, cx, cy, cz, tmax) != INF else -1
    sp = 0
    while True:
        node, sp = _next_leaf(nodes, stack, sp, 0, node, ox, oy, oz, ix, iy, iz, cx, cy, cz, tmax)
        if node < 0:
            return seen
        first = nodes[node, 6]
        for k in range(first, first + nodes[node, 7]):
            obj = order[k]
            lox, loy, loz, ldx, ldy, ldz = to_object(inst, obj, ox, oy, oz, dx, dy, dz)
            kind = int(inst[obj, I_KIND])
            if kind == MESH_OBJECT:
                r = _blas_any(nodes, G.tri_v, G.tri_s, cut_record(G), mats, int(inst[obj, I_ROOT]), lox, loy, loz,
                              ldx, ldy, ldz, tmax, stack)
            else:
                t, _ = hit_shape_row(kind, inst, obj, lox, loy, loz, ldx, ldy, ldz, 0.0, tmax)
                r = 0 if t == INF else (1 if _transparent(mats, int(inst[obj, I_MAT])) else 2)
            if r == 2:
                return 2
            seen = max(seen, r)
        node = -1


@njit(inline="always", **JIT)
def shadow_transmittance(G, mats, ox, oy, oz, dx, dy, dz, tmax, stack):
    """Fraction of light that crosses the segment (0, tmax): 0 at the first opaque surface (any-hit
    walk), 1 when nothing is in the way, else (`transparent_crossings`) the product of (1 - opacity)
    over every surface crossed. Inlined, so that a shadow ray costs its callers one call, not two
    (a call passes each array of its records: the 6-11 % of trace time this saved on the demo and
    a soft-shadow scene), while the rare walk behind transparent surfaces stays one function."""
    seen = occlusion(G, mats, ox, oy, oz, dx, dy, dz, tmax, stack)
    if seen == 0:
        return 1.0
    if seen == 2:
        return 0.0
    return transparent_crossings(G, mats, ox, oy, oz, dx, dy, dz, tmax, stack)


@njit(**HOT)
def transparent_crossings(G, mats, ox, oy, oz, dx, dy, dz, tmax, stack):
    """The product of (1 - opacity) over every surface the segment (0, tmax) crosses, found in order
    by closest hits, each spawned again on the far side of the last; 0 at an opaque one."""
    trans = 1.0
    for _ in range(MAX_SHADOW_CROSSINGS):
        t, obj, part, b1, b2, dt = closest_hit(G, ox, oy, oz, dx, dy, dz, 0.0, tmax, stack)
        if obj < 0:
            return trans
        px, py, pz, gx, gy, gz, _, _, _, mat, err = surface(G, obj, part, b1, b2, ox, oy, oz, dx, dy, dz, t, dt)
        trans *= 1.0 - mats[mat, M_OPACITY]
        if trans <= 0.0:
            return 0.0
        side = 1.0 if gx * dx + gy * dy + gz * dz >= 0.0 else -1.0
        ox, oy, oz = offset_point(px, py, pz, gx, gy, gz, err, side)
        tmax = tmax - t
    return 0.0


# -- the surface at a hit ------------------------------------------------------------------------

#: Relative spawn offset: 1024 float64 ulps (2^-43 = 1.1e-13) of the point's error scale. Measured
#: (tests/hard_cases, random shapes and needle triangles under transforms of scale ratio 1e10,
#: sizes 1e-4 ... 1e6 at 1e7 from the origin): no self-hit down to 4.5 ulps (1e-15), self-hits at
#: 0.45 ulps (1e-16), so this is a margin of about 200 (docs/robustness.md, "Spawn offsets").
OFFSET = 2.0 ** -43


@njit(inline="always", **JIT)
def offset_point(px, py, pz, gx, gy, gz, err, side):
    """The point moved to `side` (+1/-1) of the geometric normal g by OFFSET * err."""
    s = side * OFFSET * err
    return px + s * gx, py + s * gy, pz + s * gz


@njit(inline="always", **JIT)
def world_error(inst, obj, ex, ey, ez):
    """World error scale of an object-space point whose error scale per axis is e: the largest row of
    |M| e + |translation| of the object's transform (no absolute floor)."""
    err = 0.0
    for i in range(3):
        c = I_XF + 4 * i
        r = abs(inst[obj, c]) * ex + abs(inst[obj, c + 1]) * ey + abs(inst[obj, c + 2]) * ez + abs(inst[obj, c + 3])
        if r > err:
            err = r
    return err


@njit(inline="always", **JIT)
def surface(G, obj, part, b1, b2, ox, oy, oz, dx, dy, dz, t, dt):
    """World hit point, unit geometric normal, unit shading normal (both outward, unflipped),
    the material index and the point's rounding-error scale.

    The point is computed on the surface, so its error is relative to the magnitudes it is computed
    from, then through the transform (`world_error`): |p| in object space for analytic shapes
    (reprojected). Inlined into its two callers, the integrator and `transparent_crossings` (with
    `hit_shape_row`: 3-5 % less trace time on small scenes, the same cold compile time). A triangle's point is the barycentric one, whose error scale is the triangle's
    largest vertex coordinates, or o + t d, whose scale is the ray's and t's bound dt, which the
    traversal returned with the hit (`tracer.intersect.point_on_ray`), whichever is smaller: on a
    triangle far larger than the part that is hit the barycentric point is off by ulps of its
    vertices, and the image, the offsets and the shadows would change with the triangle's size
    (docs/robustness.md, "Hit points on big triangles").
    """
    inst = G.inst
    lox, loy, loz, ldx, ldy, ldz = to_object(inst, obj, ox, oy, oz, dx, dy, dz)
    if int(inst[obj, I_KIND]) == MESH_OBJECT:
        v = G.tri_v
        ts = G.tri_s
        b0 = 1.0 - b1 - b2
        px = b0 * v[part, 0] + b1 * v[part, 3] + b2 * v[part, 6]
        py = b0 * v[part, 1] + b1 * v[part, 4] + b2 * v[part, 7]
        pz = b0 * v[part, 2] + b1 * v[part, 5] + b2 * v[part, 8]
        e1x, e1y, e1z = v[part, 3] - v[part, 0], v[part, 4] - v[part, 1], v[part, 5] - v[part, 2]
        e2x, e2y, e2z = v[part, 6] - v[part, 0], v[part, 7] - v[part, 1], v[part, 8] - v[part, 2]
        gx, gy, gz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
        smooth = ts[part, T_SMOOTH] > 0.0
        if smooth:
            sx = b0 * ts[part, 0] + b1 * ts[part, 3] + b2 * ts[part, 6]
            sy = b0 * ts[part, 1] + b1 * ts[part, 4] + b2 * ts[part, 7]
            sz = b0 * ts[part, 2] + b1 * ts[part, 5] + b2 * ts[part, 8]
        else:
            sx, sy, sz = gx, gy, gz
        mat = int(ts[part, T_MAT])
        err = world_error(inst, obj, max(abs(v[part, 0]), abs(v[part, 3]), abs(v[part, 6])),
                          max(abs(v[part, 1]), abs(v[part, 4]), abs(v[part, 7])),
                          max(abs(v[part, 2]), abs(v[part, 5]), abs(v[part, 8])))
        rx, ry, rz, ex, ey, ez = point_on_ray(lox, loy, loz, ldx, ldy, ldz, t, dt)
        err_ray = world_error(inst, obj, ex, ey, ez)
        if ex + ey + ez < INF and err_ray < err:     # never for a NaN or infinite bound
            px, py, pz, err = rx, ry, rz, err_ray
    else:
        px, py, pz, gx, gy, gz = shape_surface_of(int(inst[obj, I_KIND]), inst[obj, I_PARAMS],
                                                  inst[obj, I_PARAMS + 1], inst[obj, I_PARAMS + 2],
                                                  lox, loy, loz, ldx, ldy, ldz, t, part)
        sx, sy, sz = gx, gy, gz
        smooth = False
        mat = int(inst[obj, I_MAT])
        err = world_error(inst, obj, abs(px), abs(py), abs(pz))
    shift = inst[obj, I_SHIFT] > 0.0
    wx, wy, wz = moved_point(inst, obj, I_XF, shift, px, py, pz)
    gx, gy, gz = normal_to_world(inst, obj, shift, gx, gy, gz)
    gx, gy, gz = normalize3(gx, gy, gz)
    if smooth:
        sx, sy, sz = normal_to_world(inst, obj, shift, sx, sy, sz)
        sx, sy, sz = normalize3(sx, sy, sz)
        if sx == 0.0 and sy == 0.0 and sz == 0.0:
            sx, sy, sz = gx, gy, gz
    else:       # a flat normal is the geometric one: the same arithmetic on the same numbers, done once
        sx, sy, sz = gx, gy, gz
    return wx, wy, wz, gx, gy, gz, sx, sy, sz, mat, err


@njit(**JIT)
def closest_hits(G, origins, directions, tmin, tmax):
    """`closest_hit` for many rays (N, 3): arrays t, object, part, b1, b2, delta_t (N,) (tests,
    benchmarks, pack-time queries: the kernel's own arithmetic)."""
    G = borrowed(G)
    n = origins.shape[0]
    ts = np.empty(n)
    objs = np.empty(n, dtype=np.int64)
    parts = np.empty(n, dtype=np.int64)
    b1s = np.empty(n)
    b2s = np.empty(n)
    dts = np.empty(n)
    stack_owner = new_traversal_stack()
    stack = borrowed(stack_owner)
    for i in range(n):
        t, obj, part, b1, b2, dt = closest_hit(G, origins[i, 0], origins[i, 1], origins[i, 2],
                                               directions[i, 0], directions[i, 1], directions[i, 2],
                                               tmin, tmax, stack)
        ts[i], objs[i], parts[i], b1s[i], b2s[i], dts[i] = t, obj, part, b1, b2, dt
    keep_alive(stack_owner)
    return ts, objs, parts, b1s, b2s, dts


@njit(**JIT)
def occlusions(G, mats, origins, directions, tmax):
    """`occlusion` for many rays (N, 3) over (0, tmax[i]): (N,) int64, 2 opaque, 1 transparent only,
    0 nothing (tests and benchmarks: the shadow rays' own walk)."""
    G = borrowed(G)
    n = origins.shape[0]
    out = np.empty(n, dtype=np.int64)
    stack_owner = new_traversal_stack()
    stack = borrowed(stack_owner)
    for i in range(n):
        out[i] = occlusion(G, mats, origins[i, 0], origins[i, 1], origins[i, 2], directions[i, 0],
                           directions[i, 1], directions[i, 2], tmax[i], stack)
    keep_alive(stack_owner)
    return out
