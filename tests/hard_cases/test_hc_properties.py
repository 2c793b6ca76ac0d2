"""Property-based hard cases (hypothesis): random rays against random spheres, boxes, cylinders, cones
and triangles compared with an mpmath (200-bit) reference; random closed meshes (subdivided, jittered,
far from the origin) never let a ray out; random nested dielectrics never produce NaN or energy.

Examples are derandomised (the same on every run, so the suite is a regression test); set
HYPOTHESIS_PROFILE=explore for fresh random examples (and HC_EXAMPLES=10 for more of them). A ray whose hit/miss answer is within 1e-9
(relative) of changing, such as a near-tangent ray or one within 1e-9 of an edge, is too close to
call in float64: there only the answer's finiteness is checked.
"""

import math
import os

import mpmath
import numpy as np
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

from hardcases import MPF, hits, render_checked, report
from tracer import scene as S
from tracer.builder import SceneBuilder, look_at_camera, rotate, scale, translate
from tracer.intersect import INF, hit_box, hit_frustum, hit_sphere, hit_triangle, ray_shear
from tracer.pack import pack

settings.register_profile("hardcases", deadline=None, derandomize=True, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
settings.register_profile("explore", deadline=None, derandomize=False, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "hardcases"))
#: HC_EXAMPLES=10 runs ten times as many examples (for exploring, not for CI).
N = int(os.environ.get("HC_EXAMPLES", "1"))

EPS = 2.0 ** -53
MARGIN = 1e-9          # hit/miss decisions closer than this (relative) are not checked
K_TOL = 64             # error allowance in ulps of the problem's magnitude, over the conditioning

coord = st.floats(-1.0, 1.0, allow_nan=False)
exponent = st.floats(-3.0, 3.0)


def unit(v):
    v = np.asarray(v, dtype=np.float64)
    n = np.linalg.norm(v)
    assume(n > 1e-3)
    return v / n


@st.composite
def rays(draw, size):
    """A ray from a random point (up to 4 sizes away, sometimes inside) towards a random point of the
    shape's neighbourhood, with a random length of direction (rays in object space are unnormalised)."""
    o = np.array([draw(coord) for _ in range(3)]) * size * draw(st.sampled_from([0.5, 2.0, 4.0]))
    tgt = np.array([draw(coord) for _ in range(3)]) * size * 1.2
    d = unit(tgt - o) * 10.0 ** draw(st.floats(-2, 2))
    if draw(st.booleans()):                       # axis-aligned components
        k = draw(st.integers(0, 2))
        d[k] = 0.0 if draw(st.booleans()) else -0.0
        assume(np.linalg.norm(d) > 0)
    return o, d


def _check(t, t_ref, margin, cond, scale_, d):
    """Compare the tracer's t with the reference: hit/miss agree unless too close to call; t within
    K_TOL ulps of the problem's scale, divided by the conditioning (cosine of incidence)."""
    assert t == INF or math.isfinite(t)
    if margin is not None and margin < MARGIN:
        return "ambiguous"
    if t_ref is None:
        assert t == INF, f"false hit at t = {t}"
        return "miss"
    assert t != INF, f"missed a hit at t = {float(t_ref)}"
    nd = float(np.linalg.norm(d))
    tol = K_TOL * EPS * (scale_ / nd + abs(float(t_ref))) / max(cond, 1e-300)
    assert abs(t - float(t_ref)) <= tol, (t, float(t_ref), tol)
    return "hit"


def _mp(v):
    return [MPF(float(x)) for x in v]


def _dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def _cos(d, n):
    return float(abs(_dot(d, n)) / mpmath.sqrt(_dot(d, d) * _dot(n, n)))


# -- spheres ---------------------------------------------------------------------------------------

def mp_sphere(o, d, r):
    O, D, R = _mp(o), _mp(d), MPF(float(r))
    a, b, c = _dot(D, D), _dot(O, D), _dot(O, O) - R * R
    disc = b * b - a * c
    margin = float(abs(disc) / (a * R * R))           # relative distance from tangency
    if disc < 0:
        return None, margin, 1.0
    s = mpmath.sqrt(disc)
    for t in ((-b - s) / a, (-b + s) / a):
        if t > 0:
            p = [x + t * y for x, y in zip(O, D)]
            return t, min(margin, float(t * mpmath.sqrt(a) / R)), _cos(D, p)
    return None, margin, 1.0


@settings(max_examples=300 * N)
@given(exponent, st.data())
def test_prop_sphere_vs_mpmath(e, data):
    r = 10.0 ** e
    o, d = data.draw(rays(r))
    t, _ = hit_sphere(*o, *d, r, 0.0, INF)
    t_ref, margin, cond = mp_sphere(o, d, r)
    event(_check(t, t_ref, margin, cond, float(np.abs(o).max()) + r, d))


# -- boxes -----------------------------------------------------------------------------------------

def mp_box(o, d, h):
    O, D, H = _mp(o), _mp(d), _mp(h)
    tn, tf = MPF("-inf"), MPF("inf")
    margin = 1.0
    for i in range(3):
        if D[i] == 0:
            gap = H[i] - abs(O[i])
            margin = min(margin, float(abs(gap) / H[i]))
            if gap < 0:
                return None, margin, 1.0
            continue
        t1, t2 = (-H[i] - O[i]) / D[i], (H[i] - O[i]) / D[i]
        tn, tf = max(tn, min(t1, t2)), min(tf, max(t1, t2))
    if tn > tf:
        return None, min(margin, float((tn - tf) * mpmath.sqrt(_dot(D, D)) / max(H))), 1.0
    for t in (tn, tf):
        if t > 0:
            p = [x + t * y for x, y in zip(O, D)]
            # distance of the hit from the face's edges (relative), and from t = 0
            rel = [abs(H[i] - abs(p[i])) / H[i] for i in range(3)]
            face = int(np.argmin([float(x) for x in rel]))
            edge = min(float(rel[i]) for i in range(3) if i != face)
            n = [MPF(0)] * 3
            n[face] = MPF(1)
            return t, min(margin, edge, float(t * mpmath.sqrt(_dot(D, D)) / max(H))), _cos(D, n)
    return None, margin, 1.0


@settings(max_examples=300 * N)
@given(st.tuples(exponent, exponent, exponent), st.data())
def test_prop_box_vs_mpmath(es, data):
    h = [10.0 ** (e / 3) for e in es]
    o, d = data.draw(rays(max(h)))
    t, _ = hit_box(*o, *d, *h, 0.0, INF)
    t_ref, margin, cond = mp_box(o, d, h)
    event(_check(t, t_ref, margin, cond, float(np.abs(o).max()) + max(h), d))


# -- cylinders and cones (frustum) -----------------------------------------------------------------

def mp_frustum(o, d, rb, rt, h):
    O, D = _mp(o), _mp(d)
    rb, rt, h = MPF(float(rb)), MPF(float(rt)), MPF(float(h))
    k = (rt - rb) / (2 * h)
    m = (rt + rb) / 2
    size = max(rb, rt, h)
    cands = []
    # side: (ox + t dx)^2 + (oy + t dy)^2 = (k (oz + t dz) + m)^2
    ro = k * O[2] + m
    A = D[0] ** 2 + D[1] ** 2 - k * k * D[2] ** 2
    B = O[0] * D[0] + O[1] * D[1] - k * D[2] * ro
    C = O[0] ** 2 + O[1] ** 2 - ro * ro
    roots = []
    margin = 1.0
    disc_rel = 1.0
    if A != 0:
        disc = B * B - A * C
        scale_ = (D[0] ** 2 + D[1] ** 2 + k * k * D[2] ** 2) * size * size
        disc_rel = float(abs(disc) / scale_)
        margin = min(margin, disc_rel)
        if disc >= 0:
            s = mpmath.sqrt(disc)
            roots = [(-B - s) / A, (-B + s) / A]
    elif B != 0:
        roots = [-C / (2 * B)]
    for t in roots:
        if t > 0:
            z = O[2] + t * D[2]
            if abs(z) <= h and k * z + m >= 0:
                p = [O[0] + t * D[0], O[1] + t * D[1], z]
                n = [p[0], p[1], -k * (k * z + m)]
                edge = min(abs(h - abs(z)) / h, abs(k * z + m) / size if k != 0 else MPF(1))
                # conditioning: the incidence, and the nearness of a double root (apex of a cone)
                cond = min(_cos(D, n) if _dot(n, n) > 0 else 1.0, math.sqrt(disc_rel))
                cands.append((t, float(edge), cond))
            else:
                margin = min(margin, float(abs(h - abs(z)) / h))
    for zc, rc in ((-h, rb), (h, rt)):
        if rc > 0 and D[2] != 0:
            t = (zc - O[2]) / D[2]
            if t > 0:
                rho2 = (O[0] + t * D[0]) ** 2 + (O[1] + t * D[1]) ** 2
                edge = float(abs(rc * rc - rho2) / (rc * rc))
                if rho2 <= rc * rc:
                    cands.append((t, edge, _cos(D, [0, 0, 1])))
                else:
                    margin = min(margin, edge)
    if not cands:
        return None, margin, 1.0
    t, edge, cond = min(cands, key=lambda c: c[0])
    tn = float(t * mpmath.sqrt(_dot(D, D)) / size)
    # two surfaces meeting at nearly the same t (the rim): either is right
    close = [c for c in cands if c is not None and abs(c[0] - t) * mpmath.sqrt(_dot(D, D)) / size < MARGIN]
    return t, min(margin, edge, tn, 1.0 if len(close) == 1 else 0.0), cond


@settings(max_examples=300 * N)
@given(exponent, st.sampled_from(["cylinder", "cone", "frustum"]), st.floats(0.05, 1.0), st.floats(0.05, 2.0),
       st.data())
def test_prop_cylinder_cone_vs_mpmath(e, kind, ratio, hh, data):
    r = 10.0 ** e
    rb, rt = {"cylinder": (r, r), "cone": (r, 0.0), "frustum": (r, r * ratio)}[kind]
    h = r * hh
    o, d = data.draw(rays(max(r, h)))
    t, _ = hit_frustum(*o, *d, rb, rt, h, 0.0, INF)
    t_ref, margin, cond = mp_frustum(o, d, rb, rt, h)
    event(_check(t, t_ref, margin, cond, float(np.abs(o).max()) + max(r, h), d))


# -- triangles -------------------------------------------------------------------------------------

def mp_triangle(o, d, v):
    O, D = _mp(o), _mp(d)
    V = [_mp(x) for x in v]
    e1 = [a - b for a, b in zip(V[1], V[0])]
    e2 = [a - b for a, b in zip(V[2], V[0])]
    s = [a - b for a, b in zip(O, V[0])]
    n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
    if _dot(n, n) == 0:
        return None, 1.0, 1.0                 # zero area: no hit, ever
    e3 = [a - b for a, b in zip(V[2], V[1])]
    longest2 = max(_dot(e, e) for e in (e1, e2, e3))
    aspect = float(mpmath.sqrt(_dot(n, n)) / longest2)
    if aspect <= 1e-12:
        return None, 0.0, 1.0                 # degenerate (tracer.pack drops it): too close to call
    # conditioning: the incidence, and the triangle's shape (t is a barycentric mean, and the
    # barycentrics of a needle are only as good as eps / aspect)
    cond = min(_cos(D, n), aspect)
    if cond < 1e-12:
        return None, 0.0, 1.0
    # Cramer's rule on [-d, e1, e2] (t, u, w) = o - v0, in 200 bits
    def det3(a, b, c):
        return (a[0] * (b[1] * c[2] - b[2] * c[1]) - b[0] * (a[1] * c[2] - a[2] * c[1])
                + c[0] * (a[1] * b[2] - a[2] * b[1]))
    nd = [-x for x in D]
    den = det3(nd, e1, e2)
    if den == 0:
        return None, 0.0, 1.0
    t, u, w = det3(s, e1, e2) / den, det3(nd, s, e2) / den, det3(nd, e1, s) / den
    margin = float(min(u, w, 1 - u - w))
    size = max(max(abs(x) for x in p) for p in V) + max(abs(x) for x in O)
    if margin < 0 or t <= 0:
        return None, abs(margin), cond
    return t, min(abs(margin), float(t * mpmath.sqrt(_dot(D, D)) / size)), cond


@settings(max_examples=300 * N)
@given(exponent, st.floats(-6, 6), st.data())
def test_prop_triangle_vs_mpmath(e, far, data):
    size = 10.0 ** e
    c = np.array([data.draw(coord) for _ in range(3)]) * 10.0 ** far
    v = c + np.array([[data.draw(coord) for _ in range(3)] for _ in range(3)]) * size
    o, d = data.draw(rays(size))
    o = o + c
    if data.draw(st.booleans()):              # aim at a point of the triangle (half the rays)
        w = np.array([data.draw(st.floats(0, 1)) for _ in range(3)]) + 1e-3
        d = unit((w / w.sum()) @ v - o) * np.linalg.norm(d)
    t, b1, b2 = hit_triangle(*o, *ray_shear(*d), v, 0.0, INF)
    assert math.isfinite(b1) and math.isfinite(b2)
    t_ref, margin, cond = mp_triangle(o, d, v)
    event(_check(t, t_ref, margin, cond, float(np.abs(o).max() + np.abs(v).max()), d))


# -- closed meshes never let a ray through ---------------------------------------------------------

def icosphere(level):
    """A closed icosahedron subdivided `level` times (shared midpoints), on the unit sphere."""
    t = (1 + 5 ** 0.5) / 2
    pts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t), (0, -1, -t), (0, 1, -t),
           (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    pts = [np.array(p) / np.linalg.norm(p) for p in pts]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4), (11, 10, 2),
             (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8), (3, 8, 9), (4, 9, 5), (2, 4, 11),
             (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    for _ in range(level):
        cache = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                m = pts[a] + pts[b]
                pts.append(m / np.linalg.norm(m))
                cache[key] = len(pts) - 1
            return cache[key]
        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    return np.array(pts), np.array(faces)


@settings(max_examples=40 * N)
@given(st.integers(0, 3), st.floats(0.0, 0.3), st.floats(-4, 4), st.floats(0, 7), st.booleans(),
       st.integers(0, 2 ** 31 - 1))
def test_prop_closed_meshes_are_watertight(level, jitter, size_e, far_e, baked, seed):
    """A subdivided icosphere with radial jitter, random anisotropic scale, rotation and a translation
    up to 1e7 (in the instance matrix or baked into world vertices): 3,000 rays from points inside,
    in random directions and aimed at vertices and edge midpoints, all hit it."""
    rng = np.random.default_rng(seed)
    pts, tris = icosphere(level)
    pts = pts * rng.uniform(1 - jitter, 1 + jitter, len(pts))[:, None]
    size = 10.0 ** size_e
    aniso = 10.0 ** rng.uniform(-0.5, 0.5, 3)
    shift = rng.normal(size=3) * 10.0 ** far_e
    x = translate(shift) @ rotate(rng.normal(size=3), rng.uniform(0, 360)) @ scale(size * aniso)
    b = SceneBuilder()
    b.material("m")
    if baked:
        b.mesh(pts @ x[:3, :3].T + x[:3, 3], tris, 0, name="/mesh")
    else:
        try:
            b.mesh(pts, tris, 0, xform=x, name="/mesh")
        except S.SceneError:          # builder's own inverse check refuses some far, small transforms
            assume(False)
    P = pack(b.build(look_at_camera((0, 0, 1), (0, 0, 0))))
    inner = (1 - jitter) * 0.5 * math.cos(math.pi / 3)       # well inside the jittered polyhedron
    n = 3000
    q = rng.normal(size=(n, 3))
    q *= (inner * rng.uniform(0, 1, n) ** (1 / 3) / np.linalg.norm(q, axis=1))[:, None]
    o = q @ x[:3, :3].T + x[:3, 3]
    world = pts @ x[:3, :3].T + x[:3, 3]
    tgt = np.empty_like(o)
    tgt[: n // 3] = world[rng.integers(0, len(world), n // 3)]
    e = tris[rng.integers(0, len(tris), n // 3)]
    tgt[n // 3: 2 * n // 3] = 0.5 * (world[e[:, 0]] + world[e[:, 1]])
    tgt[2 * n // 3:] = o[2 * n // 3:] + rng.normal(size=(n - 2 * n // 3, 3))
    d = tgt - o
    d /= np.linalg.norm(d, axis=1)[:, None]
    _, obj, *_ = hits(P, o, d)
    assert np.all(obj == 0), f"{int(np.sum(obj != 0))} of {n} rays escaped"


# -- nested dielectrics never produce NaN or energy ------------------------------------------------

@settings(max_examples=30 * N)
@given(st.integers(1, 5), st.integers(1, 10), st.booleans(), st.integers(0, 2 ** 31 - 1))
def test_prop_nested_dielectrics_never_gain_energy(n_obj, depth, camera_inside, seed):
    """1-5 transparent spheres and boxes (concentric, overlapping, coincident; iors 1 ... 2.5, some
    exactly equal or 1; opacity 0 ... 0.5, gloss 0 ... 1) in an emissive room of radiance 1, no lights,
    depth 1-10, the camera sometimes inside them: no NaN sample, no energy gain event, and no pixel
    brighter than the room (the weights of a split add up to at most 1)."""
    rng = np.random.default_rng(seed)
    b = SceneBuilder()
    room = b.material("room", diffuse=(0, 0, 0), emissive=(1.0, 1.0, 1.0), roughness=1.0)
    b.sphere((0, 0, 0), 40.0, room, "/room")
    for i in range(n_obj):
        ior = rng.choice([1.0, 1.33, 1.5, 1.5, 2.5, rng.uniform(1.0, 2.5)])
        m = b.material(f"g{i}", diffuse=tuple(rng.uniform(0, 1, 3)), opacity=float(rng.choice([0.0, 0.0, 0.2, 0.5])),
                       roughness=float(rng.choice([0.0, 0.0, 0.2, 0.4])), ior=float(ior), use_specular_workflow=True,
                       specular=(0, 0, 0))
        c = rng.choice([0.0, 0.3]) * rng.normal(size=3)
        r = float(rng.choice([1.0, 1.0, 0.5, rng.uniform(0.3, 1.5)]))
        if rng.uniform() < 0.6:
            b.sphere(c, r, m, f"/s{i}")
        else:
            b.box((r, r, r), translate(c) @ rotate(rng.normal(size=3), rng.uniform(0, 90)), m, f"/b{i}")
    eye = rng.normal(size=3) * 0.1 if camera_inside else np.array([0.3, 0.5, 6.0])
    target = eye + rng.normal(size=3) if camera_inside else np.zeros(3)
    cam = look_at_camera(eye, target, up=(0.01, 1, 0.02), focal_length=1.0, h_aperture=1.5, v_aperture=1.5)
    res = render_checked(b.build(cam, S.Settings(12, 12, 1, depth)))
    assert res.image.min() >= 0.0
    assert res.image.max() <= 1.0 + 1e-9
