"""The environment effect (DomeLight): escaping rays see the dome, local shading adds rho * Lbar.

Facts against closed forms: the latlong convention (u = 1/4 -> +X, u = 3/4 -> -X, the seam
at -Z, the top row +Y, texel centres at ((j + 0.5)/W, (i + 0.5)/H)), a constant dome as
the background, a perfect mirror returning the dome in the mirror direction, the ambient
term rho * Lbar, and Lbar itself (the solid-angle-weighted mean).
"""

import math

import numpy as np
import pytest

from tracer.builder import SceneBuilder, look_at_camera, rotate
from tracer.environment import env_radiance, kernel_environment
from tracer.kernel import trace_ray
from tracer.pack import pack
from tracer.render import render
from tracer.scene import Environment, SceneError, Settings, latlong_mean

H, W = 5, 6   # odd H: the equator is a row centre; W = 6: u = 1/4 and 3/4 are column centres
L = np.array([2.0, 1.0, 0.5])


def _texture():
    """Every texel distinct: r = column, g = row, b = 1."""
    t = np.zeros((H, W, 3), dtype=np.float32)
    t[..., 0] = np.arange(W)[None, :] + 1.0
    t[..., 1] = np.arange(H)[:, None] + 1.0
    t[..., 2] = 1.0
    return t


def _scene(texture=None, rotation=None, radiance=L, material=None, sphere_at=(0.0, -100.0, 0.0)):
    """A tiny sphere out of the way (or where asked), no lights, an environment."""
    b = SceneBuilder()
    mat = b.material("/m", **(material or {}))
    b.sphere(sphere_at, 0.5, mat, "/ball")
    if radiance is not None:
        b.environment(radiance, texture=texture, texture_path="test.exr" if texture is not None else "",
                      rotation=rotation, name="/Dome")
    cam = look_at_camera((0, 0, 0), (0, 0, -1), focal_length=1.0, h_aperture=1.0, v_aperture=0.75)
    return b.build(cam, Settings(8, 6, 1, 3))


def _escape(scene, direction):
    P = pack(scene)
    rgb, log, _ = trace_ray(P, (0.0, 0.0, 0.0), direction, 3, env=kernel_environment(scene, P))
    assert len(log) == 1 and log[0, 11] < 0   # one ray, it hit nothing
    return rgb


def test_camera_rays_along_the_axes_return_the_latlong_texels():
    t = _texture()
    s = _scene(t)
    equator = H // 2
    np.testing.assert_allclose(_escape(s, (1, 0, 0)), L * t[equator, 1], rtol=1e-9)       # u = 1/4 -> +X
    np.testing.assert_allclose(_escape(s, (-1, 0, 0)), L * t[equator, 4], rtol=1e-9)      # u = 3/4 -> -X
    seam = 0.5 * (t[equator, 0].astype(float) + t[equator, W - 1])                        # u = 0 -> -Z
    np.testing.assert_allclose(_escape(s, (0, 0, -1)), L * seam, rtol=1e-9)
    middle = 0.5 * (t[equator, 2].astype(float) + t[equator, 3])                          # u = 1/2 -> +Z
    np.testing.assert_allclose(_escape(s, (0, 0, 1)), L * middle, rtol=1e-9)
    # the centre of the top row (polar angle pi/(2H)) on the +X side: texel (0, 1); the top row is +Y
    a = math.pi / (2 * H)
    np.testing.assert_allclose(_escape(s, (math.sin(a), math.cos(a), 0)), L * t[0, 1], rtol=1e-9)
    np.testing.assert_allclose(_escape(s, (math.sin(a), -math.cos(a), 0)), L * t[H - 1, 1], rtol=1e-9)


def test_the_dome_rotation_turns_the_lookup():
    t = _texture()
    r = rotate((0, 1, 0), 90)[:3, :3]         # dome +X (u = 1/4) now faces world -Z
    s = _scene(t, rotation=r)
    np.testing.assert_allclose(_escape(s, (0, 0, -1)), L * t[H // 2, 1], rtol=1e-9)


def test_a_constant_dome_is_the_background_of_every_pixel():
    s = _scene(None)
    image = render(s).image
    np.testing.assert_allclose(image, np.broadcast_to(L, image.shape), rtol=0, atol=0)


def test_no_dome_gives_a_black_background_and_force_gives_a_neutral_one():
    s = _scene(radiance=None)
    assert kernel_environment(s, pack(s)) is None
    P = pack(s)
    neutral = kernel_environment(s, P, force=True)
    rgb, _, _ = trace_ray(P, (0.0, 0.0, 0.0), (0, 0, -1), 3, env=neutral)
    assert tuple(rgb) == (0.0, 0.0, 0.0)


def test_a_mirror_reflects_the_dome():
    # a perfect metal mirror (F0 = F90 = 1, no albedo so no ambient) ahead of the camera: the ray
    # hitting its centre comes straight back along +Z and returns the dome's radiance there
    t = _texture()
    s = _scene(t, material=dict(diffuse=(1, 1, 1), metallic=1.0, roughness=0.0), sphere_at=(0, 0, -3))
    P = pack(s)
    env = kernel_environment(s, P)
    rgb, log, _ = trace_ray(P, (0.0, 0.0, 0.0), (0, 0, -1), 3, env=env)
    assert len(log) == 2 and log[0, 11] >= 0 and log[1, 11] < 0
    expected = np.array(env_radiance(env, 0.0, 0.0, 1.0))
    np.testing.assert_allclose(rgb, expected, rtol=1e-12)
    np.testing.assert_allclose(expected, L * 0.5 * (t[H // 2, 2].astype(float) + t[H // 2, 3]), rtol=1e-9)


def test_the_ambient_term_is_albedo_times_lbar_on_an_unlit_matte_surface():
    t = _texture()
    rho = np.array([0.6, 0.3, 0.2])
    s = _scene(t, material=dict(diffuse=tuple(rho), roughness=1.0), sphere_at=(0, 0, -3))
    lbar = s.environment.mean_radiance
    np.testing.assert_allclose(lbar, L * latlong_mean(t))
    P = pack(s)
    rgb, log, _ = trace_ray(P, (0.0, 0.0, 0.0), (0, 0, -1), 3, env=kernel_environment(s, P))
    assert len(log) == 1                       # rough matte: no secondary ray, no lights
    np.testing.assert_allclose(rgb, rho * lbar, rtol=1e-12)
    # half-transparent: the ambient term is weighted by opacity (POV-Ray's 1 - transmit)
    s = _scene(None, material=dict(diffuse=tuple(rho), roughness=1.0, opacity=0.25), sphere_at=(0, 0, -3))
    P = pack(s)
    rgb, log, _ = trace_ray(P, (0.0, 0.0, 0.0), (0, 0, -1), 0, env=kernel_environment(s, P))
    np.testing.assert_allclose(rgb, 0.25 * rho * L, rtol=1e-12)


def test_lbar_is_the_solid_angle_weighted_mean():
    const = np.full((8, 16, 3), 0.75, dtype=np.float32)
    np.testing.assert_allclose(Environment(L, texture=const).mean_radiance, 0.75 * L, rtol=1e-12)
    np.testing.assert_allclose(Environment(L).mean_radiance, L)
    half = np.zeros((8, 16, 3), dtype=np.float32)
    half[:4] = 1.0                              # the upper hemisphere: half the sphere's solid angle
    np.testing.assert_allclose(latlong_mean(half), 0.5, rtol=1e-12)
    polar = np.zeros((8, 16, 3), dtype=np.float32)
    polar[0] = 1.0                              # the top row: the cap within pi/8 of the pole
    np.testing.assert_allclose(latlong_mean(polar), (1 - math.cos(math.pi / 8)) / 2, rtol=1e-12)


def test_bad_environments_are_refused_by_name():
    with pytest.raises(SceneError, match="/Dome.*negative"):
        Environment((-1, 0, 0), name="/Dome")
    with pytest.raises(SceneError, match="/Dome.*orthogonal"):
        Environment(L, rotation=np.diag([2.0, 1, 1]), name="/Dome")
    with pytest.raises(SceneError, match="sky.exr"):
        Environment(L, texture=np.full((2, 4, 3), np.nan), texture_path="sky.exr", name="/Dome")
