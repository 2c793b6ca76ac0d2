"""Texture maps on every input reach POV-Ray (docs/pov_mapping.md, Textures): colour maps as image_map
pigments, scalar maps as a texture_map over their pigment_pattern, a UsdTransform2d as the pigment's
matrix. Measured here against the tracer on a quad lit at 30 degrees, so N.H = cos 15 degrees and the
highlight's exponent shows."""

import re
import sys
from pathlib import Path

import numpy as np
import pytest

from pov_export import export_warnings, render_povray, scene_to_sdl
from pov_export.textures import pattern_textures
from povtest import needs_povray
from tracer import scene as S
from tracer.builder import SceneBuilder
from tracer.render import render

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tracer"))
from texmap_scenes import N, map_quad  # noqa: E402  (the tracer tests' quad)

#: POV-Ray writes half-float EXR: 2^-11 relative, plus its single-precision image lookup.
HALF = 2e-3


def lit_quad(maps: dict, uv_transform=None, wrap=S.WRAP_REPEAT, **material):
    """The tracer tests' quad (`texmap_scenes.map_quad`), the light at 30 degrees."""
    return map_quad(maps, light=(0.0, -0.5, -np.sqrt(0.75)), uv_transform=uv_transform, wrap=wrap, **material)


def grey(h, w, lo, hi, seed=7):
    return np.repeat(np.random.default_rng(seed).uniform(lo, hi, (h, w, 1)), 3, axis=2)


def colours(h=4, w=8, seed=5, lo=0.05, hi=0.95):
    return np.random.default_rng(seed).uniform(lo, hi, (h, w, 3))


def both(scene):
    pov = render_povray(scene, threads=2)
    return render(scene).image, pov.image


def test_scalar_map_is_a_texture_map_over_its_normalised_pattern():
    texels = grey(4, 4, 0.45, 0.9)
    scene = lit_quad({S.MAP_ROUGHNESS: texels})
    (pat,) = pattern_textures(scene).values()
    assert pat.lo == pytest.approx(texels.min()) and pat.hi == pytest.approx(texels.max())
    assert pat.image.pixels.min() == pytest.approx(0.0) and pat.image.pixels.max() == pytest.approx(1.0)
    sdl = scene_to_sdl(scene)
    assert re.search(rf'pigment_pattern {{ uv_mapping image_map {{ exr "{pat.image.filename}"', sdl)
    assert len(re.findall(r"\[[0-9.e-]+ pigment \{", sdl)) == 33     # PATTERN_ENTRIES[1] finishes


@needs_povray
@pytest.mark.parametrize("slot,texels,material,tol", [
    # roughness: the exponent between two of 33 entries is blended linearly (measured 3e-4 at most)
    (S.MAP_ROUGHNESS, grey(4, 4, 0.45, 0.9), {}, 1e-3),
    (S.MAP_METALLIC, grey(4, 4, 0.0, 1.0), {"use_specular_workflow": False, "roughness": 0.6}, 1e-3),
    # the highlight is linear in specularColor's mean: exact but for half floats
    (S.MAP_SPECULAR, colours(lo=0.0, hi=1.0), {"roughness": 0.6}, 0.0),
    (S.MAP_EMISSIVE, colours(lo=0.0, hi=2.0), {"opacity": 0.7}, 0.0),
])
def test_povray_renders_the_mapped_input_as_the_tracer(slot, texels, material, tol):
    ours, pov = both(lit_quad({slot: texels}, **material))
    np.testing.assert_allclose(pov, ours, atol=HALF + tol, rtol=HALF)


def rotation_scale_translation():
    """A UsdTransform2d's [A | t]: scale 1.5, rotation 0.4 rad, translation (0.3, -0.2)."""
    c, s = np.cos(0.4), np.sin(0.4)
    return np.array([[1.5 * c, -1.5 * s, 0.3], [1.5 * s, 1.5 * c, -0.2]])


@needs_povray
def test_diffuse_and_emissive_maps_with_transparency_and_a_transform():
    scene = lit_quad({S.MAP_DIFFUSE: colours(), S.MAP_EMISSIVE: colours(seed=9, hi=0.5)},
                     uv_transform=rotation_scale_translation(), opacity=0.6)
    assert "matrix <" in scene_to_sdl(scene)
    ours, pov = both(scene)
    np.testing.assert_allclose(pov, ours, atol=HALF, rtol=HALF)


@needs_povray
def test_diffuse_and_roughness_maps_with_a_transform():
    scene = lit_quad({S.MAP_DIFFUSE: colours(), S.MAP_ROUGHNESS: grey(4, 8, 0.5, 0.9)},
                     uv_transform=rotation_scale_translation(), opacity=0.6)
    ours, pov = both(scene)
    np.testing.assert_allclose(pov, ours, atol=HALF + 1e-3, rtol=HALF)


@needs_povray
def test_emission_over_a_scalar_map_falls_back_to_the_maps_mean_with_a_warning():
    texels = grey(4, 4, 0.5, 0.9)
    scene = lit_quad({S.MAP_ROUGHNESS: texels}, emissive=(0.1, 0.2, 0.0))
    assert ("material /Looks/M: POV-Ray cannot layer emission over the texture_map of its roughness map: "
            "the SDL uses each map's mean") in export_warnings(scene)
    pov = render_povray(scene, threads=2)
    flat = render(lit_quad({}, emissive=(0.1, 0.2, 0.0), roughness=float(texels[..., 0].mean()))).image
    np.testing.assert_allclose(pov.image, flat, atol=HALF, rtol=HALF)


@needs_povray
def test_two_scalar_maps_nest_their_texture_maps():
    scene = lit_quad({S.MAP_ROUGHNESS: grey(4, 4, 0.5, 0.9), S.MAP_METALLIC: grey(2, 4, 0.0, 1.0, seed=3)},
                     use_specular_workflow=False)
    ours, pov = both(scene)
    np.testing.assert_allclose(pov, ours, atol=HALF + 2e-3, rtol=HALF)


def test_a_normal_map_is_not_in_the_sdl_and_the_export_says_so():
    scene = lit_quad({S.MAP_NORMAL: np.full((2, 2, 3), (0.3, 0.0, 0.95))})
    assert ("material /Looks/M: its normal map is not expressed in SDL (POV-Ray shades with the mesh's own "
            "normals)") in export_warnings(scene)
    assert "image_map" not in scene_to_sdl(scene) and "normal {" not in scene_to_sdl(scene)


def cut_scene(threshold=0.5, opacity=1.0, with_map=True, light_from=(-1.0, 0.0, 4.0)):
    """A cut-out quad at z = 1 (opacity map 2x1 texels, 0 | 1, clamped) over a green backdrop at z = 0."""
    b = SceneBuilder()
    rows = {}
    if with_map:
        rows[S.MAP_OPACITY] = b.texture(np.array([[[0.0] * 3, [1.0] * 3]]), S.WRAP_CLAMP, S.WRAP_CLAMP)
    rows[S.MAP_DIFFUSE] = b.texture(colours(), S.WRAP_REPEAT, S.WRAP_REPEAT)
    cut = b.material("/Looks/Cut", roughness=0.6, opacity=opacity, opacity_threshold=threshold, maps=rows)
    back = b.material("/Looks/Back", diffuse=(0.1, 0.7, 0.2), roughness=0.6)
    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    b.mesh(quad + [0, 0, 1], tri, cut, corner_uvs=quad[tri][:, :, :2], name="/Front")
    b.mesh(quad * 3 - [1, 1, 0], tri, back, name="/Back")
    b.sphere((0.25, 0.75, 1.2), 0.1, cut, name="/Ball")     # no uvs: the constant opacity decides
    d = np.asarray(light_from) / np.linalg.norm(light_from)
    b.distant_light(-d, radiance=(np.pi,) * 3, angle=0.0)
    cam = S.Camera(eye=[0.5, 0.5, 5.0], right=[1, 0, 0], up=[0, 1, 0], forward=[0, 0, -1],
                   projection=S.ORTHOGRAPHIC, h_aperture=1.0, v_aperture=1.0)
    return b.build(cam, S.Settings(N, N, 1, 4))   # POV-Ray spends a trace level on a clear surface


@needs_povray
@pytest.mark.parametrize("opacity", [1.0, 0.2])
def test_povray_cuts_out_where_the_tracer_does(opacity):
    """The cut part and a ball whose constant opacity is below the threshold let camera and shadow rays
    through in POV-Ray too (a texture_map step to a clear texture); the kept part is opaque."""
    scene = cut_scene(opacity=opacity)
    ours, pov = both(scene)
    assert np.abs(ours[16, :14] - ours[16, 18:]).max() > 0.1   # the cut shows
    np.testing.assert_allclose(pov, ours, atol=HALF, rtol=HALF)   # measured: 4.2e-4 at most, the edge included
