"""Fog (POV-Ray's constant fog, docs/shading.md "Fog") against its closed form, per ray segment.

    a = max(exp(-d/D), t),  out = (1 - a) fog + a ((1 - f) + f fog) in

Orthographic cameras looking down -Z from z = 3, so every camera segment to the plane z = 0
has length 3 exactly (the case measured against POV-Ray in docs/shading.md "Fog": d = 3, D = 2).
"""

import math

import numpy as np
import pytest

from tracer.builder import SceneBuilder, look_at_camera
from tracer.effects import KERNEL_ARGS, analyse, kernel_args
from tracer.fog import FOG_OFF, fog_transmittance, kernel_fog
from tracer.pack import pack
from tracer.render import render
from tracer.scene import ORTHOGRAPHIC, Atmosphere, SceneError, Settings

W = H = 8
FOG = (0.5, 0.6, 0.7)


def _camera(z=3.0, x=0.0, film=4.0):
    return look_at_camera((x, 0.0, z), (x, 0.0, 0.0), projection=ORTHOGRAPHIC, h_aperture=film, v_aperture=film)


def _quad(b, material, z=0.0, half=1.0, name="/wall"):
    """A square in the plane z, facing +Z, covering [-half, half]^2 (the centre of the image)."""
    b.mesh([[-half, -half, z], [half, -half, z], [half, half, z], [-half, half, z]], [[0, 1, 2], [0, 2, 3]],
           material, name=name)


def _matte_wall_scene(atmosphere, rho=0.8):
    b = SceneBuilder()
    m = b.material("matte", diffuse=(rho, rho, rho), use_specular_workflow=True, specular=(0, 0, 0))
    _quad(b, m)
    b.distant_light((0, 0, -1), (math.pi, math.pi, math.pi))   # C = E/pi = 1 at normal incidence
    return b.build(_camera(), Settings(W, H, 1, 0), atmosphere=atmosphere)


def _expected(d, D, fog, f, t, incoming):
    a = max(math.exp(-d / D) if math.isfinite(d) else 0.0, t)
    fog = np.asarray(fog)
    return (1 - a) * fog + a * ((1 - f) + f * fog) * np.asarray(incoming)


def test_matte_wall_at_distance_3_in_fog_of_distance_2():
    """Also: the shadow ray to the distant light is not fogged (an infinite fogged segment would
    leave the wall black)."""
    img = render(_matte_wall_scene(Atmosphere(2.0, FOG))).image
    want = _expected(3.0, 2.0, FOG, 0.0, 0.0, (0.8, 0.8, 0.8))
    np.testing.assert_allclose(img[H // 2, W // 2], want, rtol=1e-12)
    # the numbers of the verified POV-Ray case: a = exp(-1.5) = 0.2231
    assert want[0] == pytest.approx(0.5 * (1 - math.exp(-1.5)) + 0.8 * math.exp(-1.5))


def test_background_is_the_fog_colour():
    img = render(_matte_wall_scene(Atmosphere(2.0, FOG))).image
    np.testing.assert_allclose(img[0, 0], FOG, rtol=1e-15)     # a corner ray misses the wall


def test_transmit_is_the_least_share_that_gets_through():
    img = render(_matte_wall_scene(Atmosphere(2.0, FOG, transmit=0.3))).image
    np.testing.assert_allclose(img[0, 0], 0.7 * np.asarray(FOG), rtol=1e-15)     # 0.7 fog + 0.3 black
    # the wall: exp(-1.5) = 0.223 < 0.3, so a = 0.3
    np.testing.assert_allclose(img[H // 2, W // 2], _expected(3.0, 2.0, FOG, 0.0, 0.3, (0.8,) * 3), rtol=1e-12)
    # distance far beyond the wall: exp(-3/200) = 0.985 > t, so transmit changes nothing there
    img = render(_matte_wall_scene(Atmosphere(200.0, FOG, transmit=0.3))).image
    np.testing.assert_allclose(img[H // 2, W // 2], _expected(3.0, 200.0, FOG, 0.0, 0.3, (0.8,) * 3), rtol=1e-12)


def test_filter_tints_what_is_seen_through_the_fog():
    img = render(_matte_wall_scene(Atmosphere(2.0, FOG, filter=0.6))).image
    np.testing.assert_allclose(img[H // 2, W // 2], _expected(3.0, 2.0, FOG, 0.6, 0.0, (0.8,) * 3), rtol=1e-12)


def _mirror_scene(atmosphere, emission=(2.0, 1.0, 0.5)):
    """A perfect mirror in the plane z = x (normal (-1, 0, 1)/sqrt2) turns the camera's -Z rays to -X,
    onto an emissive wall at x = -4 facing +X. No lights: the mirror's local shading is 0."""
    b = SceneBuilder()
    mirror = b.material("mirror", diffuse=(1, 1, 1), metallic=1.0, roughness=0.0)
    glow = b.material("glow", diffuse=(0, 0, 0), emissive=emission)
    s = 3.0
    b.mesh([[-s, -s, -s], [s, -s, s], [s, s, s], [-s, s, -s]], [[0, 1, 2], [0, 2, 3]], mirror, name="/mirror")
    b.mesh([[-4, -9, -9], [-4, -9, 9], [-4, 9, 9], [-4, 9, -9]], [[0, 1, 2], [0, 2, 3]], glow, name="/glow")
    cam = _camera(z=5.0, x=0.5, film=2.0)      # x in [-0.5, 1.5]: every ray meets the mirror
    return b.build(cam, Settings(W, H, 1, 2), atmosphere=atmosphere), cam


def test_the_reflected_segment_is_fogged():
    D = 3.0
    scene, cam = _mirror_scene(Atmosphere(D, FOG, filter=0.25))
    img = render(scene).image
    from tracer.camera import camera_ray
    px, py = 5, 3
    o, _ = camera_ray(cam, (px + 0.5) / W - 0.5, 0.5 - (py + 0.5) / H)
    x0 = o[0]
    d1 = 5.0 - x0          # camera to the mirror (z = x0)
    d2 = x0 + 4.0          # mirror to the wall at x = -4
    seen_by_mirror = _expected(d2, D, FOG, 0.25, 0.0, (2.0, 1.0, 0.5))
    want = _expected(d1, D, FOG, 0.25, 0.0, 1.0 * seen_by_mirror)   # R = 1
    np.testing.assert_allclose(img[py, px], want, rtol=1e-9)
    # fogging only the camera segment would give something else
    wrong = _expected(d1, D, FOG, 0.25, 0.0, (2.0, 1.0, 0.5))
    assert np.max(np.abs(wrong - want)) > 0.1


def test_no_fog_inside_glass():
    """A slab of index-matched glass (ior 1, opacity 0: no Fresnel, straight on) between the camera
    and an emissive wall: the segments before and after it are fogged, the one inside is not."""
    D, e = 2.0, np.array([1.5, 1.0, 0.5])
    b = SceneBuilder()
    glass = b.material("glass", diffuse=(1, 1, 1), opacity=0.0, ior=1.0, roughness=0.0)
    glow = b.material("glow", diffuse=(0, 0, 0), emissive=tuple(e))
    _quad(b, glow, z=-2.0, half=9.0, name="/glow")
    b.box((9.0, 9.0, 0.5), material=glass, name="/slab")          # z in [-0.5, 0.5]
    scene = b.build(_camera(z=3.0), Settings(W, H, 1, 3), atmosphere=Atmosphere(D, FOG))
    img = render(scene).image
    behind = _expected(1.5, D, FOG, 0.0, 0.0, e)                   # slab exit (z=-0.5) to the wall (z=-2)
    want = _expected(2.5, D, FOG, 0.0, 0.0, behind)                # camera (z=3) to the slab (z=0.5)
    np.testing.assert_allclose(img[H // 2, W // 2], want, rtol=1e-9)
    fogged_inside = _expected(3.5, D, FOG, 0.0, 0.0, behind)
    assert np.max(np.abs(fogged_inside - want)) > 0.05


def test_camera_inside_glass_sees_no_fog_until_it_leaves():
    D, e = 2.0, np.array([1.5, 1.0, 0.5])
    b = SceneBuilder()
    glass = b.material("glass", diffuse=(1, 1, 1), opacity=0.0, ior=1.0, roughness=0.0)
    glow = b.material("glow", diffuse=(0, 0, 0), emissive=tuple(e))
    _quad(b, glow, z=-2.0, half=9.0, name="/glow")
    b.box((9.0, 9.0, 4.0), material=glass, name="/block")          # z in [-4, 4]: around the camera
    scene = b.build(_camera(z=3.0), Settings(W, H, 1, 3), atmosphere=Atmosphere(D, FOG))
    # the wall at z=-2 is inside the block: no segment is outside glass, so no fog at all
    img = render(scene).image
    np.testing.assert_allclose(img[H // 2, W // 2], e, rtol=1e-12)


def test_fog_off_is_switched_off_and_a_neutral_fog_changes_no_pixel():
    scene, _ = _mirror_scene(None)
    assert kernel_fog(scene, None) is None and not analyse(scene).fog
    plain = render(scene).image
    packed = pack(scene)
    assert kernel_args(scene, packed, analyse(scene))[KERNEL_ARGS.index("fog")] == FOG_OFF and not FOG_OFF.on
    neutral = kernel_fog(scene, packed, force=True)
    assert neutral is not None and fog_transmittance(neutral, math.inf) == 1.0
    forced = analyse(scene, force_all=True)
    assert forced.fog and kernel_args(scene, packed, forced)[KERNEL_ARGS.index("fog")] is not None
    assert np.array_equal(render(scene, effects=forced).image, plain)
    assert analyse(scene.replace(atmosphere=Atmosphere(3.0, FOG))).fog


@pytest.mark.parametrize("kw, problem", [
    (dict(distance=0.0), "distance must be positive"),
    (dict(distance=-1.0), "distance must be positive"),
    (dict(distance=math.nan), "distance must be positive"),
    (dict(distance=math.inf), "distance must be positive"),
    (dict(color=(0.5, -0.1, 0.5)), "color must be >= 0"),
    (dict(color=(0.5, math.nan, 0.5)), "NaN or infinity"),
    (dict(filter=1.5), "filter must be in [0, 1]"),
    (dict(transmit=-0.2), "transmit must be in [0, 1]"),
])
def test_atmosphere_is_validated(kw, problem):
    args = dict(distance=2.0, color=FOG, name="/Render/settings")
    args.update(kw)
    with pytest.raises(SceneError) as info:
        Atmosphere(**args)
    assert problem in str(info.value) and "/Render/settings" in str(info.value)


def test_scene_atmosphere_must_be_an_atmosphere():
    scene = _matte_wall_scene(None)
    with pytest.raises(SceneError, match="atmosphere"):
        scene.replace(atmosphere=(2.0, FOG))
