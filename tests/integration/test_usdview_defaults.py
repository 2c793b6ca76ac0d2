"""A stage with no camera and no light: usdview's framing and headlight, the same pixels in both renderers."""

import math
import shutil

import numba  # noqa: F401  (before colour-science)
import numpy as np
import pytest

from pov_export.povray import render_povray
from tracer.render import render
from usd_io import load_scene

BARE = '#usda 1.0\n(\n    upAxis = "Y"\n)\ndef Sphere "Ball"\n{\n}\n'   # radius 1 at the origin, fallback material
SIZE = 31   # odd: the middle pixel's ray is the camera axis, through the ball's nearest point


@pytest.fixture(scope="module")
def bare(tmp_path_factory):
    path = tmp_path_factory.mktemp("bare") / "bare.usda"
    path.write_text(BARE)
    return load_scene(path, width=SIZE, height=SIZE)


def expected_middle_pixel(scene) -> float:
    """docs/shading.md at the ball's nearest point, N = L = V: (rho + ks) C with C = J / (pi (fd^2 + d^2))."""
    lights = scene.lights
    d = float(np.linalg.norm(scene.camera.eye)) - 1.0
    c = lights.radiance[0, 0] / (math.pi * (lights.fade_distance[0] ** 2 + d * d))
    rho = 0.18                                  # UsdPreviewSurface's fallback diffuseColor
    n = 2 / (0.5 ** 2) ** 2 - 2                 # roughness 0.5: a = 0.25, n = 30
    ks = ((1.5 - 1) / (1.5 + 1)) ** 2 * (n + 2) / 8
    return (rho + ks) * c


def test_the_headlight_sits_at_the_camera_and_gives_one_at_the_bounds_centre(bare):
    scene = bare.scene
    assert scene.lights.names == ("<default light>",)
    np.testing.assert_array_equal(scene.lights.position[0], scene.camera.eye)
    d = float(np.linalg.norm(scene.camera.eye))          # the bounds' centre is the origin
    fd = scene.lights.fade_distance[0]
    np.testing.assert_allclose(scene.lights.radiance[0] / (math.pi * (fd * fd + d * d)), 1.0, rtol=1e-12)


def test_a_pixel_facing_the_headlight_has_the_analytic_value(bare):
    image = render(bare.scene).image
    np.testing.assert_allclose(image[SIZE // 2, SIZE // 2], expected_middle_pixel(bare.scene), rtol=1e-6)


@pytest.mark.povray
@pytest.mark.skipif(shutil.which("povray") is None, reason="povray is not installed: apt-get install povray")
def test_povray_gives_the_same_pixel(bare):
    image = render_povray(bare.scene).image
    np.testing.assert_allclose(image[SIZE // 2, SIZE // 2], expected_middle_pixel(bare.scene), rtol=2e-3)
