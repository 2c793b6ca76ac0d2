"""The geometry record's two big tables filled in one compiled pass each (`tracer.accel.geometry_record`):
BVH node rows (float32 bounds rounded outward, links made absolute) and triangle shading rows. numpy
made several full-size temporaries of each (a 2 M-triangle mesh: a third of its packing time).
"""

import numpy as np
from numba import njit

from tracer.vec import JIT


@njit(inline="always", **JIT)
def _outward(bounds, links, r, k, x, down):
    """bounds[r, k] := x rounded to float32 downward (down) or upward; links is the int32 view of the
    same row, whose bit pattern steps one float32 outward (a float32's neighbours are its bits -+ 1;
    from zero, the smallest subnormal of the right sign). Beyond float32's range: -inf, inf."""
    f = np.float32(x)
    bounds[r, k] = f
    if down and np.float64(f) > x:
        links[r, k] = -2147483647 if f == 0.0 else links[r, k] + (1 if f < 0.0 else -1)
    elif not down and np.float64(f) < x:
        links[r, k] = 1 if f == 0.0 else links[r, k] + (1 if f > 0.0 else -1)


@njit(**JIT)
def node_rows(lo, hi, a, n, bounds, links, row0, leaf_off, inner_off, s, e):
    """Rows row0 + i, i in [s, e), of the node table from node i: bounds (N, 8) float32 and links
    (N, 8) int32 are two views of the table. Bounds rounded outward from lo, hi (n, 3); a leaf's first
    index + leaf_off, an internal node's left child + inner_off."""
    for i in range(s, e):
        r = row0 + i
        for k in range(3):
            _outward(bounds, links, r, k, lo[i, k], True)
            _outward(bounds, links, r, 3 + k, hi[i, k], False)
        links[r, 6] = a[i] + (leaf_off if n[i] > 0 else inner_off)
        links[r, 7] = n[i]


@njit(**JIT)
def blas_rows(lo, hi, a, n, bounds, links, row0, tri_off, node_off, s, e):
    """`node_rows` for nodes [s, e) of the BLAS of every prototype, stored one after another from row
    row0: prototype p's nodes start at node_off[p] (ascending), its leaves index triangles from
    tri_off[p]."""
    n_proto = len(node_off)
    for p in range(n_proto):
        first = max(node_off[p], s)
        end = min(node_off[p + 1] if p + 1 < n_proto else len(a), e)
        if first < end:
            node_rows(lo, hi, a, n, bounds, links, row0, tri_off[p], row0 + node_off[p], first, end)


@njit(**JIT)
def shading_rows(tri_n, smooth, mat, s, e, out):
    """out[s:e] (rows of 11) := corner normals (zero for a flat triangle, whose tri_n is not read),
    smooth flag, material."""
    for t in range(s, e):
        for k in range(9):
            out[t, k] = tri_n[t, k // 3, k % 3] if smooth[t] else 0.0
        out[t, 9] = smooth[t]
        out[t, 10] = mat[t]
