"""POV-Ray with adaptive anti-aliasing: +AM2 options in place of -A, at 1x, agreeing with the tracer."""

import numpy as np
import pytest
from povscenes import floor_ball_cube
from povtest import needs_povray

from ci.metrics import delta_e_2000
from pov_export.povray import render_povray, sample_counts
from tracer.adaptive import povray_options
from tracer.builder import SceneBuilder, look_at_camera
from tracer.render import render
from tracer.scene import AA_ADAPTIVE, Settings


def _scene(w=48, h=36, threshold=0.1, depth=2):
    """Edges of every kind the contrast sees: a ball, a box and their shadows on a floor."""
    b = floor_ball_cube(SceneBuilder())
    b.point_light((-1.0, 4.0, 2.0), (60.0,) * 3, fade_distance=1e-3, name="/Key")
    return b.build(look_at_camera((0, 2.5, 5), (0, 0.4, 0)),
                   Settings(w, h, 16, 1, aa=AA_ADAPTIVE, aa_threshold=threshold, aa_depth=depth))


def test_sample_counts_reads_povrays_statistics():
    log = "Render Statistics\nImage Resolution 160 x 120\n" \
          "Pixels:            20460   Samples:           38752   Smpls/Pxl: 1.89\n"
    assert sample_counts(log) == (20460, 38752)
    assert sample_counts("no statistics") is None


def test_adaptive_scene_without_options_is_refused():
    with pytest.raises(ValueError, match=r"pass tracer.adaptive.povray_options\(scene.settings\)"):
        render_povray(_scene())


@needs_povray
def test_adaptive_options_reach_povray_at_one_x():
    scene = _scene(w=16, h=12, threshold=0.2, depth=2)
    options = tuple(povray_options(scene.settings))
    assert options == ("+AM2", "+A0.2", "+R3", "-J", "Antialias_Gamma=2.5")
    res = render_povray(scene, threads=1, antialias=options)
    assert res.command[-len(options) - 3:-3] == options and "-A" not in res.command
    assert "+W16" in res.command and "+H12" in res.command        # not 4x for spp 16: spp is unused
    assert res.image.shape == (12, 16, 3)
    # POV-Ray's own account of the options it took (its log wraps the line)
    assert "Antialiasing.........On (Method 2, Threshold 0.200, Depth 3, Jitter Off, Gamma 2.50)" in " ".join(
        res.log.split())


@needs_povray
def test_povray_and_whitted_adaptive_agree_and_split_alike():
    scene = _scene()
    pov = render_povray(scene, threads=1, antialias=tuple(povray_options(scene.settings)))
    ours = render(scene)
    assert pov.warnings == []
    de = delta_e_2000(pov.image, ours.image)
    assert de.mean() < 0.05, de.mean()
    pixels, samples = sample_counts(pov.log)
    assert samples > 0 and np.count_nonzero(ours.split) > 0      # both split some pixels
    # the same rule and contrast split the same pixels: camera rays within 5 % of POV-Ray's
    assert ours.stats.camera_rays == pytest.approx(pixels + samples, rel=0.05)
