"""pov_export writes image textures: uv-mapped image_map pigments reading float EXRs of the tracer's
texels, wrap modes baked into the exported image, files beside the SDL; POV-Ray renders the same
texels as the tracer (measured here: POV-Ray's texel centres and v orientation are checked, not assumed)."""

import re

import numpy as np
import OpenImageIO as oiio
import pytest

import usd_io
from pov_export import render_povray, scene_to_sdl, write_sdl
from pov_export.povray import CAMERA_WARNING
from pov_export.textures import exported_textures
from povtest import needs_povray
from tracer import scene as S
from tracer.builder import SceneBuilder
from tracer.render import render

N = 32
#: POV-Ray writes half-float EXR: 2^-11 relative, plus its single-precision image lookup.
HALF = 2e-3


def quad_scene(pixels, wrap=(S.WRAP_REPEAT, S.WRAP_REPEAT), uv_lo=(0.0, 0.0), uv_hi=(1.0, 1.0),
               bias=(0.0, 0.0, 0.0), opacity=1.0, emissive=(0.0, 0.0, 0.0)):
    """A unit quad seen head-on (orthographic, framing [0,1]^2), light C = 1, no highlight: pixel = albedo."""
    b = SceneBuilder()
    k = b.texture(pixels, wrap[0], wrap[1], (1, 1, 1), bias, path="t.exr", name="/Looks/M/Tex")
    m = b.material("/Looks/M", specular=(0, 0, 0), use_specular_workflow=True, roughness=1.0, opacity=opacity,
                   emissive=emissive, diffuse_texture=k)
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    lo, hi = np.array(uv_lo), np.array(uv_hi)
    b.mesh(pts, tri, m, corner_uvs=lo + pts[tri][:, :, :2] * (hi - lo), name="/Quad")
    b.distant_light((0, 0, -1), radiance=(np.pi,) * 3)
    cam = S.Camera(eye=[0.5, 0.5, 5.0], right=[1, 0, 0], up=[0, 1, 0], forward=[0, 0, -1],
                   projection=S.ORTHOGRAPHIC, h_aperture=1.0, v_aperture=1.0)
    return b.build(cam, S.Settings(N, N, 1, 0))


def pattern(h=4, w=8, seed=5):
    return np.random.default_rng(seed).uniform(0.05, 0.95, (h, w, 3))


def test_sdl_reads_the_exported_exr_with_bilinear_uv_mapping():
    scene = quad_scene(pattern())
    sdl = scene_to_sdl(scene)
    (name,) = exported_textures(scene).values()
    assert re.search(rf'pigment {{ uv_mapping image_map {{ exr "{name.filename}" gamma 1.0 interpolate 2 }}', sdl)
    assert "uv_vectors" in sdl and "uv_indices" in sdl
    assert scene_to_sdl(scene) == sdl                                 # deterministic, file name included


def test_mirror_and_clamp_are_baked_into_the_exported_image():
    pix = pattern(2, 3)
    ex = exported_textures(quad_scene(pix, (S.WRAP_MIRROR, S.WRAP_CLAMP), (0, -0.5), (1, 1.5)))[0]
    assert ex.scale == (2.0, 5.0) and ex.translate == (0.0, -2.0)    # mirror: period 2; clamp: [-2, 3]
    img = ex.pixels[::-1]                                            # bottom row first
    bottom = pix[::-1]
    np.testing.assert_allclose(img[4:6, :3], bottom, rtol=1e-6)       # the image itself at v in [0, 1]
    np.testing.assert_allclose(img[4:6, 3:], bottom[:, ::-1], rtol=1e-6)   # its mirror in u
    np.testing.assert_allclose(img[:4, :3], np.broadcast_to(bottom[0], (4, 3, 3)), rtol=1e-6)  # clamped below


def test_write_sdl_puts_the_textures_beside_the_pov(tmp_path):
    scene = quad_scene(pattern())
    out = write_sdl(scene, tmp_path / "scene.pov")
    (ex,) = exported_textures(scene).values()
    written = tmp_path / ex.filename
    assert written.is_file() and f'"{ex.filename}"' in out.read_text()
    inp = oiio.ImageInput.open(str(written))
    assert inp.spec().format == oiio.FLOAT
    np.testing.assert_array_equal(inp.read_image(0, 0, 0, 3, oiio.FLOAT), ex.pixels)
    inp.close()


@needs_povray
@pytest.mark.parametrize("wrap", [(S.WRAP_REPEAT, S.WRAP_REPEAT), (S.WRAP_MIRROR, S.WRAP_MIRROR),
                                  (S.WRAP_CLAMP, S.WRAP_BLACK), (S.WRAP_BLACK, S.WRAP_MIRROR)])
def test_povray_renders_the_tracers_texels(wrap):
    # uvs beyond [0,1] on both sides, so every wrap mode is exercised; bias shows the black border
    scene = quad_scene(pattern(), wrap, (-1.3, -0.6), (1.9, 2.2), bias=(0.05, 0.03, 0.0))
    ours = render(scene).image
    pov = render_povray(scene, threads=2)
    assert [w for w in pov.warnings if CAMERA_WARNING not in w] == []
    np.testing.assert_allclose(pov.image, ours, atol=HALF, rtol=HALF)


@needs_povray
def test_povray_texel_convention_centres_and_v_up():
    # a 2x1 image on [0,1]: left texel centre at u = 1/4, right at 3/4; repeat wraps between them
    pix = np.array([[[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]])
    pov = render_povray(quad_scene(pix), threads=2).image
    u = (np.arange(N) + 0.5) / N
    right = (u - 0.25) * 2 % 2                                     # weight of the right texel, wrapped
    right = np.where(right > 1, 2 - right, right)
    np.testing.assert_allclose(pov[N // 2, :, 2], right, atol=HALF)
    # v up: the file's last row is st v = 0 (bottom of the quad)
    pix2 = np.array([[[0.9, 0.9, 0.9]], [[0.1, 0.1, 0.1]]])
    pov2 = render_povray(quad_scene(pix2, (S.WRAP_CLAMP, S.WRAP_CLAMP)), threads=2).image
    assert pov2[N - 1, 0, 0] == pytest.approx(0.1, abs=HALF) and pov2[0, 0, 0] == pytest.approx(0.9, abs=HALF)


@needs_povray
def test_transparent_and_emissive_textured_material_matches():
    scene = quad_scene(pattern(), opacity=0.6, emissive=(0.2, 0.0, 0.1))
    ours = render(scene).image
    pov = render_povray(scene, threads=2).image
    np.testing.assert_allclose(pov, ours, atol=HALF, rtol=HALF)


@needs_povray
def test_srgb_png_texel_through_usd_and_povray_is_the_decoded_file_pixel(tmp_path):
    # 8-bit sRGB 4x4 checker of known codes on a quad seen head-on: POV-Ray's pixel at a texel centre
    codes = np.array([[40, 200], [120, 250]], dtype=np.uint8)
    img = np.repeat(np.repeat(codes, 2, axis=0), 2, axis=1)
    img = np.stack([img, img // 2, 255 - img], axis=-1).astype(np.uint8)
    out = oiio.ImageOutput.create(str(tmp_path / "c.png"))
    out.open(str(tmp_path / "c.png"), oiio.ImageSpec(4, 4, 3, oiio.UINT8))
    out.write_image(img)
    out.close()
    (tmp_path / "s.usda").write_text('''#usda 1.0
(
    upAxis = "Y"
    metersPerUnit = 1
)
def Mesh "Quad" (prepend apiSchemas = ["MaterialBindingAPI"])
{
    uniform token subdivisionScheme = "none"
    int[] faceVertexCounts = [4]
    int[] faceVertexIndices = [0, 1, 2, 3]
    point3f[] points = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    texCoord2f[] primvars:st = [(0, 0), (1, 0), (1, 1), (0, 1)] (interpolation = "vertex")
    rel material:binding = </M>
}
def Material "M"
{
    token outputs:surface.connect = </M/S.outputs:surface>
    def Shader "S"
    {
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor.connect = </M/T.outputs:rgb>
        color3f inputs:specularColor = (0, 0, 0)
        int inputs:useSpecularWorkflow = 1
        float inputs:roughness = 1
        token outputs:surface
    }
    def Shader "T"
    {
        uniform token info:id = "UsdUVTexture"
        asset inputs:file = @./c.png@
        float2 inputs:st.connect = </M/R.outputs:result>
        float3 outputs:rgb
    }
    def Shader "R"
    {
        uniform token info:id = "UsdPrimvarReader_float2"
        string inputs:varname = "st"
        float2 outputs:result
    }
}
def DistantLight "Sun"
{
    float inputs:intensity = 3.14159265358979
    float inputs:angle = 0
}
def Camera "Cam"
{
    token projection = "orthographic"
    float horizontalAperture = 10
    float verticalAperture = 10
    double3 xformOp:translate = (0.5, 0.5, 5)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
''')
    conv = usd_io.load_scene(tmp_path / "s.usda", width=N, height=N, spp=1)   # C = E/pi = 1: pixel = albedo
    pov = render_povray(conv.scene, threads=2).image
    ours = render(conv.scene).image
    # pixel (4, 4) is at uv (9/64, 1 - 9/64): the top-left texel's interior (centre 1/8), a flat 2x2 block
    lin = np.where(img / 255 <= 0.04045, img / 255 / 12.92, ((img / 255 + 0.055) / 1.055) ** 2.4)
    for (py, px), (row, col) in (((4, 4), (0, 0)), ((27, 4), (3, 0)), ((4, 27), (0, 3)), ((27, 27), (3, 3))):
        np.testing.assert_allclose(ours[py, px], lin[row, col], atol=1e-4)
        np.testing.assert_allclose(pov[py, px], lin[row, col], atol=HALF, rtol=HALF)


@needs_povray
@pytest.mark.parametrize("opacity", [0.6, 0.0])
def test_transparent_textured_material_without_emission_matches(opacity):
    scene = quad_scene(pattern(), opacity=opacity)
    ours = render(scene).image
    pov = render_povray(scene, threads=2).image
    np.testing.assert_allclose(pov, ours, atol=HALF, rtol=HALF)


@needs_povray
def test_whitted_export_writes_the_textures_beside_the_pov_and_povray_renders_it(tmp_path):
    import subprocess
    from pathlib import Path

    from whitted.cli import main
    repo = Path(__file__).resolve().parents[2]
    out = tmp_path / "textured.pov"
    assert main(["export", str(repo / "scenes" / "textured.usda"), "-o", str(out), "-q"]) == 0
    names = sorted(re.findall(r'exr "([^"]+)"', out.read_text()))
    assert len(names) == 3 and sorted(p.name for p in tmp_path.glob("*.exr")) == names
    log = subprocess.run(["povray", f"+I{out.name}", "+Oout.png", "+W80", "+H60", "-D", "-P", "-A"], cwd=tmp_path,
                         capture_output=True, text=True)
    assert log.returncode == 0 and (tmp_path / "out.png").is_file()
    assert [ln for ln in log.stderr.splitlines() if "Warning" in ln and "Stream" not in ln] == []
