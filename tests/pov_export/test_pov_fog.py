"""Fog in the SDL: the block written, and POV-Ray's pixels against the closed form of docs/shading.md.

    a = max(exp(-d/D), t),  out = (1 - a) fog + a ((1 - f) + f fog) in
"""

import math

import numpy as np
import pytest

from pov_export import render_povray, scene_to_sdl
from povtest import assert_close, needs_povray, unexpected_warnings
from tracer.builder import SceneBuilder, look_at_camera
from tracer.render import render
from tracer.scene import ORTHOGRAPHIC, Atmosphere, Settings

W = H = 8
FOG = (0.5, 0.6, 0.7)


def _camera(z=3.0, film=4.0):
    return look_at_camera((0.0, 0.0, z), (0.0, 0.0, 0.0), projection=ORTHOGRAPHIC, h_aperture=film,
                          v_aperture=film)


def _quad(b, material, z=0.0, half=1.0, name="/wall"):
    b.mesh([[-half, -half, z], [half, -half, z], [half, half, z], [-half, half, z]], [[0, 1, 2], [0, 2, 3]],
           material, name=name)


def _wall(atmosphere, rho=0.8):
    """A matte wall at distance 3 from an orthographic camera, lit head-on with C = 1."""
    b = SceneBuilder()
    m = b.material("matte", diffuse=(rho, rho, rho), use_specular_workflow=True, specular=(0, 0, 0))
    _quad(b, m)
    b.distant_light((0, 0, -1), (math.pi, math.pi, math.pi))
    return b.build(_camera(), Settings(W, H, 1, 0), atmosphere=atmosphere)


def _expected(d, D, fog, f, t, incoming):
    a = max(math.exp(-d / D) if math.isfinite(d) else 0.0, t)
    fog = np.asarray(fog)
    return (1 - a) * fog + a * ((1 - f) + f * fog) * np.asarray(incoming)


def test_the_fog_block():
    sdl = scene_to_sdl(_wall(Atmosphere(2.0, (0.5, 0.25, 0.125), filter=0.2, transmit=0.3, name="/Render/settings")))
    assert "fog { fog_type 1 distance 2 color rgbft <0.5, 0.25, 0.125, 0.2, 0.3> }" in sdl
    assert "// fog from /Render/settings" in sdl
    assert "fog {" not in scene_to_sdl(_wall(None))
    assert "hollow" not in sdl     # objects stay solid: glass is fog-free inside, as in the tracer


def test_an_opaque_shape_around_the_camera_is_a_shell_in_fog_scenes():
    """POV-Ray does not fog rays inside a non-hollow object; a shell contains no camera."""
    b = SceneBuilder()
    room = b.material("room", diffuse=(0.5, 0.5, 0.5))
    b.sphere((0, 0, 0), 50.0, room, name="/room")
    cam = look_at_camera((0, 0, 5), (0, 0, 0))
    assert "difference" not in scene_to_sdl(b.build(cam))
    assert "difference { sphere" in scene_to_sdl(b.build(cam, atmosphere=Atmosphere(10.0, FOG)))


@needs_povray
def test_povray_matte_wall_background_and_transmit_match_the_formula(tmp_path):
    cases = [(Atmosphere(2.0, FOG), 0.0, 0.0), (Atmosphere(2.0, FOG, transmit=0.3), 0.0, 0.3),
             (Atmosphere(2.0, FOG, filter=0.6), 0.6, 0.0)]
    for k, (atm, f, t) in enumerate(cases):
        result = render_povray(_wall(atm), keep_sdl=tmp_path / f"fog{k}.pov", threads=1)
        assert unexpected_warnings(result) == []
        assert_close(result.image[H // 2, W // 2], _expected(3.0, 2.0, FOG, f, t, (0.8, 0.8, 0.8)))
        assert_close(result.image[0, 0], (1 - t) * np.asarray(FOG))     # a miss: d = infinity


@needs_povray
def test_povray_fogs_the_reflected_segment_and_not_the_inside_of_glass():
    """The tracer's two secondary-segment cases (tests/tracer/test_fog.py), rendered by POV-Ray."""
    b = SceneBuilder()
    mirror = b.material("mirror", diffuse=(1, 1, 1), metallic=1.0, roughness=0.0)
    glass = b.material("glass", diffuse=(1, 1, 1), opacity=0.0, ior=1.0, roughness=0.0)
    glow = b.material("glow", diffuse=(0, 0, 0), emissive=(1.5, 1.0, 0.5))
    # left half of the image: a mirror at 45 degrees (z = x + 1, x in [-2.8, 0.2]), seen from z = 5;
    # right half: a slab of index-matched glass, z in [-0.5, 0.5], in front of the emissive floor z = -2
    b.mesh([[-2.8, -3, -1.8], [0.2, -3, 1.2], [0.2, 3, 1.2], [-2.8, 3, -1.8]], [[0, 1, 2], [0, 2, 3]], mirror,
           name="/mirror")
    b.mesh([[-6, -9, -9], [-6, -9, 9], [-6, 9, 9], [-6, 9, -9]], [[0, 1, 2], [0, 2, 3]], glow, name="/side")
    b.box((1.0, 9.0, 0.5), xform=np.array([[1, 0, 0, 1.2], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]),
          material=glass, name="/slab")
    _quad(b, glow, z=-2.0, half=9.0, name="/floor")
    D = 3.0
    atm = Atmosphere(D, FOG, filter=0.25)
    cam = _camera(z=5.0, film=4.0)
    scene = b.build(cam, Settings(W, H, 1, 3), atmosphere=atm)
    result = render_povray(scene, threads=1)
    assert unexpected_warnings(result) == []
    ours = render(scene).image
    e = np.array([1.5, 1.0, 0.5])
    # mirror pixel (column 1: x = -1.25): camera -> mirror (z = x + 1) -> side wall at x = -6
    x = -2.0 + 1.5 * 0.5
    via_mirror = _expected(5.0 - (x + 1.0), D, FOG, 0.25, 0, _expected(x + 6.0, D, FOG, 0.25, 0, e))
    # glass pixel (column 6: x = 1.25): camera -> slab (2.5 + 0.5 inside, not fogged) -> floor (1.5)
    via_glass = _expected(4.5, D, FOG, 0.25, 0, _expected(1.5, D, FOG, 0.25, 0, e))
    for px, want in ((1, via_mirror), (6, via_glass)):
        np.testing.assert_allclose(ours[H // 2, px], want, rtol=1e-9)
        assert_close(result.image[H // 2, px], want)


@needs_povray
def test_povray_fogs_inside_an_opaque_room_around_the_camera():
    """The room is written as a shell: without it POV-Ray would put every camera ray inside a
    non-hollow object and compute no fog at all (the wall would be 0.8, unfogged). The wall is
    emissive: the room would shadow any light outside it."""
    b = SceneBuilder()
    m = b.material("glow", diffuse=(0, 0, 0), emissive=(0.8, 0.8, 0.8))
    black = b.material("room", diffuse=(0, 0, 0), use_specular_workflow=True, specular=(0, 0, 0))
    _quad(b, m)
    b.sphere((0, 0, 0), 50.0, black, name="/room")
    scene = b.build(_camera(), Settings(W, H, 1, 0), atmosphere=Atmosphere(2.0, FOG))
    result = render_povray(scene, threads=1)
    assert unexpected_warnings(result) == []
    want = _expected(3.0, 2.0, FOG, 0, 0, (0.8, 0.8, 0.8))
    assert_close(result.image[H // 2, W // 2], want)
    np.testing.assert_allclose(render(scene).image[H // 2, W // 2], want, rtol=1e-12)


@needs_povray
def test_povray_and_the_tracer_do_not_fog_while_the_camera_is_inside_glass():
    b = SceneBuilder()
    glass = b.material("glass", diffuse=(1, 1, 1), opacity=0.0, ior=1.0, roughness=0.0)
    glow = b.material("glow", diffuse=(0, 0, 0), emissive=(1.5, 1.0, 0.5))
    _quad(b, glow, z=-6.0, half=9.0, name="/glow")
    b.box((9.0, 9.0, 4.0), material=glass, name="/block")          # z in [-4, 4], around the camera at z = 3
    scene = b.build(_camera(), Settings(W, H, 1, 3), atmosphere=Atmosphere(2.0, FOG))
    want = _expected(2.0, 2.0, FOG, 0, 0, (1.5, 1.0, 0.5))           # only the block exit -> wall segment
    result = render_povray(scene, threads=1)
    assert unexpected_warnings(result) == []
    assert_close(result.image[H // 2, W // 2], want)
    np.testing.assert_allclose(render(scene).image[H // 2, W // 2], want, rtol=1e-9)


@needs_povray
@pytest.mark.parametrize("depth", [0, 1, 2])
def test_a_path_cut_off_by_the_depth_bound_is_black_not_fogged(depth):
    """Two facing perfect mirrors (z = 0 and z = 4, camera at z = 3 between them): the k-th
    segment is fogged, the ray the depth bound does not trace contributes nothing, in both."""
    b = SceneBuilder()
    mirror = b.material("mirror", diffuse=(1, 1, 1), metallic=1.0, roughness=0.0)
    _quad(b, mirror, z=0.0, half=5.0, name="/m0")
    _quad(b, mirror, z=4.0, half=5.0, name="/m1")
    scene = b.build(_camera(), Settings(W, H, 1, depth), atmosphere=Atmosphere(2.0, FOG))
    want, through = np.zeros(3), 1.0
    for d in [3.0] + [4.0] * depth:            # the segments traced: camera ray, then `depth` bounces
        a = math.exp(-d / 2.0)
        want += through * (1 - a) * np.asarray(FOG)
        through *= a                            # R = 1
    np.testing.assert_allclose(render(scene).image[H // 2, W // 2], want, rtol=1e-9)
    assert_close(render_povray(scene, threads=1).image[H // 2, W // 2], want)
