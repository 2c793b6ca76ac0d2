"""The binned-SAH tree by its definition (`tracer.bvh`'s docstring), in numpy, one node at a time: the
tests compare the compiled builder's tree with it leaf by leaf."""

import numpy as np

from tracer import bvh


def _area(lo, hi):
    d = hi - lo
    return 2.0 * (d[0] * d[1] + d[1] * d[2] + d[2] * d[0])


def reference_leaves(bmin, bmax, max_leaf=bvh.MAX_LEAF) -> set:
    """The leaves (frozensets of primitive ids) of the binned-SAH tree over boxes bmin, bmax (N, 3):
    the axis of the widest centroid extent, N_BINS bins over it, the split after the bin of least
    area-weighted count (the first of equal costs). Only for inputs that stay above SAH_DEPTH."""
    cent = 0.5 * (bmin + bmax)
    leaves, todo = set(), [(np.arange(len(bmin)), 0)]
    while todo:
        ids, level = todo.pop()
        c = cent[ids]
        clo, chi = c.min(axis=0), c.max(axis=0)
        axis = int(np.argmax(chi - clo))
        ext = chi[axis] - clo[axis]
        if len(ids) <= max_leaf or not ext > 0.0:
            leaves.add(frozenset(ids.tolist()))
            continue
        assert level < bvh.SAH_DEPTH, "the reference covers SAH levels only"
        b = np.clip(((c[:, axis] - clo[axis]) * (bvh.N_BINS / ext)).astype(np.int64), 0, bvh.N_BINS - 1)
        costs = np.full(bvh.N_BINS - 1, np.inf)
        for i in range(bvh.N_BINS - 1):
            left = b <= i
            n_left = int(left.sum())
            if 0 < n_left < len(ids):
                lo, hi = bmin[ids], bmax[ids]
                costs[i] = (_area(lo[left].min(axis=0), hi[left].max(axis=0)) * n_left
                            + _area(lo[~left].min(axis=0), hi[~left].max(axis=0)) * (len(ids) - n_left))
        left = b <= int(np.argmin(costs))
        todo += [(ids[left], level + 1), (ids[~left], level + 1)]
    return leaves
