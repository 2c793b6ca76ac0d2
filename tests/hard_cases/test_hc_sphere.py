"""Hard cases 1-5 (docs/robustness.md, "The hard-case suite"): spheres tiny, far, huge, touched and spawned from."""

import math

import numpy as np
import pytest

from hardcases import (camera_rays, hits, mp_sphere_roots, render_checked, report, sphere_coverage,
                       srgb, ulps)
from tracer import scene as S
from tracer.builder import SceneBuilder, look_at_camera, rotate, scale, translate
from tracer.intersect import sphere_roots
from tracer.pack import pack
from tracer.shade import offset_point
from tracer.trace import surface_at


def _one_sphere(center, radius, xform=None, emissive=(1.0, 1.0, 1.0)):
    b = SceneBuilder()
    m = b.material("glow", diffuse=(0, 0, 0), emissive=emissive, use_specular_workflow=True, specular=(0, 0, 0))
    b.sphere(center, radius, m, "/s", xform=xform)
    return b


# -- 1. SPH-FAR ---------------------------------------------------------------------------------

def test_01_sph_far_roots_within_4_ulps():
    """Tiny sphere far away: c = (5e-4, 0, 1e5), r = 1e-3, ray from 0 along +z; both roots within
    4 ulps of the mpmath roots (99999.99913397459, 100000.00086602541)."""
    c, r = (5e-4, 0.0, 1e5), 1e-3
    ref0, ref1 = mp_sphere_roots((0, 0, 0), (0, 0, 1), c, r)
    assert float(ref0) == 99999.99913397459 and float(ref1) == 100000.00086602541
    P = pack(_one_sphere(c, r).build(look_at_camera((0, 0, -1), (0, 0, 0))))
    o, d = np.zeros((1, 3)), np.array([[0.0, 0.0, 1.0]])
    t0 = hits(P, o, d)[0][0]
    t1 = hits(P, o, d, tmin=t0)[0][0]          # the far root: the next hit past the near one
    e0, e1 = ulps(t0, ref0), ulps(t1, ref1)
    # the object-space root solver on its own, too
    s0, s1 = sphere_roots(-5e-4, 0.0, -1e5, 0.0, 0.0, 1.0, r)
    report("01 SPH-FAR roots", ulps_near=e0, ulps_far=e1,
           ulps_solver=(ulps(s0, ref0), ulps(s1, ref1)))
    assert e0 <= 4 and e1 <= 4
    assert ulps(s0, ref0) <= 4 and ulps(s1, ref1) <= 4


def far_sphere_scene(ratio, size=48, r=1e-3):
    """r = 1e-3 at distance D = ratio * r along an oblique direction, camera at the origin with a
    field of view about 1.33 times the sphere's angular size (an emissive sphere on black)."""
    dist = ratio * r
    axis = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
    c = axis * dist
    cam = look_at_camera((0.0, 0.0, 0.0), c, focal_length=1.0, h_aperture=2.66 * r / dist,
                         v_aperture=2.66 * r / dist)
    return _one_sphere(c, r).build(cam, S.Settings(size, size, 1, 0)), c, r


@pytest.mark.parametrize("ratio", [1e5, 1e7, 1e8, 1e9])
def test_01_sph_far_image_coverage(ratio):
    """Image variant: coverage of the tiny far sphere equals the analytic disc (exact per-pixel
    reference on the kernel's own camera rays), within 1 pixel."""
    scene, c, r = far_sphere_scene(ratio)
    img = render_checked(scene).image[..., 0]
    ref = sphere_coverage(*camera_rays(scene.camera, 48, 48), c, r)
    got = img > 0.5
    wrong = int(np.sum(got != ref))
    report("01 SPH-FAR image", ratio=ratio, covered=int(got.sum()), analytic=int(ref.sum()), wrong=wrong)
    assert abs(int(got.sum()) - int(ref.sum())) <= 1 and wrong <= 1
    assert ref.sum() > 900       # the disc fills the frame: about 44 % of 48 x 48


# -- 2. SPH-GROUND -------------------------------------------------------------------------------

def test_02_sph_ground_near_root():
    """Huge ground sphere: c = (0, -1e6, 0), r = 1e6, o = (0, 1, 0), d = (0.6, -0.8, 0): the near
    root within 4 ulps of 1.2500003515626976."""
    c, r = (0.0, -1e6, 0.0), 1e6
    ref0, _ = mp_sphere_roots((0, 1, 0), (0.6, -0.8, 0), c, r)
    assert float(ref0) == 1.2500003515626976
    P = pack(_one_sphere(c, r).build(look_at_camera((0, 5, 5), (0, 0, 0))))
    t = hits(P, [[0.0, 1.0, 0.0]], [[0.6, -0.8, 0.0]])[0][0]
    report("02 SPH-GROUND root", ulps=ulps(t, ref0))
    assert ulps(t, ref0) <= 4


def _ground_scene(radius):
    """A ground (sphere of `radius` touching y = 0 from below, or the plane y = 0 if radius is None),
    a unit ball resting on it, a distant light; 96 x 72."""
    b = SceneBuilder()
    ground = b.material("ground", diffuse=(0.5, 0.5, 0.5), use_specular_workflow=True, specular=(0, 0, 0))
    ball = b.material("ball", diffuse=(0.2, 0.3, 0.7), roughness=0.4)
    if radius is None:
        big = 1e9
        b.mesh([[-big, 0, -big], [big, 0, -big], [big, 0, big], [-big, 0, big]], [[0, 2, 1], [0, 3, 2]], ground,
               name="/ground")
    else:
        b.sphere((0.0, -radius, 0.0), radius, ground, "/ground")
    b.sphere((0.0, 1.0, 0.0), 1.0, ball, "/ball")
    b.distant_light((0.4, -1.0, -0.3), (3.0, 3.0, 3.0))
    cam = look_at_camera((0.0, 2.5, 7.0), (0.0, 0.6, 0.0), focal_length=3.5, h_aperture=4.8, v_aperture=3.6)
    return b.build(cam, S.Settings(96, 72, 1, 0))


@pytest.mark.parametrize("radius", [1e6, 1e7, 1e8])
def test_02_sph_ground_image_and_acne(radius):
    """Ground sphere r in {1e6, 1e7, 1e8} against the plane y = 0: < 0.1 % of pixels differ by more
    than 10/255; shadow acne on the ground (lit by analysis, dark in the image) < 1e-4."""
    sphere_scene = _ground_scene(radius)
    img = render_checked(sphere_scene).image
    plane = render_checked(_ground_scene(None)).image
    differ = float(np.mean(np.abs(srgb(img) - srgb(plane)).max(axis=-1) > 10 / 255))
    # acne: ground pixels whose shadow ray is not blocked by the ball (by analysis), rendered dark
    P = pack(sphere_scene)
    o, d = camera_rays(sphere_scene.camera, 96, 72)
    t, obj, *_ = hits(P, o.reshape(-1, 3), d.reshape(-1, 3))
    on_ground = obj == 0
    p = o.reshape(-1, 3) + np.where(on_ground, t, 0.0)[:, None] * d.reshape(-1, 3)
    sun = -np.array([0.4, -1.0, -0.3]) / np.linalg.norm([0.4, -1.0, -0.3])
    # analytic shadow of the unit ball at (0, 1, 0): does p + s * sun pass within 1 of it?
    f = np.array([0.0, 1.0, 0.0]) - p
    along = f @ sun
    perp = np.linalg.norm(f - along[:, None] * sun, axis=1)
    lit = on_ground & ~((along > 0) & (perp < 1.0 - 1e-6)) & ~((along > 0) & (np.abs(perp - 1) <= 1e-6))
    n = (p - np.array([0.0, -radius, 0.0])) / radius
    expected = 0.5 * 3.0 / math.pi * np.clip(n @ sun, 0, None)
    value = img.reshape(-1, 3)[:, 0]
    acne = float(np.mean(value[lit] < 0.5 * expected[lit]))
    report("02 SPH-GROUND image", radius=radius, differ_gt_10=differ, acne=acne, ground_pixels=int(lit.sum()))
    assert differ < 1e-3
    assert acne < 1e-4
    assert lit.sum() > 3000


# -- 3. SPH-ON -----------------------------------------------------------------------------------

@pytest.mark.parametrize("center", [(0.0, 0.0, 0.0), (3.0, -2.0, 5.0), (1e6, -3e5, 2e6)])
def test_03_sph_on_origin_on_or_inside(center):
    """Origin on the unit sphere: inward t = 2 (never 0), outward and tangent: no hit; from the
    centre t = 1; no NaN. (Also on spheres away from the origin, through the object transform.)"""
    c = np.asarray(center)
    P = pack(_one_sphere(center, 1.0).build(look_at_camera((0, 0, 9), (0, 0, 0))))
    o = np.array([c + (1, 0, 0), c + (1, 0, 0), c + (1, 0, 0), c])
    d = np.array([[-1.0, 0, 0], [1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0]])
    t, obj, *_ = hits(P, o, d)
    tol = 8 * np.spacing(np.abs(c).max() + 2) + 1e-15
    report("03 SPH-ON", center=list(center), t=list(t))
    assert abs(t[0] - 2.0) <= tol and obj[0] == 0
    assert obj[1] == -1 and obj[2] == -1
    assert abs(t[3] - 1.0) <= tol
    assert np.all(np.isfinite(t[[0, 3]]))


# -- 4. SPH-REINT --------------------------------------------------------------------------------

def test_04_sph_reint_spawned_rays_never_hit_their_sphere():
    """pbrt's FullSphere/Reintersect: 1,000 spheres, centres and radii log-uniform in 10^[-4, 6],
    some behind random rotations and non-unit scales; from a hit on each, 1,000 rays spawned into the
    normal's hemisphere (the kernel's offset_point), half towards random points (SpawnRayTo, tmax = the
    distance): 0 hits on the same sphere."""
    rng = np.random.default_rng(4)
    bad = 0
    total = 0
    for k in range(1000):
        r = 10.0 ** rng.uniform(-4, 6)
        c = 10.0 ** rng.uniform(-4, 6, 3) * rng.choice([-1, 1], 3)
        b = SceneBuilder()
        b.material("m")
        if k % 2:
            s = 10.0 ** rng.uniform(-2, 2)
            x = translate(c) @ rotate(rng.normal(size=3), rng.uniform(0, 360)) @ scale(s)
            b.sphere((0, 0, 0), r / s, 0, "/s", xform=x)
        else:
            b.sphere(c, r, 0, "/s")
        P = pack(b.build(look_at_camera((0, 0, 1), (0, 0, 0))))
        # a point on the sphere: a ray from outside at a random direction
        w = rng.normal(size=3)
        w /= np.linalg.norm(w)
        o0 = c + 3 * r * w
        tgt = c + r * 0.9 * rng.uniform(-1, 1, 3) / math.sqrt(3)
        d0 = (tgt - o0) / np.linalg.norm(tgt - o0)
        t, obj, part, b1, b2, dt = (a[0] for a in hits(P, o0[None], d0[None]))
        assert obj == 0
        px, py, pz, gx, gy, gz, nx, ny, nz, mat, err = surface_at(P, obj, part, b1, b2, o0, d0, t, dt)
        if gx * d0[0] + gy * d0[1] + gz * d0[2] > 0:
            gx, gy, gz = -gx, -gy, -gz
        q = np.array(offset_point(px, py, pz, gx, gy, gz, err, 1.0))
        g = np.array([gx, gy, gz])
        dirs = rng.normal(size=(1000, 3))
        dirs /= np.linalg.norm(dirs, axis=1)[:, None]
        dirs[dirs @ g < 0] *= -1
        # SpawnRayTo: towards points up to 10 r away in that hemisphere
        to = q + dirs[500:] * (r * 10.0 ** rng.uniform(-3, 1, 500))[:, None]
        dist = np.linalg.norm(to - q, axis=1)
        dirs[500:] = (to - q) / dist[:, None]
        _, o1, *_ = hits(P, np.broadcast_to(q, (500, 3)), dirs[:500])
        t2, o2, *_ = hits(P, np.broadcast_to(q, (500, 3)), dirs[500:])
        bad += int(np.sum(o1 == 0)) + int(np.sum((o2 == 0) & (t2 < dist)))
        total += 1000
    report("04 SPH-REINT", rays=total, self_hits=bad)
    assert bad == 0


# -- 5. SPH-TINYR --------------------------------------------------------------------------------

@pytest.mark.parametrize("radius", [1e-4, 2e-5, 1e-5, 1e-6, 1e-7])
def test_05_sph_tinyr_coverage_is_the_same_at_every_radius(radius):
    """sphere{0, R}, camera at distance 1, field of view 2 atan(2.5 R): the coverage equals the
    analytic disc, the same for every R (pi/25 = 12.6 % of the frame)."""
    size = 64
    cam = look_at_camera((0.0, 0.0, 1.0), (0.0, 0.0, 0.0), focal_length=1.0, h_aperture=5 * radius,
                         v_aperture=5 * radius)
    scene = _one_sphere((0.0, 0.0, 0.0), radius).build(cam, S.Settings(size, size, 1, 0))
    got = render_checked(scene).image[..., 0] > 0.5
    ref = sphere_coverage(*camera_rays(cam, size, size), (0.0, 0.0, 0.0), radius)
    report("05 SPH-TINYR", radius=radius, covered=int(got.sum()), analytic=int(ref.sum()),
           wrong=int(np.sum(got != ref)))
    assert np.array_equal(got, ref)
    assert abs(ref.mean() - math.pi / 25) < 0.01
