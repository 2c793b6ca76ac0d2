"""Ray queries on a packed scene (`tracer.pack.Packed`), for pack time, tests and benchmarks.

`closest_hits` and `surface_at` run the kernel's own traversal (`tracer.accel`) on the packed
scene's records; `count_crossings` counts every triangle a ray crosses (the parity behind
`tracer.pack.inside_object`), on the packed float64 BVH before the kernel records exist.
"""

import numpy as np
from numba import njit

from tracer.accel import STACK, geometry_record  # noqa: F401  (STACK: the traversal's depth bound)
from tracer.accel import closest_hits as accel_closest_hits
from tracer.accel import surface as accel_surface
from tracer.bvh import slab
from tracer.intersect import INF, hit_triangle, ray_shear
from tracer.vec import JIT, xform_dir, xform_point


def closest_hits(P, origins, directions, tmin, tmax):
    """`tracer.accel.closest_hit` for many rays (N, 3) of a packed scene: arrays t, object, part, b1,
    b2, delta_t (N,) (tests, benchmarks: the kernel's own traversal and arithmetic)."""
    return accel_closest_hits(geometry_record(P), np.ascontiguousarray(origins, dtype=np.float64),
                              np.ascontiguousarray(directions, dtype=np.float64), tmin, tmax)


def surface_at(P, obj, part, b1, b2, o, d, t, dt):
    """`tracer.accel.surface` of a packed scene's hit (tests), dt the bound `closest_hits` returned with
    it: (p, g, n, material, error scale) as 11 values."""
    return accel_surface(geometry_record(P), obj, part, b1, b2, *o, *d, t, dt)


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
    stack = np.empty(2 * STACK, dtype=np.int64)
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
