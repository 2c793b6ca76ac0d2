"""Dispersion in SDL: `interior { ior I dispersion D dispersion_samples N }`, parsed by POV-Ray, and
POV-Ray's band images landing on the same pixels as the tracer's (same per-band iors)."""

import re
import sys
from pathlib import Path

import numpy as np
import pytest

from pov_export import render_povray, scene_to_sdl
from povtest import needs_povray, unexpected_warnings
from tracer.builder import SceneBuilder, look_at_camera
from tracer.render import render
from tracer.scene import Settings

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tracer"))
from dispersion_scenes import prism_scene  # noqa: E402  (the tracer tests' prism)


def _two_glasses(n: int = 8):
    b = SceneBuilder()
    plain = b.material("/Looks/Plain", opacity=0.0, ior=1.5, roughness=0.0)
    flint = b.material("/Looks/Flint", opacity=0.0, ior=1.62, roughness=0.0, dispersion=1.045)
    opaque = b.material("/Looks/Opaque", dispersion=1.2)
    b.sphere((-1.5, 0, 0), 0.8, plain, name="/A")
    b.sphere((0, 0, 0), 0.8, flint, name="/B")
    b.sphere((1.5, 0, 0), 0.8, opaque, name="/C")
    b.distant_light((0, -1, -1))
    return b.build(look_at_camera((0, 0, 6), (0, 0, 0)), Settings(32, 24, 1, 3, spectral_samples=n))


def test_dispersive_interior_carries_dispersion_and_the_scenes_samples():
    sdl = scene_to_sdl(_two_glasses(n=11))
    interiors = re.findall(r"interior \{ (ior [^}]*) \}", sdl)
    assert "ior 1.62 dispersion 1.045 dispersion_samples 11" in interiors
    assert "ior 1.5" in interiors                       # no dispersion written for D = 1
    assert sum("dispersion" in i for i in interiors) == 1
    assert len(interiors) == 2                          # the opaque material has no interior at all


@needs_povray
def test_povray_parses_the_dispersive_interior_without_warnings(tmp_path):
    result = render_povray(_two_glasses(), keep_sdl=tmp_path / "scene.pov", threads=2)
    assert "dispersion_samples 8" in result.sdl_path.read_text()
    assert unexpected_warnings(result) == []
    assert np.all(np.isfinite(result.image)) and result.image.max() > 0


@needs_povray
def test_povray_images_the_slit_on_the_same_pixels_per_band():
    """Same per-band iors: every one of the 8 band lines of the slit is lit at the same columns in both
    renderers (their colours differ: POV-Ray has its own hue table, docs/shading.md)."""
    scene = prism_scene(size=(320, 240))
    ours = render(scene).image[100]
    pov = render_povray(scene, threads=2).image[100]
    lit_ours = ours.max(axis=1) > 0.004
    lit_pov = pov.max(axis=1) > 0.004
    assert lit_ours.sum() > 16
    assert np.array_equal(lit_ours, lit_pov)


@pytest.mark.parametrize("n", [2, 8, 64])
def test_sample_count_is_written_as_given(n):
    assert f"dispersion_samples {n}" in scene_to_sdl(_two_glasses(n=n))
