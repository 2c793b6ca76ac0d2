"""The two-level BVH finds the same closest hit as testing every primitive."""

import warnings

import numpy as np
import pytest

from tracer import bvh
from tracer.accel import I_SHIFT, geometry_record, near_columns, node_entry, outward_float32
from tracer.accel import closest_hits as accel_closest_hits
from tracer.accel import surface as accel_surface
from tracer.builder import SceneBuilder, look_at_camera, rotate, scale, translate
from tracer.intersect import INF, hit_shape, hit_triangle, ray_shear
from tracer.pack import MESH_OBJECT, pack
from tracer.trace import closest_hits
from tracer.vec import xform_dir, xform_point


def _random_scene(seed):
    rng = np.random.default_rng(seed)
    b = SceneBuilder()
    b.material("m")
    for _ in range(25):
        c = rng.uniform(-5, 5, 3)
        kind = rng.integers(0, 4)
        x = translate(c) @ rotate(rng.normal(size=3), rng.uniform(0, 360)) @ scale(rng.uniform(0.3, 1.5, 3))
        if kind == 0:
            b.sphere(radius=rng.uniform(0.1, 0.8), xform=x)
        elif kind == 1:
            b.box(rng.uniform(0.1, 0.8, 3), x)
        elif kind == 2:
            b.frustum(rng.uniform(0.1, 0.8), rng.uniform(0.0, 0.8), rng.uniform(0.1, 0.8), x)
        else:
            b.capsule(rng.uniform(0.1, 0.5), rng.uniform(0.1, 0.5), x)
    pts = rng.uniform(-1, 1, (40, 3))
    tris = rng.integers(0, 40, (60, 3))
    tris = tris[(tris[:, 0] != tris[:, 1]) & (tris[:, 1] != tris[:, 2]) & (tris[:, 0] != tris[:, 2])]
    proto = b.prototype(pts, tris)
    for _ in range(4):
        b.instance(proto, translate(rng.uniform(-4, 4, 3)) @ rotate(rng.normal(size=3), rng.uniform(0, 360)))
    return b.build(look_at_camera((0, 0, 10), (0, 0, 0))), rng


def _brute(P, o, d):
    best, best_obj = INF, -1
    for obj in range(len(P.obj_kind)):
        inv = P.obj_inv[obj]
        lo = xform_point(inv, *o)        # the kernel's own arithmetic, so t agrees bit for bit
        ld = xform_dir(inv, *d)
        if P.obj_kind[obj] == MESH_OBJECT:
            p = P.obj_ref[obj]
            first = P.proto_tri_off[p]
            last = P.proto_tri_off[p + 1] if p + 1 < len(P.proto_tri_off) else len(P.tri_v)
            shear = ray_shear(*ld)
            for tri in range(first, last):
                t = hit_triangle(*lo, *shear, P.tri_v[tri], 0.0, best)[0]
                if t < best:
                    best, best_obj = t, obj
        else:
            t = hit_shape(P.obj_kind[obj], P.obj_params[obj], *lo, *ld, 0.0, best)[0]
            if t < best:
                best, best_obj = t, obj
    return best, best_obj


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bvh_closest_hit_equals_brute_force(seed):
    scene, rng = _random_scene(seed)
    P = pack(scene)
    hits = 0
    for _ in range(300):
        o = rng.uniform(-8, 8, 3)
        d = rng.uniform(-3, 3, 3) - o
        d /= np.linalg.norm(d)
        t, obj = (a[0] for a in closest_hits(P, o[None], d[None], 0.0, INF)[:2])
        tb, objb = _brute(P, o, d)
        assert obj == objb
        assert t == tb
        hits += obj >= 0
    assert hits > 75   # the test is about hits, not misses


def test_build_invariants_on_degenerate_input():
    # all centroids equal (100 identical boxes) and a flat set: no infinite recursion, every prim once
    lo = np.zeros((100, 3))
    hi = np.ones((100, 3))
    tree = bvh.build(lo, hi)
    assert sorted(tree.order) == list(range(100))
    flat_lo = np.column_stack([np.arange(50.0), np.zeros(50), np.zeros(50)])
    tree = bvh.build(flat_lo, flat_lo + [1.0, 1.0, 0.0])
    assert sorted(tree.order) == list(range(50))
    leaves = tree.node_n > 0
    assert tree.node_n[leaves].sum() == 50
    # every node contains its children
    for i in np.flatnonzero(~leaves):
        for c in (tree.node_a[i], tree.node_a[i] + 1):
            assert np.all(tree.node_min[c] >= tree.node_min[i]) and np.all(tree.node_max[c] <= tree.node_max[i])


def test_slab_accepts_rays_on_a_face_plane_and_zero_components():
    node_min = np.array([[0.0, 0.0, 0.0]])
    node_max = np.array([[1.0, 1.0, 1.0]])
    inf = np.inf
    # ray in the plane x = 0 (origin on the slab plane, d_x = 0 -> 0 * inf = NaN, ignored)
    assert bvh.slab(node_min, node_max, 0, 0.0, 0.5, -1.0, inf, inf, 1.0, inf) == 1.0
    # outside the slab with d_x = 0: miss
    assert bvh.slab(node_min, node_max, 0, -0.1, 0.5, -1.0, inf, inf, 1.0, inf) == inf
    # zero-thickness box (a flat triangle's bounds) is still hit
    assert bvh.slab(np.zeros((1, 3)), np.array([[1.0, 1.0, 0.0]]), 0, 0.5, 0.5, -1.0, inf, inf, 1.0, inf) == 1.0


# -- the kernel's 32-byte nodes (tracer.accel) ------------------------------------------------------

@pytest.mark.parametrize("lo,hi", [((-1e-300, 0.1, -0.0), (1e-300, 0.3, 0.0)),
                                    ((-3.5e38, -1e7 - 0.3, 1.0 / 3.0), (3.5e38, 1e7 + 0.3, 2.0 / 3.0)),
                                    ((-1e300, -1.0, 0.0), (1e300, 1.0, 1e-40))])
def test_float32_bounds_contain_the_float64_box(lo, hi):
    """Rounded outward: below float32's range a bound becomes the nearest float32 outside it, beyond
    it infinity, never a value inside the box, and no NumPy overflow warning on the way."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        lo32, hi32 = outward_float32(np.array([lo]), np.array([hi]))
    assert np.all(lo32.astype(np.float64) <= np.array(lo)) and np.all(hi32.astype(np.float64) >= np.array(hi))
    assert np.all(lo32 <= hi32)


@pytest.mark.parametrize("seed", [0, 1])
def test_kernel_nodes_enter_every_box_the_exact_slab_test_enters(seed):
    """Every node of the kernel's table contains its float64 box, and `node_entry` meets every box
    `tracer.bvh.slab` meets, no later: the float32 nodes lose no hit."""
    scene, rng = _random_scene(seed)
    P = pack(scene)
    G = geometry_record(P)
    lo = np.concatenate([P.tlas_min, P.blas_min])
    hi = np.concatenate([P.tlas_max, P.blas_max])
    assert np.all(G.nodes[:, 0:3].view(np.float32) <= lo) and np.all(G.nodes[:, 3:6].view(np.float32) >= hi)
    met = 0
    for _ in range(200):
        o = rng.uniform(-8, 8, 3)
        d = rng.uniform(-3, 3, 3) - o
        inv = 1.0 / d
        for i in range(len(lo)):
            exact = bvh.slab(lo, hi, i, *o, *inv, INF)
            if exact < INF:
                met += 1
                assert node_entry(G.nodes, i, *o, *inv, *near_columns(*inv), INF) <= exact
    assert met > 1000


def _kernel_node(lo, hi) -> np.ndarray:
    """A one-row kernel node table holding the float32 box [lo, hi]."""
    nodes = np.zeros((1, 8), dtype=np.int32)
    nodes.view(np.float32)[0, 0:3] = lo
    nodes.view(np.float32)[0, 3:6] = hi
    return nodes


def test_branchless_node_entry_is_the_slab_test_bit_for_bit():
    """`node_entry` picks near and far bounds by the direction's signs instead of swapping, and lets a
    NaN end fail its comparison instead of testing for it: on rays that start on the box's planes
    with +0 and -0 direction components, inside, outside and through corners, it returns exactly
    what `tracer.bvh.slab` (the swap-and-test form) returns on the same float32 bounds."""
    rng = np.random.default_rng(5)
    lo = np.array([-1.0, 0.0, 2.0], dtype=np.float32)
    hi = np.array([1.0, 0.5, 2.0], dtype=np.float32)     # z flat: a zero-thickness box
    nodes = _kernel_node(lo, hi)
    lo64, hi64 = lo.astype(np.float64)[None], hi.astype(np.float64)[None]
    planes = [np.array([lo64[0, a], hi64[0, a], 0.5 * (lo64[0, a] + hi64[0, a]), lo64[0, a] - 1.0, hi64[0, a] + 3.0])
              for a in range(3)]
    comps = np.array([0.0, -0.0, 1.0, -1.0, 0.25, -3.0])
    cases = 0
    for _ in range(3000):
        o = np.array([rng.choice(planes[a]) for a in range(3)])
        d = rng.choice(comps, 3)
        if not d.any():
            continue
        with np.errstate(divide="ignore"):
            inv = 1.0 / d
        for tmax in (INF, 1.0, 0.0):
            want = bvh.slab(lo64, hi64, 0, *o, *inv, tmax)
            got = node_entry(nodes, 0, *o, *inv, *near_columns(*inv), tmax)
            assert got == want or (np.isinf(got) and np.isinf(want)), (o, d, tmax, got, want)
            cases += want < INF
    assert cases > 1000


def test_a_translation_only_object_skips_its_transform_with_the_same_numbers():
    """`accel.to_object` and `surface` take a translated object's ray and hit without the 3x3
    products: the flag is set exactly where both linear parts are the identity, and hits and
    surfaces are the same numbers as through the full transform (== also equates -0 and +0, the
    only difference 1 x + 0 y + 0 z + c and x + c can have)."""
    rng = np.random.default_rng(7)
    b = SceneBuilder()
    b.material("m")
    shifted = []
    for k in range(24):
        c = rng.uniform(-5, 5, 3)
        moved = k % 2 == 0
        x = translate(c) if moved else translate(c) @ rotate(rng.normal(size=3), rng.uniform(1, 359))
        if k % 4 < 2:
            b.sphere(radius=rng.uniform(0.3, 0.9), xform=x)
        else:
            b.box(rng.uniform(0.2, 0.8, 3), x)
        shifted.append(moved)
    proto = b.prototype(rng.uniform(-1, 1, (12, 3)), np.arange(12).reshape(4, 3))
    b.instance(proto, translate((0.5, -0.25, 2.0)))
    b.instance(proto, translate((1.0, 2.0, -1.0)) @ scale((1.0, 1.0, 2.0)))
    shifted += [True, False]
    P = pack(b.build(look_at_camera((0, 0, 12), (0, 0, 0))))
    G = geometry_record(P)
    assert (G.inst[:, I_SHIFT] > 0).tolist() == shifted
    full = G._replace(inst=G.inst.copy())
    full.inst[:, I_SHIFT] = 0.0
    o = rng.uniform(-9, 9, (2000, 3))
    d = rng.uniform(-4, 4, (2000, 3)) - o
    d /= np.linalg.norm(d, axis=1)[:, None]
    d[::7, 0] = 0.0                      # axis-parallel components, where a zero's sign could differ
    d[::11, 1] = -0.0
    d /= np.linalg.norm(d, axis=1)[:, None]
    fast = accel_closest_hits(G, o, d, 0.0, INF)
    slow = accel_closest_hits(full, o, d, 0.0, INF)
    for a, b_ in zip(fast, slow):
        assert np.array_equal(a, b_)
    hit = np.flatnonzero(fast[1] >= 0)
    assert len(hit) > 400 and np.isin(fast[1][hit], np.flatnonzero(shifted)).sum() > 200
    for i in hit[:300]:
        args = (int(fast[1][i]), int(fast[2][i]), fast[3][i], fast[4][i], *o[i], *d[i], fast[0][i], fast[5][i])
        assert accel_surface(G, *args) == accel_surface(full, *args)
