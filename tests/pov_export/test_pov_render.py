"""POV-Ray renders our SDL: representative scenes parse cleanly; camera and transforms land where the tracer says."""

import numpy as np
import pytest

import povscenes
from pov_export import render_povray
from pov_export.povray import pov_warnings
from povtest import centroid, needs_povray, unexpected_warnings
from tracer.builder import SceneBuilder, look_at_camera, rotate, translate
from tracer.camera import project_point
from tracer.scene import ORTHOGRAPHIC, PERSPECTIVE, Camera, Settings


@needs_povray
@pytest.mark.parametrize("name", sorted(povscenes.REPRESENTATIVE))
def test_representative_scene_renders_without_warnings(name, tmp_path):
    scene = povscenes.REPRESENTATIVE[name]()
    result = render_povray(scene, keep_sdl=tmp_path / "scene.pov", threads=2)
    assert result.image.shape == (scene.settings.height, scene.settings.width, 3)
    assert result.image.dtype == np.float32 and np.all(np.isfinite(result.image)) and result.image.max() > 0
    assert unexpected_warnings(result) == []
    assert result.trace_seconds is not None and result.wall_seconds > 0
    assert result.sdl_path.read_text().startswith("// generator: whitted")
    if name == "oblique_camera":  # the one expected warning is really there, and only filtered explicitly
        assert any("Camera vectors are not perpendicular" in w for w in pov_warnings(result.log))


@needs_povray
def test_handedness_plus_x_is_right_plus_y_is_up():
    b = SceneBuilder()
    red = b.material("red", diffuse=(1, 0, 0), emissive=(1, 0, 0))
    green = b.material("green", diffuse=(0, 1, 0), emissive=(0, 1, 0))
    b.sphere((1.5, 0, 0), 0.4, material=red)
    b.sphere((0, 1.0, 0), 0.4, material=green)
    cam = look_at_camera((0, 0, 6), (0, 0, 0), h_aperture=2.0, v_aperture=1.5, focal_length=2.0)
    image = render_povray(b.build(cam, Settings(width=64, height=48)), threads=2).image
    rx, ry = centroid(image[..., 0])
    gx, gy = centroid(image[..., 1])
    assert rx > 40 and abs(ry - 24) < 1  # red (+X) on the right
    assert gy < 16 and abs(gx - 32) < 1  # green (+Y) at the top (row 0 is the top)


def _camera(projection):
    m = translate((1.0, -0.5, 8.0)) @ rotate((0, 1, 0), 25) @ rotate((1, 0, 0), -10)
    r = m[:3, :3]
    if projection == PERSPECTIVE:
        film = dict(focal_length=3.5, h_aperture=3.6, v_aperture=3.6 * 200 / 320, h_offset=0.3, v_offset=-0.2)
    else:
        film = dict(h_aperture=12.0, v_aperture=12.0 * 200 / 320, h_offset=0.7, v_offset=-0.4)
    return Camera(eye=m[:3, 3], right=r[:, 0], up=r[:, 1], forward=-r[:, 2], projection=projection, **film)


@needs_povray
@pytest.mark.parametrize("projection", [PERSPECTIVE, ORTHOGRAPHIC], ids=["perspective", "orthographic"])
def test_sphere_centroids_land_on_project_point(projection):
    """Rotated camera, aperture offsets, 320x200: small emissive spheres vs tracer.camera.project_point."""
    width, height = 320, 200
    cam = _camera(projection)
    b = SceneBuilder()
    glow = b.material("glow", diffuse=(1, 1, 1), emissive=(1, 1, 1))
    points = []
    for k, (sx, sy, depth) in enumerate(((-0.3, -0.3, 6), (0.3, -0.25, 9), (0.0, 0.0, 7), (-0.28, 0.3, 8),
                                         (0.3, 0.3, 5))):
        scale = depth / cam.focal_length if projection == PERSPECTIVE else 1.0
        p = (cam.eye + cam.forward * depth + cam.right * (cam.h_offset + sx * cam.h_aperture) * scale
             + cam.up * (cam.v_offset + sy * cam.v_aperture) * scale)
        b.sphere(p, 0.06, material=glow, name=f"/Spot{k}")
        points.append(p)
    image = render_povray(b.build(cam, Settings(width=width, height=height, spp=16)), threads=2).image
    for p in points:
        px, py, _ = project_point(cam, width, height, p)
        cx, cy = centroid(image, window=((px, py), 12))
        assert np.hypot(cx - px, cy - py) < 0.5, (p, (cx, cy), (px, py))


@needs_povray
def test_nested_transforms_land_on_their_projections():
    """Spheres and triangle meshes under nested rotate/scale/translate products (orthographic: centroids exact)."""
    scene, child, tri = povscenes.nested_transforms()
    image = render_povray(scene, threads=2).image
    w, h, cam = scene.settings.width, scene.settings.height, scene.camera
    for corner in ((1, 1, 1), (-1, 1, -1), (1, -1, -1), (-1, -1, 1)):
        px, py, _ = project_point(cam, w, h, (child @ np.array([*corner, 1.0]))[:3])
        cx, cy = centroid(image[..., 2], window=((px, py), 5))
        assert np.hypot(cx - px, cy - py) < 0.25, (corner, (cx, cy), (px, py))
    for channel, xform in zip((0, 1), scene.meshes.xform):
        px, py, _ = project_point(cam, w, h, (xform @ np.array([*tri.mean(axis=0), 1.0]))[:3])
        cx, cy = centroid(image[..., channel])
        assert np.hypot(cx - px, cy - py) < 0.25, (channel, (cx, cy), (px, py))
