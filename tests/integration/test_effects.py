"""Only the effects a scene calls for: the analysis is right on every suite scene, and the kernel
specialised for those effects draws the same image as the kernel with every effect on."""

from pathlib import Path

import numba  # noqa: F401  (before colour-science)
import numpy as np
import pytest

from ci.manifest import load_manifest
from tracer.builder import SceneBuilder, look_at_camera
from tracer.effects import SPECIALISED, analyse
from tracer.render import render
from tracer.scene import Settings
from usd_io import load_scene

ROOT = Path(__file__).resolve().parents[2]
CASES = load_manifest(ROOT / "scenes" / "manifest.toml")


def _small(case, **kw):
    settings = {"width": 48, "height": 36, "spp": 1, "max_depth": case.settings["max_depth"], **kw}
    return load_scene(case.path, **settings).scene


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_analysis_finds_the_effects_the_manifest_lists(case):
    fx = analyse(_small(case))
    assert set(fx.active) - {"depth"} == set(case.effects)


@pytest.mark.parametrize("case", CASES, ids=[c.name for c in CASES])
def test_specialised_kernel_draws_the_all_effects_image(case):
    scene = _small(case)
    auto = render(scene)
    forced = render(scene, all_effects=True)
    assert forced.effects.forced and set(forced.effects.signature) == set(SPECIALISED)
    assert auto.stats.nonfinite_samples == forced.stats.nonfinite_samples == 0
    scale = max(float(np.max(forced.image)), 1e-300)
    assert np.max(np.abs(auto.image - forced.image)) <= 1e-12 * scale
    assert auto.stats.camera_rays == forced.stats.camera_rays


def _lonely_ball(lights: bool):
    b = SceneBuilder()
    lamp = b.material("lamp", diffuse=(0.0, 0.0, 0.0), emissive=(0.5, 0.4, 0.3))
    b.sphere((0.0, 0.0, 0.0), 1.0, lamp, name="/ball")
    if lights:
        b.point_light((3.0, 3.0, 3.0), (20.0, 20.0, 20.0), name="/light")
    return b.build(look_at_camera((0.0, 0.0, 5.0), (0.0, 0.0, 0.0)), Settings(24, 18, 1, 5))


def test_a_scene_without_lights_runs_without_shadow_rays_or_secondary_rays():
    scene = _lonely_ball(lights=False)
    fx = analyse(scene)
    assert fx.signature == () and fx.depth == 0
    assert dict(fx.skipped)["shadows"] == "no lights"
    assert dict(fx.skipped)["refraction"] == "every material is opaque"
    res = render(scene)
    assert res.stats.shadow_rays == 0 and res.stats.secondary_rays == 0
    assert np.allclose(res.image[9, 12], (0.5, 0.4, 0.3))       # the ball's emission at the centre
    assert np.all(res.image[0, 0] == 0.0)                     # background


def test_forcing_every_effect_on_says_so_and_changes_no_pixel():
    scene = _lonely_ball(lights=True)
    auto, forced = analyse(scene), analyse(scene, force_all=True)
    assert auto.active == ("shadows",) and auto.signature == () and forced.signature == SPECIALISED
    assert forced.depth == scene.settings.max_depth and auto.depth == 0
    reasons = dict((name, why) for name, _, why in forced.reasons)
    assert reasons["refraction"].startswith("forced on (--effects all)")
    assert np.array_equal(render(scene).image, render(scene, all_effects=True).image)


def test_compile_kernel_alone_builds_the_specialisation_the_scene_needs():
    from tracer.render import compile_kernel
    scene = _lonely_ball(lights=True)
    assert compile_kernel(scene) >= 0.0
    assert compile_kernel(scene, effects=analyse(scene, force_all=True)) >= 0.0
