"""End-to-end renders that must show facts the shading model (docs/shading.md) predicts."""

import math

import numba
import numpy as np
import pytest

from tracer.builder import SceneBuilder, look_at_camera, translate
from tracer.camera import camera_ray, project_point
from tracer.render import render
from tracer.scene import ORTHOGRAPHIC, Camera, Settings

RHO = 0.5


def _top_camera(half=4.0):
    """Orthographic camera looking straight down at the floor y = 0, covering [-half, half]^2."""
    return Camera(eye=(0.0, 10.0, 0.0), right=(1.0, 0.0, 0.0), up=(0.0, 0.0, -1.0), forward=(0.0, -1.0, 0.0),
                  projection=ORTHOGRAPHIC, h_aperture=2 * half, v_aperture=2 * half)


def _floor(b, material, size=20.0):
    b.mesh([[-size, 0, -size], [size, 0, -size], [size, 0, size], [-size, 0, size]], [[0, 2, 1], [0, 3, 2]],
           material, name="/floor")


def _pixel_of(camera, w, h, point):
    x, y, _ = project_point(camera, w, h, point)
    return int(x), int(y)


def _floor_point(camera, w, h, px, py):
    o, d = camera_ray(camera, (px + 0.5) / w - 0.5, 0.5 - (py + 0.5) / h)
    return o + d * (-o[1] / d[1])


def test_shadow_darkens_by_the_predicted_ratio():
    b = SceneBuilder()
    m = b.material("floor", diffuse=(RHO, RHO, RHO), use_specular_workflow=True, specular=(0, 0, 0))
    occ = b.material("occluder")
    _floor(b, m)
    b.sphere((2.0, 1.0, 0.0), 0.3, occ)
    E, J, fd = 0.8, 12.0, 1e-4
    sun = np.array([-0.5, -1.0, 0.0]) / math.sqrt(1.25)     # its shadow of the sphere falls around x = 1.5
    b.distant_light(sun, (E, E, E))
    light = np.array([0.0, 4.0, 0.0])                        # its shadow falls around x = 8/3
    b.point_light(light, (J, J, J), fade_distance=fd)
    cam = _top_camera()
    w = h = 200
    img = render(b.build(cam, Settings(w, h, 1, 2))).image

    def expected(px, py, sun_visible, point_visible):
        p = _floor_point(cam, w, h, px, py)
        d2 = float(np.sum((light - p) ** 2))
        ndl = (light[1] - p[1]) / math.sqrt(d2)
        return RHO * ((E / math.pi) * -sun[1] * sun_visible
                      + J / (math.pi * (fd * fd + d2)) * ndl * point_visible)

    lx, ly = _pixel_of(cam, w, h, (-2.0, 0.0, 1.5))           # lit by both
    px, py = _pixel_of(cam, w, h, (8.0 / 3.0, 0.0, 0.0))      # the point light is blocked
    sx, sy = _pixel_of(cam, w, h, (1.5, 0.0, 0.0))            # the distant light is blocked
    lit, point_shadow, sun_shadow = img[ly, lx, 0], img[py, px, 0], img[sy, sx, 0]
    assert lit == pytest.approx(expected(lx, ly, 1, 1), rel=1e-9)
    assert point_shadow == pytest.approx(expected(px, py, 1, 0), rel=1e-9)
    assert sun_shadow == pytest.approx(expected(sx, sy, 0, 1), rel=1e-9)
    assert point_shadow < lit and sun_shadow < lit


def test_emissive_surface_adds_its_colour_and_nothing_else():
    b = SceneBuilder()
    m = b.material("glow", diffuse=(0.0, 0.0, 0.0), emissive=(0.25, 0.5, 1.0),
                   use_specular_workflow=True, specular=(0, 0, 0))
    _floor(b, m)
    img = render(b.build(_top_camera(), Settings(16, 16, 1, 0))).image
    assert np.all(img == np.array([0.25, 0.5, 1.0]))


def _mirror_scene(max_depth):
    b = SceneBuilder()
    red = b.material("red", diffuse=(0.8, 0.0, 0.0), use_specular_workflow=True, specular=(0, 0, 0))
    mirror = b.material("mirror", diffuse=(0.9, 0.9, 0.9), metallic=1.0, roughness=0.0)
    _floor(b, red)
    b.sphere((0.0, 1.0, 0.0), 1.0, mirror)
    b.distant_light((0.3, -1.0, -0.2), (2.0, 2.0, 2.0))
    cam = look_at_camera((0.0, 1.0, 6.0), (0.0, 1.0, 0.0), focal_length=3.5, h_aperture=3.6, v_aperture=3.6)
    return b.build(cam, Settings(64, 64, 1, max_depth)), cam


def test_mirror_sphere_shows_the_floor_and_depth_zero_turns_it_off():
    scene, cam = _mirror_scene(5)
    img = render(scene).image
    # a point on the sphere's lower half, facing the camera and the floor
    lower = np.array([0.0, 1.0 - math.sin(math.radians(35)), math.cos(math.radians(35))])
    x, y = _pixel_of(cam, 64, 64, lower)
    r, g, b = img[y, x]
    assert r > 0.05 and g < 1e-9 * r + 1e-12 and b < 1e-9 * r + 1e-12
    # the upper half reflects the black sky
    upper = np.array([0.0, 1.0 + math.sin(math.radians(35)), math.cos(math.radians(35))])
    ux, uy = _pixel_of(cam, 64, 64, upper)
    assert img[uy, ux].max() < 1e-3
    # depth 0: no mirror ray, the metal (albedo 0) shows only its highlight, which is not here
    img0 = render(_mirror_scene(0)[0]).image
    assert img0[y, x].max() < 1e-6
    assert render(_mirror_scene(0)[0]).effects.depth == 0


def test_glass_sphere_inverts_the_image_behind_it():
    b = SceneBuilder()
    top = b.material("top", diffuse=(0, 0, 0), emissive=(1.0, 0.0, 0.0))
    bottom = b.material("bottom", diffuse=(0, 0, 0), emissive=(0.0, 0.0, 1.0))
    glass = b.material("glass", opacity=0.0, roughness=0.0, ior=1.5)
    # a wall at z = -6, red above y = 0, blue below
    b.mesh([[-20, 0, -6], [20, 0, -6], [20, 20, -6], [-20, 20, -6]], [[0, 1, 2], [0, 2, 3]], top, name="/top")
    b.mesh([[-20, -20, -6], [20, -20, -6], [20, 0, -6], [-20, 0, -6]], [[0, 1, 2], [0, 2, 3]], bottom, name="/bot")
    b.sphere((0.0, 0.0, 0.0), 1.0, glass)
    cam = look_at_camera((0.0, 0.0, 8.0), (0.0, 0.0, 0.0), focal_length=3.5, h_aperture=1.2, v_aperture=1.2)
    img = render(b.build(cam, Settings(64, 64, 1, 6))).image
    above = _pixel_of(cam, 64, 64, (0.0, 0.5, 0.9))
    below = _pixel_of(cam, 64, 64, (0.0, -0.5, 0.9))
    beside = _pixel_of(cam, 64, 64, (0.0, 1.3, 0.0))   # outside the sphere: the wall as it is
    assert img[above[1], above[0], 2] > 5 * img[above[1], above[0], 0]       # upper half shows blue
    assert img[below[1], below[0], 0] > 5 * img[below[1], below[0], 2]       # lower half shows red
    assert img[beside[1], beside[0], 0] == 1.0 and img[beside[1], beside[0], 2] == 0.0


def test_same_pixels_on_any_thread_count():
    scene, _ = _mirror_scene(5)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = render(scene).image
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
        many = render(scene).image
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(one, many)


def test_counters_and_finite_samples():
    scene, _ = _mirror_scene(5)
    st = render(scene).stats
    assert st.camera_rays == 64 * 64
    assert st.nonfinite_samples == 0
    assert st.shadow_rays > 0 and st.secondary_rays > 0
