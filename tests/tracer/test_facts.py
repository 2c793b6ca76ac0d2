"""The facts both renderers need, each computed once: the tracer's packing (`tracer.pack`,
`tracer.soft_shadows`, `tracer.shade`) and the POV-Ray export (`pov_export`) get the same answer
from the same numba-free module (`tracer.bounds`, `inside`, `meshfacts`, `lightfacts`)."""

import math

import numpy as np
import pytest

from pov_export import bounds as pov_bounds
from pov_export import shapes as pov_shapes
from pov_export.lights import parallel_light_anchor
from pov_export.materials import declare_materials
from pov_export.meshes import is_closed as pov_is_closed
from pov_export.meshes import mesh_interior
from pov_export.names import NameTable
from pov_export.sdl import scene_to_sdl
from tracer import lightfacts, pack, shade, soft_shadows
from tracer.bounds import mesh_bounds, padded, shape_bounds, triangle_bounds, world_box
from tracer.builder import SceneBuilder, look_at_camera, rotate, translate
from tracer.inside import inside_shape
from tracer.meshfacts import ZERO_AREA, interior_material, is_closed, zero_area
from tracer.scene import BOX, CAPSULE, FRUSTUM, SPHERE, Settings
from usd_io import geometry


def _cube(split: bool):
    """The cube [-1, 1]^3, outward faces; split: each face on its own 4 vertices (as per-face normals
    or uvs make a mesh), else 8 shared corners."""
    corners = np.array([[x, y, z] for x in (-1.0, 1.0) for y in (-1.0, 1.0) for z in (-1.0, 1.0)])
    quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    if not split:
        return corners, np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    points = np.concatenate([corners[q] for q in quads])
    return points, np.array([t for k in range(0, 24, 4) for t in ((k, k + 1, k + 2), (k, k + 2, k + 3))])


def _glass_cube_scene(split: bool, eye=(0.2, 0.1, 0.3)):
    b = SceneBuilder()
    glass = b.material("glass", opacity=0.0, ior=1.5)
    points, tris = _cube(split)
    b.mesh(points, tris, glass, name="/Cube")
    return b.build(look_at_camera(eye, (0.0, 0.0, -5.0)), Settings(8, 6, 1, 2))


# -- shape bounds -----------------------------------------------------------------------------

def test_shape_bounds_are_the_canonical_boxes():
    assert [h.tolist() for h in shape_bounds(SPHERE, (2.0,))] == [[-2.0] * 3, [2.0] * 3]
    assert shape_bounds(BOX, (1.0, 2.0, 3.0, 0.0))[1].tolist() == [1.0, 2.0, 3.0]
    assert shape_bounds(FRUSTUM, (0.5, 2.0, 3.0))[1].tolist() == [2.0, 2.0, 3.0]      # the wider radius
    assert shape_bounds(CAPSULE, (0.5, 1.0))[1].tolist() == [0.5, 0.5, 1.5]           # the caps' reach
    lo, hi = world_box(rotate((0, 0, 1), 45.0), *shape_bounds(BOX, (1.0, 1.0, 1.0)))
    assert hi[:2] == pytest.approx([math.sqrt(2)] * 2) and hi[2] == pytest.approx(1.0)


def test_both_renderers_bound_a_mesh_by_its_triangles_corners():
    """A point no triangle uses does not grow the box: the tracer's TLAS never bounded it, and the
    exporter's (which places parallel lights beyond the scene) no longer does either."""
    b = SceneBuilder()
    points = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [100.0, 100.0, 100.0]])
    b.mesh(points, [[0, 1, 2]], name="/Tri", xform=translate((0.0, 0.0, 2.0)))
    b.sphere((5.0, 0.0, 0.0), 0.5, name="/Ball")
    scene = b.build(look_at_camera((0, 0, 5), (0, 0, 0)), Settings(8, 6, 1, 0))
    P = pack.pack(scene)
    (mesh_lo, mesh_hi), = pov_bounds.instance_boxes(scene)
    assert mesh_lo.tolist() == [0.0, 0.0, 2.0] and mesh_hi.tolist() == [1.0, 1.0, 2.0]
    assert [v.tolist() for v in triangle_bounds(points[[[0, 1, 2]]])] == [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    assert [v.tolist() for v in mesh_bounds(points, [[0, 1, 2]])] == [[0.0, 0.0, 0.0], [1.0, 1.0, 0.0]]
    (ball_lo, ball_hi), = pov_bounds.shape_boxes(scene)
    for obj, (lo, hi) in ((0, (ball_lo, ball_hi)), (1, (mesh_lo, mesh_hi))):
        tlo, thi = pack._object_world_bounds(P, obj)
        assert [tlo.tolist(), thi.tolist()] == [v.tolist() for v in padded(lo, hi)]     # the tracer's: padded
        assert np.all(tlo < lo) and np.all(thi > hi)


# -- the point-inside-shape test --------------------------------------------------------------

@pytest.mark.parametrize("kind, params, inside, outside", [
    (SPHERE, (1.0,), [0.0, 0.0, 0.999], [0.0, 0.0, 1.0]),                       # the surface is outside
    (BOX, (1.0, 2.0, 3.0, 0.0), [0.99, 1.99, 2.99], [1.01, 0.0, 0.0]),
    (FRUSTUM, (1.0, 0.0, 1.0), [0.0, 0.49, 0.0], [0.0, 0.51, 0.0]),              # radius 0.5 at z = 0
    (CAPSULE, (0.5, 1.0), [0.0, 0.0, 1.49], [0.0, 0.4, 1.4]),                    # in the cap, then beside it
])
def test_inside_shape_is_the_implicit_test(kind, params, inside, outside):
    move = translate((3.0, -2.0, 1.0)) @ rotate((1, 1, 0), 30.0)
    world = np.array([inside, outside]) @ move[:3, :3].T + move[:3, 3]
    assert inside_shape(kind, params, np.linalg.inv(move), world).tolist() == [True, False]


def test_both_renderers_ask_the_same_inside_question():
    """The tracer starts camera rays inside a glass capsule; the exporter writes an opaque one around the
    camera as a shell: both from `inside_shape`, on the same points."""
    b = SceneBuilder()
    b.capsule(0.5, 1.0, xform=rotate((1, 0, 0), 90.0), material=b.material("glass", opacity=0.0), name="/Glass")
    b.capsule(0.5, 1.0, xform=translate((5, 0, 0)), material=b.material("wall"), name="/Wall")
    for eye, expected in (((0.0, 1.4, 0.0), {0}), ((0.0, 1.6, 0.0), set()), ((5.0, 0.0, 1.2), {1})):
        scene = b.build(look_at_camera(eye, (0.0, -3.0, 0.1)), Settings(8, 6, 1, 2))
        P = pack.pack(scene)
        tracer_side = {obj for obj in range(2) if pack.inside_object(P, obj, scene.camera.eye)[0]}
        assert tracer_side == pov_shapes.enclosing_camera(scene) == expected


# -- mesh closedness --------------------------------------------------------------------------

@pytest.mark.parametrize("split", [False, True])
def test_a_cube_is_closed_for_both_renderers_with_split_vertices_too(split):
    """Closed means watertight by position: per-face vertices (split for normals or uvs) open no seam.
    Before one home, the exporter counted edges by index and wrote a split-vertex glass cube without
    ``inside_vector``, while the tracer (by position) started the camera's rays inside it."""
    scene = _glass_cube_scene(split)
    proto = scene.meshes.prototypes[0]
    assert is_closed(proto.points[proto.triangles]) and pov_is_closed(proto)
    sdl = scene_to_sdl(scene)
    assert "inside_vector" in sdl[sdl.index("#declare P_Cube"):]
    P = pack.pack(scene)
    assert pack.inside_object(P, 0, scene.camera.eye).tolist() == [True]


def test_an_open_box_is_open_for_both_renderers():
    points, tris = _cube(split=True)
    scene = _glass_cube_scene(True)
    proto = scene.meshes.prototypes[0]
    assert not is_closed(points[tris[:-2]])                      # the last face removed
    b = SceneBuilder()
    b.mesh(points, tris[:-2], b.material("glass", opacity=0.0), name="/Cube")
    open_scene = b.build(scene.camera, scene.settings)
    assert not pov_is_closed(open_scene.meshes.prototypes[0]) and pov_is_closed(proto)
    assert "inside_vector" not in scene_to_sdl(open_scene)
    assert pack.inside_object(pack.pack(open_scene), 0, scene.camera.eye).tolist() == [False]


# -- a mesh's interior material ---------------------------------------------------------------

def test_a_mesh_with_two_glasses_gets_the_lowest_numbered_one_in_both_renderers():
    assert interior_material(np.array([3, 2, 0, 2]), np.array([False, False, True, True])) == 2
    assert interior_material(np.array([0, 1]), np.array([False, False])) == -1
    b = SceneBuilder()
    b.material("opaque")
    low, high = b.material("low", opacity=0.0, ior=1.3), b.material("high", opacity=0.0, ior=1.7)
    points, tris = _cube(split=False)
    mats = np.full(len(tris), high, dtype=np.int32)
    mats[-1] = low                                               # the last triangle has the lower number
    b.mesh(points, tris, mats, name="/Cube")
    scene = b.build(look_at_camera((0.1, 0.2, 0.3), (0, 0, -5)), Settings(8, 6, 1, 2))
    _, refs = declare_materials(scene, NameTable())
    assert mesh_interior(scene.meshes.prototypes[0], refs).ior == 1.3
    assert pack.transparent_materials(pack.pack(scene)) == [(0, low)]


# -- zero-area triangles ----------------------------------------------------------------------

def test_zero_area_is_relative_to_the_longest_edge_and_shared_with_usd_io():
    v = np.array([[[0, 0, 0], [1, 0, 0], [0, 1, 0]],              # a triangle
                  [[0, 0, 0], [1, 0, 0], [2, 0, 0]],              # collinear
                  [[0, 0, 0], [0, 0, 0], [0, 1, 0]],              # a repeated vertex
                  [[0, 0, 0], [1, 0, 0], [0.5, 1e-13, 0]],        # a needle: area below ZERO_AREA
                  [[0, 0, 0], [1e-9, 0, 0], [0, 1e-9, 0]]],       # tiny but a triangle: scale-free
                 dtype=np.float64)
    assert zero_area(v).tolist() == [False, True, True, True, False]
    assert zero_area(v * 1e20).tolist() == zero_area(v).tolist()
    assert pack.ZERO_AREA == ZERO_AREA        # the packing's compiled pass: tests/tracer/test_bvh_build.py
    assert geometry.zero_area is zero_area                        # usd_io drops what the packing would


# -- area-light axes and the one-sided cut-off ------------------------------------------------

def _lights_scene():
    b = SceneBuilder()
    b.sphere((0, 0, 0), 1.0)
    b.point_light((0, 4, 0), (1,) * 3, radius=0.25, name="/Sphere")
    b.rect_light((0, 3, 0), 1.5, 0.5, (1,) * 3, u_axis=(0, 0, 1), v_axis=(1, 0, 0), name="/Rect")
    b.disk_light((0, 3, 1), 0.3, (1,) * 3, u_axis=(0, 0, 1), v_axis=(1, 0, 0), name="/Disk")
    b.distant_light((0.0, -1.0, 0.0), (1,) * 3, angle=math.radians(10), name="/Sun")
    return b.build(look_at_camera((0, 2, 6), (0, 0, 0)), Settings(8, 6, 1, 0, light_samples=4))


def test_area_light_axes_are_the_same_in_the_kernel_argument_and_the_sdl():
    scene = _lights_scene()
    soft = soft_shadows.kernel_soft_shadows(scene)
    lights = scene.lights
    assert soft.mode.tolist() == [lightfacts.AREA_SPHERE, lightfacts.AREA_RECT, lightfacts.AREA_DISK,
                                  lightfacts.AREA_DISTANT]
    assert soft.axis1[1].tolist() == [0.0, 0.0, 1.5] and soft.axis2[1].tolist() == [0.5, 0.0, 0.0]
    assert soft.axis1[2].tolist() == [0.0, 0.0, 0.6] and soft.axis2[2].tolist() == [0.6, 0.0, 0.0]
    assert soft.size[0] == 0.5 and soft.size[3] == pytest.approx(2 * math.tan(math.radians(5)), rel=1e-15)
    assert soft.one_sided.tolist() == [False, True, True, False]
    sdl = [ln for ln in scene_to_sdl(scene).splitlines() if ln.startswith("light_source")]
    assert "area_light <0.5, 0, 0>, <0, 0.5, 0>, 4, 4 circular orient" in sdl[0]
    assert "area_light <0, 0, 1.5>, <0.5, 0, 0>, 4, 4 area_illumination" in sdl[1]
    assert "area_light <0, 0, 0.6>, <0.6, 0, 0>, 4, 4 circular area_illumination" in sdl[2]
    anchor, target = parallel_light_anchor(pov_bounds.scene_bounds(scene), lights.direction[3])
    size = float(np.linalg.norm(anchor - target)) * lightfacts.orient_size(lights, 3)
    assert f"area_light <{size!r}, 0, 0>, <0, {size!r}, 0>, 4, 4 circular orient" in sdl[3]


def test_one_sided_cut_off_is_one_angle_for_both_renderers():
    assert lightfacts.ONE_SIDED_DEGREES == 89.99
    assert shade.COS_ONE_SIDED == lightfacts.COS_ONE_SIDED == math.cos(math.radians(89.99))
    rect = [ln for ln in scene_to_sdl(_lights_scene()).splitlines() if ln.startswith("light_source")][1]
    assert "spotlight radius 89.99 falloff 89.99 tightness 1" in rect
    assert lightfacts.is_power_of_two(4) and not lightfacts.is_power_of_two(3) and not lightfacts.is_power_of_two(0)
