"""The packing pass over a mesh prototype's triangles, compiled and on threads: the boxes the BVH
builder reads, and the kernel's triangle rows (corners, corner normals, materials) in the builder's
order, without full-size numpy temporaries or serial numpy passes (numpy's took three times the
build's time on a 2 M-triangle mesh).

`kept_boxes` drops what `tracer.pack` drops: zero-area triangles (`tracer.meshfacts.zero_area`'s rule,
evaluated in the same order, so usd_io, the exporter and the tracer agree triangle by triangle) and
triangles of a material that is not packed.
"""

import math

import numpy as np
from numba import njit

from tracer.meshfacts import ZERO_AREA
from tracer.threads import run_pieces
from tracer.vec import JIT


@njit(**JIT)
def triangle_boxes(points, triangles, material, dropped, s, e, W, kept):
    """Of triangles [s, e): the bounds (lo, hi) of the kept ones into W[s:] (rows (6,)), their indices
    into kept[s:], in order. Returns (kept count, zero-area count). dropped (M,): materials not packed."""
    k = s
    zero = 0
    for t in range(s, e):
        if dropped[material[t]]:
            continue
        i0, i1, i2 = triangles[t, 0], triangles[t, 1], triangles[t, 2]
        x0, y0, z0 = points[i1, 0] - points[i0, 0], points[i1, 1] - points[i0, 1], points[i1, 2] - points[i0, 2]
        x1, y1, z1 = points[i2, 0] - points[i0, 0], points[i2, 1] - points[i0, 1], points[i2, 2] - points[i0, 2]
        x2, y2, z2 = points[i2, 0] - points[i1, 0], points[i2, 1] - points[i1, 1], points[i2, 2] - points[i1, 2]
        cx = y0 * z1 - z0 * y1
        cy = z0 * x1 - x0 * z1
        cz = x0 * y1 - y0 * x1
        area2 = math.sqrt(cx * cx + cy * cy + cz * cz)
        longest2 = max(max(x0 * x0 + y0 * y0 + z0 * z0, x1 * x1 + y1 * y1 + z1 * z1), x2 * x2 + y2 * y2 + z2 * z2)
        if not area2 > ZERO_AREA * longest2:
            zero += 1
            continue
        for a in range(3):
            p0, p1, p2 = points[i0, a], points[i1, a], points[i2, a]
            W[k, a] = min(min(p0, p1), p2)
            W[k, 3 + a] = max(max(p0, p1), p2)
        kept[k] = t
        k += 1
    return k - s, zero


def kept_boxes(points, triangles, material, dropped, threads=None):
    """(W (K, 6) bounds rows of the kept triangles, kept (K,) their indices, zero-area count)."""
    n = len(triangles)
    W = np.empty((n, 6))
    kept = np.empty(n, dtype=np.int64)
    counts = run_pieces(lambda s, e: (s, *triangle_boxes(points, triangles, material, dropped, s, e, W, kept)),
                        n, threads)
    k = 0
    for s, m, _ in counts:            # close the gaps the dropped triangles left between the pieces
        if s != k:
            W[k:k + m] = W[s:s + m]
            kept[k:k + m] = kept[s:s + m]
        k += m
    return W[:k], kept[:k], sum(z for *_, z in counts)


@njit(**JIT)
def triangle_rows(points, triangles, material, normals, kept, order, s, e, src, tri_v, tri_n, tri_m, off):
    """For k in [s, e): src[k] := kept[order[k]] (the prototype's triangle in BVH slot k), and row
    off + k of tri_v (T, 3, 3), tri_m (T,) and, if the prototype has corner normals (normals (K, 3, 3),
    else (0, 3, 3)), tri_n (T, 3, 3) := its three corners, material and corner normals."""
    for k in range(s, e):            # one gather a loop: a chain of dependent loads in one loop was half as fast
        src[k] = kept[order[k]]
    for k in range(s, e):
        t = src[k]
        for c in range(3):
            p = triangles[t, c]
            for a in range(3):
                tri_v[off + k, c, a] = points[p, a]
    for k in range(s, e):
        tri_m[off + k] = material[src[k]]
    if len(normals):
        for k in range(s, e):
            t = src[k]
            for c in range(3):
                for a in range(3):
                    tri_n[off + k, c, a] = normals[t, c, a]


def gather_rows(proto, kept, order, tri_v, tri_n, tri_m, off, threads=None) -> np.ndarray:
    """Rows off.. of tri_v, tri_m and (a smooth prototype) tri_n := the corners, materials and corner
    normals of prototype `proto`'s kept triangles in BVH order (kept[order]), on threads; returns
    kept[order], the prototype's triangle of each row."""
    src = np.empty(len(order), dtype=np.int64)
    run_pieces(lambda s, e: triangle_rows(proto.points, proto.triangles, proto.material, proto.corner_normals, kept,
                                          order, s, e, src, tri_v, tri_n, tri_m, off), len(order), threads)
    return src
