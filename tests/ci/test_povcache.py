"""ci.povcache and ci.suite.render_both: anti-aliasing options are part of the key, and an adaptive
scene (anti-aliasing, area lights) renders with its own in both engines."""

import shutil
from pathlib import Path

import numpy as np
import pytest

from ci.manifest import DEFAULT_GATES, SceneCase
from ci.metrics import delta_e_2000
from ci.povcache import cache_key, render_cached
from ci.suite import load_case_scene, render_both
from tracer.builder import SceneBuilder, look_at_camera
from tracer.scene import AA_ADAPTIVE, Settings

pytestmark = [pytest.mark.povray,
              pytest.mark.skipif(shutil.which("povray") is None, reason="povray is not installed")]


def _scene(**settings):
    b = SceneBuilder()
    b.sphere((0, 0, 0), 1.0, b.material("red", diffuse=(0.8, 0.1, 0.1)))
    b.point_light((2, 3, 4), (40.0,) * 3, fade_distance=1e-3)
    return b.build(look_at_camera((0, 0, 5), (0, 0, 0)), Settings(12, 9, 1, 0, **settings))


def test_antialias_options_change_the_key_and_none_keeps_the_old_one():
    scene = _scene()
    assert cache_key(scene) == cache_key(scene, ())
    assert cache_key(scene, ("+AM2", "+A0.1", "+R4", "-J")) != cache_key(scene)
    assert cache_key(scene, ("+AM2", "+A0.1", "+R4", "-J")) != cache_key(scene, ("+AM1", "+A0.1", "+R4", "-J"))


def test_adaptive_scene_renders_with_its_options_and_is_cached(tmp_path):
    adaptive = _scene(aa=AA_ADAPTIVE, aa_threshold=0.1, aa_depth=2)
    first = render_cached(adaptive, threads=1, directory=tmp_path)
    again = render_cached(adaptive, threads=1, directory=tmp_path)
    assert not first.cached and again.cached and again.key == first.key
    np.testing.assert_array_equal(first.image, again.image)
    plain = render_cached(_scene(), threads=1, directory=tmp_path)
    assert plain.key != first.key and not plain.cached
    assert np.abs(plain.image - first.image).max() > 0.01   # the sphere's edge pixels are anti-aliased
    assert len(list(tmp_path.glob("*.exr"))) == 2


def test_render_both_passes_the_adaptive_settings_to_both_engines(tmp_path):
    path = Path(__file__).resolve().parents[2] / "scenes" / "soft_sphere_light.usda"
    case = SceneCase(name="soft", path=path, description="", effects=(),
                     settings={"width": 40, "height": 30, "spp": 1, "max_depth": 2},
                     gates={t: dict(g) for t, g in DEFAULT_GATES.items()})
    kw = dict(light_samples=5, light_adaptive=0, aa="adaptive", aa_threshold=0.1, aa_depth=1)
    r = render_both(case, pov_threads=1, pov_cache=tmp_path, **kw)
    assert r.povray is not None, r.problems
    key = cache_key(load_case_scene(case, **kw).scene, ("+AM2", "+A0.1", "+R2", "-J", "Antialias_Gamma=2.5"))
    assert (tmp_path / f"{key}.exr").is_file()          # POV-Ray rendered with the matching +AM2 options
    assert not any("power of two" in w for w in r.warnings)   # N = 5 is fine with adaptive lights
    assert delta_e_2000(r.povray, r.whitted).mean() < 0.05
