"""Representative scenes built with SceneBuilder for the pov_export tests."""

from __future__ import annotations

import numpy as np

from povtest import ortho_camera
from tracer.builder import SceneBuilder, look_at_camera, rotate, scale, translate
from tracer.scene import Settings


def cube(half=1.0):
    """A closed unit cube mesh (8 points, 12 triangles, outward winding)."""
    p = np.array([[x, y, z] for x in (-half, half) for y in (-half, half) for z in (-half, half)])
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    tris = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return p, np.array(tris)


def all_shapes(width=96, height=72):
    """Every analytic shape kind, several material kinds, a point and a distant light, perspective camera."""
    b = SceneBuilder()
    red = b.material("/Looks/Red", diffuse=(0.8, 0.1, 0.1), roughness=0.3)
    glass = b.material("/Looks/Glass", opacity=0.0, roughness=0.0, ior=1.5)
    glow = b.material("/Looks/Glow", diffuse=(0.5, 0.0, 0.2), emissive=(1.0, 0.5, 0.2))
    metal = b.material("/Looks/Metal", diffuse=(0.9, 0.7, 0.3), metallic=1.0, roughness=0.1)
    b.box((6, 6, 0.2), xform=translate((0, 0, -1.4)), material=red, name="/World/Floor")
    b.sphere((0, 0, 0), 1.0, material=metal, name="/World/Sphere")
    b.box((0.5, 0.5, 0.5), xform=translate((2, 0, 0)) @ rotate((0, 0, 1), 30), material=glass, name="/World/Box")
    b.frustum(0.5, 0.0, 0.7, xform=translate((-2, 0, 0)), material=glow, name="/World/Cone")
    b.frustum(0.5, 0.5, 0.7, xform=translate((0, 2, 0)), material=red, name="/World/Cylinder")
    b.frustum(0.6, 0.3, 0.5, xform=translate((2, 2, 0)), material=glass, name="/World/Frustum")
    b.capsule(0.3, 0.5, xform=translate((0, -2, 0)) @ rotate((1, 0, 0), 90), material=glass, name="/World/Capsule")
    b.point_light((3, 4, 5), radiance=(100, 100, 100), fade_distance=1e-3, name="/World/Light")
    b.distant_light((-1, -1, -1), radiance=(2, 2, 2), name="/World/Sun")
    cam = look_at_camera((0, -6, 8), (0, 0, 0), up=(0, 0, 1), h_aperture=2.0955, v_aperture=2.0955 * height / width)
    return b.build(cam, Settings(width=width, height=height, max_depth=4))


def instanced_mesh(width=96, height=72):
    """One prototype (smooth normals, uvs, per-triangle materials) drawn three times, plus a faceted closed cube."""
    b = SceneBuilder()
    a = b.material("/Looks/A", diffuse=(0.2, 0.6, 0.9))
    c = b.material("/Looks/C", diffuse=(0.9, 0.6, 0.2), roughness=0.2)
    pts, tris = cube(0.6)
    normals = pts[tris] / np.linalg.norm(pts[tris], axis=-1, keepdims=True)
    uvs = np.stack([pts[tris][..., 0], pts[tris][..., 1]], axis=-1) + 0.5
    proto = b.prototype(pts, tris, material=np.arange(len(tris)) % 2 + a, corner_normals=normals, corner_uvs=uvs,
                        name="/World/Proto")
    for k, x in enumerate((-2.0, 0.0, 2.0)):
        b.instance(proto, translate((x, 0, 0)) @ rotate((1, 1, 0), 20 * k), name=f"/World/Instance_{k}")
    b.mesh(*cube(0.4), material=c, xform=translate((0, 1.8, 0)), name="/World/Cube")
    b.distant_light((0.3, -0.5, -1.0), radiance=(3, 3, 3), name="/World/Sun")
    cam = look_at_camera((0, -3, 6), (0, 0, 0), up=(0, 1, 0), h_aperture=3.0, v_aperture=3.0 * height / width,
                         focal_length=3.0)
    return b.build(cam, Settings(width=width, height=height, max_depth=3))


def glass_and_mirrors(width=80, height=60):
    """Transparent mesh (closed), glass sphere, mirror, layered emission, spp 4 on an orthographic camera."""
    b = SceneBuilder()
    wall = b.material("/Looks/Wall", diffuse=(0.0, 0.3, 0.0), emissive=(0.6, 0.2, 0.1))
    mirror = b.material("/Looks/Mirror", diffuse=(0.9, 0.9, 0.9), metallic=1.0, roughness=0.0)
    glass = b.material("/Looks/Glass", diffuse=(0.9, 0.9, 1.0), opacity=0.2, roughness=0.05, ior=1.33)
    b.box((10, 10, 0.5), xform=translate((0, 0, -3)), material=wall, name="/World/Wall")
    b.box((1, 1, 0.1), xform=translate((2, 1, 0)) @ rotate((1, 0, 0), 30), material=mirror, name="/World/Mirror")
    b.sphere((-1.5, 0, 0), 1.0, material=glass, name="/World/Ball")
    b.mesh(*cube(0.7), material=glass, xform=translate((1.5, -1.5, 0)), name="/World/GlassCube")
    b.point_light((0, 0, 6), radiance=(60, 60, 60), name="/World/Light")
    return b.build(ortho_camera(width, height, film_width=8.0), Settings(width=width, height=height, spp=4,
                                                                           max_depth=6))


def oblique_camera(width=96, height=60):
    """Rotated perspective camera with film offsets (POV-Ray prints its 'not perpendicular' warning), depth 0."""
    b = SceneBuilder()
    m = b.material("/Looks/Grey", diffuse=(0.5, 0.5, 0.5))
    for k in range(5):
        b.sphere((k - 2.0, 0.3 * k, -k), 0.4, material=m, name=f"/World/S{k}")
    b.point_light((0, 5, 5), radiance=(30, 30, 30), name="/World/Light")
    cam = look_at_camera((1, 2, 8), (0, 0, -1), h_aperture=3.6, v_aperture=3.6 * height / width,
                         focal_length=3.5, h_offset=0.4, v_offset=-0.25)
    return b.build(cam, Settings(width=width, height=height, max_depth=0))


def nested_transforms(width=96, height=72):
    """Objects under nested rotate/scale/translate stacks (the transform agreement scene), no lights.

    Blue spheres at the corners of a transformed box, a red and a green triangle-mesh instance.
    """
    b = SceneBuilder()
    blue, red, green = (b.material(f"/Looks/{n}", diffuse=c, emissive=c)
                        for n, c in (("Blue", (0, 0, 1)), ("Red", (1, 0, 0)), ("Green", (0, 1, 0))))
    parent = translate((0.5, -0.3, 0.2)) @ rotate((0, 0, 1), 35) @ scale((1.5, 0.8, 1.2))
    child = parent @ rotate((1, 1, 1), 50) @ translate((0.4, 0.2, 0.0)) @ scale(0.9)
    for i, corner in enumerate(((1, 1, 1), (-1, 1, -1), (1, -1, -1), (-1, -1, 1))):
        b.sphere(corner, 0.08, material=blue, xform=child, name=f"/World/Parent/Child/Corner{i}")
    tri = np.array([[0.0, 0.0, 0.0], [0.6, 0.0, 0.0], [0.0, 0.5, 0.0]])
    b.mesh(tri, [[0, 1, 2]], material=red, xform=parent @ translate((-1.2, 3.0, 0.0)) @ rotate((0, 1, 0), 20),
           name="/World/Parent/TriA")
    b.mesh(tri, [[0, 1, 2]], material=green, xform=child @ translate((0.3, 1.2, -1.5)), name="/World/Parent/Child/TriB")
    cam = ortho_camera(width, height, eye=(0.3, 0.2, 10.0), target=(0.3, 0.2, 0.0), film_width=7.0)
    return b.build(cam, Settings(width=width, height=height, spp=16, max_depth=1)), child, tri


REPRESENTATIVE = {"all_shapes": all_shapes, "instanced_mesh": instanced_mesh,
                  "glass_and_mirrors": glass_and_mirrors, "oblique_camera": oblique_camera,
                  "nested_transforms": lambda: nested_transforms()[0]}


def floor_ball_cube(b: SceneBuilder) -> SceneBuilder:
    """A grey floor, a red ball and a grey cube on it (the soft-shadow and adaptive AA scenes' geometry)."""
    grey = b.material("grey", diffuse=(0.6,) * 3, roughness=0.8)
    red = b.material("red", diffuse=(0.7, 0.2, 0.1), roughness=0.3)
    b.box((6.0, 0.5, 6.0), translate((0, -0.5, 0)), grey, name="/floor")
    b.sphere((-0.8, 0.6, 0.0), 0.6, red, name="/ball")
    b.box((0.4, 0.4, 0.4), translate((1.0, 0.4, 0.3)), grey, name="/cube")
    return b
