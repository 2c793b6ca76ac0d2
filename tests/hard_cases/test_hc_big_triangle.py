"""Hard case: one big triangle (issue 14, item 10). The hit point, its error bound and the
spawn offsets must scale with the part of the triangle that is hit, not with its vertices.

Camera at (0, 1, 9) looking down -Z, point light at (-3, 4, 6) (J = 100, fade distance 1e-4),
one Lambertian triangle (-s, 0, 0), (s, 0, 0), (0, s, 0) in the plane z = 0, normal +Z. For
every s >= 10 the camera sees the same piece of the same plane (the half y >= 0 of its view),
so the image is the same for every s that float64 represents: 1e1 ... 1e12 here.

Reference (docs/shading.md, closed form): at the hit point p of a pixel-centre ray,
rho * C * (N . L) with C = J / (pi (fd^2 + d^2)), d = |light - p|, N = +Z, L the unit vector
to the light, rho = 0.5, no highlight and no mirror (specular workflow, specular 0, roughness 1);
black where the ray misses (p.y < 0). The kernel of 2026-12 failed s >= 1e5: its hit point was the
barycentric one, off by ulps of the vertices (max abs error 3.0e-12 at s = 1e5, 1.5e-5 at 1e12);
`tracer.accel.surface` now takes o + t d when its bound, from the watertight test's own, is smaller.

Through USD the same stage also darkens with s for another reason: the lights' fade distance is
1e-4 times the stage's bounding-box diagonal (docs/shading.md), 224 at s = 1e6 against a light
distance of about 9, which divides the light by about 600. This module fixes the fade distance, so
it measures the hit point alone.
"""

import numpy as np
import pytest

from hardcases import camera_rays, hits, render_checked, report
from tracer import scene as S
from tracer.builder import SceneBuilder, look_at_camera
from tracer.pack import pack
from tracer.shade import OFFSET, offset_point
from tracer.trace import surface_at

EYE, LIGHT, J, FD, RHO = (0.0, 1.0, 9.0), np.array([-3.0, 4.0, 6.0]), 100.0, 1e-4, 0.5
WIDTH, HEIGHT = 32, 24
#: relative agreement with the reference: the hit's coordinates are below 10, so a hit point exact to a
#: few of their ulps, and the shading's float64 steps, stay orders of magnitude under this (about 4500
#: ulps of 1); an error that grows with s does not
RTOL = 1e-12
#: largest spawn offset allowed at any s: 1024 ulps (OFFSET) of 200, the magnitude of the ray's
#: coordinates (below 10) times the watertight bound's factor on t (about 12 here); at s = 1e12 the
#: vertices' ulps would give 0.11
MAX_OFFSET = OFFSET * 200.0
SIZES = [10.0 ** k for k in range(1, 13)]


def big_triangle_scene(s: float) -> S.Scene:
    b = SceneBuilder()
    m = b.material("lambert", diffuse=(RHO,) * 3, use_specular_workflow=True, specular=(0.0, 0.0, 0.0),
                   roughness=1.0)
    b.mesh(np.array([[-s, 0.0, 0.0], [s, 0.0, 0.0], [0.0, s, 0.0]]), np.array([[0, 1, 2]]), m, name="/tri")
    b.point_light(LIGHT, (J, J, J), fade_distance=FD, name="/light")
    camera = look_at_camera(EYE, (0.0, 1.0, 0.0), focal_length=3.5, h_aperture=3.6, v_aperture=2.7)
    return b.build(camera, S.Settings(WIDTH, HEIGHT, 1, 1, light_samples=1))


def reference(camera: S.Camera) -> tuple[np.ndarray, np.ndarray]:
    """(H, W) expected radiance of every pixel, and the mask of pixels clear of the y = 0 edge."""
    o, d = camera_rays(camera, WIDTH, HEIGHT)
    t = -o[..., 2] / d[..., 2]
    p = o + t[..., None] * d
    to_light = LIGHT - p
    dist = np.linalg.norm(to_light, axis=-1)
    cos = to_light[..., 2] / dist
    lit = p[..., 1] > 0
    value = np.where(lit, RHO * J / (np.pi * (FD * FD + dist * dist)) * cos, 0.0)
    clear = np.abs(p[..., 1]) > 1e-6
    return value, clear


def test_the_reference_sees_the_plane_and_the_empty_half():
    """The reference is not trivial: lit pixels in the upper part, black below the edge y = 0."""
    value, clear = reference(big_triangle_scene(10.0).camera)
    assert (value > 0).sum() > WIDTH * HEIGHT // 4 and (value == 0).sum() > WIDTH * HEIGHT // 4
    assert 0.01 < value.max() < 1.0 and clear.sum() > 0.9 * value.size


@pytest.mark.parametrize("s", SIZES, ids=[f"s=1e{k}" for k in range(1, 13)])
def test_big_triangle_image_does_not_depend_on_its_size(s):
    scene = big_triangle_scene(s)
    value, clear = reference(scene.camera)
    image = render_checked(scene).image
    got = image[..., 0]
    assert np.allclose(image[..., 1], got) and np.allclose(image[..., 2], got)
    error = np.abs(got - value)[clear]
    report("big_triangle", s=s, max_abs_error=float(error.max()), peak=float(got.max()))
    np.testing.assert_allclose(got[clear], value[clear], rtol=RTOL, atol=1e-12)


@pytest.mark.parametrize("s", SIZES, ids=[f"s=1e{k}" for k in range(1, 13)])
def test_big_triangle_spawn_offset_does_not_depend_on_its_size(s):
    """Every pixel's hit: the point lies on z = 0 within its bound, the shadow ray's origin is above
    the plane by at most MAX_OFFSET whatever s, and that ray reaches the light (no self-hit)."""
    scene = big_triangle_scene(s)
    P = pack(scene)
    o, d = camera_rays(scene.camera, WIDTH, HEIGHT)
    o, d = o.reshape(-1, 3), d.reshape(-1, 3)
    t, obj, part, b1, b2, dt = hits(P, o, d)
    hit = np.flatnonzero(obj >= 0)
    assert len(hit) > WIDTH * HEIGHT // 4
    lifts = []
    for i in hit:
        px, py, pz, gx, gy, gz, _, _, _, _, err = surface_at(P, obj[i], part[i], b1[i], b2[i], o[i], d[i], t[i], dt[i])
        assert abs(pz) <= OFFSET * err and gz == 1.0
        q = np.array(offset_point(px, py, pz, gx, gy, gz, err, 1.0))
        lifts.append(q[2])
        to_light = LIGHT - q
        dist = np.linalg.norm(to_light)
        t2, obj2, *_ = hits(P, q[None], (to_light / dist)[None], 0.0, dist)
        assert obj2[0] == -1, f"the shadow ray from pixel {i} re-hits the triangle at t = {t2[0]}"
    lifts = np.array(lifts)
    report("big_triangle_offsets", s=s, max_offset=float(lifts.max()), min_offset=float(lifts.min()))
    assert np.all(lifts > 0.0) and lifts.max() <= MAX_OFFSET
