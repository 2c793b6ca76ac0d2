"""Camera conversion: world points project to the pixels Gf.Frustum predicts; camera choice."""

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom

import usd_io
from tracer import scene as S
from tracer.camera import project_point

POINTS = [(0, 0, 0), (1.5, -0.7, -2), (-3, 1, 1), (0.2, 2.5, -4), (2, 2, 2)]


def camera_prim(attrs: str, ops: str, parent_ops: str = "") -> str:
    return f"""
def Xform "Rig"
{{
{parent_ops}
    def Camera "Cam"
    {{
{attrs}
{ops}
    }}
}}
def Sphere "Ball"
{{
}}
"""


ROTATED = """
        double3 xformOp:translate = (1, 2, 12)
        float3 xformOp:rotateXYZ = (-8, 12, 4)
        uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateXYZ"]
"""


def gf_pixels(path, prim_path, width, height, points):
    """Pixels from USD's Gf.Frustum, the window conformed to the image (expandAperture) here."""
    stage = Usd.Stage.Open(str(path))
    gc = UsdGeom.Camera(stage.GetPrimAtPath(prim_path)).GetCamera(Usd.TimeCode.Default())
    aspect = width / height
    if gc.horizontalAperture / gc.verticalAperture > aspect:
        gc.verticalAperture = gc.horizontalAperture / aspect
    else:
        gc.horizontalAperture = gc.verticalAperture * aspect
    f = gc.frustum
    world_to_ndc = f.ComputeViewMatrix() * f.ComputeProjectionMatrix()
    out = []
    for p in points:
        ndc = world_to_ndc.Transform(Gf.Vec3d(*p))
        out.append(((ndc[0] + 1) / 2 * width, (1 - ndc[1]) / 2 * height))
    return np.array(out)


def our_pixels(conversion, width, height, points):
    return np.array([project_point(conversion.scene.camera, width, height, p)[:2] for p in points])


CASES = {
    "rotated with offsets, wide image": ("""
        float focalLength = 35
        float horizontalAperture = 36
        float verticalAperture = 24
        float horizontalApertureOffset = 3
        float verticalApertureOffset = -2
""", ROTATED, "", 400, 150),
    "tall image": ("        float focalLength = 20\n", ROTATED, "", 120, 300),
    "orthographic with offsets": ("""
        token projection = "orthographic"
        float horizontalAperture = 80
        float verticalAperture = 60
        float horizontalApertureOffset = 5
        float verticalApertureOffset = 7
""", ROTATED, "", 320, 200),
    "scaled and sheared parent": ("        float focalLength = 28\n", ROTATED, """
    float3 xformOp:scale = (1, 2, 0.5)
    float xformOp:rotateZ = 30
    uniform token[] xformOpOrder = ["xformOp:scale", "xformOp:rotateZ"]
""", 320, 240),
}


@pytest.mark.parametrize("case", CASES)
def test_projection_matches_gf_frustum(write, case):
    attrs, ops, parent_ops, width, height = CASES[case]
    path = write(camera_prim(attrs, ops, parent_ops), with_camera=False)
    c = usd_io.load_scene(path, camera="/Rig/Cam", width=width, height=height)
    np.testing.assert_allclose(our_pixels(c, width, height, POINTS), gf_pixels(path, "/Rig/Cam", width, height, POINTS),
                               atol=1e-4)
    cam = c.scene.camera
    for v in (cam.right, cam.up, cam.forward):
        assert np.isclose(np.linalg.norm(v), 1)
    assert c.camera_path == "/Rig/Cam"


def test_units_and_conform(load):
    c = load(camera_prim("""
        float focalLength = 50
        float horizontalAperture = 36
        float verticalAperture = 24
        float horizontalApertureOffset = 2
        float fStop = 2.8
        float focusDistance = 7
""", ""), with_camera=False, width=300, height=300)
    cam = c.scene.camera
    assert cam.focal_length == pytest.approx(5) and cam.h_offset == pytest.approx(0.2)
    assert (cam.h_aperture, cam.v_aperture) == pytest.approx((3.6, 3.6))  # expanded to the square image
    assert (cam.f_stop, cam.focus_distance) == pytest.approx((2.8, 7))
    assert cam.projection == S.PERSPECTIVE
    np.testing.assert_allclose([cam.right, cam.up, cam.forward], [(1, 0, 0), (0, 1, 0), (0, 0, -1)])


def test_scaled_camera_keeps_its_field_of_view(load):
    c = load(camera_prim("", "        float3 xformOp:scale = (3, 3, 3)\n"
                             '        uniform token[] xformOpOrder = ["xformOp:scale"]\n'), with_camera=False)
    cam = c.scene.camera
    assert np.linalg.norm(cam.right) == pytest.approx(1)
    assert cam.h_aperture / cam.focal_length == pytest.approx(20.955 / 50)
    assert c.warnings == ()  # uniform scale: nothing lost


def test_the_only_camera_is_used_without_a_warning(load):
    c = load('def Sphere "S"\n{\n}\n')
    assert c.camera_path == "/Camera" and c.warnings == ()


def test_several_cameras_use_the_first_with_a_warning(load):
    body = 'def Camera "A"\n{\n}\ndef Camera "B"\n{\n}\n'
    c = load(body)
    assert c.camera_path == "/A"
    assert any(w.startswith("3 cameras in the stage and none chosen: using the first in traversal order, /A")
               for w in c.warnings)
    assert load(body, camera="/B").camera_path == "/B"


def test_missing_camera_path_is_an_error_listing_the_cameras(load):
    with pytest.raises(usd_io.UsdLoadError) as info:
        load('def Sphere "S"\n{\n}\n', camera="/Nope")
    assert "/Nope" in str(info.value) and "/Camera" in str(info.value)


def test_camera_path_that_is_not_a_camera_is_an_error(load):
    with pytest.raises(usd_io.UsdLoadError, match=r"/S is a Sphere, not a Camera"):
        load('def Sphere "S"\n{\n}\n', camera="/S")


BOX = ('def Cube "C"\n{\n    double size = 2\n    double3 xformOp:translate = (5, 5, 5)\n'
       '    float3 xformOp:scale = (1.5, 0.5, 3)\n    uniform token[] xformOpOrder = ["xformOp:translate", '
       '"xformOp:scale"]\n}\n')
BOX_CORNERS = [(5 + x, 5 + y, 5 + z) for x in (-1.5, 1.5) for y in (-0.5, 0.5) for z in (-3, 3)]


@pytest.mark.parametrize("up_axis, forward, up", [("Y", (0, 0, -1), (0, 1, 0)), ("Z", (0, 1, 0), (0, 0, 1))])
@pytest.mark.parametrize("width, height", [(200, 100), (90, 160)])
def test_default_camera_frames_the_bounds_as_usdview(load, up_axis, forward, up, width, height):
    c = load(BOX, with_camera=False, up_axis=up_axis, width=width, height=height)
    cam = c.scene.camera
    assert c.camera_path is None
    assert any(w.startswith("no camera in the stage: using usdview's free camera") for w in c.warnings)
    # usdview's default view (rotations 0): down -Z for Y-up, down +Y for Z-up, aimed at the bounds' centre
    np.testing.assert_allclose(cam.forward, forward, atol=1e-15)
    np.testing.assert_allclose(cam.up, up, atol=1e-15)
    np.testing.assert_allclose(np.cross(cam.eye - (5, 5, 5), forward), 0, atol=1e-12)
    # the lens: a 60 degree vertical field of view on a square window (Gf.Camera's), expanded to the image
    gf = Gf.Camera()
    gf.SetPerspectiveFromAspectRatioAndFieldOfView(1.0, 60.0, Gf.Camera.FOVVertical)
    narrow = min(cam.h_aperture, cam.v_aperture)
    assert 2 * np.degrees(np.arctan(0.5 * narrow / cam.focal_length)) == pytest.approx(60.0, abs=1e-12)
    assert cam.h_aperture / cam.v_aperture == pytest.approx(width / height)
    assert narrow / cam.focal_length == pytest.approx(gf.verticalAperture / gf.focalLength, rel=1e-6)
    # every corner of the bounds projects inside the image with the 1.1 frame-fit margin, and one touches it
    reach = []
    for px, py, depth in (project_point(cam, width, height, p) for p in BOX_CORNERS):
        assert depth > 0
        reach.append(max(abs(px - width / 2) / (width / 2), abs(py - height / 2) / (height / 2)))
    assert max(reach) == pytest.approx(1 / 1.1, rel=1e-9)


def test_default_camera_of_an_empty_stage_frames_the_unit_box(load):
    c = load("", with_camera=False, width=100, height=100)
    cam = c.scene.camera
    reach = [max(abs(px - 50), abs(py - 50)) / 50 for px, py, _ in
             (project_point(cam, 100, 100, (x, y, z)) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1))]
    assert max(reach) == pytest.approx(1 / 1.1, rel=1e-9)


def test_default_camera_of_a_segment_along_the_view_axis_stays_outside_it(load):
    c = load('def Cube "C"\n{\n    float3 xformOp:scale = (0, 0, 2)\n'
             '    uniform token[] xformOpOrder = ["xformOp:scale"]\n}\n', with_camera=False, width=64, height=64)
    cam = c.scene.camera
    # the segment (0, 0, -2)..(0, 0, 2) lies on the axis: framed as if it were as wide (4) as long
    assert cam.eye[2] == pytest.approx(2 / (np.tan(np.radians(30)) / 1.1) + 2)
    assert all(depth > 0 for _, _, depth in (project_point(cam, 64, 64, (0, 0, z)) for z in (-2, 2)))
