"""Depth of field from USD: fStop and focusDistance (animated too), RenderSettings disableDepthOfField."""

import pytest

import usd_io
from tracer.depth_of_field import kernel_depth_of_field, pupil_diameter

LENS_CAMERA = """
def Camera "Cam"
{
    float focalLength = 50
    float fStop = 2
    float focusDistance.timeSamples = { 1: 4, 11: 14 }
    float fStop.timeSamples = { 1: 2, 11: 8 }
    double3 xformOp:translate = (0, 0, 10)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def Sphere "Ball" {}
"""


def test_f_stop_and_focus_distance_are_read_at_the_frame(load):
    cam = load(LENS_CAMERA, with_camera=False, frame=6).scene.camera
    assert (cam.f_stop, cam.focus_distance) == pytest.approx((5.0, 9.0))   # halfway along both curves
    # pupil D = focalLength * 0.1 / fStop in scene units
    assert pupil_diameter(cam) == pytest.approx(5.0 / 5.0)
    lens = kernel_depth_of_field(load(LENS_CAMERA, with_camera=False, frame=1).scene)
    assert lens.radius == pytest.approx(0.5 * 5.0 / 2.0) and lens.focus == pytest.approx(4.0)


def test_unauthored_f_stop_is_a_pinhole(load):
    c = load("def Sphere \"Ball\" {}\n")
    assert c.scene.camera.f_stop == 0.0 and kernel_depth_of_field(c.scene) is None


SETTINGS = """
def Scope "Render"
{
    def RenderSettings "Final"
    {
        bool disableDepthOfField = %s
    }
}
"""


@pytest.mark.parametrize("metadata", ['renderSettingsPrimPath = "/Render/Final"', ""])
def test_render_settings_can_disable_depth_of_field(load, metadata):
    c = load(LENS_CAMERA + SETTINGS % "true", with_camera=False, frame=1, metadata=metadata)
    assert c.scene.camera.f_stop == 0.0 and kernel_depth_of_field(c.scene) is None
    assert any("depth of field turned off by /Render/Final disableDepthOfField: /Cam" in w for w in c.warnings)
    kept = load(LENS_CAMERA + SETTINGS % "false", with_camera=False, frame=1, metadata=metadata)
    assert kept.scene.camera.f_stop == pytest.approx(2.0) and not kept.warnings


def test_suite_scene_reads_its_lens():
    from pathlib import Path
    c = usd_io.load_scene(Path(__file__).parents[2] / "scenes" / "depth_of_field.usda")
    cam = c.scene.camera
    assert (cam.f_stop, cam.focus_distance, cam.focal_length) == pytest.approx((5.6, 10.0, 3.5))
    assert pupil_diameter(cam) == pytest.approx(0.625)
