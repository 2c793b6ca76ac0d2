"""DomeLight / DomeLight_1 -> the scene's environment: radiance, texture, orientation, warnings."""

import math

import numpy as np
import pytest

import usd_io
from tracer.image import write_image
from usd_helpers import usda

BALL = 'def Sphere "Ball"\n{\n}\n'


def _sky(path, h=4, w=8, value=None):
    t = np.zeros((h, w, 3), dtype=np.float32)
    t[..., 0] = np.arange(w)[None, :] + 1
    t[..., 1] = np.arange(h)[:, None] + 1
    t[..., 2] = 0.5
    if value is not None:
        t[:] = value
    write_image(path, t, half=False)
    return t


def test_colour_dome_radiance_ignores_normalize_and_suppresses_the_default_light(load):
    c = load(BALL + """
def DomeLight "Sky"
{
    float inputs:intensity = 3
    float inputs:exposure = 1
    color3f inputs:color = (0.5, 1, 0.25)
    bool inputs:normalize = true
}
""", with_light=False)
    env = c.scene.environment
    assert env.name == "/Sky" and env.texture is None
    np.testing.assert_allclose(env.radiance, 3 * 2 * np.array([0.5, 1, 0.25]))
    np.testing.assert_allclose(env.mean_radiance, env.radiance)
    assert len(c.scene.lights) == 0 and c.warnings == ()    # a dome alone: no default light


def test_texture_is_resolved_against_its_own_layer_and_read_once(tmp_path):
    (tmp_path / "lights" / "maps").mkdir(parents=True)
    t = _sky(tmp_path / "lights" / "maps" / "sky.exr")
    (tmp_path / "lights" / "dome.usda").write_text(usda("""
def DomeLight "Sky"
{
    asset inputs:texture:file = @./maps/sky.exr@
    token inputs:texture:format = "latlong"
    float xformOp:rotateY = 90
    double3 xformOp:translate = (5, 6, 7)
    float3 xformOp:scale = (3, 3, 3)
    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateY", "xformOp:scale"]
}
""", with_camera=False, with_light=False))
    root = tmp_path / "shot.usda"
    root.write_text(usda(BALL, metadata='subLayers = [@./lights/dome.usda@]'))
    c = usd_io.load_scene(root)
    env = c.scene.environment
    assert c.warnings == ()
    np.testing.assert_array_equal(env.texture, t)
    assert env.texture_path == str(tmp_path / "lights" / "maps" / "sky.exr")
    # rotation only (translation and scale dropped): +90 about Y
    np.testing.assert_allclose(env.rotation, [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], atol=1e-12)


def test_missing_texture_warns_once_naming_prim_and_file_and_keeps_the_colour(load, tmp_path):
    c = load(BALL + """
def DomeLight "Sky"
{
    color3f inputs:color = (0.2, 0.3, 0.4)
    asset inputs:texture:file = @./nowhere/sky.exr@
}
""")
    env = c.scene.environment
    assert env.texture is None
    np.testing.assert_allclose(env.radiance, (0.2, 0.3, 0.4), rtol=1e-6)
    dome_warnings = [w for w in c.warnings if "/Sky" in w]
    assert len(dome_warnings) == 1
    assert str(tmp_path / "nowhere" / "sky.exr") in dome_warnings[0] and "not found" in dome_warnings[0]


def test_unsupported_format_warns_and_uses_the_colour(load, tmp_path):
    _sky(tmp_path / "ball.exr")
    c = load(BALL + """
def DomeLight "Sky"
{
    asset inputs:texture:file = @./ball.exr@
    token inputs:texture:format = "mirroredBall"
}
""")
    assert c.scene.environment.texture is None
    assert any("/Sky" in w and "mirroredBall" in w for w in c.warnings)


def test_a_second_dome_warns_naming_both_and_is_skipped(load):
    c = load(BALL + """
def DomeLight "First"
{
    color3f inputs:color = (1, 0, 0)
}
def DomeLight_1 "Second"
{
    color3f inputs:color = (0, 1, 0)
}
""")
    assert c.scene.environment.name == "/First"
    np.testing.assert_allclose(c.scene.environment.radiance, (1, 0, 0))
    assert any("/Second" in w and "/First" in w and "skipped" in w for w in c.warnings)


@pytest.mark.parametrize("cls, pole, up_axis, top", [
    ("DomeLight", None, "Z", (0, 1, 0)),         # the classic dome: +Y, whatever the stage says
    ("DomeLight_1", "Y", "Z", (0, 1, 0)),
    ("DomeLight_1", "Z", "Y", (0, 0, 1)),
    ("DomeLight_1", "scene", "Z", (0, 0, 1)),
    ("DomeLight_1", "scene", "Y", (0, 1, 0)),
])
def test_pole_axis(load, cls, pole, up_axis, top):
    pole_line = f'uniform token poleAxis = "{pole}"' if pole else ""
    c = load(BALL + f'def {cls} "Sky"\n{{\n    {pole_line}\n}}\n', up_axis=up_axis)
    rot = c.scene.environment.rotation
    np.testing.assert_allclose(rot @ (0, 1, 0), top, atol=1e-12)       # the dome's top pole in world
    assert np.linalg.det(rot) == pytest.approx(1.0)
    if top == (0, 0, 1):
        # +90 degrees about X: the latlong seam (dome -Z) faces world +Y
        np.testing.assert_allclose(rot @ (0, 0, -1), (0, 1, 0), atol=1e-12)


def test_constant_texture_gives_lbar_equal_to_l(load, tmp_path):
    _sky(tmp_path / "grey.exr", value=0.5)
    c = load(BALL + """
def DomeLight "Sky"
{
    float inputs:intensity = 4
    asset inputs:texture:file = @./grey.exr@
}
""")
    assert c.warnings == ()
    np.testing.assert_allclose(c.scene.environment.mean_radiance, 4 * 0.5, rtol=1e-12)
    assert math.isclose(float(c.scene.environment.texture[0, 0, 0]), 0.5)
