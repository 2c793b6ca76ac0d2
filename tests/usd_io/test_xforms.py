"""Transform stacks, !resetXformStack!, non-finite transforms and time samples."""

import numpy as np
import pytest
from pxr import Usd
from usd_helpers import apply, gf_point, shape, usd_world

import usd_io

STACK = """
def Xform "A"
{
    double3 xformOp:translate = (1, -2, 3)
    float xformOp:rotateY = 40
    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateY"]

    def Xform "B"
    {
        float3 xformOp:scale = (2, 0.5, 1.5)
        float xformOp:rotateZ = 30
        uniform token[] xformOpOrder = ["xformOp:scale", "xformOp:rotateZ"]

        def Cube "Box"
        {
            double size = 1
            float3 xformOp:rotateXYZ = (15, 0, 45)
            double3 xformOp:translate = (0.5, 1, 0)
            uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateXYZ"]
        }

        def Cylinder "Pivoted"
        {
            uniform token axis = "X"
            double3 xformOp:translate:pivot = (0, 1, 0)
            float xformOp:rotateX = 25
            uniform token[] xformOpOrder = [
                "xformOp:translate:pivot", "xformOp:rotateX", "!invert!xformOp:translate:pivot"]
        }

        def Sphere "Reset"
        {
            double3 xformOp:translate = (7, 8, 9)
            uniform token[] xformOpOrder = ["!resetXformStack!", "xformOp:translate"]
        }
    }
}
"""
PROBES = [(0, 0, 0), (0.5, 0.5, 0.5), (-0.5, 0.25, 0.5), (0.3, -0.2, 0.1)]


@pytest.mark.parametrize("path", ["/A/B/Box", "/A/B/Reset"])
def test_matrix_equals_usd_world_transform(load, write, path):
    c = load(STACK)
    m = c.scene.shapes.xform[shape(c, path)]
    world = usd_world(write(STACK), path)
    for p in PROBES:  # Box and Sphere: canonical object space = prim space
        np.testing.assert_allclose(apply(m, p), gf_point(world, p), atol=1e-12)
    np.testing.assert_allclose(c.scene.shapes.inverse[shape(c, path)] @ m, np.eye(4), atol=1e-12)


def test_non_uniform_scale_shears_the_child(load):
    c = load(STACK)
    linear = c.scene.shapes.xform[shape(c, "/A/B/Box")][:3, :3]
    gram = linear.T @ linear
    assert abs(gram[0, 1]) > 1e-3  # the object axes are no longer orthogonal in world


def test_reset_xform_stack_ignores_the_parents(load):
    c = load(STACK)
    np.testing.assert_allclose(c.scene.shapes.xform[shape(c, "/A/B/Reset")], np.array(
        [[1, 0, 0, 7], [0, 1, 0, 8], [0, 0, 1, 9], [0, 0, 0, 1]]), atol=1e-12)


def test_axis_frame_composes_with_a_pivot(load, write):
    c = load(STACK)
    m = c.scene.shapes.xform[shape(c, "/A/B/Pivoted")]
    world = usd_world(write(STACK), "/A/B/Pivoted")
    # a Cylinder along X: canonical +Z cap centre = prim-space (+1, 0, 0)
    np.testing.assert_allclose(apply(m, (0, 0, 1)), gf_point(world, (1, 0, 0)), atol=1e-12)


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_non_finite_transform_names_the_prim(load, value):
    body = f'def Xform "Parent"\n{{\n    def Sphere "Bad"\n    {{\n' \
           f'        double3 xformOp:translate = (0, {value}, 0)\n' \
           '        uniform token[] xformOpOrder = ["xformOp:translate"]\n    }\n}\n'
    with pytest.raises(usd_io.UsdLoadError) as info:
        load(body)
    assert "/Parent/Bad" in str(info.value) and "stage.usda" in str(info.value)
    assert info.value.prim == "/Parent/Bad"


ANIMATED = """
def Sphere "Ball"
{
    double3 xformOp:translate.timeSamples = {
        1: (0, 0, 0),
        11: (10, 0, 0),
    }
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
"""


def ball_x(conversion):
    return conversion.scene.shapes.xform[0][0, 3]


def test_frame_none_reads_the_start_time_code(load):
    c = load(ANIMATED, metadata="startTimeCode = 1\nendTimeCode = 11")
    assert c.time == 1.0 and c.scene.frame == 1.0 and ball_x(c) == 0


def test_frame_selects_the_time_sample(load, write):
    c = load(ANIMATED, metadata="startTimeCode = 1\nendTimeCode = 11", frame=6)
    assert c.time == 6.0 and ball_x(c) == pytest.approx(5)
    path = write(ANIMATED, metadata="startTimeCode = 1\nendTimeCode = 11")
    np.testing.assert_allclose(ball_x(c), gf_point(usd_world(path, "/Ball", Usd.TimeCode(6)), (0, 0, 0))[0])
    assert ball_x(load(ANIMATED, frame=20)) == 10  # held after the last sample


def test_time_samples_without_a_range_read_defaults_with_a_warning(load):
    c = load(ANIMATED)
    assert c.time is None and c.scene.frame is None
    assert any("time samples but no startTimeCode" in w for w in c.warnings)


def test_no_time_samples_no_warning(load):
    c = load('def Sphere "Ball"\n{\n}\n')
    assert c.time is None and c.warnings == ()
