"""Texture maps on every UsdPreviewSurface input the tracer honours (docs/shading.md, Textures), and the
UsdTransform2d between the primvar and the texture.

The scene of test_textures_kernel: a unit quad at z = 0 seen head-on by an orthographic camera framing
[0,1]^2, lit by a distant light with C = 1 along -z, so N.L = N.H = 1 and a pixel is
opacity * (emission + rho) + ks: every term of the hit is read off one pixel.
"""

import numpy as np
import pytest

from test_textures_kernel import _reference, _uv_of_pixel
from texmap_scenes import N, map_quad
from tracer import scene as S
from tracer.builder import SceneBuilder
from tracer.material_terms import material_terms, row_terms
from tracer.render import render

#: a 2x2 clamped texture: the pixels near the image's corners see the corner texels exactly
CORNERS = {(N - 1, 0): (1, 0), (0, 0): (0, 0), (0, N - 1): (0, 1), (N - 1, N - 1): (1, 1)}


def _quad(maps: dict, uv_transform=None, wrap=S.WRAP_CLAMP, **material):
    """The quad lit head-on (`texmap_scenes.map_quad`)."""
    return map_quad(maps, uv_transform=uv_transform, wrap=wrap, **material)


def _grey(values):
    """A 2x2 texture of grey texels, file order (row 0 = top)."""
    return np.repeat(np.asarray(values, float).reshape(2, 2, 1), 3, axis=2)


def _head_on(terms, row=0):
    """The pixel of a hit shaded with `terms` (MaterialTerms) row `row`, head-on: op (e + rho) + ks."""
    return terms.opacity[row] * (terms.emission[row] + terms.albedo[row]) + terms.highlight[row]


@pytest.mark.parametrize("slot,key", [(S.MAP_ROUGHNESS, "roughness"), (S.MAP_METALLIC, "metallic")])
def test_a_scalar_map_texel_gives_the_material_terms_at_its_value(slot, key):
    texels = np.array([[0.1, 0.35], [0.6, 0.95]])
    scene = _quad({slot: _grey(texels)}, use_specular_workflow=False, metallic=0.2, roughness=0.3)
    img = render(scene).image
    for (py, px), (j, i) in CORNERS.items():
        want = _head_on(row_terms(scene.materials, 0, **{key: texels[j, i]}))
        np.testing.assert_allclose(img[py, px], want, rtol=1e-12, err_msg=f"{key} texel {texels[j, i]}")


def test_specular_colour_map_sets_the_highlight_in_the_specular_workflow():
    texels = np.array([[[0.02, 0.04, 0.06], [0.5, 0.5, 0.5]], [[0.9, 0.1, 0.2], [1.0, 1.0, 1.0]]])
    scene = _quad({S.MAP_SPECULAR: texels})
    img = render(scene).image
    for (py, px), (j, i) in CORNERS.items():
        want = _head_on(row_terms(scene.materials, 0, specular=texels[j, i]))
        np.testing.assert_allclose(img[py, px], want, rtol=1e-12)


def test_emissive_and_diffuse_maps_together():
    glow = np.array([[[0.5, 0.0, 0.0], [0.0, 0.25, 0.0]], [[0.0, 0.0, 2.0], [1.0, 1.0, 1.0]]])
    albedo = np.array([[[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]], [[0.7, 0.8, 0.9], [0.0, 0.5, 1.0]]])
    scene = _quad({S.MAP_EMISSIVE: glow, S.MAP_DIFFUSE: albedo}, opacity=0.5, emissive=(9.0, 9.0, 9.0))
    ks = material_terms(scene.materials).highlight[0]
    img = render(scene).image
    for (py, px), (j, i) in CORNERS.items():
        np.testing.assert_allclose(img[py, px], 0.5 * (glow[j, i] + albedo[j, i]) + ks, rtol=1e-12)


@pytest.mark.parametrize("slot,key,value", [(S.MAP_ROUGHNESS, "roughness", 0.3), (S.MAP_METALLIC, "metallic", 0.4),
                                            (S.MAP_EMISSIVE, "emissive", (0.2, 0.1, 0.05)),
                                            (S.MAP_DIFFUSE, "diffuse", (0.3, 0.6, 0.9))])
def test_a_map_of_the_constant_value_changes_no_pixel(slot, key, value):
    """The per-hit formulas are those of tracer.material_terms: a map holding the input's own value
    renders what the constant renders (to the last bit but rounding: 1e-15)."""
    texel = np.broadcast_to(np.asarray(value, float), (2, 2, 3)).copy()
    kw = dict(use_specular_workflow=False, metallic=0.4, roughness=0.3, emissive=(0.2, 0.1, 0.05))
    mapped = render(_quad({slot: texel}, **kw)).image
    plain = render(_quad({}, **kw)).image
    np.testing.assert_allclose(mapped, plain, rtol=1e-14, atol=1e-15)


def test_uv_transform_moves_a_known_texel_to_a_known_uv():
    """A translation (1/4 + 1/64, 1/64): pixel (row 8, column 15), st = (31/64, 47/64), reads uv (3/4, 3/4),
    the centre of texel column 1 of file row 0, exactly; a 90 degree rotation reads (-t, s)."""
    pix = np.array([[[0.1, 0.1, 0.1], [0.9, 0.2, 0.2]], [[0.3, 0.8, 0.3], [0.2, 0.2, 0.7]]])
    ks = material_terms(_quad({}).materials).highlight[0]
    shift = np.array([[1.0, 0.0, 0.25 + 1 / 64], [0.0, 1.0, 1 / 64]])
    img = render(_quad({S.MAP_DIFFUSE: pix}, uv_transform=shift, wrap=S.WRAP_REPEAT)).image
    np.testing.assert_allclose(img[8, 15], pix[0, 1] + ks, atol=1e-12)
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0]])
    img = render(_quad({S.MAP_DIFFUSE: pix}, uv_transform=rot, wrap=S.WRAP_REPEAT)).image
    ref = np.array([[_reference(pix, -_uv_of_pixel(px, py)[1], _uv_of_pixel(px, py)[0], (0, 0))
                     for px in range(N)] for py in range(N)])
    np.testing.assert_allclose(img, ref + ks, atol=1e-12)


def test_scene_refuses_a_non_finite_uv_transform():
    b = SceneBuilder()
    b.texture(np.ones((1, 1, 3)), name="/Looks/T", uv_transform=[[np.nan, 0, 0], [0, 1, 0]])
    cam = S.Camera(eye=[0, 0, 5], right=[1, 0, 0], up=[0, 1, 0], forward=[0, 0, -1])
    with pytest.raises(S.SceneError, match="textures.uv_transform: contains NaN"):
        b.build(cam)


@pytest.mark.parametrize("material,message", [
    ({"maps": {S.MAP_ROUGHNESS: 2}}, "material /Bad: roughness texture index 2 out of range"),
    ({"opacity_threshold": 1.5}, "material /Bad: opacity_threshold must be in \\[0, 1\\], got 1.5")])
def test_scene_refuses_a_bad_map_or_threshold_naming_the_material(material, message):
    b = SceneBuilder()
    b.material("/Bad", **material)
    cam = S.Camera(eye=[0, 0, 5], right=[1, 0, 0], up=[0, 1, 0], forward=[0, 0, -1])
    with pytest.raises(S.SceneError, match=message):
        b.build(cam)


# -- normal maps ------------------------------------------------------------------------------

def _lit_from(direction, maps, uv_rotate=False, xform=None, **material):
    """The quad with one map set, lit by a distant light *from* `direction` (C = 1); uv_rotate: st = (y, -x)."""
    b = SceneBuilder()
    rows = {slot: b.texture(px, S.WRAP_REPEAT, S.WRAP_REPEAT, signed=slot == S.MAP_NORMAL) for slot, px in maps.items()}
    m = b.material("/Looks/N", maps=rows, diffuse=(0.5, 0.5, 0.5), specular=(0.04,) * 3, use_specular_workflow=True,
                   roughness=0.5, **material)
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    uv = pts[tri][:, :, :2]
    if uv_rotate:
        uv = np.stack([uv[..., 1], -uv[..., 0]], axis=-1)
    proto = b.prototype(pts, tri, np.full(2, m), corner_uvs=uv, name="/Quad")
    b.instance(proto, np.eye(4) if xform is None else xform, "/Quad")
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    b.distant_light(-d, radiance=(np.pi,) * 3, angle=0.0)
    cam = S.Camera(eye=[0.5, 0.5, 5.0], right=[1, 0, 0], up=[0, 1, 0], forward=[0, 0, -1],
                   projection=S.ORTHOGRAPHIC, h_aperture=1.0, v_aperture=1.0)
    if xform is not None:
        cam = S.Camera(eye=[*(xform @ [0.5, 0.5, 0, 1])[:2], 5.0], right=[1, 0, 0], up=[0, 1, 0], forward=[0, 0, -1],
                       projection=S.ORTHOGRAPHIC, h_aperture=1.0, v_aperture=1.0)
    return b.build(cam, S.Settings(N, N, 1, 0))


def _texel(x, y, z):
    return np.broadcast_to(np.array([x, y, z], float), (2, 2, 3)).copy()


def _shaded(scene, n, light):
    """rho (n.L) + ks (n.H)^n_exp for a unit normal n, light from `light`, viewer along +z."""
    t = material_terms(scene.materials)
    l_ = np.asarray(light, float) / np.linalg.norm(light)
    h = (l_ + [0, 0, 1]) / np.linalg.norm(l_ + [0, 0, 1])
    return t.albedo[0] * max(n @ l_, 0.0) + t.highlight[0] * max(n @ h, 0.0) ** t.exponent[0]


A = np.radians(40.0)
TILT_S, TILT_T = (np.sin(A), 0.0, np.cos(A)), (0.0, np.sin(A), np.cos(A))


def test_a_flat_normal_map_changes_no_pixel():
    light = (0.3, 0.2, 1.0)
    plain = render(_lit_from(light, {})).image
    flat = render(_lit_from(light, {S.MAP_NORMAL: _texel(0, 0, 1)})).image
    np.testing.assert_allclose(flat, plain, atol=1e-15)


@pytest.mark.parametrize("texel,light,normal", [
    (TILT_S, (1.0, 0.0, 1.0), TILT_S),            # +x of tangent space is +s: here world +x
    (TILT_T, (0.0, 1.0, 1.0), TILT_T),            # +y is +t: world +y
    ((-np.sin(A), 0.0, np.cos(A)), (1.0, 0.0, 1.0), (-np.sin(A), 0.0, np.cos(A))),
])
def test_a_tilted_texel_turns_the_normal_along_the_tangent_frame(texel, light, normal):
    scene = _lit_from(light, {S.MAP_NORMAL: _texel(*texel)})
    img = render(scene).image
    np.testing.assert_allclose(img[16, 16], _shaded(scene, np.array(normal), light), rtol=1e-12)


def test_the_tangent_follows_the_uvs_and_the_instance():
    # st = (y, -x): +s is world +y, so a texel tilted along +s tilts the normal toward +y
    light = (0.0, 1.0, 1.0)
    scene = _lit_from(light, {S.MAP_NORMAL: _texel(*TILT_S)}, uv_rotate=True)
    np.testing.assert_allclose(render(scene).image[16, 16], _shaded(scene, np.array(TILT_T), light), rtol=1e-12)
    # the instance turned 90 degrees about z: +s (object +x) is world +y
    turn = np.array([[0.0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    scene = _lit_from(light, {S.MAP_NORMAL: _texel(*TILT_S)}, xform=turn)
    np.testing.assert_allclose(render(scene).image[16, 16], _shaded(scene, np.array(TILT_T), light), rtol=1e-12)


def test_mikktspace_frames_of_a_quad_and_of_mirrored_uvs():
    from tracer.tangents import corner_tangents
    pts = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0]], float)
    tri = np.array([[0, 1, 2], [0, 2, 3]], np.int32)
    uv = pts[tri][:, :, :2]
    proto = S.MeshPrototype(pts, tri, np.zeros((0, 3, 3)), uv, np.zeros(2, np.int32), "/Q")
    frames = corner_tangents(proto).reshape(-1, 6)
    np.testing.assert_allclose(frames, np.tile([1, 0, 0, 0, 1, 0], (6, 1)), atol=1e-15)
    mirrored = S.MeshPrototype(pts, tri, np.zeros((0, 3, 3)), uv * [-1, 1], np.zeros(2, np.int32), "/Q")
    frames = corner_tangents(mirrored).reshape(-1, 6)
    np.testing.assert_allclose(frames, np.tile([-1, 0, 0, 0, 1, 0], (6, 1)), atol=1e-15)


def test_copies_that_turn_a_normal_mapped_mesh_differently_are_warned():
    from tracer.pack import pack
    b = SceneBuilder()
    k = b.texture(_texel(*TILT_S), signed=True)
    m = b.material("/Looks/N", maps={S.MAP_NORMAL: k})
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    proto = b.prototype(pts, tri, m, corner_uvs=pts[tri][:, :, :2], name="/Tile")
    turn = np.array([[0.0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]])
    b.instance(proto, np.eye(4), "/A")
    b.instance(proto, np.diag([2.0, 2.0, 2.0, 1.0]), "/B")    # a uniform scale turns nothing
    cam = S.Camera(eye=[0, 0, 5], right=[1, 0, 0], up=[0, 1, 0], forward=[0, 0, -1])
    warnings = []
    pack(b.build(cam), warnings)
    assert warnings == []
    b.instance(proto, turn, "/C")
    pack(b.build(cam), warnings)
    assert warnings == ["mesh /Tile: 1 of its 3 copies turn its normal-mapped surface differently from the "
                        "first; they are shaded with the first copy's tangents"]
