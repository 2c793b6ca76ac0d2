"""usd_io reads UsdUVTexture on diffuseColor: files (resolved per layer), colour spaces, wraps,
scale/bias, the st primvar (varname, interpolation, indices), and warns for what it cannot honour."""

import numpy as np
import OpenImageIO as oiio
import pytest

import usd_io
from tracer import scene as S
from tracer.image import read_texture


def _write_image(path, pixels, fmt):
    h, w, c = pixels.shape
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), oiio.ImageSpec(w, h, c, fmt)) and out.write_image(pixels) and out.close()
    return path


def srgb_decode(c):
    """The sRGB transfer function (IEC 61966-2-1), encoded [0,1] -> linear."""
    c = np.asarray(c, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


RAMP8 = np.stack([np.arange(256, dtype=np.uint8).reshape(16, 16)] * 3, axis=-1)


def _material(file="tex.png", extra="", st_source="</Looks/M/St.outputs:result>", varname="st",
              surface_extra="", input_="color3f inputs:diffuseColor", output="rgb", shaders=""):
    """A Material whose UsdPreviewSurface input `input_` reads output `output` of one UsdUVTexture (`extra`
    inside it), st from a primvar reader; `shaders`: more shaders in the Material."""
    return f'''
def Scope "Looks"
{{
    def Material "M"
    {{
        token outputs:surface.connect = </Looks/M/Surface.outputs:surface>
        def Shader "Surface"
        {{
            uniform token info:id = "UsdPreviewSurface"
            {input_}.connect = </Looks/M/Tex.outputs:{output}>
            {surface_extra}
            token outputs:surface
        }}
        def Shader "Tex"
        {{
            uniform token info:id = "UsdUVTexture"
            asset inputs:file = @{file}@
            float2 inputs:st.connect = {st_source}
            {extra}
            {"float3" if output == "rgb" else "float"} outputs:{output}
        }}
        def Shader "St"
        {{
            uniform token info:id = "UsdPrimvarReader_float2"
            string inputs:varname = "{varname}"
            float2 outputs:result
        }}
        {shaders}
    }}
}}
'''


QUAD = '''
def Mesh "Quad" (prepend apiSchemas = ["MaterialBindingAPI"])
{{
    uniform token subdivisionScheme = "none"
    int[] faceVertexCounts = [4]
    int[] faceVertexIndices = [0, 1, 2, 3]
    point3f[] points = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
    {uvs}
    rel material:binding = </Looks/M>
}}
'''
VERTEX_ST = 'texCoord2f[] primvars:st = [(0, 0), (1, 0), (1, 1), (0, 1)] (interpolation = "vertex")'


# -- decoding -------------------------------------------------------------------------------

def test_8bit_png_auto_is_srgb_decoded_by_the_formula(tmp_path):
    path = _write_image(tmp_path / "ramp.png", RAMP8, oiio.UINT8)
    pixels, srgb = read_texture(path, "auto")
    assert srgb
    np.testing.assert_allclose(pixels[..., 0].ravel(), srgb_decode(np.arange(256) / 255), atol=5e-5, rtol=0)
    raw, srgb = read_texture(path, "raw")
    assert not srgb
    np.testing.assert_allclose(raw[..., 1].ravel(), np.arange(256) / 255, atol=1e-7)


def test_16bit_png_auto_is_raw_and_srgb_on_request(tmp_path):
    values = np.arange(0, 65536, 257, dtype=np.uint16)[:256].reshape(16, 16)
    path = _write_image(tmp_path / "ramp16.png", np.stack([values] * 3, axis=-1), oiio.UINT16)
    raw, srgb = read_texture(path, "auto")
    assert not srgb
    np.testing.assert_allclose(raw[..., 2].ravel(), values.ravel() / 65535, atol=1e-7)
    dec, srgb = read_texture(path, "sRGB")
    assert srgb
    np.testing.assert_allclose(dec[..., 0].ravel(), srgb_decode(values.ravel() / 65535), atol=5e-5, rtol=0)


def test_float_exr_is_read_as_is(tmp_path):
    px = np.random.default_rng(1).uniform(-0.5, 4.0, (8, 4, 3)).astype(np.float32)
    path = _write_image(tmp_path / "f.exr", px, oiio.FLOAT)
    pixels, srgb = read_texture(path, "auto")
    assert not srgb and pixels.shape == (8, 4, 3)
    np.testing.assert_array_equal(pixels, px.astype(np.float64))


# -- reading the shader ---------------------------------------------------------------------

def test_texture_row_wraps_scale_bias_and_mesh_uvs(write, tmp_path):
    _write_image(tmp_path / "tex.png", RAMP8, oiio.UINT8)
    extra = '''token inputs:wrapS = "mirror"
            token inputs:wrapT = "clamp"
            float4 inputs:scale = (2, 3, 4, 1)
            float4 inputs:bias = (0.1, 0.2, 0.3, 0)'''
    conv = usd_io.load_scene(write(QUAD.format(uvs=VERTEX_ST) + _material(extra=extra)))
    s = conv.scene
    assert conv.warnings == ()
    assert len(s.textures) == 1 and s.textures.paths[0] == str(tmp_path / "tex.png")
    assert s.textures.names[0] == "/Looks/M/Tex"
    assert (s.textures.wrap_s[0], s.textures.wrap_t[0]) == (S.WRAP_MIRROR, S.WRAP_CLAMP)
    np.testing.assert_allclose(s.textures.scale[0], (2, 3, 4))
    np.testing.assert_allclose(s.textures.bias[0], (0.1, 0.2, 0.3))
    np.testing.assert_allclose(s.textures.pixels[0], read_texture(tmp_path / "tex.png")[0])
    assert s.materials.diffuse_texture.tolist() == [0]
    proto = s.meshes.prototypes[0]
    np.testing.assert_allclose(proto.corner_uvs, proto.points[proto.triangles][:, :, :2])


def test_use_metadata_wrap_is_black_and_sRGB_token(write, tmp_path):
    _write_image(tmp_path / "tex.png", RAMP8, oiio.UINT8)
    conv = usd_io.load_scene(write(QUAD.format(uvs=VERTEX_ST) + _material(extra='token inputs:sourceColorSpace = "raw"')))
    t = conv.scene.textures
    assert (t.wrap_s[0], t.wrap_t[0]) == (S.WRAP_BLACK, S.WRAP_BLACK)
    np.testing.assert_allclose(t.pixels[0][0, :, 0], np.arange(16) / 255, atol=1e-7)    # raw: not decoded


def test_st_primvar_by_varname_indexed_face_varying(write, tmp_path):
    _write_image(tmp_path / "tex.png", RAMP8, oiio.UINT8)
    uvs = '''texCoord2f[] primvars:uv = [(0.5, 0.5), (2, 0), (2, 2), (0, 2)] (interpolation = "faceVarying")
    int[] primvars:uv:indices = [3, 2, 1, 0]
    texCoord2f[] primvars:st = [(9, 9), (9, 9), (9, 9), (9, 9)] (interpolation = "vertex")'''
    conv = usd_io.load_scene(write(QUAD.format(uvs=uvs) + _material(varname="uv")))
    proto = conv.scene.meshes.prototypes[0]
    flat = np.array([(0, 2), (2, 2), (2, 0), (0.5, 0.5)])       # face-vertex order after the indices
    corners = np.array([[0, 1, 2], [0, 2, 3]])                   # the quad's fan
    np.testing.assert_allclose(proto.corner_uvs, flat[corners])


def test_file_resolved_relative_to_the_layer_that_authored_it(tmp_path, write):
    sub = tmp_path / "lib"
    sub.mkdir()
    _write_image(sub / "wood.png", RAMP8, oiio.UINT8)
    (sub / "looks.usda").write_text("#usda 1.0\n" + _material(file="./wood.png"))
    body = QUAD.format(uvs=VERTEX_ST) + '\ndef Scope "Looks" (prepend references = @./lib/looks.usda@</Looks>)\n{\n}\n'
    conv = usd_io.load_scene(write(body))
    assert conv.scene.textures.paths == (str(sub / "wood.png"),)


def test_missing_file_warns_naming_shader_and_path_and_uses_the_fallback(write, tmp_path):
    body = QUAD.format(uvs=VERTEX_ST) + _material(file="./lost.png", extra="float4 inputs:fallback = (0.2, 0.4, 0.6, 1)")
    conv = usd_io.load_scene(write(body))
    assert len(conv.scene.textures) == 0
    np.testing.assert_allclose(conv.scene.materials.diffuse[0], (0.2, 0.4, 0.6))
    assert conv.scene.materials.diffuse_texture.tolist() == [-1]
    (msg,) = [w for w in conv.warnings if "lost.png" in w]
    assert "/Looks/M/Tex" in msg and str(tmp_path / "lost.png") in msg and "no such image file" in msg


def test_unreadable_file_without_fallback_uses_the_diffuse_colour_value(write, tmp_path):
    (tmp_path / "bad.png").write_bytes(b"not a png at all")
    body = QUAD.format(uvs=VERTEX_ST) + _material(file="./bad.png",
                                                  surface_extra="color3f inputs:diffuseColor = (0.7, 0.1, 0.1)")
    conv = usd_io.load_scene(write(body))
    np.testing.assert_allclose(conv.scene.materials.diffuse[0], (0.7, 0.1, 0.1))
    assert sum("/Looks/M/Tex" in w and "bad.png" in w for w in conv.warnings) == 1


def test_texture_on_an_analytic_shape_warns_once_and_uses_the_fallback(write, tmp_path):
    _write_image(tmp_path / "tex.png", RAMP8, oiio.UINT8)
    spheres = "".join(f'''
def Sphere "Ball{i}" (prepend apiSchemas = ["MaterialBindingAPI"])
{{
    rel material:binding = </Looks/M>
}}
''' for i in range(2))
    conv = usd_io.load_scene(write(spheres + _material(extra="float4 inputs:fallback = (0.3, 0.3, 0.1, 1)")))
    (msg,) = [w for w in conv.warnings if "analytic" in w]
    assert "/Ball0" in msg and "/Ball1" in msg and "fallback" in msg
    np.testing.assert_allclose(conv.scene.materials.diffuse[0], (0.3, 0.3, 0.1))


def test_mesh_without_the_primvar_warns(write, tmp_path):
    _write_image(tmp_path / "tex.png", RAMP8, oiio.UINT8)
    conv = usd_io.load_scene(write(QUAD.format(uvs="") + _material(varname="uv")))
    assert any("/Quad" in w and "primvars:uv" in w for w in conv.warnings)
    assert len(conv.scene.meshes.prototypes[0].corner_uvs) == 0


def test_st_not_from_a_primvar_reader_warns(write, tmp_path):
    _write_image(tmp_path / "tex.png", RAMP8, oiio.UINT8)
    body = QUAD.format(uvs=VERTEX_ST) + _material().replace(
        "float2 inputs:st.connect = </Looks/M/St.outputs:result>", "float2 inputs:st = (0.5, 0.5)")
    conv = usd_io.load_scene(write(body))
    assert any("/Looks/M/Tex" in w and "UsdPrimvarReader_float2" in w for w in conv.warnings)
