"""Depth of field in POV-Ray: focal blur written so that it is the tracer's thin lens.

aperture = 2 D (POV-Ray's lens disc has diameter aperture/2), focal_point on the
focus plane along `direction`, blur_samples N, N (no early exit), rendered at 1x.
The blur radius is measured as in tests/tracer/test_depth_of_field.py, through
the second moment of a small emissive sphere's image.
"""

import dataclasses
import math
import re

import numpy as np
import pytest
from povtest import needs_povray

from pov_export.camera import blur_samples, camera_sdl
from pov_export.povray import pov_warnings, render_povray
from pov_export.sdl import export_warnings, scene_to_sdl
from tracer.builder import SceneBuilder, look_at_camera
from tracer.depth_of_field import circle_of_confusion_px
from tracer.scene import ORTHOGRAPHIC, Settings

W, H = 160, 120


def _camera(f_stop, **kw):
    return look_at_camera((0, 0, 0), (0, 0, -1), focal_length=5.0, h_aperture=3.6, v_aperture=2.7,
                          f_stop=f_stop, focus_distance=6.0, name="/Cam", **kw)


def _dot_scene(f_stop, spp=16, camera=None):
    b = SceneBuilder()
    glow = b.material("glow", diffuse=(0, 0, 0), emissive=(1, 1, 1))
    b.sphere((0, 0, -12.0), 0.2, glow, name="/Dot")
    return b.build(camera or _camera(f_stop), Settings(W, H, spp, 0))


def _floats(text):
    return [float(v) for v in re.findall(r"-?[\d.]+(?:e-?\d+)?", text)]


def test_focal_blur_sdl():
    sdl = camera_sdl(_camera(2.0), 16)
    # D = 5 / 2 = 2.5 -> aperture 5; focal point = eye + direction * focus / f = (0, 0, -6)
    assert "aperture 5 focal_point <0, 0, -6>" in sdl
    assert "blur_samples 256, 256 confidence 0.95 variance 0" in sdl and blur_samples(16) == 256
    offset = dataclasses.replace(_camera(2.0), h_offset=0.5)
    # with a film offset the focal point stays on the plane z = -6, along the oblique direction (0.5, 0, -5)
    fp = _floats(camera_sdl(offset).split("focal_point")[1].split("\n")[0])
    assert fp == pytest.approx([0.6, 0, -6])
    assert "aperture" not in camera_sdl(_camera(0.0)) and "aperture" not in camera_sdl(
        dataclasses.replace(_camera(2.0), focus_distance=0.0))


def test_orthographic_camera_gets_no_focal_blur():
    ortho = dataclasses.replace(_camera(2.0), projection=ORTHOGRAPHIC)
    assert "aperture" not in camera_sdl(ortho)
    assert any("/Cam: depth of field" in w and "orthographic" in w for w in export_warnings(_dot_scene(2.0, 1, ortho)))
    assert export_warnings(_dot_scene(2.0)) == []


def _second_moment(img):
    lum = np.asarray(img, dtype=np.float64).sum(axis=2)
    ys, xs = np.mgrid[0:lum.shape[0], 0:lum.shape[1]]
    total = lum.sum()
    cx, cy = (lum * xs).sum() / total, (lum * ys).sum() / total
    return (lum * ((xs - cx) ** 2 + (ys - cy) ** 2)).sum() / total


@needs_povray
def test_povray_blur_radius_is_the_thin_lens_circle_of_confusion():
    pin = render_povray(_dot_scene(0.0), threads=2)
    blur = render_povray(_dot_scene(2.0), threads=2)
    assert pov_warnings(blur.log) == [] and "aperture 5" in scene_to_sdl(_dot_scene(2.0))
    measured = math.sqrt(2.0 * (_second_moment(blur.image) - _second_moment(pin.image)))
    expected = circle_of_confusion_px(_camera(2.0), W, 12.0)     # 23.1 px
    # measured 23.3 px (+0.6 %) with blur_samples 256; POV-Ray's fixed lens grid + jitter is not exactly uniform
    assert measured == pytest.approx(expected, rel=0.03)
    assert blur.image.sum() == pytest.approx(pin.image.sum(), rel=0.03)
