"""Image textures in the tracer: texel lookup, wrap modes, scale/bias, bilinear filtering (docs/shading.md).

The scene: a unit quad at z = 0 seen head-on by an orthographic camera that frames exactly [0,1]^2,
lit by a distant light with C = 1 along -z and a material without highlight, so a pixel is the
albedo, i.e. the texel at the pixel centre's uv (bilinear between texel centres (i + 1/2)/W).
"""

import numpy as np
import pytest

from tracer import scene as S
from tracer.builder import SceneBuilder
from tracer.pack import pack
from tracer.render import render
from tracer.textures import kernel_textures, used_textures

N = 32   # image pixels per side


def _scene(pixels, wrap=(S.WRAP_REPEAT, S.WRAP_REPEAT), uv_lo=(0.0, 0.0), uv_hi=(1.0, 1.0), scale=(1, 1, 1),
           bias=(0, 0, 0), metallic=0.0, specular_workflow=True, extra_sphere=False, uvs=True):
    b = SceneBuilder()
    k = b.texture(pixels, wrap[0], wrap[1], scale, bias, path="test.exr", name="/Looks/M/Tex")
    m = b.material("/Looks/M", diffuse=(0.3, 0.6, 0.9), specular=(0, 0, 0), use_specular_workflow=specular_workflow,
                   metallic=metallic, roughness=1.0, diffuse_texture=k)
    lo, hi = np.array(uv_lo, float), np.array(uv_hi, float)
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    corner = lo + pts[tri][:, :, :2] * (hi - lo)
    b.mesh(pts, tri, m, corner_uvs=corner if uvs else None, name="/Quad")
    if extra_sphere:
        b.sphere((0.8, 0.8, 1.0), 0.1, m, name="/Ball")   # centred on pixel (25.6, 6.4)
    b.distant_light((0, 0, -1), radiance=(np.pi,) * 3, angle=0.0)
    cam = S.Camera(eye=[0.5, 0.5, 5.0], right=[1, 0, 0], up=[0, 1, 0], forward=[0, 0, -1],
                   projection=S.ORTHOGRAPHIC, h_aperture=1.0, v_aperture=1.0)
    return b.build(cam, S.Settings(N, N, 1, 0))


def _uv_of_pixel(px, py, lo=(0, 0), hi=(1, 1)):
    x, y = (px + 0.5) / N, 1.0 - (py + 0.5) / N
    return lo[0] + x * (hi[0] - lo[0]), lo[1] + y * (hi[1] - lo[1])


def _reference(pixels, u, v, wrap, scale=(1, 1, 1), bias=(0, 0, 0)):
    """Independent bilinear lookup: texel (i, j) with j counted from the bottom row, centres (i+1/2)/W."""
    h, w, _ = pixels.shape
    tex = np.maximum(np.asarray(pixels, float) * scale + bias, 0.0)
    border = np.maximum(np.asarray(bias, float), 0.0)

    def fetch(i, j):
        out = []
        for idx, n, mode in ((i, w, wrap[0]), (j, h, wrap[1])):
            if mode == S.WRAP_REPEAT:
                idx = idx % n
            elif mode == S.WRAP_CLAMP:
                idx = min(max(idx, 0), n - 1)
            elif mode == S.WRAP_MIRROR:
                period = idx % (2 * n)
                idx = period if period < n else 2 * n - 1 - period
            elif not 0 <= idx < n:
                return border
            out.append(idx)
        return tex[h - 1 - out[1], out[0]]    # row 0 of the file is the top

    x, y = u * w - 0.5, v * h - 0.5
    i, j = int(np.floor(x)), int(np.floor(y))
    fx, fy = x - i, y - j
    return ((1 - fx) * (1 - fy) * fetch(i, j) + fx * (1 - fy) * fetch(i + 1, j)
            + (1 - fx) * fy * fetch(i, j + 1) + fx * fy * fetch(i + 1, j + 1))


def _pattern(h=4, w=8, seed=3):
    return np.random.default_rng(seed).uniform(0.05, 0.95, (h, w, 3))


def test_texel_at_its_centre_is_the_file_pixel_and_bottom_left_is_the_last_row():
    # 4x8 texels on 32x32 pixels: pixel (2, 29) has uv (5/64, 3/32)... use a 2x2 texture whose
    # texel centres (1/4, 3/4) are pixel centres exactly: 32 px, texel centre 1/4 -> pixel 7.5 (between).
    pix = np.array([[[0.9, 0.1, 0.1], [0.1, 0.9, 0.1]],
                    [[0.1, 0.1, 0.9], [0.8, 0.8, 0.2]]])
    img = render(_scene(pix, (S.WRAP_CLAMP, S.WRAP_CLAMP))).image
    # pixels near the corners are beyond the outer texel centres: clamp gives the corner texel exactly
    np.testing.assert_allclose(img[N - 1, 0], pix[1, 0], atol=1e-12)     # bottom-left = last row, first column
    np.testing.assert_allclose(img[0, 0], pix[0, 0], atol=1e-12)         # top-left = first row
    np.testing.assert_allclose(img[0, N - 1], pix[0, 1], atol=1e-12)
    np.testing.assert_allclose(img[N - 1, N - 1], pix[1, 1], atol=1e-12)


def test_bilinear_midpoint_between_texel_centres():
    pix = np.zeros((1, 2, 3))
    pix[0, 0] = (0.2, 0.4, 0.6)
    pix[0, 1] = (0.6, 0.0, 1.0)
    # uv range [0, 2] on the quad: u = 0.5 (midway between texel centres 0.25, 0.75) at x = 0.25
    scene = _scene(pix, (S.WRAP_CLAMP, S.WRAP_CLAMP), uv_lo=(0, 0), uv_hi=(2, 1))
    img = render(scene).image
    # pixel column 7 has x = 7.5/32, u = 15/32: weight of the right texel (u*2 - 0.5) = 0.4375
    f = 15 / 32 * 2 - 0.5
    np.testing.assert_allclose(img[16, 7], (1 - f) * pix[0, 0] + f * pix[0, 1], atol=1e-12)
    # the exact midpoint u = 1/2 between two pixels: mean of the two neighbours' expected values
    mid = 0.5 * (pix[0, 0] + pix[0, 1])
    left, right = _reference(pix, 15 / 32, 0.5, (2, 2)), _reference(pix, 17 / 32, 0.5, (2, 2))
    np.testing.assert_allclose(0.5 * (left + right), mid, atol=1e-12)
    np.testing.assert_allclose(0.5 * (img[16, 7] + img[16, 8]), mid, atol=1e-12)


@pytest.mark.parametrize("mode", [S.WRAP_REPEAT, S.WRAP_MIRROR, S.WRAP_CLAMP, S.WRAP_BLACK])
def test_wrap_modes_outside_the_unit_square(mode):
    pix = _pattern()
    lo, hi = (-1.3, -0.7), (2.1, 1.9)
    bias = (0.05, 0.02, 0.0)
    img = render(_scene(pix, (mode, mode), lo, hi, bias=bias)).image
    ref = np.array([[_reference(pix, *_uv_of_pixel(px, py, lo, hi), (mode, mode), bias=bias) for px in range(N)]
                    for py in range(N)])
    np.testing.assert_allclose(img, ref, atol=1e-12)
    if mode == S.WRAP_BLACK:   # far outside: the border (black, then the bias)
        np.testing.assert_allclose(img[N - 1, 0], bias, atol=1e-12)


def test_mixed_wrap_s_and_t():
    pix = _pattern(5, 3)
    lo, hi = (-0.8, -1.2), (1.7, 2.3)
    wrap = (S.WRAP_MIRROR, S.WRAP_CLAMP)
    img = render(_scene(pix, wrap, lo, hi)).image
    ref = np.array([[_reference(pix, *_uv_of_pixel(px, py, lo, hi), wrap) for px in range(N)] for py in range(N)])
    np.testing.assert_allclose(img, ref, atol=1e-12)


def test_scale_bias_and_clip_at_zero():
    pix = _pattern()
    scale, bias = (2.0, 0.5, -1.0), (-0.1, 0.25, 0.6)
    img = render(_scene(pix, (S.WRAP_REPEAT,) * 2, scale=scale, bias=bias)).image
    ref = np.array([[_reference(pix, *_uv_of_pixel(px, py), (0, 0), scale, bias) for px in range(N)]
                    for py in range(N)])
    np.testing.assert_allclose(img, ref, atol=1e-12)
    assert np.all(img >= 0) and np.any(ref[..., 2] == 0)


def test_metallic_scales_the_texture_and_analytic_shapes_keep_the_constant():
    from tracer.material_terms import material_terms
    pix = np.full((2, 2, 3), 0.5)
    scene = _scene(pix, metallic=0.25, specular_workflow=False, extra_sphere=True)
    ks = material_terms(scene.materials).highlight[0]   # head-on: N.H = 1
    img = render(scene).image
    np.testing.assert_allclose(img[16, 16], 0.75 * 0.5 + ks, atol=1e-12)
    # the sphere (no texture coordinates) is drawn with the constant diffuse colour (the fallback)
    np.testing.assert_allclose(img[6, 25], 0.75 * np.array([0.3, 0.6, 0.9]) + ks, rtol=0.02)


def test_mesh_without_uvs_uses_the_material_colour_and_no_texture_kernel():
    scene = _scene(_pattern(), uvs=False)
    assert len(used_textures(scene)) == 0
    assert kernel_textures(scene, pack(scene)) is None
    img = render(scene).image
    np.testing.assert_allclose(img[16, 16], (0.3, 0.6, 0.9), atol=1e-12)


def test_forced_neutral_textures_change_no_pixel():
    from tracer.effects import KERNEL_ARGS, analyse, kernel_args
    scene = _scene(_pattern(), uvs=False)
    packed = pack(scene)
    neutral = kernel_textures(scene, packed, force=True)
    assert neutral is not None
    forced = analyse(scene, force_all=True)
    assert kernel_args(scene, packed, forced)[KERNEL_ARGS.index("textures")] is not None
    out = [render(scene).image, render(scene, effects=forced).image]
    assert np.array_equal(out[0], out[1])


def test_texture_follows_the_bvh_triangle_order():
    # a 16x16 grid of quads (512 triangles, reordered by the BVH), uvs per corner from positions
    b = SceneBuilder()
    pix = _pattern(6, 6)
    k = b.texture(pix, S.WRAP_REPEAT, S.WRAP_REPEAT)
    m = b.material("/M", specular=(0, 0, 0), use_specular_workflow=True, roughness=1.0, diffuse_texture=k)
    g = 16
    xs = np.linspace(0, 1, g + 1)
    pts = np.array([[x, y, 0.0] for y in xs for x in xs])
    tri = []
    for j in range(g):
        for i in range(g):
            a = j * (g + 1) + i
            tri += [[a, a + 1, a + g + 2], [a, a + g + 2, a + g + 1]]
    tri = np.array(tri)
    b.mesh(pts, tri, m, corner_uvs=pts[tri][:, :, :2], name="/Grid")
    b.distant_light((0, 0, -1), radiance=(np.pi,) * 3)
    cam = S.Camera(eye=[0.5, 0.5, 5.0], right=[1, 0, 0], up=[0, 1, 0], forward=[0, 0, -1],
                   projection=S.ORTHOGRAPHIC, h_aperture=1.0, v_aperture=1.0)
    img = render(b.build(cam, S.Settings(N, N, 1, 0))).image
    ref = np.array([[_reference(pix, *_uv_of_pixel(px, py), (0, 0)) for px in range(N)] for py in range(N)])
    np.testing.assert_allclose(img, ref, atol=1e-9)


def test_scene_rejects_a_texture_index_out_of_range():
    b = SceneBuilder()
    b.material("/Bad", diffuse_texture=3)
    cam = S.Camera(eye=[0, 0, 5], right=[1, 0, 0], up=[0, 1, 0], forward=[0, 0, -1])
    with pytest.raises(S.SceneError, match="/Bad.*texture index"):
        b.build(cam)
