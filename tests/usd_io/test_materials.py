"""Material binding, UsdPreviewSurface inputs and their fallbacks, GeomSubsets, displayColor."""

import numpy as np
import pytest
from pxr import Sdr


def material(name: str, inputs: str = "", shader_id: str = "UsdPreviewSurface", interface: str = "") -> str:
    return f"""
def Material "{name}"
{{
{interface}
    token outputs:surface.connect = </Looks/{name}/S.outputs:surface>
    def Shader "S"
    {{
        uniform token info:id = "{shader_id}"
{inputs}
        token outputs:surface
    }}
}}
"""


def looks(*materials: str) -> str:
    return 'def Scope "Looks"\n{\n' + "".join(materials) + "}\n"


def bound(name: str, material_name: str | None, type_name: str = "Sphere", extra: str = "") -> str:
    binding = f"    rel material:binding = </Looks/{material_name}>\n" if material_name else ""
    return (f'def {type_name} "{name}" (\n    prepend apiSchemas = ["MaterialBindingAPI"]\n)\n{{\n'
            f"{binding}{extra}}}\n")


def row(conversion, shape_name: str) -> dict:
    """The material row of a shape, as a dict of its columns."""
    s = conversion.scene
    m = int(s.shapes.material[s.shapes.names.index(shape_name)])
    mats = s.materials
    return dict(name=mats.names[m], diffuse=tuple(mats.diffuse[m]), specular=tuple(mats.specular[m]),
                use_specular_workflow=bool(mats.use_specular_workflow[m]), metallic=mats.metallic[m],
                roughness=mats.roughness[m], opacity=mats.opacity[m], ior=mats.ior[m],
                emissive=tuple(mats.emissive[m]))


def sdr(name):
    value = Sdr.Registry().GetShaderNodeByIdentifier("UsdPreviewSurface").GetShaderInput(name).GetDefaultValue()
    return tuple(float(v) for v in value) if hasattr(value, "__len__") else float(value)


def test_authored_inputs_are_read(load):
    c = load(looks(material("Gold", """
        color3f inputs:diffuseColor = (0.9, 0.6, 0.2)
        color3f inputs:specularColor = (0.1, 0.2, 0.3)
        int inputs:useSpecularWorkflow = 1
        float inputs:metallic = 0.75
        float inputs:roughness = 0.125
        float inputs:opacity = 0.5
        float inputs:ior = 1.33
        color3f inputs:emissiveColor = (0, 1, 2)""")) + bound("S", "Gold"))
    r = row(c, "/S")
    assert r["name"] == "/Looks/Gold"
    np.testing.assert_allclose(r["diffuse"], (0.9, 0.6, 0.2), rtol=1e-7)
    np.testing.assert_allclose(r["specular"], (0.1, 0.2, 0.3), rtol=1e-7)
    assert r["use_specular_workflow"] is True
    np.testing.assert_allclose([r["metallic"], r["roughness"], r["opacity"], r["ior"]], [0.75, 0.125, 0.5, 1.33],
                               rtol=1e-7)
    assert r["emissive"] == (0, 1, 2)
    assert c.warnings == ()


def test_unauthored_inputs_take_the_sdr_fallbacks(load):
    c = load(looks(material("Plain", "        color3f inputs:diffuseColor = (1, 0, 0)")) + bound("S", "Plain"))
    r = row(c, "/S")
    assert r["diffuse"] == (1, 0, 0)
    assert r["specular"] == sdr("specularColor") and r["emissive"] == sdr("emissiveColor")
    assert r["use_specular_workflow"] == bool(sdr("useSpecularWorkflow"))
    for key, name in (("metallic", "metallic"), ("roughness", "roughness"), ("opacity", "opacity"), ("ior", "ior")):
        assert r[key] == sdr(name)
    assert (r["roughness"], r["ior"], r["opacity"], r["metallic"]) == (0.5, 1.5, 1, 0)  # the spec's values


def test_one_row_per_material(load):
    c = load(looks(material("A"), material("B")) + bound("S1", "A") + bound("S2", "B") + bound("S3", "A"))
    assert c.scene.materials.names == ("/Looks/A", "/Looks/B")
    assert list(c.scene.shapes.material) == [0, 1, 0]


def test_interface_inputs_are_followed(load):
    c = load(looks(material("Tinted", "        color3f inputs:diffuseColor.connect = </Looks/Tinted.inputs:tint>",
                            interface="    color3f inputs:tint = (0.25, 0.5, 0.75)")) + bound("S", "Tinted"))
    assert row(c, "/S")["diffuse"] == (0.25, 0.5, 0.75)
    assert c.warnings == ()


def test_textured_input_with_a_missing_file_takes_the_fallback_with_a_warning(load):
    c = load(looks("""
def Material "Tex"
{
    token outputs:surface.connect = </Looks/Tex/S.outputs:surface>
    def Shader "S"
    {
        uniform token info:id = "UsdPreviewSurface"
        color3f inputs:diffuseColor.connect = </Looks/Tex/Image.outputs:rgb>
        color3f inputs:emissiveColor.connect = </Looks/Tex/Image.outputs:rgb>
        float inputs:ior.connect = </Looks/Tex/Image.outputs:r>
        token outputs:surface
    }
    def Shader "Image"
    {
        uniform token info:id = "UsdUVTexture"
        asset inputs:file = @missing.png@
        float3 outputs:rgb
        float outputs:r
    }
}
""") + bound("S", "Tex"))
    assert row(c, "/S")["diffuse"] == sdr("diffuseColor")
    assert row(c, "/S")["emissive"] == sdr("emissiveColor")
    # one warning for the file, though two inputs read it
    assert sum("/Looks/Tex/Image" in w and "missing.png" in w for w in c.warnings) == 1
    # ior takes no texture: connected, it takes its fallback, warned
    assert row(c, "/S")["ior"] == sdr("ior")
    assert any("input ior is connected to a shader" in w and "/Looks/Tex" in w for w in c.warnings)


def test_non_preview_surface_warns_and_uses_the_default(load):
    c = load(looks(material("Std", shader_id="ND_standard_surface_surfaceshader")) + bound("S", "Std"))
    r = row(c, "/S")
    assert r["name"] == "<default>" and r["diffuse"] == sdr("diffuseColor")
    assert any("/Looks/Std" in w and "UsdPreviewSurface" in w for w in c.warnings)


def test_unsupported_inputs_warn_once_per_input_naming_the_materials(load):
    c = load(looks(material("A", "        float inputs:clearcoat = 1\n        float inputs:occlusion = 0.5"),
                   material("B", "        float inputs:clearcoat = 0.5"),
                   material("C", '        float inputs:clearcoat = 0\n'
                                 '        token inputs:opacityMode = "transparent"'))
             + bound("S1", "A") + bound("S2", "B") + bound("S3", "C"))
    assert "UsdPreviewSurface input clearcoat is not supported (ignored): /Looks/A, /Looks/B (2 materials)" \
        in c.warnings
    assert "UsdPreviewSurface input occlusion is not supported (ignored): /Looks/A (1 material)" \
        in c.warnings
    assert not any("/Looks/C" in w for w in c.warnings)  # authored at the fallback: no effect, no warning


MESH = """
    uniform token subdivisionScheme = "none"
    int[] faceVertexCounts = [4, 3, 3]
    int[] faceVertexIndices = [0, 1, 4, 3, 1, 2, 4, 2, 5, 4]
    point3f[] points = [(0,0,0), (1,0,0), (2,0,0), (0,1,0), (1,1,0), (2,1,0)]
"""


def subset(name, indices, material_name):
    return f"""
    def GeomSubset "{name}" (
        prepend apiSchemas = ["MaterialBindingAPI"]
    )
    {{
        uniform token elementType = "face"
        uniform token familyName = "materialBind"
        int[] indices = {indices}
        rel material:binding = </Looks/{material_name}>
    }}
"""


def test_geomsubsets_give_per_triangle_materials(load):
    c = load(looks(material("Base"), material("Red"), material("Blue"))
             + bound("M", "Base", "Mesh", MESH + subset("Reds", "[1]", "Red") + subset("Blues", "[2]", "Blue")))
    (proto,) = c.scene.meshes.prototypes
    names = [c.scene.materials.names[m] for m in proto.material]
    assert names == ["/Looks/Base", "/Looks/Base", "/Looks/Red", "/Looks/Blue"]


def test_display_color_when_no_material(load):
    colour = '    color3f[] primvars:displayColor = [(0.2, 0.4, 0.6)]\n'
    c = load(bound("A", None, extra=colour) + bound("B", None, extra=colour)
             + bound("C", None, extra=colour + '    float[] primvars:displayOpacity = [0.25]\n'))
    a, b, cc = row(c, "/A"), row(c, "/B"), row(c, "/C")
    np.testing.assert_allclose(a["diffuse"], (0.2, 0.4, 0.6), rtol=1e-7)
    assert a == b and len(c.scene.materials) == 2
    assert cc["opacity"] == 0.25 and cc["diffuse"] == a["diffuse"]
    assert a["roughness"] == sdr("roughness")
    assert c.warnings == ()


def test_varying_display_color_uses_the_mean_with_a_warning(load):
    c = load(bound("V", None, extra='    color3f[] primvars:displayColor = [(1, 0, 0), (0, 0, 1)] '
                                    '(interpolation = "vertex")\n'))
    assert row(c, "/V")["diffuse"] == (0.5, 0, 0.5)
    assert any("displayColor" in w and "/V" in w for w in c.warnings)


def test_display_color_is_inherited_from_an_ancestor(load):
    c = load('def Xform "G"\n{\n    color3f[] primvars:displayColor = [(0, 1, 0)]\n'
             '    def Sphere "S"\n    {\n    }\n}\n')
    assert row(c, "/G/S")["diffuse"] == (0, 1, 0)


def test_no_material_no_display_color_is_the_default_grey(load):
    c = load('def Sphere "S"\n{\n}\n')
    r = row(c, "/S")
    assert r["name"] == "<default>" and r["diffuse"] == pytest.approx((0.18, 0.18, 0.18))
