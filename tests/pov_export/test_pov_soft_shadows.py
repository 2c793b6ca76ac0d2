"""Area lights in SDL: the area_light grid, the one-sided spotlight trick, parsing and agreement."""

import math
import re

import numpy as np
import pytest
from povscenes import floor_ball_cube
from povtest import needs_povray

from pov_export.lights import light_warnings as export_warnings
from pov_export.povray import render_povray
from pov_export.sdl import scene_to_sdl
from tracer.builder import SceneBuilder, look_at_camera
from tracer.render import render
from tracer.scene import Settings


def _scene(n=4, w=64, h=48, adaptive=-1):
    b = floor_ball_cube(SceneBuilder())
    b.point_light((-0.5, 3.5, 1.0), (30.0,) * 3, radius=0.5, fade_distance=1e-3, name="/Sphere")
    b.rect_light((1.0, 3.0, 0.0), 1.5, 0.6, (4.0,) * 3, u_axis=(0, 0, 1), v_axis=(1, 0, 0),
                 fade_distance=1e-3, name="/Rect")
    b.disk_light((0.0, 3.0, -1.0), 0.4, (6.0,) * 3, u_axis=(0, 0, 1), v_axis=(1, 0, 0),
                 fade_distance=1e-3, name="/Disk")
    b.distant_light((0.3, -1.0, -0.2), (0.4,) * 3, angle=math.radians(8), normalize=True, name="/Sun")
    return b.build(look_at_camera((0, 4, 6), (0, 0.4, 0)), Settings(w, h, 1, 0, light_samples=n,
                                                                                    light_adaptive=adaptive))


def test_sdl_carries_the_grid_and_the_one_sided_spotlights():
    sdl = scene_to_sdl(_scene())
    blocks = {name: line for name, line in zip(("Sphere", "Rect", "Disk", "Sun"),
                                               [ln for ln in sdl.splitlines() if ln.startswith("light_source")])}
    assert "area_light <1, 0, 0>, <0, 1, 0>, 4, 4 circular orient area_illumination on" in blocks["Sphere"]
    assert "spotlight radius 89.99 falloff 89.99 tightness 1 point_at <1, 2, 0>" in blocks["Rect"]
    assert "area_light <0, 0, 1.5>, <0.6, 0, 0>, 4, 4 area_illumination on" in blocks["Rect"]
    assert "area_light <0, 0, 0.8>, <0.8, 0, 0>, 4, 4 circular area_illumination on" in blocks["Disk"]
    assert "parallel" in blocks["Sun"] and "circular orient area_illumination on" in blocks["Sun"]
    assert "jitter" not in sdl


def test_one_sample_writes_no_area_light():
    assert "area_light" not in scene_to_sdl(_scene(n=1))


def test_odd_sample_counts_are_warned():
    assert any("light_samples 3 is not a power of two" in w for w in export_warnings(_scene(n=3)))
    assert not any("power of two" in w for w in export_warnings(_scene(n=4)))


def test_shaping_softness_and_wide_cones_are_warned_naming_the_light():
    b = SceneBuilder()
    b.sphere((0, 0, 0), 1.0)
    b.point_light((0, 3, 0), (10,) * 3, direction=(0, -1, 0), cone_angle=math.radians(30), cone_softness=0.5,
                  name="/Soft")
    b.point_light((0, 3, 0), (10,) * 3, direction=(0, -1, 0), cone_angle=math.radians(120), name="/Wide")
    scene = b.build(look_at_camera((0, 2, 6), (0, 0, 0)))
    warnings = export_warnings(scene)
    assert any(w.startswith("/Soft: shaping:cone:softness 0.5") for w in warnings)
    assert any(w.startswith("/Wide: shaping cone angle 120") for w in warnings)
    m = re.search(r"spotlight radius ([\d.]+) falloff ([\d.]+) tightness 0 ", scene_to_sdl(scene))
    assert m and float(m.group(1)) == pytest.approx(15) and float(m.group(2)) == pytest.approx(30)


@needs_povray
def test_povray_renders_the_area_lights_cleanly_and_agrees():
    scene = _scene()
    pov = render_povray(scene, threads=1)
    assert pov.warnings == []
    ours = render(scene).image
    assert ours.max() > 0.05
    # same grid, same law: mean difference a small fraction of the mean level
    assert np.abs(pov.image - ours).mean() < 0.01 * ours.mean()


def test_adaptive_is_written_exactly_when_asked():
    def area_lines(sdl):
        return [ln for ln in sdl.splitlines() if ln.startswith("light_source") and "area_light" in ln]
    assert len(area_lines(scene_to_sdl(_scene()))) == 4
    assert not any("adaptive" in ln for ln in area_lines(scene_to_sdl(_scene())))
    for level in (0, 1, 3):
        lines = area_lines(scene_to_sdl(_scene(n=5, adaptive=level)))
        assert len(lines) == 4 and all(f", 5, 5 adaptive {level} " in ln for ln in lines)
    assert "adaptive" not in scene_to_sdl(_scene(n=1, adaptive=2))   # no area light, nothing to adapt


def test_adaptive_lights_are_not_warned_for_any_n():
    assert any("not a power of two" in w for w in export_warnings(_scene(n=5)))
    for n in (3, 5, 9):
        assert not any("power of two" in w for w in export_warnings(_scene(n=n, adaptive=0)))


@needs_povray
@pytest.mark.parametrize("level", [0, 1])
def test_povray_adaptive_area_lights_agree_with_the_tracers_quadtree(level):
    """N = 5 is where the full grids disagree (POV-Ray's uneven weights); POV-Ray's quad-tree,
    which the tracer reproduces, agrees with it."""
    from ci.metrics import delta_e_2000
    scene = _scene(n=5, w=48, h=36, adaptive=level)
    pov = render_povray(scene, threads=1)
    assert pov.warnings == []
    ours = render(scene)
    assert ours.image.max() > 0.05
    adaptive_de = float(delta_e_2000(pov.image, ours.image).mean())
    uniform = _scene(n=5, w=48, h=36)
    uniform_de = float(delta_e_2000(render_povray(uniform, threads=1).image, render(uniform).image).mean())
    assert adaptive_de < 0.03 and uniform_de > 2 * adaptive_de, (adaptive_de, uniform_de)
    assert ours.stats.shadow_rays < render(uniform).stats.shadow_rays   # and it traced fewer shadow rays
