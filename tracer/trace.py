"""Closest-hit queries through the two-level BVH, and the world-space surface at a hit.

`closest_hit` walks the TLAS in world space; at a mesh-instance leaf it moves the
ray into the instance's object space (unnormalised direction, so t is shared)
and walks that prototype's BLAS. Explicit stacks, no recursion.
"""

import numpy as np
from numba import njit

from tracer.bvh import slab
from tracer.intersect import INF, hit_shape, hit_triangle, ray_shear, shape_surface
from tracer.pack import MESH_OBJECT
from tracer.vec import JIT, normalize3, xform_dir, xform_normal, xform_point

STACK = 64


@njit(**JIT)
def new_stack():
    """Traversal scratch for `closest_hit` (one per thread)."""
    return np.empty(2 * STACK, dtype=np.int64)


@njit(inline="always", **JIT)
def _inv(d):
    return 1.0 / d   # +-inf for a zero component (error_model numpy); the slab test copes


@njit(inline="always", **JIT)
def _push_children(stack, sp, left, tl, tr):
    """Push the children (left, left + 1) whose entry distances tl, tr are finite, nearer on top."""
    if tl != INF and tr != INF:
        if tl <= tr:
            stack[sp] = left + 1
            stack[sp + 1] = left
        else:
            stack[sp] = left
            stack[sp + 1] = left + 1
        return sp + 2
    if tl != INF:
        stack[sp] = left
        return sp + 1
    if tr != INF:
        stack[sp] = left + 1
        return sp + 1
    return sp


@njit(**JIT)
def _blas_hit(P, proto, ox, oy, oz, dx, dy, dz, tmin, tbest, stack):
    """Closest triangle of prototype `proto` for an object-space ray: (t, triangle, b1, b2).
    `stack` is scratch of at least STACK entries."""
    node_off = P.proto_node_off[proto]
    tri_off = P.proto_tri_off[proto]
    kx, ky, kz, sx, sy, sz = ray_shear(dx, dy, dz)
    ix, iy, iz = _inv(dx), _inv(dy), _inv(dz)
    best_tri = -1
    bu = 0.0
    bv = 0.0
    if slab(P.blas_min, P.blas_max, node_off, ox, oy, oz, ix, iy, iz, tbest) == INF:
        return tbest, -1, 0.0, 0.0
    stack[0] = 0
    sp = 1
    while sp > 0:
        sp -= 1
        node = stack[sp] + node_off
        cnt = P.blas_n[node]
        if cnt > 0:
            first = P.blas_a[node]
            for k in range(first, first + cnt):
                tri = tri_off + k
                t, b1, b2 = hit_triangle(ox, oy, oz, kx, ky, kz, sx, sy, sz, P.tri_v[tri], tmin, tbest)
                if t < tbest:
                    tbest = t
                    best_tri = tri
                    bu = b1
                    bv = b2
            continue
        left = P.blas_a[node]
        tl = slab(P.blas_min, P.blas_max, left + node_off, ox, oy, oz, ix, iy, iz, tbest)
        tr = slab(P.blas_min, P.blas_max, left + 1 + node_off, ox, oy, oz, ix, iy, iz, tbest)
        sp = _push_children(stack, sp, left, tl, tr)
    return tbest, best_tri, bu, bv


@njit(**JIT)
def closest_hit(P, ox, oy, oz, dx, dy, dz, tmin, tmax, stack):
    """Closest hit along the world ray in (tmin, tmax): (t, object, part_or_triangle, b1, b2); object -1 = miss.

    `stack` is per-thread scratch of 2 * STACK int64 (see `new_stack`): no allocation per ray.
    """
    best_t = tmax
    best_obj = -1
    best_part = -1
    bu = 0.0
    bv = 0.0
    if P.obj_kind.shape[0] == 0:
        return INF, -1, -1, 0.0, 0.0
    ix, iy, iz = _inv(dx), _inv(dy), _inv(dz)
    if slab(P.tlas_min, P.tlas_max, 0, ox, oy, oz, ix, iy, iz, best_t) == INF:
        return INF, -1, -1, 0.0, 0.0
    blas_stack = stack[STACK:]
    stack[0] = 0
    sp = 1
    while sp > 0:
        sp -= 1
        node = stack[sp]
        cnt = P.tlas_n[node]
        if cnt > 0:
            first = P.tlas_a[node]
            for k in range(first, first + cnt):
                obj = P.tlas_order[k]
                inv = P.obj_inv[obj]
                lox, loy, loz = xform_point(inv, ox, oy, oz)
                ldx, ldy, ldz = xform_dir(inv, dx, dy, dz)
                kind = P.obj_kind[obj]
                if kind == MESH_OBJECT:
                    t, tri, b1, b2 = _blas_hit(P, P.obj_ref[obj], lox, loy, loz, ldx, ldy, ldz, tmin, best_t,
                                               blas_stack)
                    if tri >= 0 and t < best_t:
                        best_t, best_obj, best_part, bu, bv = t, obj, tri, b1, b2
                else:
                    t, part = hit_shape(kind, P.obj_params[obj], lox, loy, loz, ldx, ldy, ldz, tmin, best_t)
                    if t < best_t:
                        best_t, best_obj, best_part = t, obj, part
            continue
        left = P.tlas_a[node]
        tl = slab(P.tlas_min, P.tlas_max, left, ox, oy, oz, ix, iy, iz, best_t)
        tr = slab(P.tlas_min, P.tlas_max, left + 1, ox, oy, oz, ix, iy, iz, best_t)
        sp = _push_children(stack, sp, left, tl, tr)
    if best_obj < 0:
        return INF, -1, -1, 0.0, 0.0
    return best_t, best_obj, best_part, bu, bv


@njit(inline="always", **JIT)
def world_error_scale(m, ex, ey, ez):
    """Magnitude that bounds the rounding error of the world point m @ p when |p_j| <= e_j in object
    space: the largest row of |M| e + |translation|. Relative to the coordinates, no absolute floor."""
    s = 0.0
    for i in range(3):
        r = abs(m[i, 0]) * ex + abs(m[i, 1]) * ey + abs(m[i, 2]) * ez + abs(m[i, 3])
        if r > s:
            s = r
    return s


@njit(**JIT)
def surface(P, obj, part, b1, b2, ox, oy, oz, dx, dy, dz, t):
    """World hit point, unit geometric normal, unit shading normal (both outward, unflipped),
    the material index and the point's rounding-error scale.

    The point is computed on the surface (analytic shapes: reprojected; triangles: from the
    barycentrics), so its error is relative to the magnitudes it is computed from: |p| in object
    space for analytic shapes, the triangle's largest vertex coordinates for a triangle (a point
    near the origin of a huge triangle is no more accurate than its vertices), then the transform.
    """
    xf = P.obj_xform[obj]
    inv = P.obj_inv[obj]
    lox, loy, loz = xform_point(inv, ox, oy, oz)
    ldx, ldy, ldz = xform_dir(inv, dx, dy, dz)
    if P.obj_kind[obj] == MESH_OBJECT:
        v = P.tri_v[part]
        b0 = 1.0 - b1 - b2
        px = b0 * v[0, 0] + b1 * v[1, 0] + b2 * v[2, 0]
        py = b0 * v[0, 1] + b1 * v[1, 1] + b2 * v[2, 1]
        pz = b0 * v[0, 2] + b1 * v[1, 2] + b2 * v[2, 2]
        e1x, e1y, e1z = v[1, 0] - v[0, 0], v[1, 1] - v[0, 1], v[1, 2] - v[0, 2]
        e2x, e2y, e2z = v[2, 0] - v[0, 0], v[2, 1] - v[0, 1], v[2, 2] - v[0, 2]
        gx, gy, gz = e1y * e2z - e1z * e2y, e1z * e2x - e1x * e2z, e1x * e2y - e1y * e2x
        if P.tri_smooth[part]:
            nn = P.tri_n[part]
            sx = b0 * nn[0, 0] + b1 * nn[1, 0] + b2 * nn[2, 0]
            sy = b0 * nn[0, 1] + b1 * nn[1, 1] + b2 * nn[2, 1]
            sz = b0 * nn[0, 2] + b1 * nn[1, 2] + b2 * nn[2, 2]
        else:
            sx, sy, sz = gx, gy, gz
        mat = P.tri_mat[part]
        ex = max(abs(v[0, 0]), abs(v[1, 0]), abs(v[2, 0]))
        ey = max(abs(v[0, 1]), abs(v[1, 1]), abs(v[2, 1]))
        ez = max(abs(v[0, 2]), abs(v[1, 2]), abs(v[2, 2]))
    else:
        px, py, pz, gx, gy, gz = shape_surface(P.obj_kind[obj], P.obj_params[obj], lox, loy, loz,
                                               ldx, ldy, ldz, t, part)
        sx, sy, sz = gx, gy, gz
        mat = P.obj_material[obj]
        ex, ey, ez = abs(px), abs(py), abs(pz)
    err = world_error_scale(xf, ex, ey, ez)
    wx, wy, wz = xform_point(xf, px, py, pz)
    gx, gy, gz = xform_normal(inv, gx, gy, gz)
    gx, gy, gz = normalize3(gx, gy, gz)
    sx, sy, sz = xform_normal(inv, sx, sy, sz)
    sx, sy, sz = normalize3(sx, sy, sz)
    if sx == 0.0 and sy == 0.0 and sz == 0.0:
        sx, sy, sz = gx, gy, gz
    return wx, wy, wz, gx, gy, gz, sx, sy, sz, mat, err


@njit(**JIT)
def closest_hits(P, origins, directions, tmin, tmax):
    """`closest_hit` for many rays (N,3): arrays t (N,), object (N,), part (N,), b1 (N,), b2 (N,).

    For tests, benchmarks and pack-time queries; the same arithmetic as the kernel's rays.
    """
    n = origins.shape[0]
    ts = np.empty(n)
    objs = np.empty(n, dtype=np.int64)
    parts = np.empty(n, dtype=np.int64)
    b1s = np.empty(n)
    b2s = np.empty(n)
    stack = new_stack()
    for i in range(n):
        t, obj, part, b1, b2 = closest_hit(P, origins[i, 0], origins[i, 1], origins[i, 2],
                                           directions[i, 0], directions[i, 1], directions[i, 2],
                                           tmin, tmax, stack)
        ts[i], objs[i], parts[i], b1s[i], b2s[i] = t, obj, part, b1, b2
    return ts, objs, parts, b1s, b2s


@njit(**JIT)
def count_crossings(P, obj, points, direction):
    """(N,) number of triangles of mesh object `obj` crossed by the rays points[i] + t*direction, t > 0.

    Every triangle hit counts (no closest-hit pruning); the parity says whether a point is inside
    a closed mesh (`tracer.pack.inside_object`).
    """
    n = points.shape[0]
    out = np.zeros(n, dtype=np.int64)
    inv = P.obj_inv[obj]
    proto = P.obj_ref[obj]
    node_off = P.proto_node_off[proto]
    tri_off = P.proto_tri_off[proto]
    stack = new_stack()
    dx, dy, dz = xform_dir(inv, direction[0], direction[1], direction[2])
    kx, ky, kz, sx, sy, sz = ray_shear(dx, dy, dz)
    ix, iy, iz = _inv(dx), _inv(dy), _inv(dz)
    for i in range(n):
        ox, oy, oz = xform_point(inv, points[i, 0], points[i, 1], points[i, 2])
        count = 0
        stack[0] = 0
        sp = 1
        while sp > 0:
            sp -= 1
            node = stack[sp] + node_off
            cnt = P.blas_n[node]
            if cnt > 0:
                first = P.blas_a[node]
                for k in range(first, first + cnt):
                    t, b1, b2 = hit_triangle(ox, oy, oz, kx, ky, kz, sx, sy, sz, P.tri_v[tri_off + k], 0.0, INF)
                    if t < INF:
                        count += 1
                continue
            left = P.blas_a[node]
            tl = slab(P.blas_min, P.blas_max, left + node_off, ox, oy, oz, ix, iy, iz, INF)
            tr = slab(P.blas_min, P.blas_max, left + 1 + node_off, ox, oy, oz, ix, iy, iz, INF)
            sp = _push_children(stack, sp, left, tl, tr)
        out[i] = count
    return out
