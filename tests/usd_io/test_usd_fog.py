"""Fog from the RenderSettings prim's whitted:fog:* attributes (README "Fog", docs/usd_mapping.md)."""

import numpy as np
import pytest

import usd_io

SPHERE = 'def Sphere "Ball"\n{\n}\n'


def _settings(attrs: str, name: str = "settings") -> str:
    return f'def Scope "Render"\n{{\n    def RenderSettings "{name}"\n    {{\n{attrs}\n    }}\n}}\n'


GOOD = """
        custom token whitted:fog:type = "constant"
        custom float whitted:fog:distance = 20
        custom color3f whitted:fog:color = (0.5, 0.5, 0.55)
        custom float whitted:fog:filter = 0.25
        custom float whitted:fog:transmit = 0.1
"""
META = 'renderSettingsPrimPath = "/Render/settings"'


def test_fog_from_the_stage_render_settings(load):
    c = load(SPHERE + _settings(GOOD), metadata=META)
    atm = c.scene.atmosphere
    assert atm is not None and atm.name == "/Render/settings"
    assert atm.distance == 20.0 and atm.filter == 0.25 and atm.transmit == pytest.approx(0.1)
    np.testing.assert_allclose(atm.color, (0.5, 0.5, 0.55), rtol=1e-7)
    assert c.warnings == ()


def test_defaults_and_the_only_render_settings_prim_without_metadata(load):
    c = load(SPHERE + _settings("        custom double whitted:fog:distance = 7.5"))
    atm = c.scene.atmosphere
    assert atm.distance == 7.5 and atm.filter == 0.0 and atm.transmit == 0.0
    assert np.array_equal(atm.color, (0.0, 0.0, 0.0))


def test_no_settings_or_no_distance_means_no_fog(load):
    assert load(SPHERE).scene.atmosphere is None
    assert load(SPHERE + _settings("")).scene.atmosphere is None
    c = load(SPHERE + _settings('        custom color3f whitted:fog:color = (1, 1, 1)'))
    assert c.scene.atmosphere is None
    assert any("without whitted:fog:distance" in w and "/Render/settings" in w for w in c.warnings)


def test_metadata_picks_one_of_several_settings_prims(load):
    body = SPHERE + ('def Scope "Render"\n{\n'
                     '    def RenderSettings "a"\n    {\n        custom float whitted:fog:distance = 3\n    }\n'
                     '    def RenderSettings "b"\n    {\n        custom float whitted:fog:distance = 4\n    }\n}\n')
    assert load(body, metadata='renderSettingsPrimPath = "/Render/b"').scene.atmosphere.distance == 4.0
    assert load(body).scene.atmosphere is None         # two candidates and no metadata: none is the stage's


def test_other_fog_types_warn_and_are_skipped(load):
    c = load(SPHERE + _settings('        custom token whitted:fog:type = "ground"\n'
                                '        custom float whitted:fog:distance = 5'), metadata=META)
    assert c.scene.atmosphere is None
    assert any('whitted:fog:type "ground" is not supported' in w and "/Render/settings" in w for w in c.warnings)


@pytest.mark.parametrize("attrs, problem", [
    ("custom float whitted:fog:distance = 0", "whitted:fog:distance must be positive"),
    ("custom float whitted:fog:distance = -2", "whitted:fog:distance must be positive"),
    ("custom float whitted:fog:distance = nan", "whitted:fog:distance must be a finite number"),
    ("custom float whitted:fog:distance = inf", "whitted:fog:distance must be a finite number"),
    ('custom string whitted:fog:distance = "far"', "whitted:fog:distance must be a float or double, got a string"),
    ("custom float3 whitted:fog:distance = (1, 2, 3)", "whitted:fog:distance must be a float or double"),
    ("custom float whitted:fog:distance = 2\n        custom float whitted:fog:color = 0.5",
     "whitted:fog:color must be a color3f"),
    ("custom float whitted:fog:distance = 2\n        custom color3f whitted:fog:color = (0.5, -1, 0)",
     "whitted:fog:color must be >= 0"),
    ("custom float whitted:fog:distance = 2\n        custom color3f whitted:fog:color = (0.5, nan, 0)",
     "whitted:fog:color must be finite"),
    ("custom float whitted:fog:distance = 2\n        custom float whitted:fog:filter = 2",
     "whitted:fog:filter must be in [0, 1]"),
    ("custom float whitted:fog:distance = 2\n        custom float whitted:fog:transmit = -0.5",
     "whitted:fog:transmit must be in [0, 1]"),
    ("custom float whitted:fog:distance = 2\n        custom int whitted:fog:type = 1",
     "whitted:fog:type must be a token or string"),
])
def test_bad_values_name_the_file_prim_and_attribute(load, tmp_path, attrs, problem):
    with pytest.raises(usd_io.UsdLoadError) as info:
        load(SPHERE + _settings("        " + attrs), metadata=META)
    message = str(info.value)
    assert problem in message, message
    assert info.value.prim == "/Render/settings"
    assert info.value.file == str(tmp_path / "stage.usda")
    assert message.count("whitted:fog:") == 1     # one message, about one attribute
