"""`whitted:dispersion` (POV-Ray's violet/red ior ratio) read from the Material, else its shader."""

import math

import pytest
from test_materials import bound, looks

import usd_io

GLASS = """        float inputs:opacity = 0
        float inputs:ior = 1.5
        float inputs:roughness = 0
"""


def glass(name: str, material_attr: str = "", shader_attr: str = "", inputs: str = GLASS) -> str:
    return f"""
def Material "{name}"
{{
{material_attr}
    token outputs:surface.connect = </Looks/{name}/S.outputs:surface>
    def Shader "S"
    {{
        uniform token info:id = "UsdPreviewSurface"
{inputs}{shader_attr}
        token outputs:surface
    }}
}}
"""


def dispersion_of(conversion, shape_name: str) -> float:
    s = conversion.scene
    return float(s.materials.dispersion[int(s.shapes.material[s.shapes.names.index(shape_name)])])


def test_dispersion_on_the_material_on_the_shader_and_the_fallback(load):
    conv = load(bound("A", "OnMaterial") + bound("B", "OnShader") + bound("C", "Plain") + bound("D", "Both")
                + bound("E", None)
                + looks(glass("OnMaterial", material_attr="    custom float whitted:dispersion = 1.05"),
                        glass("OnShader", shader_attr="        custom float whitted:dispersion = 1.2\n"),
                        glass("Plain"),
                        glass("Both", material_attr="    custom float whitted:dispersion = 1.03",
                              shader_attr="        custom float whitted:dispersion = 1.4\n")))
    assert dispersion_of(conv, "/A") == pytest.approx(1.05, abs=1e-7)      # float attribute
    assert dispersion_of(conv, "/B") == pytest.approx(1.2, abs=1e-7)
    assert dispersion_of(conv, "/C") == 1.0                                # unauthored: none
    assert dispersion_of(conv, "/D") == pytest.approx(1.03, abs=1e-7)      # the Material's wins
    assert dispersion_of(conv, "/E") == 1.0                                # no material
    assert conv.warnings == ()


def test_dispersion_is_read_at_the_frame(load):
    attr = "    custom float whitted:dispersion.timeSamples = { 1: 1.1, 2: 1.3 }"
    conv = load(bound("A", "G") + looks(glass("G", material_attr=attr)), frame=2)
    assert dispersion_of(conv, "/A") == pytest.approx(1.3, abs=1e-7)


@pytest.mark.parametrize("value", ["0", "-1.05", "nan", "inf"])
def test_bad_dispersion_names_the_prim(load, value):
    with pytest.raises(usd_io.UsdLoadError) as info:
        load(bound("A", "Bad") + looks(glass("Bad", material_attr=f"    custom float whitted:dispersion = {value}")))
    err = info.value
    assert err.prim == "/Looks/Bad"
    assert "whitted:dispersion must be a finite number > 0" in err.problem
    assert err.file and err.file.endswith("stage.usda")
    got = float(err.problem.rsplit("got ", 1)[1])
    assert got == pytest.approx(float(value), rel=1e-6) or (math.isnan(got) and value == "nan")


def test_bad_dispersion_on_the_shader_names_the_shader(load):
    with pytest.raises(usd_io.UsdLoadError, match=r"/Looks/Bad/S: whitted:dispersion must be a finite number"):
        load(bound("A", "Bad") + looks(glass("Bad", shader_attr="        custom float whitted:dispersion = 0\n")))


def test_dispersion_on_an_opaque_material_is_warned(load):
    conv = load(bound("A", "Opaque") + looks(glass("Opaque", inputs="",
                                                   material_attr="    custom float whitted:dispersion = 1.1")))
    assert dispersion_of(conv, "/A") == pytest.approx(1.1, abs=1e-7)
    assert any("whitted:dispersion on an opaque material" in w and "/Looks/Opaque" in w for w in conv.warnings)


def test_spectral_samples_reach_the_settings(load):
    conv = load(bound("A", "G") + looks(glass("G")), spectral_samples=5)
    assert conv.scene.settings.spectral_samples == 5
