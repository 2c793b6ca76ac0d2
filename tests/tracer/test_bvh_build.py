"""The compiled builder makes the binned-SAH tree of the definition, with exact bounds, the same on
any thread count; the packing pass keeps and drops the triangles `tracer.meshfacts` says."""

import numpy as np
import pytest

from tests.tracer.bvh_reference import reference_leaves
from tracer import bvh, threads
from tracer.accel import geometry_record, outward_float32
from tracer.builder import SceneBuilder, look_at_camera
from tracer.geometry_rows import node_rows
from tracer.meshfacts import zero_area
from tracer.meshpack import kept_boxes
from tracer.pack import pack


def height_field(n):
    """benchmarks/speed.py's field: 2 n^2 triangles over a bumpy grid (many equal centroid coordinates)."""
    x = np.linspace(-1.0, 1.0, n + 1)
    X, Y = np.meshgrid(x, x, indexing="ij")
    Z = 0.08 * np.sin(7.0 * X) * np.cos(5.0 * Y) + 0.03 * np.sin(23.0 * X + 11.0 * Y)
    points = np.stack([X, Z, Y], axis=-1).reshape(-1, 3)
    i = np.arange(n)
    a = (i[:, None] * (n + 1) + i[None, :]).ravel()
    tris = np.concatenate([np.stack([a, a + n + 1, a + 1], 1), np.stack([a + 1, a + n + 1, a + n + 2], 1)])
    return points, tris


def soup(n, seed):
    """n random triangles of mixed sizes in a unit cube."""
    rng = np.random.default_rng(seed)
    c = rng.uniform(-1, 1, (n, 1, 3))
    return c + rng.normal(size=(n, 3, 3)) * 10.0 ** rng.uniform(-3, -1, (n, 1, 1))


def field_triangles(n):
    points, tris = height_field(n)
    return points[tris]


def leaves(tree) -> set:
    return {frozenset(tree.order[a:a + k].tolist()) for a, k in zip(tree.node_a, tree.node_n) if k > 0}


def subtree_ranges(tree):
    """(first, end) of every node's slots in `order` (a subtree's leaves are one contiguous range)."""
    n = len(tree.node_a)
    first, end = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64)
    for i in range(n - 1, -1, -1):          # children come after their parent
        if tree.node_n[i] > 0:
            first[i], end[i] = tree.node_a[i], tree.node_a[i] + tree.node_n[i]
        else:
            l = tree.node_a[i]
            first[i], end[i] = first[l], end[l + 1]
    return first, end


def assert_exact_bounds(tree, bmin, bmax):
    """Every node's bounds are exactly the union of its primitives' bounds (float64)."""
    first, end = subtree_ranges(tree)
    for i in range(len(tree.node_a)):
        ids = tree.order[first[i]:end[i]]
        assert np.array_equal(tree.node_min[i], bmin[ids].min(axis=0))
        assert np.array_equal(tree.node_max[i], bmax[ids].max(axis=0))


@pytest.mark.parametrize("v", [field_triangles(30), soup(3000, 1)], ids=["height field", "soup"])
def test_the_tree_is_the_binned_sah_tree_with_exact_bounds(v):
    bmin, bmax = v.min(axis=1), v.max(axis=1)
    tree = bvh.build(bmin, bmax)
    assert leaves(tree) == reference_leaves(bmin, bmax)
    assert sorted(tree.order) == list(range(len(v)))
    assert_exact_bounds(tree, bmin, bmax)


def test_the_parallel_build_is_the_serial_tree_on_any_thread_count(monkeypatch):
    """Above PARALLEL_MIN the top levels hand subtrees to threads: the same leaves and bounds as the
    one-thread serial build, and the same arrays, node for node, on 1 and 2 threads."""
    v = np.concatenate([field_triangles(120), soup(40_000, 2)])       # 68,800 triangles
    bmin, bmax = v.min(axis=1), v.max(axis=1)
    assert len(v) >= bvh.PARALLEL_MIN
    calls = []
    run_tasks = bvh.run_tasks
    monkeypatch.setattr(bvh, "run_tasks", lambda run, order, n: (calls.append(len(order)), run_tasks(run, order, n)))
    one, two = bvh.build(bmin, bmax, threads=1), bvh.build(bmin, bmax, threads=2)
    assert calls[::2] == [2, 2] and calls[1] > 4            # the root's children's tops, then the subtrees
    for a, b in zip(one, two):
        assert np.array_equal(a, b)
    monkeypatch.setattr(bvh, "PARALLEL_MIN", len(v) + 1)
    serial = bvh.build(bmin, bmax)
    assert len(calls) == 4 and leaves(serial) == leaves(two) and len(serial.node_a) == len(two.node_a)
    assert_exact_bounds(two, bmin, bmax)
    first, end = subtree_ranges(two)
    assert np.all(first[two.node_n == 0] < end[two.node_n == 0])


def test_the_tops_are_numbered_as_one_walk_of_the_top():
    """The root split, then the tops below its two children on threads, give the nodes, links, tasks
    and rows that one depth-first walk of the whole top gives (the one-thread numbering)."""
    v = np.concatenate([field_triangles(120), soup(40_000, 2)])
    W = np.concatenate([v.min(axis=1), v.max(axis=1)], axis=1)
    n = len(W)
    task_hi = n // bvh.TASK_SHARE
    task_lo = task_hi // 8
    box = np.empty((1, bvh.BOX))
    bvh.range_box(W, 0, n, box, 0)
    out = []
    for parallel in (False, True):
        rows, ids = W.copy(), np.arange(n, dtype=np.int32)
        nodes = (np.zeros((2 * n, 3)), np.zeros((2 * n, 3)), np.zeros(2 * n, dtype=np.int32), np.zeros(2 * n, dtype=np.int32))
        if parallel:
            top, tasks, task_box = bvh._tops(rows, ids, box, bvh.MAX_LEAF, task_lo, task_hi, nodes, 2)
        else:
            tasks, task_box = bvh._task_arrays(n, task_lo)
            top, k = bvh.build_range(rows, ids, 0, n, 0, box, bvh.MAX_LEAF, task_lo, task_hi, *nodes, 0, 1, tasks, task_box)
            tasks, task_box = tasks[:k], task_box[:k]
        out.append([top, tasks, task_box, rows, ids, *(a[:top] for a in nodes)])
    assert out[0][0] > 7 and len(out[0][1]) > 4                        # a top of several levels
    for a, b in zip(*out):
        assert np.array_equal(a, b)


def lone_outlier(n):
    """n - 1 small triangles near the origin and one far away: the root splits off a one-triangle leaf."""
    v = soup(n, 5)
    v[0] += 1e6
    return v


def same_centroids(n):
    """n boxes of one centroid: the root is a leaf."""
    return np.broadcast_to(np.array([[-1.0, 0, 0], [1.0, 0, 0], [0, 0, 0]]), (n, 3, 3)) * np.arange(1, n + 1)[:, None, None]


@pytest.mark.parametrize("make", [lone_outlier, same_centroids])
def test_a_parallel_build_whose_root_has_one_child_or_none_to_split(monkeypatch, make):
    """The tops below the root's children: one child a leaf, or the root itself a leaf (every centroid
    the same): the same arrays on 1 and 2 threads, the leaves and node count of the serial build."""
    v = make(bvh.PARALLEL_MIN)
    bmin, bmax = v.min(axis=1), v.max(axis=1)
    one, two = bvh.build(bmin, bmax, threads=1), bvh.build(bmin, bmax, threads=2)
    for a, b in zip(one, two):
        assert np.array_equal(a, b)
    monkeypatch.setattr(bvh, "PARALLEL_MIN", len(v) + 1)
    serial = bvh.build(bmin, bmax)
    assert leaves(serial) == leaves(two) and len(serial.node_a) == len(two.node_a)
    assert_exact_bounds(two, bmin, bmax)
    if make is same_centroids:
        assert len(two.node_a) == 1 and two.node_n[0] == len(v)
    else:
        kids = two.node_a[0], two.node_a[0] + 1
        assert sorted(two.node_n[k] for k in kids)[0] == 0 and max(two.node_n[k] for k in kids) == 1


# -- the packing pass ---------------------------------------------------------------------------

def awkward_triangles(seed):
    """Random triangles, and ones at the zero-area threshold: needles, collinear and repeated corners."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(3000, 3, 3))
    needle = v[:1000].copy()
    needle[:, 2] = 0.5 * (needle[:, 0] + needle[:, 1]) + rng.normal(size=(1000, 3)) * 10.0 ** rng.uniform(-14, -11, (1000, 1))
    repeated = v[1000:1200].copy()
    repeated[:, 1] = repeated[:, 0]
    return np.concatenate([v, needle, repeated]) * 10.0 ** rng.uniform(-8, 8, (4200, 1, 1))


@pytest.mark.parametrize("pieces", [1, 3])
def test_the_packing_pass_keeps_what_meshfacts_keeps(monkeypatch, pieces):
    v = awkward_triangles(pieces)
    points, tris = v.reshape(-1, 3), np.arange(3 * len(v)).reshape(-1, 3)
    material = np.arange(len(v)) % 3
    dropped = np.array([0, 1, 0], dtype=np.uint8)                      # material 1 is not packed
    monkeypatch.setattr(threads, "MIN_PIECE", len(v) // pieces)
    assert len(threads.range_pieces(len(v), pieces)) == pieces
    W, kept, zero = kept_boxes(points, tris, material, dropped, threads=pieces)
    zero_mask = zero_area(v)
    assert 500 < zero_mask.sum() < 1500                                 # both sides of the threshold
    assert kept.tolist() == np.flatnonzero(~zero_mask & (material != 1)).tolist()
    assert zero == int(np.sum(zero_mask & (material != 1)))
    assert np.array_equal(W[:, :3], v[kept].min(axis=1)) and np.array_equal(W[:, 3:], v[kept].max(axis=1))


def test_packed_triangles_are_the_prototypes_in_bvh_order():
    points, tris = height_field(12)
    rng = np.random.default_rng(3)
    normals = rng.normal(size=(len(tris), 3, 3))
    b = SceneBuilder()
    m = b.material("m"), b.material("n")
    b.mesh(points, tris, np.arange(len(tris)) % 2, name="/smooth", corner_normals=normals)
    b.mesh(points + 3.0, tris, m[0], name="/flat")
    sources = []
    P = pack(b.build(look_at_camera((0, 5, 5), (0, 0, 0))), sources=sources)
    G = geometry_record(P)
    off = P.proto_tri_off
    for k, proto in enumerate((points, points + 3.0)):
        part = slice(int(off[k]), int(off[k]) + len(tris))
        assert np.array_equal(P.tri_v[part], proto[tris][sources[k]])
        assert np.array_equal(G.tri_s[part, 10], (np.arange(len(tris)) % 2 if k == 0 else np.zeros(len(tris)))[sources[k]])
    assert np.array_equal(G.tri_s[:len(tris), :9], normals[sources[0]].reshape(-1, 9))
    assert np.all(G.tri_s[len(tris):, :10] == 0.0)
    assert np.all(G.tri_s[:len(tris), 9] == 1.0)


def test_node_rows_round_outward_as_outward_float32():
    rng = np.random.default_rng(4)
    x = rng.normal(size=(20000, 3)) * 10.0 ** rng.integers(-48, 48, (20000, 3))
    x = np.concatenate([x, [[0.0, -0.0, 1e-300], [-1e-300, 3.5e38, -3.5e38], [1.0, -0.5, 2.0 ** -149],
                            [1e-46, -1e-46, 3.4028234663852886e38], [np.inf, -np.inf, 1.0 / 3.0]]])
    nodes = np.zeros((len(x), 8), dtype=np.int32)
    a, n = np.arange(len(x), dtype=np.int32), np.arange(len(x), dtype=np.int32) % 3
    node_rows(x, x, a, n, nodes.view(np.float32), nodes, 0, 100, 7, 0, len(x))
    with np.errstate(over="ignore"):
        lo32, hi32 = outward_float32(x, x)
    assert np.array_equal(nodes[:, 0:3], lo32.view(np.int32)) and np.array_equal(nodes[:, 3:6], hi32.view(np.int32))
    assert np.array_equal(nodes[:, 6], np.where(n > 0, a + 100, a + 7)) and np.array_equal(nodes[:, 7], n)


@pytest.mark.parametrize("pieces", [1, 3])
def test_node_table_is_the_numpy_construction(monkeypatch, pieces):
    """The node table of three prototypes (one drawn twice), its rows filled in pieces that cut through
    prototypes: float32 bounds as `outward_float32` rounds them, leaves offset to the prototype's
    triangles, internal links to its nodes after the TLAS."""
    b = SceneBuilder()
    b.material("m")
    protos = [b.prototype(*height_field(k), 0) for k in (5, 9, 4)]
    for p in protos + [protos[1]]:
        b.instance(p)
    P = pack(b.build(look_at_camera((0, 5, 5), (0, 0, 0))))
    monkeypatch.setattr(threads, "MIN_PIECE", len(P.blas_a) // pieces)
    monkeypatch.setattr(threads, "thread_count", lambda n: pieces)
    assert len(threads.range_pieces(len(P.blas_a))) == pieces
    nodes = geometry_record(P).nodes
    n_tl = len(P.tlas_a)
    lo32, hi32 = outward_float32(np.concatenate([P.tlas_min, P.blas_min]), np.concatenate([P.tlas_max, P.blas_max]))
    proto = np.searchsorted(P.proto_node_off, np.arange(len(P.blas_a)), side="right") - 1
    links = np.where(P.blas_n > 0, P.blas_a + P.proto_tri_off[proto], P.blas_a + P.proto_node_off[proto] + n_tl)
    assert np.array_equal(nodes[:, 0:3], lo32.view(np.int32)) and np.array_equal(nodes[:, 3:6], hi32.view(np.int32))
    assert np.array_equal(nodes[:n_tl, 6], P.tlas_a) and np.array_equal(nodes[n_tl:, 6], links)
    assert np.array_equal(nodes[:, 7], np.concatenate([P.tlas_n, P.blas_n]))
