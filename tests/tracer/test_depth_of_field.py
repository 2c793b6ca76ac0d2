"""Depth of field (tracer/depth_of_field.py): the thin lens against its closed-form answers.

A point on the focus plane is sharp; a point at depth s is spread over a disc of
radius (D/2) f |1/focus - 1/s| on the film (D = focal_length / f_stop), measured
here through the second moment of a small emissive sphere's image: blurring by a
uniform disc of radius R adds R^2/2 to the mean squared distance from the centroid.
"""

import dataclasses
import math

import numba
import numpy as np
import pytest

from tracer import kernel
from tracer.builder import SceneBuilder, look_at_camera
from tracer.depth_of_field import (Lens, circle_of_confusion_px, concentric_disc, kernel_depth_of_field,
                                   lens_point, pixel_lens_seed)
from tracer.effects import analyse
from tracer.pack import camera_media, pack
from tracer.render import render
from tracer.scene import ORTHOGRAPHIC, Settings

W, H = 160, 120


def _camera(f_stop, focus=6.0, **kw):
    return look_at_camera((0, 0, 0), (0, 0, -1), focal_length=5.0, h_aperture=3.6, v_aperture=2.7,
                          f_stop=f_stop, focus_distance=focus, name="/Cam", **kw)


def _dot_scene(f_stop, depth, spp=64, radius=0.2, x=0.0):
    b = SceneBuilder()
    glow = b.material("glow", diffuse=(0, 0, 0), emissive=(1, 1, 1))
    b.sphere((x, 0, -depth), radius, glow, name="/Dot")
    return b.build(_camera(f_stop), Settings(W, H, spp, 0))


def _second_moment(img):
    lum = img.sum(axis=2)
    ys, xs = np.mgrid[0:lum.shape[0], 0:lum.shape[1]]
    total = lum.sum()
    cx, cy = (lum * xs).sum() / total, (lum * ys).sum() / total
    return (lum * ((xs - cx) ** 2 + (ys - cy) ** 2)).sum() / total, total


@pytest.mark.parametrize("depth", [12.0, 4.0])   # behind and in front of the focus plane at 6
def test_circle_of_confusion_matches_the_thin_lens(depth):
    pin, pin_total = _second_moment(render(_dot_scene(0.0, depth)).image)
    dof, dof_total = _second_moment(render(_dot_scene(2.0, depth)).image)
    measured = math.sqrt(2.0 * (dof - pin))
    # (D/2) f |1/6 - 1/s| / h_ap * W with D = 5/2: 23.1 px at s = 12, 23.1 px at s = 4
    expected = 0.5 * (5.0 / 2.0) * 5.0 * abs(1 / 6 - 1 / depth) / 3.6 * W
    assert circle_of_confusion_px(_camera(2.0), W, depth) == pytest.approx(expected)
    assert measured == pytest.approx(expected, rel=0.02)       # measured: +0.08 % (s = 12), +1.4 % (s = 4: the sphere's perspective ellipse)
    # the lens moves light and makes none, up to a sphere looking larger from an off-axis pupil point
    # (its perspective ellipse): measured +2.6 % at s = 4 (pupil radius 1.25), -0.04 % at s = 12
    assert dof_total == pytest.approx(pin_total, rel=0.04)


def _focus_plane_scene(f_stop):
    """An emissive card exactly on the focus plane (depth 6), half bright, half dim, with a sharp edge."""
    b = SceneBuilder()
    bright = b.material("bright", diffuse=(0, 0, 0), emissive=(1.0, 0.8, 0.6))
    dim = b.material("dim", diffuse=(0, 0, 0), emissive=(0.1, 0.2, 0.3))
    z = -6.0
    b.mesh([[-0.3, -3, z], [5, -3, z], [5, 3, z], [-0.3, 3, z]], [[0, 1, 2], [0, 2, 3]], bright, name="/Bright")
    b.mesh([[-5, -3, z], [-0.3, -3, z], [-0.3, 3, z], [-5, 3, z]], [[0, 1, 2], [0, 2, 3]], dim, name="/Dim")
    return b.build(_camera(f_stop), Settings(W, H, 16, 0))


def test_the_focus_plane_is_sharp():
    pinhole = render(_focus_plane_scene(0.0)).image
    lens = render(_focus_plane_scene(1.4)).image
    # every lens sample of a film point meets the card at the same point: the pinhole image, to rounding
    np.testing.assert_allclose(lens, pinhole, rtol=0, atol=1e-9)
    assert 0.1 < pinhole[:, :, 0].mean() < 1.0   # the edge is in view


def test_f_stop_zero_is_the_pinhole_exactly():
    scene = _dot_scene(0.0, 12.0, spp=16)
    assert kernel_depth_of_field(scene, None) is None
    assert not analyse(scene).depth_of_field
    assert kernel_depth_of_field(scene.replace(camera=_camera(2.0, focus=0.0)), None) is None
    # the neutral lens of `--effects all` changes no pixel either
    P = pack(scene)
    forced = analyse(scene, force_all=True)
    assert forced.depth_of_field
    out = [render(scene).image, render(scene, effects=forced).image]
    assert np.array_equal(out[0], out[1]) and out[0].max() > 0


def test_same_pixels_on_any_thread_count():
    scene = _dot_scene(2.0, 12.0, spp=16, radius=0.5, x=0.4)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = render(scene).image
        numba.set_num_threads(max(2, before))
        many = render(scene).image
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(one, many)


def test_orthographic_camera_ignores_depth_of_field_with_a_warning():
    scene = _dot_scene(2.0, 12.0, spp=4)
    ortho = dataclasses.replace(scene.camera, projection=ORTHOGRAPHIC)
    result = render(scene.replace(camera=ortho))
    plain = render(scene.replace(camera=dataclasses.replace(ortho, f_stop=0.0)))
    assert np.array_equal(result.image, plain.image)
    assert any("camera /Cam" in w and "orthographic" in w for w in result.warnings)
    assert not result.effects.depth_of_field
    assert ("depth_of_field", False, "orthographic camera /Cam") in result.effects.reasons


def test_effect_reported_on():
    fx = analyse(_dot_scene(2.0, 12.0))
    assert fx.depth_of_field and "depth_of_field" in fx.active


def test_lens_pattern_is_stratified_on_the_disc():
    n2 = 64
    u0, v0, shift = pixel_lens_seed(17, 5, n2)
    pts = np.array([lens_point(k, n2, u0, v0, shift) for k in range(n2)])
    r2 = (pts ** 2).sum(axis=1)
    assert r2.max() <= 1.0
    assert r2.mean() == pytest.approx(0.5, abs=0.03)             # uniform disc: E[r^2] = 1/2
    assert abs(pts.mean(axis=0)).max() < 0.05
    # 8 equal-area rings of the disc hold 8 points each (a stratified, not a random, pattern)
    counts = np.bincount(np.minimum((r2 * 8).astype(int), 7), minlength=8)
    assert counts.min() >= 6 and counts.max() <= 10
    # another pixel gets another (rotated) pattern
    assert not np.allclose(pts, [lens_point(k, n2, *pixel_lens_seed(18, 5, n2)) for k in range(n2)])
    assert concentric_disc(0.5, 0.5) == (0.0, 0.0) and concentric_disc(1.0, 0.5) == pytest.approx((1.0, 0.0))
