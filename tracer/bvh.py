"""Binned-SAH bounding volume hierarchy: one flat layout, built and traversed in Numba.

Layout (tinybvh-style), for N primitives at most 2N-1 nodes:
  node_min, node_max (nodes, 3)  bounds
  node_a (nodes,)                internal: index of the left child (right = left + 1);
                                 leaf: first slot in `order`
  node_n (nodes,)                0 for an internal node, else the leaf's primitive count
  order (N,)                     primitive ids, leaf ranges contiguous
Node 0 is the root. Invariants kept by `build`: every node's bounds are exactly the union of its
primitives' bounds; a leaf is made whenever the centroid extent is zero (so equal centroids cannot
recurse forever); bucket indices are clamped; the tree is at most MAX_DEPTH levels deep, whatever the
input (below SAH_DEPTH levels the split is by equal counts, which halves the range), so the
traversal's fixed stacks (`tracer.trace.STACK`) cannot overflow.
The build: a node's N_BINS bins over its widest centroid axis each keep their primitives' bounds,
centroid bounds and count, so the one binning pass gives the split of least SAH cost and both
children's boxes (no bounds pass per node); the primitives' rows (lo, hi) are partitioned in place
with their ids (sequential memory, not gathers through `order`). Above PARALLEL_MIN primitives the
root is split on the calling thread, the top levels below each of its two children on a thread each,
and the subtrees below the top on threads, each into its own node slots, then packed down
(`compact`): node numbering is the one-thread depth-first numbering, whatever the thread count.
The slab test is conservative (tFar scaled by 1 + 2*gamma(3), Ize 2013) and
skips a slab whose plane the ray lies in (origin on it, zero or -0.0 direction
component), so rays on a slab plane never miss a box they touch.
"""

from collections import namedtuple

import numpy as np
from numba import njit

from tracer.threads import run_tasks
from tracer.vec import JIT

N_BINS = 12
MAX_LEAF = 4
MAX_BUILD_STACK = 256
#: Deepest level (root = 0) the build makes; traversal needs at most MAX_DEPTH + 2 stack entries.
MAX_DEPTH = 60
#: From this level on, nodes are split by equal counts (SAH can peel one primitive per level
#: off exponentially spaced input; halving bounds the rest of the depth by log2(N)).
SAH_DEPTH = 28
#: Below this many primitives the build runs on the calling thread alone.
PARALLEL_MIN = 50_000
#: The serial top of a parallel build hands on subtrees of at most 1/TASK_SHARE of the primitives
#: (and at least 1/(8 TASK_SHARE)), so the threads have enough of them to share out evenly.
TASK_SHARE = 16
_GAMMA3 = 3 * 2.0 ** -53 / (1 - 3 * 2.0 ** -53)
SLAB_SCALE = 1.0 + 2.0 * _GAMMA3

#: A box row (12,): bounds lo (0:3), hi (3:6), centroid bounds lo (6:9), hi (9:12).
BOX = 12

BVH = namedtuple("BVH", "node_min node_max node_a node_n order")


@njit(**JIT)
def _area(B, r):
    """Surface area of the bounds in box row B[r] (0 for an empty box)."""
    dx = B[r, 3] - B[r, 0]
    dy = B[r, 4] - B[r, 1]
    dz = B[r, 5] - B[r, 2]
    if not (dx >= 0.0 and dy >= 0.0 and dz >= 0.0):
        return 0.0
    return 2.0 * (dx * dy + dy * dz + dz * dx)


@njit(**JIT)
def _clear(B, r):
    """Box row B[r] made empty."""
    for a in range(3):
        B[r, a] = np.inf
        B[r, 3 + a] = -np.inf
        B[r, 6 + a] = np.inf
        B[r, 9 + a] = -np.inf


@njit(**JIT)
def _grow(B, r, C, k):
    """Box row B[r] grown by box row C[k]."""
    for a in range(3):
        B[r, a] = min(B[r, a], C[k, a])
        B[r, 3 + a] = max(B[r, 3 + a], C[k, 3 + a])
        B[r, 6 + a] = min(B[r, 6 + a], C[k, 6 + a])
        B[r, 9 + a] = max(B[r, 9 + a], C[k, 9 + a])


@njit(**JIT)
def _grow_bounds(B, r, C, k):
    """The bounds of box row B[r] grown by those of C[k] (the centroid bounds left as they are)."""
    for a in range(3):
        B[r, a] = min(B[r, a], C[k, a])
        B[r, 3 + a] = max(B[r, 3 + a], C[k, 3 + a])


@njit(**JIT)
def _add_prim(B, r, W, j):
    """Box row B[r] grown by primitive row W[j] (its bounds and its centroid)."""
    for a in range(3):
        lo = W[j, a]
        hi = W[j, 3 + a]
        c = 0.5 * (lo + hi)
        B[r, a] = min(B[r, a], lo)
        B[r, 3 + a] = max(B[r, 3 + a], hi)
        B[r, 6 + a] = min(B[r, 6 + a], c)
        B[r, 9 + a] = max(B[r, 9 + a], c)


@njit(**JIT)
def range_box(W, s, e, B, r):
    """Box row B[r] := the exact bounds and centroid bounds of primitive rows [s, e) of W (N, 6)."""
    _clear(B, r)
    for j in range(s, e):
        _add_prim(B, r, W, j)


@njit(**JIT)
def _bin(W, j, axis, clo, scale):
    """The bin of primitive row j's centroid (clamped)."""
    b = int((0.5 * (W[j, axis] + W[j, 3 + axis]) - clo) * scale)
    return min(max(b, 0), N_BINS - 1)


@njit(**JIT)
def _swap(W, ids, i, j):
    for a in range(6):
        W[i, a], W[j, a] = W[j, a], W[i, a]
    ids[i], ids[j] = ids[j], ids[i]


@njit(**JIT)
def _permute(W, ids, s, idx):
    """Rows s + k of W and ids := rows s + idx[k] (an equal-count split's sort)."""
    m = len(idx)
    rows = np.empty((m, 6))
    moved = np.empty(m, dtype=ids.dtype)
    for k in range(m):
        for a in range(6):
            rows[k, a] = W[s + idx[k], a]
        moved[k] = ids[s + idx[k]]
    for k in range(m):
        for a in range(6):
            W[s + k, a] = rows[k, a]
        ids[s + k] = moved[k]


@njit(**JIT)
def build_range(W, ids, s0, e0, level0, box0, max_leaf, task_lo, task_hi,
                node_min, node_max, node_a, node_n, root, base, tasks, task_box):
    """Build the subtree of primitive rows [s0, e0) (box row box0 (1, BOX), depth level0) at node
    `root`, its other nodes from `base` on. W (N, 6) (primitive bounds lo, hi) and ids (N,) are
    partitioned in place. A node of task_lo..task_hi primitives that would be split is recorded in
    tasks (node, s, e, level) and task_box instead, for `build` to finish on a thread.
    Returns (next free node, number of tasks)."""
    stack = np.empty((MAX_BUILD_STACK, 4), dtype=np.int64)
    sbox = np.empty((MAX_BUILD_STACK, BOX))      # the box row of each pending range
    bins = np.empty((N_BINS, BOX))
    bin_cnt = np.empty(N_BINS, dtype=np.int64)
    used = np.empty(N_BINS, dtype=np.int64)      # the bins that have primitives, ascending
    right = np.empty((N_BINS, BOX))
    right_cnt = np.empty(N_BINS, dtype=np.int64)
    acc = np.empty((1, BOX))
    stack[0, 0], stack[0, 1], stack[0, 2], stack[0, 3] = root, s0, e0, level0
    for a in range(BOX):
        sbox[0, a] = box0[0, a]
    sp = 1
    count = base
    n_tasks = 0
    while sp > 0:
        sp -= 1
        node, s, e, level = stack[sp, 0], stack[sp, 1], stack[sp, 2], stack[sp, 3]
        for a in range(3):
            node_min[node, a] = sbox[sp, a]
            node_max[node, a] = sbox[sp, 3 + a]
        cnt = e - s
        axis = 0
        for a in range(1, 3):
            if sbox[sp, 9 + a] - sbox[sp, 6 + a] > sbox[sp, 9 + axis] - sbox[sp, 6 + axis]:
                axis = a
        clo = sbox[sp, 6 + axis]
        ext = sbox[sp, 9 + axis] - clo
        # leaf: few primitives, all centroids equal, or (pathological input) the depth bound
        if cnt <= max_leaf or not ext > 0.0 or level >= MAX_DEPTH or sp >= MAX_BUILD_STACK - 2:
            node_a[node] = s
            node_n[node] = cnt
            continue
        if task_lo <= cnt <= task_hi:
            tasks[n_tasks, 0], tasks[n_tasks, 1], tasks[n_tasks, 2], tasks[n_tasks, 3] = node, s, e, level
            for a in range(BOX):
                task_box[n_tasks, a] = sbox[sp, a]
            n_tasks += 1
            continue
        # bin the centroids: per bin the primitives' bounds and centroid bounds (a bin's row is set
        # by its first primitive, so only the bins in use cost anything)
        for i in range(N_BINS):
            bin_cnt[i] = 0
        scale = N_BINS / ext
        for j in range(s, e):
            b = _bin(W, j, axis, clo, scale)
            if bin_cnt[b] == 0:
                _clear(bins, b)
            bin_cnt[b] += 1
            _add_prim(bins, b, W, j)
        n_used = 0
        for i in range(N_BINS):
            if bin_cnt[i] > 0:
                used[n_used] = i
                n_used += 1
        # sweep the bins in use from the right: right[u] bounds the used bins [u, n_used) (the SAH
        # needs bounds only; the chosen children's centroid bounds are gathered below)
        c = 0
        for u in range(n_used - 1, 0, -1):
            if u == n_used - 1:
                _clear(right, u)
            else:
                for a in range(6):
                    right[u, a] = right[u + 1, a]
            _grow_bounds(right, u, bins, used[u])
            c += bin_cnt[used[u]]
            right_cnt[u] = c
        # then from the left: the cheapest split after a bin in use (an empty bin's split costs what
        # the split after the last bin in use before it costs, so the choice is the full sweep's)
        _clear(acc, 0)
        c = 0
        best_cost = np.inf
        best = -1
        for u in range(n_used - 1):
            _grow_bounds(acc, 0, bins, used[u])
            c += bin_cnt[used[u]]
            cost = _area(acc, 0) * c + _area(right, u + 1) * right_cnt[u + 1]
            if cost < best_cost:
                best_cost = cost
                best = u
        if level >= SAH_DEPTH:
            best = -1                    # equal counts from here on
        mid = s
        if best >= 0:
            # partition rows [s, e) so that bins <= split come first
            split = used[best]
            i, j = s, e - 1
            while True:
                while i <= j and _bin(W, i, axis, clo, scale) <= split:
                    i += 1
                while i <= j and _bin(W, j, axis, clo, scale) > split:
                    j -= 1
                if i >= j:
                    break
                _swap(W, ids, i, j)
                i += 1
                j -= 1
            mid = i
        left = count
        count += 2
        node_a[node] = left
        node_n[node] = 0
        if mid <= s or mid >= e:
            mid = (s + e) // 2
            # equal-count split along the axis (keeps the tree balanced when SAH cannot split)
            keys = 0.5 * (W[s:e, axis] + W[s:e, 3 + axis])
            idx = np.argsort(keys, kind="mergesort")
            _permute(W, ids, s, idx)
            range_box(W, mid, e, sbox, sp)
            range_box(W, s, mid, sbox, sp + 1)
        else:
            # the children's boxes are the bins': used [0, best] and [best + 1, n_used)
            _clear(sbox, sp + 1)
            _clear(sbox, sp)
            for u in range(n_used):
                _grow(sbox, sp + 1 if u <= best else sp, bins, used[u])
        stack[sp, 0], stack[sp, 1], stack[sp, 2], stack[sp, 3] = left + 1, mid, e, level + 1
        stack[sp + 1, 0], stack[sp + 1, 1], stack[sp + 1, 2], stack[sp + 1, 3] = left, s, mid, level + 1
        sp += 2
    return count, n_tasks


@njit(**JIT)
def compact(node_min, node_max, node_a, node_n, top, tasks, starts, ends):
    """Close the gaps between the top part [0, top) and the subtrees built at [starts[k], ends[k])
    (task k's root, tasks[k, 0], is in the top part): move each subtree down and rebase its links.
    Returns the node count."""
    dst = top
    for k in range(len(starts)):
        shift = starts[k] - dst
        for i in range(starts[k], ends[k] if shift else starts[k]):     # (one in place, the first, stays)
            d = i - shift
            for a in range(3):
                node_min[d, a] = node_min[i, a]
                node_max[d, a] = node_max[i, a]
            node_n[d] = node_n[i]
            node_a[d] = node_a[i] - shift if node_n[i] == 0 else node_a[i]
        r = tasks[k, 0]
        if node_n[r] == 0:
            node_a[r] -= shift
        dst += ends[k] - starts[k]
    return dst


def build(bmin: np.ndarray, bmax: np.ndarray, max_leaf: int = MAX_LEAF, threads: int | None = None) -> BVH:
    """A BVH over primitives with bounds `bmin`, `bmax` (N,3)."""
    n = len(bmin)
    W = np.empty((n, 6))
    W[:, :3] = bmin
    W[:, 3:] = bmax
    return build_rows(W, max_leaf, threads)


def build_rows(W: np.ndarray, max_leaf: int = MAX_LEAF, threads: int | None = None) -> BVH:
    """A BVH over the primitives whose bounds are the rows (lo, hi) of W (N, 6) float64, which it
    reorders in place (into `order`). Large inputs: the root split here, the top levels below each of
    its children on a thread of their own (`_tops`), then the subtrees below them on `threads` threads
    (default Numba's count); the tree is the same on any count."""
    n = len(W)
    cap = max(2 * n - 1, 1)
    node_min = np.empty((cap, 3))
    node_max = np.empty((cap, 3))
    node_a = np.zeros(cap, dtype=np.int32)
    node_n = np.zeros(cap, dtype=np.int32)
    ids = np.arange(n, dtype=np.int32)
    if n == 0:
        node_min[0, :] = np.inf
        node_max[0, :] = -np.inf
        return BVH(node_min, node_max, node_a, node_n, ids)
    box = np.empty((1, BOX))
    range_box(W, 0, n, box, 0)
    nodes = (node_min, node_max, node_a, node_n)
    if n < PARALLEL_MIN:
        count = build_range(W, ids, 0, n, 0, box, max_leaf, 0, -1, *nodes, 0, 1, _NO_TASKS, _NO_BOX)[0]
        return BVH(node_min[:count], node_max[:count], node_a[:count], node_n[:count], ids)
    task_hi = n // TASK_SHARE
    task_lo = max(task_hi // 8, 1)
    top, tasks, task_box = _tops(W, ids, box, max_leaf, task_lo, task_hi, nodes, threads)
    count = top
    if len(tasks):
        sizes = tasks[:, 2] - tasks[:, 1]
        starts = top + np.concatenate([[0], np.cumsum(2 * sizes - 2)[:-1]])
        ends = starts.copy()

        def run(k):
            node, s, e, level = (int(x) for x in tasks[k])
            ends[k] = build_range(W, ids, s, e, level, task_box[k:k + 1], max_leaf, 0, -1, *nodes, node,
                                  int(starts[k]), _NO_TASKS, _NO_BOX)[0]

        run_tasks(run, np.argsort(-sizes, kind="stable"), threads)
        count = compact(*nodes, top, tasks, starts, ends)
    return BVH(node_min[:count], node_max[:count], node_a[:count], node_n[:count], ids)


_NO_TASKS = np.zeros((0, 4), dtype=np.int64)
_NO_BOX = np.zeros((0, BOX))


def _task_arrays(n: int, task_lo: int) -> tuple[np.ndarray, np.ndarray]:
    """Room for the tasks of a range of n primitives (each task has at least task_lo of them)."""
    return np.zeros((n // task_lo + 1, 4), dtype=np.int64), np.zeros((n // task_lo + 1, BOX))


def _tops(W, ids, box, max_leaf, task_lo, task_hi, nodes, threads):
    """The top of a parallel build, numbered as one depth-first walk of it numbers it: the root split
    here (nodes 0, 1, 2), then the top below each child (the nodes above the subtrees of task_lo to
    task_hi primitives) on threads, the left child's from node 3, the right child's from the first
    node the left one cannot reach (3 + 2 m - 2 for m primitives), moved down after it. Returns (top
    node count, tasks (K, 4) node, s, e, level, in walk order, their box rows (K, BOX))."""
    n = len(W)
    kids, kid_box = _task_arrays(2, 1)
    count, n_kids = build_range(W, ids, 0, n, 0, box, max_leaf, 1, n - 1, *nodes, 0, 1, kids, kid_box)
    if n_kids == 0:
        return count, _NO_TASKS, _NO_BOX
    m = kids[:, 2] - kids[:, 1]
    bases = [count, count + 2 * int(m[0]) - 2]
    parts = [_task_arrays(int(m[k]), task_lo) for k in range(n_kids)]
    ends, found = [0] * n_kids, [0] * n_kids

    def run(k):
        node, s, e, level = (int(x) for x in kids[k])
        ends[k], found[k] = build_range(W, ids, s, e, level, kid_box[k:k + 1], max_leaf, task_lo, task_hi, *nodes,
                                        node, bases[k], *parts[k])

    run_tasks(run, range(n_kids), threads)
    tasks = [parts[k][0][:found[k]] for k in range(n_kids)]
    count = ends[0]
    if n_kids == 2:
        count = _move_top(nodes, int(kids[1, 0]), bases[1], ends[1], count, tasks[1])
    return count, np.concatenate(tasks), np.concatenate([parts[k][1][:found[k]] for k in range(n_kids)])


def _move_top(nodes, root, first, end, dst, tasks) -> int:
    """Move a child's top (its root at `root`, its other nodes at [first, end)) down to [dst, ...): its
    internal links and its tasks' nodes (`tasks[:, 0]`, in place) renumbered. Returns the next free node."""
    shift = first - dst
    for a in nodes:
        a[dst:dst + end - first] = a[first:end].copy()
    node_a, node_n = nodes[2], nodes[3]
    mine = np.concatenate([[root], np.arange(dst, dst + end - first)])
    inner = mine[node_n[mine] == 0]
    inner = inner[~np.isin(inner, tasks[:, 0] - np.where(tasks[:, 0] >= first, shift, 0))]   # (no children yet)
    node_a[inner] -= shift
    tasks[tasks[:, 0] >= first, 0] -= shift
    return dst + end - first


@njit(inline="always", **JIT)
def slab_axis(lo, hi, o, inv, tn, tf):
    """Narrow [tn, tf] by one axis' slab. A NaN end (0 * inf: the origin exactly on a slab plane with
    a zero direction component) means the ray lies in that plane, inside the closed slab for every t:
    the axis is skipped. Checking only the NaN end would not do: with d = -0.0 the other end is -inf
    and the ray was rejected."""
    a = (lo - o) * inv
    b = (hi - o) * inv
    if a != a or b != b:
        return tn, tf
    if a > b:
        a, b = b, a
    b *= SLAB_SCALE
    return (a if a > tn else tn), (b if b < tf else tf)


@njit(inline="always", **JIT)
def slab(node_min, node_max, i, ox, oy, oz, ix, iy, iz, tmax):
    """Entry distance of the ray into box i, or INF if it misses within [0, tmax]. Conservative: the far
    distance is scaled by 1 + 2 gamma(3) (Ize 2013), comparisons are inclusive (flat boxes are hit),
    and a ray lying in a slab's plane is inside it. The definition: the kernel runs the same test
    without branches on its float32 nodes (`tracer.accel.node_entry`), which tests/tracer/test_bvh.py
    holds to this one bit for bit."""
    tn, tf = slab_axis(node_min[i, 0], node_max[i, 0], ox, ix, 0.0, tmax)
    tn, tf = slab_axis(node_min[i, 1], node_max[i, 1], oy, iy, tn, tf)
    tn, tf = slab_axis(node_min[i, 2], node_max[i, 2], oz, iz, tn, tf)
    if tn <= tf:
        return tn
    return np.inf
