"""Shared helpers of the hard-case suite (docs/robustness.md, "The hard-case suite"): references, scene transforms,
checked renders and image comparisons.

References are independent of the tracer: closed forms, or mpmath at 200 bits on the very
float64 inputs the tracer receives. Every render in the suite goes through `render_checked`,
which asserts that no sample was NaN or infinite, that no scattering event gained energy and
that no ray had an invalid direction.

Set HC_REPORT=path to have the tests append their measured figures (JSON lines) to a file:
`docs/robustness.md` quotes them.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os

import mpmath
import numpy as np

from tracer import scene as S
from tracer.builder import SceneBuilder, look_at_camera, rotate, scale, translate
from tracer.pack import pack
from tracer.render import render
from tracer.trace import closest_hits

mp = mpmath.mp
mp.prec = 200
MPF = mpmath.mpf
F64_EPS = 2.0 ** -53


def report(case: str, **figures) -> None:
    """Record a measured figure of a hard case (when HC_REPORT names a file)."""
    path = os.environ.get("HC_REPORT")
    if path:
        with open(path, "a") as f:
            f.write(json.dumps({"case": case, **{k: _plain(v) for k, v in figures.items()}}) + "\n")


def _plain(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _plain(x) for k, x in v.items()}
    return v


# -- numbers ----------------------------------------------------------------------------------

def ulps(x: float, ref) -> float:
    """|x - ref| in float64 ulps of the reference (ref an mpf or float)."""
    ref = MPF(ref)
    return float(abs(MPF(float(x)) - ref) / MPF(float(np.spacing(abs(float(ref))))))


def mp_vec(v):
    return [MPF(float(x)) for x in v]


def mp_dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def mp_sphere_roots(o, d, c, r):
    """Exact (200-bit) roots t0 <= t1 of |o + t d - c| = r for float64 inputs, or None."""
    o, d, c, r = mp_vec(o), mp_vec(d), mp_vec(c), MPF(float(r))
    f = [a - b for a, b in zip(o, c)]
    a = mp_dot(d, d)
    b = mp_dot(f, d)
    cc = mp_dot(f, f) - r * r
    disc = b * b - a * cc
    if disc < 0:
        return None
    sq = mpmath.sqrt(disc)
    return (-b - sq) / a, (-b + sq) / a


# -- scenes -----------------------------------------------------------------------------------

def render_checked(scene: S.Scene, **kw):
    """Render and assert the sample invariants (0 NaN/inf samples, no energy gain, no bad rays)."""
    res = render(scene, **kw)
    st = res.stats
    assert st.nonfinite_samples == 0, f"{st.nonfinite_samples} non-finite samples"
    assert st.energy_gain == 0, f"{st.energy_gain} scattering events gained energy"
    assert st.bad_rays == 0, f"{st.bad_rays} rays with invalid directions"
    assert np.all(np.isfinite(res.image))
    return res


def hits(P, origins, directions, tmin=0.0, tmax=np.inf):
    """Closest hits of many rays through the kernel's traversal: (t, obj, part, b1, b2, delta_t) arrays."""
    return closest_hits(P, np.ascontiguousarray(origins, dtype=np.float64),
                        np.ascontiguousarray(directions, dtype=np.float64), float(tmin), float(tmax))


def similarity(translation=(0.0, 0.0, 0.0), factor: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """x -> factor * x + translation, and its inverse (composed exactly, not by np.linalg.inv)."""
    t = np.asarray(translation, dtype=np.float64)
    m = translate(t) @ scale(factor)
    m_inv = scale(1.0 / factor) @ translate(-t)
    return m, m_inv


def transform_scene(scene: S.Scene, translation=(0.0, 0.0, 0.0), factor: float = 1.0,
                    bake_meshes: bool = False) -> S.Scene:
    """The same scene under x -> factor * x + translation: every shape and mesh instance matrix,
    the camera eye (orthographic: film window too; perspective keeps its lens), light positions,
    sizes and fade distances. Point lights keep their look: radius scales with the scene, and where
    the intensity does not follow the radius (radius 0, or normalize) the radiance gets factor^2.
    bake_meshes: put the transform into the prototype vertices (world-space vertices far from the
    origin) instead of the instance matrices."""
    m, m_inv = similarity(translation, factor)
    sh = scene.shapes
    shapes = S.Shapes(sh.kind, sh.params, m @ sh.xform, sh.inverse @ m_inv, sh.material, sh.names) \
        if len(sh) else sh
    me = scene.meshes
    if bake_meshes:
        protos = []
        x_list, i_list, p_list, names = [], [], [], []
        for j in range(len(me)):
            p = me.prototypes[me.prototype[j]]
            full = m @ me.xform[j]
            pts = p.points @ full[:3, :3].T + full[:3, 3]
            normals = p.corner_normals
            if p.smooth:
                lin = np.linalg.inv(full[:3, :3]).T
                normals = normals @ lin.T
                normals = normals / np.linalg.norm(normals, axis=-1, keepdims=True)
            protos.append(dataclasses.replace(p, points=pts, corner_normals=normals))
            x_list.append(np.eye(4)), i_list.append(np.eye(4)), p_list.append(j), names.append(me.names[j])
        meshes = S.Meshes(tuple(protos), np.array(p_list), np.array(x_list).reshape(-1, 4, 4),
                          np.array(i_list).reshape(-1, 4, 4), tuple(names))
    else:
        meshes = S.Meshes(me.prototypes, me.prototype, m @ me.xform if len(me) else me.xform,
                          me.inverse @ m_inv if len(me) else me.inverse, me.names)
    cam = scene.camera
    cam_kw = dict(eye=m[:3, :3] @ cam.eye + m[:3, 3])
    if cam.projection == S.ORTHOGRAPHIC:
        cam_kw.update(h_aperture=cam.h_aperture * factor, v_aperture=cam.v_aperture * factor,
                      h_offset=cam.h_offset * factor, v_offset=cam.v_offset * factor)
    camera = dataclasses.replace(cam, **cam_kw)
    L = scene.lights
    if len(L):
        point = L.kind == S.POINT_LIGHT
        grow = point & ((L.radius <= 0) | L.normalize)
        lights = dataclasses.replace(
            L, position=L.position * factor + np.asarray(translation, dtype=np.float64),
            radius=L.radius * np.where(point, factor, 1.0),
            radiance=L.radiance * np.where(grow, factor * factor, 1.0)[:, None],
            fade_distance=L.fade_distance * factor)
    else:
        lights = L
    return scene.replace(shapes=shapes, meshes=meshes, camera=camera, lights=lights)


def quad(b: SceneBuilder, center, u, v, half_u, half_v, material, name=""):
    """A planar quad (two triangles) centre +- half_u u +- half_v v."""
    c, u, v = (np.asarray(x, dtype=np.float64) for x in (center, u, v))
    pts = [c - half_u * u - half_v * v, c + half_u * u - half_v * v, c + half_u * u + half_v * v,
           c - half_u * u + half_v * v]
    return b.mesh(pts, [[0, 1, 2], [0, 2, 3]], material, name=name)


def plane_frame(n):
    """Unit normal and two unit tangents of a plane with normal n."""
    n = np.asarray(n, dtype=np.float64)
    n = n / np.linalg.norm(n)
    u = np.cross(n, [0.0, 0.0, 1.0] if abs(n[2]) < 0.9 else [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    return n, u, np.cross(n, u)


BASE_N = (0.3, 0.9, 0.2)


def base_scene(width=96, height=72, spp=1, max_depth=2) -> S.Scene:
    """The §8 test-12 base scene: tilted plane n ~ (0.3, 0.9, 0.2) through the origin, unit sphere
    at (0, 1.2, 0), a box rotated 20 degrees, a cylinder r = 0.4, point light at (4, 8, -3),
    camera at (0.5, 3, -6)."""
    b = SceneBuilder()
    floor = b.material("floor", diffuse=(0.6, 0.6, 0.55), roughness=0.7)
    red = b.material("red", diffuse=(0.7, 0.1, 0.1), roughness=0.3)
    blue = b.material("blue", diffuse=(0.1, 0.2, 0.7), roughness=0.4)
    green = b.material("green", diffuse=(0.1, 0.6, 0.2), roughness=0.35)
    n, u, v = plane_frame(BASE_N)
    quad(b, (0, 0, 0), u, v, 40.0, 40.0, floor, "/plane")
    b.sphere((0.0, 1.2, 0.0), 1.0, red, "/sphere")
    b.box((0.5, 0.5, 0.5), translate((1.9, 0.2, 0.8)) @ rotate((0, 1, 0), 20.0), blue, "/box")
    b.frustum(0.4, 0.4, 0.7, translate((-1.9, 0.9, 0.9)) @ rotate((1, 0, 0), -90.0), green, "/cylinder")
    b.point_light((4.0, 8.0, -3.0), (500.0, 500.0, 500.0), fade_distance=1e-3)
    cam = look_at_camera((0.5, 3.0, -6.0), (0.0, 0.7, 0.0), focal_length=3.5, h_aperture=3.6,
                         v_aperture=2.7)
    return b.build(cam, S.Settings(width, height, spp, max_depth))


# -- images -----------------------------------------------------------------------------------

def srgb(linear: np.ndarray) -> np.ndarray:
    """The sRGB transfer function (IEC 61966-2-1) of linear values clipped to [0, 1]."""
    x = np.clip(np.nan_to_num(linear, nan=0.0), 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def fraction_within(a: np.ndarray, b: np.ndarray, tol: float = 1.0 / 255.0) -> float:
    """Share of pixels whose display (sRGB) values differ by at most tol in every channel."""
    d = np.abs(srgb(a) - srgb(b)).max(axis=-1)
    return float(np.mean(d <= tol))


def camera_rays(camera: S.Camera, width: int, height: int):
    """Origins and unit directions (H, W, 3) of the kernel's pixel-centre camera rays (spp 1),
    with the kernel's arithmetic."""
    x0 = (np.arange(width) + 0.5) / width - 0.5
    y0 = 0.5 - (np.arange(height) + 0.5) / height
    sx = (camera.h_offset + x0 * camera.h_aperture)[None, :, None]
    sy = (camera.v_offset + y0 * camera.v_aperture)[:, None, None]
    if camera.projection == S.ORTHOGRAPHIC:
        o = camera.eye + camera.right * sx + camera.up * sy
        d = np.broadcast_to(camera.forward, o.shape).copy()
        return o, d
    d = camera.forward * camera.focal_length + camera.right * sx + camera.up * sy
    n = np.sqrt(d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1] + d[..., 2] * d[..., 2])
    d = d / n[..., None]
    return np.broadcast_to(camera.eye, d.shape).copy(), d


def sphere_coverage(origins, directions, center, radius) -> np.ndarray:
    """(H, W) exact answer to "does the line o + t d (t > 0) pass strictly within `radius` of
    `center`": float64 where the margin is clear, mpmath (200 bits) where it is not."""
    o = origins.reshape(-1, 3)
    d = directions.reshape(-1, 3)
    c = np.asarray(center, dtype=np.float64)
    f = c - o
    cr = np.cross(f, d)
    dist = np.linalg.norm(cr, axis=1) / np.linalg.norm(d, axis=1)
    ahead = np.einsum("ij,ij->i", f, d) > 0
    scale_ = np.linalg.norm(f, axis=1) + radius
    unsure = np.abs(dist - radius) <= 1e-9 * scale_
    out = (dist < radius) & ahead
    for i in np.flatnonzero(unsure):
        fo = mp_vec(f[i])
        dd = mp_vec(d[i])
        proj = mp_dot(fo, dd)
        perp2 = mp_dot(fo, fo) - proj * proj / mp_dot(dd, dd)
        out[i] = bool(perp2 < MPF(float(radius)) ** 2 and proj > 0)
    return out.reshape(origins.shape[:-1])
