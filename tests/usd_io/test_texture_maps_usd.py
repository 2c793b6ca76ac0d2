"""usd_io reads a UsdUVTexture on every input of tracer.scene.MAP_INPUTS: the output's channel (r, g, b, a,
rgb) with that channel's scale and bias, the fallback per input, a UsdTransform2d between the primvar
reader and the texture (docs/usd_mapping.md, Textures), and the bad inputs around them."""

import numpy as np
import OpenImageIO as oiio
import pytest

import usd_io
from test_textures_usd import QUAD, VERTEX_ST, _material, _write_image
from tracer import scene as S
from tracer.image import read_texture
from tracer.texture_data import transformed_uvs

#: the input, its type, the output it reads
INPUTS = [("diffuseColor", "color3f", "rgb"), ("specularColor", "color3f", "rgb"),
          ("emissiveColor", "color3f", "rgb"), ("roughness", "float", "r"), ("metallic", "float", "g"),
          ("opacity", "float", "a"), ("normal", "normal3f", "rgb")]
#: 2x2 RGBA, 8 bits: every channel distinct
RGBA8 = np.array([[[10, 20, 30, 40], [50, 60, 70, 80]], [[90, 100, 110, 120], [130, 140, 150, 250]]], np.uint8)


def material(name, kind, output, file="./maps.png", tex_extra="", st="</Looks/M/St.outputs:result>", extra="",
             threshold=None):
    """A UsdPreviewSurface whose input `name` reads output `output` of one UsdUVTexture (an opacity map
    with opacityThreshold 0.5 unless `threshold` says otherwise: maps draw only cut-outs)."""
    threshold = (0.5 if name == "opacity" else 0.0) if threshold is None else threshold
    return _material(file=file, extra=tex_extra, st_source=st, input_=f"{kind} inputs:{name}", output=output,
                     surface_extra=f"float inputs:opacityThreshold = {threshold}", shaders=extra)


def _load(write, tmp_path, body):
    _write_image(tmp_path / "maps.png", RGBA8, oiio.UINT8)
    return usd_io.load_scene(write(QUAD.format(uvs=VERTEX_ST) + body))


@pytest.mark.parametrize("name,kind,output", INPUTS)
def test_each_input_takes_its_texture_and_channel(write, tmp_path, name, kind, output):
    conv = _load(write, tmp_path, material(name, kind, output))
    s = conv.scene
    slot = S.MAP_INPUTS.index(name)
    assert s.materials.maps[0].tolist() == [0 if j == slot else -1 for j in range(S.MAP_COUNT)]
    assert not any("not supported" in w for w in conv.warnings), conv.warnings
    rgba = read_texture(tmp_path / "maps.png", "auto", alpha=True)[0]
    channel = {"rgb": slice(0, 3), "r": slice(0, 1), "g": slice(1, 2), "a": slice(3, 4)}[output]
    np.testing.assert_allclose(s.textures.pixels[0], np.broadcast_to(rgba[:, :, channel], (2, 2, 3)))
    assert bool(s.textures.signed[0]) == (name == "normal")


def test_alpha_is_stored_as_is_and_8bit_colour_is_srgb_decoded(write, tmp_path):
    conv = _load(write, tmp_path, material("opacity", "float", "a"))
    np.testing.assert_allclose(conv.scene.textures.pixels[0][1, 1], [250 / 255] * 3)   # alpha: never decoded
    colour = _load(write, tmp_path, material("diffuseColor", "color3f", "r")).scene.textures.pixels[0]
    np.testing.assert_allclose(colour[0, 0], [((10 / 255 + 0.055) / 1.055) ** 2.4] * 3, rtol=1e-4)


def test_a_channel_takes_its_own_scale_bias_and_fallback(write, tmp_path):
    tex = '''float4 inputs:scale = (2, 3, 4, 5)
            float4 inputs:bias = (0.1, 0.2, 0.3, 0.4)
            float4 inputs:fallback = (0.6, 0.7, 0.8, 0.9)'''
    s = _load(write, tmp_path, material("roughness", "float", "b", tex_extra=tex)).scene
    np.testing.assert_allclose(s.textures.scale[0], (4, 4, 4))
    np.testing.assert_allclose(s.textures.bias[0], (0.3, 0.3, 0.3))
    assert s.materials.roughness[0] == pytest.approx(0.8)      # fallback's b: where the map cannot apply
    s = _load(write, tmp_path, material("metallic", "float", "a", tex_extra=tex)).scene
    np.testing.assert_allclose(s.textures.scale[0], (5, 5, 5))
    assert s.materials.metallic[0] == pytest.approx(0.9)


def transform2d(inputs: str) -> str:
    return f'''
        def Shader "Place"
        {{
            uniform token info:id = "UsdTransform2d"
            float2 inputs:in.connect = </Looks/M/St.outputs:result>
            {inputs}
            float2 outputs:result
        }}'''


def test_transform2d_scales_rotates_then_translates(write, tmp_path):
    place = transform2d('''float2 inputs:scale = (2, 1)
            float inputs:rotation = 90
            float2 inputs:translation = (0.5, 0.25)''')
    conv = _load(write, tmp_path, material("diffuseColor", "color3f", "rgb", st="</Looks/M/Place.outputs:result>",
                                           extra=place))
    assert conv.warnings == ()
    # st (0.25, 0.5): scaled (0.5, 0.5), rotated 90 degrees counter-clockwise (-0.5, 0.5), translated (0, 0.75)
    np.testing.assert_allclose(transformed_uvs(conv.scene, 0, np.array([0.25, 0.5])), (0.0, 0.75), atol=1e-12)
    proto = conv.scene.meshes.prototypes[0]
    np.testing.assert_allclose(proto.corner_uvs, proto.points[proto.triangles][:, :, :2])   # primvar read via `in`


@pytest.mark.parametrize("name,kind,output", INPUTS)
def test_a_missing_file_on_any_input_warns_and_uses_the_fallback(write, tmp_path, name, kind, output):
    conv = _load(write, tmp_path, material(name, kind, output, file="./lost.png"))
    assert len(conv.scene.textures) == 0 and conv.scene.materials.maps.max() == -1
    (msg,) = [w for w in conv.warnings if "lost.png" in w]
    assert msg.startswith(f"texture /Looks/M/Tex: cannot read {tmp_path / 'lost.png'} (no such image file): "
                          "the fallback ")
    if name in ("roughness", "metallic", "opacity"):
        default = {"roughness": 0.5, "metallic": 0.0, "opacity": 1.0}[name]
        assert msg.endswith(f"the fallback {default:.4g} is used")
        assert getattr(conv.scene.materials, name)[0] == default


def test_an_unknown_channel_warns_and_uses_the_fallback(write, tmp_path):
    fallback = "float4 inputs:fallback = (0.3, 0, 0, 1)"
    conv = _load(write, tmp_path, material("roughness", "float", "x", tex_extra=fallback))
    assert conv.scene.materials.maps.max() == -1 and conv.scene.materials.roughness[0] == pytest.approx(0.3)
    assert ("UsdUVTexture output x is not supported (only rgb, r, g, b, a): the fallback 0.3 is used for "
            "roughness: /Looks/M/Tex (1 shader)") in conv.warnings


def test_rgb_on_a_float_input_reads_its_r_channel_with_a_warning(write, tmp_path):
    conv = _load(write, tmp_path, material("roughness", "float", "rgb"))
    rgba = read_texture(tmp_path / "maps.png", "auto", alpha=True)[0]
    np.testing.assert_allclose(conv.scene.textures.pixels[0], np.repeat(rgba[:, :, :1], 3, axis=2))
    assert ("UsdUVTexture output rgb drives the float input roughness: its r channel is used: /Looks/M/Tex "
            "(1 shader)") in conv.warnings


@pytest.mark.parametrize("inputs,what", [("float inputs:rotation = nan", "rotation is not finite (nan)"),
                                         ("float2 inputs:translation = (0, inf)", "translation is not finite"),
                                         ("float2 inputs:scale = (0, 1)", "scale is singular ((0, 1))")])
def test_a_bad_transform2d_warns_and_the_texture_is_read_without_it(write, tmp_path, inputs, what):
    conv = _load(write, tmp_path, material("diffuseColor", "color3f", "rgb", st="</Looks/M/Place.outputs:result>",
                                           extra=transform2d(inputs)))
    assert len(conv.scene.textures) == 1
    np.testing.assert_array_equal(conv.scene.textures.uv_transform[0], np.eye(2, 3))
    (msg,) = [w for w in conv.warnings if "UsdTransform2d" in w]
    assert msg.startswith(f"/Looks/M/Place: UsdTransform2d input {what}")
    assert msg.endswith(": the texture is looked up without the transform")


def test_an_opacity_map_without_a_threshold_warns_and_uses_the_constant(write, tmp_path):
    conv = _load(write, tmp_path, material("opacity", "float", "a", threshold=0.0))
    assert conv.scene.materials.maps.max() == -1
    assert ("an opacity map without opacityThreshold > 0 is not drawn (only cut-outs are): the constant opacity "
            "is used: /Looks/M (1 material)") in conv.warnings
    assert conv.scene.materials.opacity_threshold[0] == 0.0


def test_opacity_threshold_is_read_and_clamped(write, tmp_path):
    s = _load(write, tmp_path, material("opacity", "float", "a", threshold=0.25)).scene
    assert s.materials.opacity_threshold[0] == 0.25 and s.materials.maps[0, S.MAP_OPACITY] == 0
    conv = _load(write, tmp_path, material("opacity", "float", "a", threshold=1.5))
    assert conv.scene.materials.opacity_threshold[0] == 1.0
    assert "UsdPreviewSurface inputs:opacityThreshold outside [0, 1]: clamped: /Looks/M (1 material)" in conv.warnings


def test_a_normal_map_decoded_as_srgb_is_warned(write, tmp_path):
    conv = _load(write, tmp_path, material("normal", "normal3f", "rgb"))     # 8-bit, sourceColorSpace auto
    assert (f"texture /Looks/M/Tex: normal map {tmp_path / 'maps.png'} is decoded as sRGB (sourceColorSpace "
            'auto); normal maps are data: author sourceColorSpace = "raw"') in conv.warnings
    raw_space = 'token inputs:sourceColorSpace = "raw"'
    raw = _load(write, tmp_path, material("normal", "normal3f", "rgb", tex_extra=raw_space))
    assert not any("sRGB" in w for w in raw.warnings)
