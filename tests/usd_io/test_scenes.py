"""Every scene in scenes/ converts without a warning; the demo and feature scenes hold what they claim."""

from pathlib import Path

import numpy as np
import pytest
from usd_helpers import apply, gf_point, usd_world

import usd_io
from tracer import scene as S

SCENES = Path(__file__).resolve().parents[2] / "scenes"
ALL = sorted(SCENES.glob("*.usda"))


def test_the_scene_directory_is_not_empty():
    assert len(ALL) >= 13


@pytest.mark.parametrize("path", ALL, ids=lambda p: p.name)
def test_scene_loads_without_warnings(path):
    c = usd_io.load_scene(path)
    assert c.warnings == ()
    assert c.camera_path == "/Camera"
    assert len(c.scene.lights) > 0 and len(c.scene.shapes) + len(c.scene.meshes) > 0
    assert path.read_text().splitlines()[1].startswith("# ")  # says what it tests


def test_whitted_demo():
    c = usd_io.load_scene(SCENES / "whitted.usda", width=640, height=480)
    s = c.scene
    (floor,) = s.meshes.prototypes
    assert len(floor.triangles) == 200 and not floor.smooth
    assert sorted({s.materials.names[m] for m in floor.material}) == ["/Looks/Red", "/Looks/Yellow"]
    counts = np.bincount(floor.material)
    assert sorted(counts[counts > 0]) == [100, 100]
    mirror = s.materials.names.index("/Looks/Mirror")
    glass = s.materials.names.index("/Looks/Glass")
    assert s.materials.metallic[mirror] == 1 and s.materials.roughness[mirror] == 0
    assert s.materials.opacity[glass] == 0 and s.materials.ior[glass] == 1.5
    assert sorted(s.lights.kind) == [S.POINT_LIGHT, S.DISTANT_LIGHT]
    # the blue sky: a constant dome of L = 0.4 * (0.25, 0.5, 1), whose mean is L itself
    assert s.environment.texture is None
    np.testing.assert_allclose(s.environment.radiance, [0.1, 0.2, 0.4], rtol=1e-6)
    np.testing.assert_allclose(s.environment.mean_radiance, [0.1, 0.2, 0.4], rtol=1e-6)


def test_prim_mesh_triangle_counts():
    c = usd_io.load_scene(SCENES / "prim_mesh.usda")
    counts = {p.name: (len(p.triangles), p.smooth) for p in c.scene.meshes.prototypes}
    assert counts == {"/World/Ngons": (7, False), "/World/Holed": (16, False),
                      "/World/SmoothVertex": (8, True), "/World/SmoothFaceVarying": (12, True)}


def test_prim_instancing_shares_one_prototype():
    s = usd_io.load_scene(SCENES / "prim_instancing.usda").scene
    assert len(s.meshes.prototypes) == 1 and len(s.meshes) == 5 and len(s.materials) == 1


def test_prim_pointinstancer():
    s = usd_io.load_scene(SCENES / "prim_pointinstancer.usda").scene
    assert len(s.shapes) == 3 and len(s.meshes) == 3 and len(s.meshes.prototypes) == 1
    assert not any("[3]" in n for n in s.shapes.names + s.meshes.names)  # invisibleIds = [3]


def test_xform_stack_matches_usd():
    path = SCENES / "xform_stack.usda"
    c = usd_io.load_scene(path)
    for name in ("/World/Arm/Squash/Ellipsoid", "/World/Arm/Squash/Slab"):
        m = c.scene.shapes.xform[c.scene.shapes.names.index(name)]
        for p in [(0, 0, 0), (0.5, 0.5, 0.5), (-0.4, 0.1, 0.3)]:
            np.testing.assert_allclose(apply(m, p), gf_point(usd_world(path, name), p), atol=1e-9)


def test_subdivision_scenes_are_refined_at_the_default_level():
    """At the suite's 320 x 240 the creased cube (54 quads) refines 3 times and the smooth shapes 4 times;
    the holes leave out their faces' children."""
    cube = usd_io.load_scene(SCENES / "subdiv_creased_cube.usda", width=320, height=240).scene
    counts = {p.name: len(p.triangles) for p in cube.meshes.prototypes}
    assert counts == {"/World/CreasedCube": 54 * 4 ** 3 * 2, "/World/Ground": 2}
    smooth = usd_io.load_scene(SCENES / "subdiv_smooth.usda", width=320, height=240).scene
    counts = {p.name: len(p.triangles) for p in smooth.meshes.prototypes}
    assert counts == {"/World/Band": 15 * 4 ** 4 * 2, "/World/Saddle": 15 * 4 ** 4 * 2,
                      "/World/Ball": 20 * 4 ** 4, "/World/Ground": 2}
