"""UsdLux area lights and shaping read from USD: sizes, frames, one-sided axes, errors naming the prim."""

import math

import numpy as np
import pytest

from tracer import scene as S
from usd_io.report import UsdLoadError

BALL = 'def Cube "Box"\n{\n    double size = 2\n}\n'


def lights_of(load, body, **kw):
    c = load(BALL + body, with_light=False, **kw)
    return c, c.scene.lights


def test_sphere_light_with_radius_is_an_area_light_unless_treat_as_point(load):
    _, lights = lights_of(load, 'def SphereLight "A"\n{\n    float inputs:radius = 0.3\n}\n'
                                'def SphereLight "P"\n{\n    float inputs:radius = 0.3\n    bool treatAsPoint = true\n}\n')
    assert lights.is_area(0) and not lights.treat_as_point[0]
    assert not lights.is_area(1) and lights.treat_as_point[1] and lights.radius[1] == pytest.approx(0.3)


def test_rect_light_size_frame_and_emission_axis(load):
    c, lights = lights_of(load, """
def RectLight "Panel"
{
    float inputs:intensity = 5
    float inputs:width = 2
    float inputs:height = 0.5
    double3 xformOp:translate = (0, 4, 0)
    float xformOp:rotateX = -90
    float3 xformOp:scale = (1.5, 2, 1)
    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateX", "xformOp:scale"]
}
""")
    assert lights.kind[0] == S.RECT_LIGHT and lights.names == ("/Panel",)
    assert lights.width[0] == pytest.approx(3.0) and lights.height[0] == pytest.approx(1.0)
    np.testing.assert_allclose(lights.position[0], (0, 4, 0), atol=1e-12)
    # rotateX -90 takes the light's -Z to world -Y: it faces down
    np.testing.assert_allclose(lights.direction[0], (0, -1, 0), atol=1e-6)
    np.testing.assert_allclose(lights.u_axis[0], (1, 0, 0), atol=1e-6)
    np.testing.assert_allclose(lights.v_axis[0], (0, 0, -1), atol=1e-6)
    assert c.warnings == ()


def test_disk_light_radius_and_axis(load):
    _, lights = lights_of(load, 'def DiskLight "Disc"\n{\n    float inputs:radius = 0.25\n'
                                '    float3 xformOp:scale = (2, 2, 2)\n'
                                '    uniform token[] xformOpOrder = ["xformOp:scale"]\n}\n')
    assert lights.kind[0] == S.DISK_LIGHT and lights.radius[0] == pytest.approx(0.5)
    np.testing.assert_allclose(lights.direction[0], (0, 0, -1), atol=1e-12)


def test_distant_light_angle(load):
    _, lights = lights_of(load, 'def DistantLight "Sun"\n{\n    float inputs:angle = 4\n}\n')
    assert lights.angle[0] == pytest.approx(math.radians(4)) and lights.is_area(0)


def test_shaping_api_is_read(load):
    _, lights = lights_of(load, 'def SphereLight "Spot" (\n    prepend apiSchemas = ["ShapingAPI"]\n)\n{\n'
                                '    float inputs:shaping:cone:angle = 30\n    float inputs:shaping:focus = 2\n'
                                '    bool treatAsPoint = true\n}\n')
    assert lights.cone_angle[0] == pytest.approx(math.radians(30)) and lights.focus[0] == 2
    assert lights.is_shaped(0) and not lights.is_area(0)


def test_unshaped_light_has_no_cone(load):
    _, lights = lights_of(load, 'def SphereLight "Bulb"\n{\n}\n')
    assert lights.cone_angle[0] == pytest.approx(math.pi) and not lights.is_shaped(0)


@pytest.mark.parametrize("body, message", [
    ('def SphereLight "Bad"\n{\n    float inputs:radius = -1\n}\n', "SphereLight inputs:radius -1.0 is negative"),
    ('def RectLight "Bad"\n{\n    float inputs:width = 0\n}\n', "RectLight size inputs:width 0.0 x inputs:height 1.0"),
    ('def DiskLight "Bad"\n{\n    float inputs:radius = 0\n}\n', "DiskLight inputs:radius 0.0 must be positive"),
    ('def DistantLight "Bad"\n{\n    float inputs:angle = -2\n}\n', "DistantLight inputs:angle -2.0 is negative"),
])
def test_bad_sizes_are_errors_naming_the_prim(load, body, message):
    with pytest.raises(UsdLoadError) as err:
        lights_of(load, body)
    assert "/Bad" in str(err.value) and message in str(err.value)
