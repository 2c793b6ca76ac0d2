"""Soft shadows from area lights: penumbrae where geometry puts them (docs/shading.md, "Soft shadows").

Area lights are sampled on POV-Ray's N x N grid (u_i = i/(N-1) - 0.5, samples on the edges); the
shading is the mean of the samples' unshadowed terms times the fraction of the N^2 shadow rays that
get through. A RectLight's square grid lets the tests count the visible samples by hand.
"""

import math

import numpy as np
import pytest

from tracer.builder import SceneBuilder, look_at_camera, translate
from tracer.kernel import trace_ray
from tracer.pack import pack
from tracer.render import render
from tracer.scene import Settings
from tracer.soft_shadows import kernel_soft_shadows

RHO = 0.5
L_RECT = 3.0          # RectLight radiance
H = 4.0               # height of the lights
FD = 1e-4


def _rect_scene(occluder=True, n=4, **light_kw):
    """A 2 x 2 RectLight at height H facing down over the floor y = 0; optionally a thin slab
    covering x < 0 at height H/2, so the segment p -> sample crosses the slab's plane at
    x = (p_x + s_x)/2: the sample is hidden exactly when p_x + s_x < 0."""
    b = SceneBuilder()
    floor = b.material("floor", diffuse=(RHO,) * 3, use_specular_workflow=True, specular=(0, 0, 0))
    occ = b.material("occ", diffuse=(0.3,) * 3)
    b.box((20.0, 0.5, 20.0), translate((0, -0.5, 0)), floor, name="/floor")
    if occluder:
        b.box((10.0, 0.01, 10.0), translate((-10.0, H / 2, 0.0)), occ, name="/slab")
    # the light's -Z = -(u x v) = -(z x x) = -y: it faces the floor
    b.rect_light((0.0, H, 0.0), 2.0, 2.0, (L_RECT,) * 3, u_axis=(0, 0, 1), v_axis=(1, 0, 0),
                 fade_distance=FD, name="/Rect", **light_kw)
    return b


def _build(b, n=4):
    return b.build(look_at_camera((0, 8, 8), (0, 0, 0)), Settings(16, 12, 1, 0, light_samples=n))


def _radiance_at(scene, x, z, y_surface=0.0, up=True):
    """Radiance seen by a short vertical ray hitting the surface at (x, y_surface, z)."""
    P = pack(scene)
    soft = kernel_soft_shadows(scene, P)
    o = (x, y_surface + (0.05 if up else -0.05), z)
    d = (0.0, -1.0 if up else 1.0, 0.0)
    rgb, _, _ = trace_ray(P, o, d, 0, soft_shadows=soft)
    return rgb


def _rect_samples(n):
    g = np.array([i / (n - 1) - 0.5 for i in range(n)]) * 2.0
    return np.array([(sx, H, sz) for sz in g for sx in g])


def _unshadowed(p, n=4):
    """Mean over the grid of rho * J0 cos(theta_e) (N.L) / (pi (fd^2 + d^2)), J0 = L * area."""
    j0 = L_RECT * 4.0
    total = 0.0
    for s in _rect_samples(n):
        v = s - p
        d2 = float(v @ v)
        cos = v[1] / math.sqrt(d2)            # = N.L on the floor = cos(theta_e) at the light
        total += RHO * j0 * cos * cos / (math.pi * (FD * FD + d2))
    return total / n ** 2


def _visible(px, n=4):
    return sum(1 for s in _rect_samples(n) if px + s[0] > 0) / n ** 2


def test_rect_light_emits_downward():
    scene = _build(_rect_scene(occluder=False))
    assert np.allclose(scene.lights.direction[0], (0, -1, 0))


@pytest.mark.parametrize("px", [-1.5, -0.5, 0.0, 0.5, 1.5])
def test_penumbra_is_the_fraction_of_visible_samples(px):
    scene = _build(_rect_scene())
    p = np.array([px, 0.0, 0.3])
    got = _radiance_at(scene, px, 0.3)
    expected = _visible(px) * _unshadowed(p)
    assert got == pytest.approx([expected] * 3, rel=1e-9, abs=1e-15)


def test_umbra_is_black_and_outside_the_penumbra_is_unshadowed():
    scene = _build(_rect_scene())
    assert np.all(_radiance_at(scene, -1.5, 0.3) == 0.0)
    lit = _radiance_at(scene, 1.5, 0.3)
    free = _radiance_at(_build(_rect_scene(occluder=False)), 1.5, 0.3)
    assert np.array_equal(lit, free)
    assert lit[0] == pytest.approx(_unshadowed(np.array([1.5, 0.0, 0.3])), rel=1e-12)
    mid = _radiance_at(scene, 0.5, 0.3)[0]
    assert 0.0 < mid < lit[0] * (_unshadowed(np.array([0.5, 0, 0.3])) / _unshadowed(np.array([1.5, 0, 0.3])))


def test_one_sided_emitters_give_nothing_behind():
    for kind in ("rect", "disk"):
        b = SceneBuilder()
        m = b.material("m", diffuse=(RHO,) * 3)
        b.box((20.0, 0.5, 20.0), translate((0, H + 2.5, 0)), m, name="/ceiling")   # bottom face at y = H + 2
        if kind == "rect":
            b.rect_light((0.0, H, 0.0), 2.0, 2.0, (L_RECT,) * 3, u_axis=(0, 0, 1), v_axis=(1, 0, 0))
        else:
            b.disk_light((0.0, H, 0.0), 1.0, (L_RECT,) * 3, u_axis=(0, 0, 1), v_axis=(1, 0, 0))
        scene = _build(b)
        assert np.all(_radiance_at(scene, 0.2, 0.1, y_surface=H + 2.0, up=False) == 0.0), kind
        # the same emitter turned over lights the ceiling
        b2 = SceneBuilder()
        m = b2.material("m", diffuse=(RHO,) * 3)
        b2.box((20.0, 0.5, 20.0), translate((0, H + 2.5, 0)), m, name="/ceiling")
        if kind == "rect":
            b2.rect_light((0.0, H, 0.0), 2.0, 2.0, (L_RECT,) * 3, u_axis=(1, 0, 0), v_axis=(0, 0, 1))
        else:
            b2.disk_light((0.0, H, 0.0), 1.0, (L_RECT,) * 3, u_axis=(1, 0, 0), v_axis=(0, 0, 1))
        assert np.all(_radiance_at(_build(b2), 0.2, 0.1, y_surface=H + 2.0, up=False) > 0.0), kind


def _sphere_scene(radius, treat_as_point=False, n=4):
    b = SceneBuilder()
    floor = b.material("floor", diffuse=(RHO,) * 3, use_specular_workflow=True, specular=(0, 0, 0))
    occ = b.material("occ", diffuse=(0.8, 0.2, 0.1), roughness=0.3)
    b.box((20.0, 0.5, 20.0), translate((0, -0.5, 0)), floor, name="/floor")
    b.sphere((0.3, 1.0, 0.2), 0.6, occ, name="/ball")
    b.point_light((0.5, H, 0.8), (40.0,) * 3, radius=radius, treat_as_point=treat_as_point, name="/Sphere")
    return b.build(look_at_camera((0, 5, 7), (0, 0.5, 0)), Settings(48, 36, 1, 0, light_samples=n))


def test_one_light_sample_is_the_point_light():
    area = render(_sphere_scene(0.5, n=1))
    point = render(_sphere_scene(0.5, treat_as_point=True))
    assert area.effects.soft_shadows and not point.effects.soft_shadows
    assert np.allclose(area.image, point.image, rtol=1e-12, atol=1e-15)
    assert area.image.max() > 0


def test_sphere_light_penumbra_lies_between_umbra_and_light():
    soft = render(_sphere_scene(0.8, n=4)).image[..., 0]
    hard = render(_sphere_scene(0.8, treat_as_point=True)).image[..., 0]
    # a penumbra: pixels in the hard umbra that see part of the sphere light, lit pixels that lose part
    penumbra = ((hard == 0) & (soft > 0)) | (soft < 0.9 * hard)
    assert 0.02 < penumbra.mean() < 0.4
    # elsewhere the sampled light is mostly the point light to within its size (r/d = 0.2); the
    # ball's terminator gets more (samples above its horizon when the centre is not)
    rest = ~penumbra & (hard > 0)
    assert np.median(np.abs(soft[rest] - hard[rest]) / hard[rest]) < 0.05
    # and umbra stays umbra: where even the soft render is black, the hard one is too
    assert np.all(hard[soft == 0] == 0)


def test_no_area_lights_no_argument_and_force_is_neutral():
    scene = _sphere_scene(0.5, treat_as_point=True)
    P = pack(scene)
    assert kernel_soft_shadows(scene, P) is None
    neutral = kernel_soft_shadows(scene, P, force=True)
    assert neutral is not None and np.all(neutral.mode == 0)
    from tracer.effects import analyse
    forced = analyse(scene, force_all=True)
    assert forced.soft_shadows and not analyse(scene).soft_shadows
    imgs = [render(scene).image, render(scene, effects=forced).image]
    assert np.array_equal(imgs[0], imgs[1])


def test_distant_light_angle_softens_and_keeps_the_lit_value():
    def scene(angle):
        b = SceneBuilder()
        floor = b.material("floor", diffuse=(RHO,) * 3, use_specular_workflow=True, specular=(0, 0, 0))
        b.box((20.0, 0.5, 20.0), translate((0, -0.5, 0)), floor, name="/floor")
        b.box((10.0, 0.01, 10.0), translate((-10.0, 2.0, 0.0)), floor, name="/slab")
        b.distant_light((0, -1, 0), (2.0,) * 3, angle=angle, normalize=True, name="/Sun")
        return _build(b)
    hard, soft = scene(0.0), scene(math.radians(20))
    half = math.tan(math.radians(10))
    # far from the edge: lit by every sample; each sample at angle a gives E/pi cos a
    g = [i / 3 - 0.5 + 0.001 for i in range(4)]
    mean_cos = 0.0
    for v in g:
        for u in g:
            sf = max(abs(u), abs(v)) / math.hypot(u, v)
            mean_cos += 1.0 / math.sqrt(1.0 + (2 * half * u * sf) ** 2 + (2 * half * v * sf) ** 2)
    mean_cos /= 16
    assert _radiance_at(soft, 3.0, 0.0)[0] == pytest.approx(RHO * 2.0 / math.pi * mean_cos, rel=1e-9)
    assert _radiance_at(soft, -3.0, 0.0)[0] == 0.0
    # the penumbra spans |x| < 2 tan(10 deg) = 0.35: hard shadow edge at x = 0, soft values between
    assert _radiance_at(hard, 0.1, 0.0)[0] == pytest.approx(RHO * 2.0 / math.pi)
    edge = _radiance_at(soft, 0.1, 0.0)[0]
    assert 0.0 < edge < RHO * 2.0 / math.pi * mean_cos
