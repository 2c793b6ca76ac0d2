"""UsdLux lights: radiance, blackbody colour, directions, radii, fade distance, the default light."""

import math

import numpy as np
import pytest
from pxr import UsdLux
from usd_helpers import usd_world

from tracer import scene as S
from usd_io.lights import blackbody

REC709_Y = np.array([0.2126, 0.7152, 0.0722])
BALL = 'def Cube "Box"\n{\n    double size = 2\n}\n'  # bounds diagonal 2 sqrt(3)


def lights_of(load, body, **kw):
    c = load(BALL + body, with_light=False, **kw)
    return c, c.scene.lights


def test_sphere_light_radiance_position_and_radius(load):
    c, lights = lights_of(load, """
def SphereLight "Bulb"
{
    float inputs:intensity = 3
    float inputs:exposure = 2
    color3f inputs:color = (0.5, 1, 0.25)
    float inputs:radius = 0.4
    bool inputs:normalize = true
    bool treatAsPoint = true
    double3 xformOp:translate = (1, 2, 3)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
""")
    assert lights.names == ("/Bulb",) and lights.kind[0] == S.POINT_LIGHT
    np.testing.assert_allclose(lights.radiance[0], 3 * 2 ** 2 * np.array([0.5, 1, 0.25]))
    np.testing.assert_array_equal(lights.position[0], (1, 2, 3))
    assert lights.radius[0] == pytest.approx(0.4) and lights.normalize[0]
    assert c.warnings == ()


def test_sphere_light_fallbacks_come_from_the_schema(load):
    _, lights = lights_of(load, 'def SphereLight "Bulb"\n{\n}\n')
    np.testing.assert_array_equal(lights.radiance[0], (1, 1, 1))
    assert lights.radius[0] == 0.5 and not lights.normalize[0]


def test_sphere_light_radius_follows_a_uniform_scale(load):
    c, lights = lights_of(load, 'def Xform "Big"\n{\n    float3 xformOp:scale = (3, 3, 3)\n'
                                '    uniform token[] xformOpOrder = ["xformOp:scale"]\n'
                                '    def SphereLight "Bulb"\n    {\n        float inputs:radius = 0.5\n    }\n}\n')
    assert lights.radius[0] == pytest.approx(1.5) and c.warnings == ()


def test_non_uniform_scale_warns_and_uses_the_geometric_mean(load):
    c, lights = lights_of(load, 'def SphereLight "Bulb"\n{\n    float inputs:radius = 1\n'
                                '    float3 xformOp:scale = (1, 8, 1)\n'
                                '    uniform token[] xformOpOrder = ["xformOp:scale"]\n}\n')
    assert lights.radius[0] == pytest.approx(2)
    assert any("non-uniform" in w and "/Bulb" in w for w in c.warnings)


def test_distant_light_direction_is_its_minus_z_axis(load, write):
    body = 'def DistantLight "Sun"\n{\n    float xformOp:rotateX = -55\n    float xformOp:rotateY = 30\n' \
           '    uniform token[] xformOpOrder = ["xformOp:rotateY", "xformOp:rotateX"]\n}\n'
    _, lights = lights_of(load, body)
    world = usd_world(write(BALL + body, with_light=False), "/Sun")
    expected = np.array(world.TransformDir((0, 0, -1)))
    np.testing.assert_allclose(lights.direction[0], expected / np.linalg.norm(expected), atol=1e-12)
    assert lights.kind[0] == S.DISTANT_LIGHT


def test_straight_down_distant_light(load):
    _, lights = lights_of(load, 'def DistantLight "Sun"\n{\n    float xformOp:rotateX = -90\n'
                                '    uniform token[] xformOpOrder = ["xformOp:rotateX"]\n}\n')
    np.testing.assert_allclose(lights.direction[0], (0, -1, 0), atol=1e-7)


def test_distant_light_fallbacks_and_angle_in_radians(load):
    _, lights = lights_of(load, 'def DistantLight "Sun"\n{\n}\n'
                                'def DistantLight "Wide"\n{\n    float inputs:angle = 10\n}\n')
    np.testing.assert_array_equal(lights.radiance[0], (50000, 50000, 50000))  # DistantLight's own fallback
    assert lights.angle[0] == pytest.approx(math.radians(0.53), rel=1e-6)
    assert lights.angle[1] == pytest.approx(math.radians(10))


def test_color_temperature_multiplies_the_radiance(load):
    _, lights = lights_of(load, 'def DistantLight "Warm"\n{\n    float inputs:intensity = 2\n'
                                '    bool inputs:enableColorTemperature = true\n'
                                '    float inputs:colorTemperature = 3000\n}\n'
                                'def DistantLight "Off"\n{\n    float inputs:colorTemperature = 3000\n}\n')
    np.testing.assert_allclose(lights.radiance[0], 2 * blackbody(3000.0))
    np.testing.assert_array_equal(lights.radiance[1], (50000, 50000, 50000))  # not enabled: no effect


@pytest.mark.parametrize("kelvin", [2000, 2500, 3000, 4000, 5000, 6500, 8000, 10000])
def test_blackbody_matches_usdlux_in_chromaticity(kelvin):
    # Measured: |rgb/sum(rgb) - usd/sum(usd)| <= 1.35e-4 for 2000..10000 K (UsdLux uses a table; at
    # 1000 K the two differ by 0.04 because both clip the out-of-gamut blue differently).
    ours = blackbody(float(kelvin))
    usd = np.array(UsdLux.BlackbodyTemperatureAsRgb(kelvin))
    np.testing.assert_allclose(ours / ours.sum(), usd / usd.sum(), atol=2e-4)
    assert ours @ REC709_Y == pytest.approx(1, abs=1e-4)  # normalised to luminance 1
    assert np.all(ours >= 0)


def test_fade_distance_is_a_fraction_of_the_bounds_diagonal(load):
    _, lights = lights_of(load, 'def SphereLight "Bulb"\n{\n}\ndef DistantLight "Sun"\n{\n}\n')
    np.testing.assert_allclose(lights.fade_distance, [1e-4 * 2 * math.sqrt(3)] * 2)


def test_no_lights_gives_a_headlight_at_the_camera_with_a_warning(load):
    c, lights = lights_of(load, "")
    cam = c.scene.camera
    assert lights.names == ("<default light>",) and lights.kind[0] == S.POINT_LIGHT
    np.testing.assert_array_equal(lights.position[0], cam.eye)
    assert lights.radius[0] == 0 and lights.treat_as_point[0]
    d = max(float(np.linalg.norm(cam.eye)), math.sqrt(3))     # the box's centre is the origin
    fd = lights.fade_distance[0]
    np.testing.assert_allclose(lights.radiance[0], (math.pi * (fd * fd + d * d),) * 3, rtol=1e-12)
    assert any(w.startswith("no lights in the stage: using a headlight (a point light at the camera")
               for w in c.warnings)


def test_a_camera_inside_the_bounds_sets_the_headlight_by_half_the_diagonal(load):
    camera = ('def Camera "Inside"\n{\n    double3 xformOp:translate = (0.1, 0, 0)\n'
              '    uniform token[] xformOpOrder = ["xformOp:translate"]\n}\n')
    c, lights = lights_of(load, camera, with_camera=False)
    fd = lights.fade_distance[0]
    np.testing.assert_allclose(lights.radiance[0], (math.pi * (fd * fd + 3),) * 3, rtol=1e-12)


def test_unsupported_light_types_warn_once_per_type(load):
    c, lights = lights_of(load, 'def CylinderLight "R1"\n{\n}\ndef CylinderLight "R2"\n{\n}\n'
                                'def DomeLight "Sky"\n{\n}\ndef SphereLight "Bulb"\n{\n}\n')
    assert lights.names == ("/Bulb",)
    assert "CylinderLight lights are not supported yet: /R1, /R2 (2 lights) skipped" in c.warnings
    assert not any("DomeLight" in w for w in c.warnings)     # a dome is the environment now
    assert c.scene.environment is not None and c.scene.environment.name == "/Sky"


def test_only_unsupported_lights_still_get_the_default_light(load):
    c, lights = lights_of(load, 'def CylinderLight "D"\n{\n}\n')
    assert lights.names == ("<default light>",)
    assert any(w.startswith("no supported lights in the stage") for w in c.warnings)


def test_unhonoured_light_inputs_are_warned(load):
    c, _ = lights_of(load, 'def SphereLight "Bulb" (\n    prepend apiSchemas = ["ShapingAPI"]\n)\n{\n'
                           '    float inputs:diffuse = 0.5\n    float inputs:specular = 1\n'
                           '    asset inputs:shaping:ies:file = @profile.ies@\n}\n')
    assert "light inputs:diffuse is not supported (ignored): /Bulb (1 light)" in c.warnings
    assert "light inputs:shaping:ies:file is not supported (ignored): /Bulb (1 light)" in c.warnings
    assert not any("inputs:specular" in w for w in c.warnings)  # authored at its fallback
