"""Hard cases 6-9 (docs/robustness.md, "The hard-case suite"): shared edges, shared vertices, closed meshes, degenerate
triangles. Rays go through the kernel's own traversal (`closest_hits`: TLAS, instance transform, BLAS,
watertight test); Moller-Trumbore in float64 (numpy, below) is run on the same rays to show that the
cases discriminate."""

import math
import textwrap

import numpy as np
import pytest

from hardcases import camera_rays, hits, render_checked, report, transform_scene
from tracer import scene as S
from tracer.builder import SceneBuilder, look_at_camera, rotate
from tracer.intersect import INF, hit_triangle, ray_shear
from tracer.pack import pack
from tracer.render import render

# -- helpers -----------------------------------------------------------------------------------


def moller_trumbore(o, d, v0, v1, v2):
    """Vectorised textbook Moller-Trumbore (float64): (N,) hit mask for rays o, d (N,3)."""
    e1, e2 = v1 - v0, v2 - v0
    p = np.cross(d, e2)
    det = p @ e1
    inv = 1.0 / det
    s = o - v0
    u = np.einsum("ij,ij->i", s, p) * inv
    q = np.cross(s, e1)
    v = np.einsum("ij,ij->i", d, q) * inv
    t = (q @ e2) * inv
    return (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)


def _frame(rng):
    q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    return q[:, 0], q[:, 1], q[:, 2]


def _mesh_scene(points, triangles, xform=None):
    b = SceneBuilder()
    b.material("m")
    b.mesh(points, triangles, 0, xform=xform, name="/mesh")
    return b.build(look_at_camera((0, 0, 5), (0, 0, 0)))


def _aimed(rng, targets, normal, dist=(1.0, 10.0)):
    """Rays from random points of the front hemisphere (about `normal`) aimed exactly at `targets`."""
    w = rng.normal(size=targets.shape)
    w /= np.linalg.norm(w, axis=1)[:, None]
    w[w @ normal < 0] *= -1
    o = targets + w * rng.uniform(*dist, len(targets))[:, None]
    d = targets - o
    return o, d / np.linalg.norm(d, axis=1)[:, None]


# -- 6. TRI-EDGE ---------------------------------------------------------------------------------

def test_06_tri_edge_no_cracks_along_a_shared_edge():
    """Planar quad far from the origin (a ~ 1e3 N(0,1)), triangles (a,b,c) and (c,b,e), 10 random
    orientations; 50,000 rays from the front hemisphere aimed at b + s(c - b), s in [0.01, 0.99]:
    0 rays miss both triangles."""
    rng = np.random.default_rng(6)
    missed = mt_missed = 0
    for _ in range(10):
        u, v, n = _frame(rng)
        a = 1e3 * rng.normal(size=3)
        b_, c = a + 1.37 * u + 0.11 * v, a + 0.21 * u + 1.53 * v
        e = a + 1.58 * u + 1.64 * v
        P = pack(_mesh_scene([a, b_, c, e], [[0, 1, 2], [2, 1, 3]]))
        s = rng.uniform(0.01, 0.99, 5000)
        o, d = _aimed(rng, b_ + s[:, None] * (c - b_), n)
        _, obj, *_ = hits(P, o, d)
        missed += int(np.sum(obj < 0))
        mt = moller_trumbore(o, d, a, b_, c) | moller_trumbore(o, d, c, b_, e)
        mt_missed += int(np.sum(~mt))
    report("06 TRI-EDGE", rays=50000, missed=missed, moller_trumbore_missed=mt_missed)
    assert missed == 0


# -- 7. TRI-VERT ---------------------------------------------------------------------------------

def test_07_tri_vert_no_pinholes_at_a_shared_vertex():
    """A planar 6-triangle fan around vertex b (radius 0.9, rotated, centred ~1e3 N(0,1)); 5,000 rays
    aimed exactly at b: every ray hits."""
    rng = np.random.default_rng(7)
    missed = mt_missed = 0
    for _ in range(5):
        u, v, n = _frame(rng)
        b_ = 1e3 * rng.normal(size=3)
        ang = np.radians(np.arange(6) * 60.0 + rng.uniform(0, 60))
        ring = b_ + 0.9 * (np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v)
        pts = np.vstack([b_, ring])
        tris = [[0, 1 + k, 1 + (k + 1) % 6] for k in range(6)]
        P = pack(_mesh_scene(pts, tris))
        o, d = _aimed(rng, np.broadcast_to(b_, (1000, 3)).copy(), n)
        _, obj, *_ = hits(P, o, d)
        missed += int(np.sum(obj < 0))
        mt = np.zeros(len(o), dtype=bool)
        for t in tris:
            mt |= moller_trumbore(o, d, *pts[t])
        mt_missed += int(np.sum(~mt))
    report("07 TRI-VERT", rays=5000, missed=missed, moller_trumbore_missed=mt_missed)
    assert missed == 0


# -- 8. MESH-CLOSED ------------------------------------------------------------------------------

def uv_sphere(n_u, n_v, radius=1.0, jitter=(1.0, 1.0), rng=None):
    """A closed UV sphere: 2 poles + (n_v - 1) rings of n_u vertices, shared exactly (poles and seam),
    vertex radii scaled by uniform(jitter); (points, triangles)."""
    rng = rng or np.random.default_rng(0)
    th = np.pi * np.arange(1, n_v) / n_v
    ph = 2 * np.pi * np.arange(n_u) / n_u
    ring = np.stack([np.sin(th)[:, None] * np.cos(ph), np.sin(th)[:, None] * np.sin(ph),
                     np.cos(th)[:, None] * np.ones_like(ph)], axis=-1).reshape(-1, 3)
    pts = np.vstack([[0, 0, 1], ring, [0, 0, -1]]) * radius
    pts *= rng.uniform(*jitter, len(pts))[:, None]
    tris = []
    south = len(pts) - 1
    for i in range(n_u):
        j = (i + 1) % n_u
        tris.append([0, 1 + i, 1 + j])
        tris.append([south, 1 + (n_v - 2) * n_u + j, 1 + (n_v - 2) * n_u + i])
        for r in range(n_v - 2):
            a, b, c, d = (1 + r * n_u + i, 1 + r * n_u + j, 1 + (r + 1) * n_u + i, 1 + (r + 1) * n_u + j)
            tris.append([a, c, b])
            tris.append([b, c, d])
    return pts, np.array(tris)


def test_08_mesh_closed_pbrt_watertight():
    """pbrt's Triangle/Watertight: a 16 x 16 sphere with vertex radii jittered in [1, 6], poles and
    seam closed exactly; 1e5 rays from random points within 0.5 of the centre in random directions,
    then 1e4 rays aimed at random vertices: every ray hits."""
    rng = np.random.default_rng(8)
    pts, tris = uv_sphere(16, 16, 1.0, (1.0, 6.0), rng)
    P = pack(_mesh_scene(pts, tris))
    o = rng.normal(size=(100000, 3))
    o *= (0.5 * rng.uniform(0, 1, len(o)) ** (1 / 3) / np.linalg.norm(o, axis=1))[:, None]
    d = rng.normal(size=o.shape)
    d /= np.linalg.norm(d, axis=1)[:, None]
    _, obj, *_ = hits(P, o, d)
    missed_random = int(np.sum(obj < 0))
    o2 = o[:10000]
    d2 = pts[rng.integers(0, len(pts), 10000)] - o2
    _, obj2, *_ = hits(P, o2, d2 / np.linalg.norm(d2, axis=1)[:, None])
    missed_vertex = int(np.sum(obj2 < 0))
    report("08 MESH-CLOSED pbrt", random_missed=missed_random, vertex_missed=missed_vertex)
    assert missed_random == 0 and missed_vertex == 0


@pytest.fixture(scope="module")
def inside_sphere_scene():
    """Camera inside a closed 240 x 120 UV sphere (57,360 triangles, radius ~1, jittered 1 %), emissive."""
    pts, tris = uv_sphere(240, 120, 1.0, (0.99, 1.01), np.random.default_rng(80))
    b = SceneBuilder()
    m = b.material("wall", diffuse=(0, 0, 0), emissive=(1.0, 0.0, 0.0), use_specular_workflow=True,
                   specular=(0, 0, 0))
    b.mesh(pts, tris, m, name="/sphere")
    cam = look_at_camera((0.05, -0.03, 0.02), (1.0, 0.3, 0.2), focal_length=1.0, h_aperture=2.4,
                         v_aperture=1.8)
    return b.build(cam, S.Settings(160, 120, 1, 0))


@pytest.mark.parametrize("bake", [False, True], ids=["instance", "world-vertices"])
@pytest.mark.parametrize("shift", [0.0, 1e4, 1e6])
def test_08_mesh_closed_camera_inside_far_from_origin(inside_sphere_scene, shift, bake):
    """Camera inside the closed UV sphere, everything translated by T in {0, 1e4, 1e6} (through the
    instance matrix, or baked into world-space vertices): 0 crack pixels (every pixel sees the wall)."""
    scene = transform_scene(inside_sphere_scene, (shift, -0.7 * shift, 0.4 * shift), bake_meshes=bake)
    img = render_checked(scene).image
    cracks = int(np.sum(img[..., 0] < 0.999))
    report("08 MESH-CLOSED camera inside", shift=shift, bake=bake, cracks=cracks, pixels=img.shape[0] * img.shape[1])
    assert cracks == 0


# -- 9. TRI-DEGEN --------------------------------------------------------------------------------

DEGENERATE = [
    [[0, 0, 0], [1, 1, 1], [2, 2, 2]],                     # collinear
    [[0.5, -0.5, 0.2], [0.5, -0.5, 0.2], [1.0, 0.5, 0.2]],  # a repeated vertex
    [[-1, 0.3, 0.1], [1, 0.3, 0.1], [0, 0.3 + 1e-12, 0.1]],   # a needle 1e-12 wide
]


def test_09_tri_degen_rejected_at_pack_with_a_count():
    """Zero-area triangles (collinear, a repeated vertex, a needle 1e-12 wide) mixed into a mesh:
    dropped when the scene is packed, with a count in the render warnings; the BVH builds; rays aimed
    at them find only the good triangles or nothing; no NaN anywhere."""
    good = [[[-3, -3, -1], [3, -3, -1], [0, 3, -1]]]
    tris = np.array(good + DEGENERATE, dtype=np.float64)
    b = SceneBuilder()
    m = b.material("m", diffuse=(0.5, 0.5, 0.5))
    b.mesh(tris.reshape(-1, 3), np.arange(len(tris) * 3).reshape(-1, 3), m, name="/mixed")
    b.mesh(np.array(DEGENERATE, dtype=np.float64).reshape(-1, 3), np.arange(9).reshape(-1, 3), m, name="/bad")
    b.distant_light((0, 0, -1), (1, 1, 1))
    cam = look_at_camera((0.3, 0.2, 6), (0.3, 0.2, 0), focal_length=3.5, h_aperture=3.6, v_aperture=3.6)
    scene = b.build(cam, S.Settings(48, 48, 1, 0))
    warnings = []
    P = pack(scene, warnings)
    assert "mesh /mixed: 3 zero-area triangle(s) dropped" in warnings
    assert "mesh /bad: 3 zero-area triangle(s) dropped (nothing left: not drawn)" in warnings
    assert len(P.tri_v) == 1 and len(P.obj_kind) == 1
    res = render_checked(scene)
    assert "mesh /mixed: 3 zero-area triangle(s) dropped" in res.warnings
    # rays at the degenerate triangles' centroids and vertices: they hit the good triangle behind
    targets = np.array(DEGENERATE).reshape(-1, 3)
    targets = np.vstack([targets, np.array(DEGENERATE).mean(axis=1)])
    o = targets + [0.01, 0.02, 5.0]
    d = (targets - o) / np.linalg.norm(targets - o, axis=1)[:, None]
    t, obj, part, b1, b2, _ = hits(P, o, d)
    assert np.all((obj == -1) | (part == 0))
    assert np.all(np.isfinite(b1) & np.isfinite(b2))
    report("09 TRI-DEGEN", dropped=6, rays=len(o))


def test_09_tri_degen_directly_no_nan_and_pbrt_bad_case():
    """The watertight test itself returns a miss (never NaN) on degenerate triangles, including
    pbrt's Triangle/BadCases ray (tMax = 0.9999, unnormalised direction): no hit."""
    p = np.array([[-1113.45459, -79.049614, -56.2431908], [-1113.45459, -87.0922699, -56.2431908],
                  [-1113.45459, -79.2090149, -56.2431908]])
    o = (-1081.47925, 99.9999542, 87.7701111)
    d = (-32.1072998, -183.355865, -144.607635)
    t, b1, b2 = hit_triangle(*o, *ray_shear(*d), p, 0.0, 0.9999)
    assert t == INF
    rng = np.random.default_rng(9)
    for tri in DEGENERATE:
        v = np.array(tri, dtype=np.float64)
        for _ in range(2000):
            tgt = v[rng.integers(0, 3)] * rng.uniform(0, 1) + v.mean(axis=0) * rng.uniform(0, 1)
            oo = tgt + rng.normal(size=3) * 3
            dd = tgt - oo
            t, b1, b2 = hit_triangle(*oo, *ray_shear(*dd), v, 0.0, INF)
            assert math.isfinite(b1) and math.isfinite(b2)
            assert t == INF or math.isfinite(t)


def test_09_tri_degen_usd_meshes_drop_them_with_a_count(tmp_path):
    """usd_io.geometry drops the same zero-area triangles when a USD mesh is loaded, with a count."""
    import usd_io
    pts = [(-3, -3, -1), (3, -3, -1), (0, 3, -1), (0, 0, 0), (1, 1, 1), (2, 2, 2), (0.5, -0.5, 0.2),
           (1.0, 0.5, 0.2), (-1, 0.3, 0.1), (1, 0.3, 0.1), (0, 0.3 + 1e-12, 0.1)]
    text = textwrap.dedent(f"""\
        #usda 1.0
        (
            upAxis = "Y"
            metersPerUnit = 1
        )
        def Mesh "M"
        {{
            uniform token subdivisionScheme = "none"
            int[] faceVertexCounts = [3, 3, 3, 3]
            int[] faceVertexIndices = [0, 1, 2, 3, 4, 5, 6, 6, 7, 8, 9, 10]
            point3f[] points = [{", ".join(f"({x}, {y}, {z})" for x, y, z in pts)}]
        }}
        def Camera "Camera"
        {{
            double3 xformOp:translate = (0, 0, 20)
            uniform token[] xformOpOrder = ["xformOp:translate"]
        }}
        """)
    path = tmp_path / "degenerate.usda"
    path.write_text(text)
    conv = usd_io.load_scene(path, width=16, height=16)
    assert "mesh /M: 3 zero-area triangle(s) dropped" in conv.warnings
    assert len(conv.scene.meshes.prototypes[0].triangles) == 1
    res = render(conv.scene)
    assert res.stats.nonfinite_samples == 0 and not any("zero-area" in w for w in res.warnings)
