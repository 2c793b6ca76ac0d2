"""Bad input: one clear UsdLoadError naming the file (and the prim), or a warning when it is safe."""

import pytest

import usd_io


def test_missing_file_names_the_path(tmp_path):
    path = tmp_path / "nowhere" / "scene.usda"
    with pytest.raises(usd_io.UsdLoadError) as info:
        usd_io.load_scene(path)
    assert str(path) in str(info.value) and "no such file" in str(info.value)
    assert info.value.file == str(path)


def test_garbage_file_names_the_file(tmp_path):
    path = tmp_path / "garbage.usda"
    path.write_bytes(b"this is not USD \x00\x01\x02")
    with pytest.raises(usd_io.UsdLoadError) as info:
        usd_io.load_scene(path)
    assert str(path) in str(info.value) and "cannot open the stage" in str(info.value)


def test_broken_usda_syntax_gives_the_parser_message(tmp_path):
    path = tmp_path / "broken.usda"
    path.write_text('#usda 1.0\ndef Sphere "s"\n{\n    double radius = (1, 2\n}\n')
    with pytest.raises(usd_io.UsdLoadError) as info:
        usd_io.load_scene(path)
    message = str(info.value)
    assert message.startswith(str(path)) and "broken.usda:" in message.split(": ", 1)[1]
    assert "pxrInternal" not in message


def test_missing_reference_is_a_warning_naming_the_prim(load):
    c = load('def Xform "Asset" (\n    references = @./missing.usda@\n)\n{\n}\ndef Sphere "S"\n{\n}\n')
    assert c.scene.shapes.names == ("/S",)
    assert any("composition error" in w and "/Asset" in w for w in c.warnings)


def test_non_finite_radius_names_the_prim(load):
    with pytest.raises(usd_io.UsdLoadError, match=r"/Ball: radius is not a finite number"):
        load('def Sphere "Ball"\n{\n    double radius = nan\n}\n')


def test_non_finite_points_name_the_mesh(load):
    with pytest.raises(usd_io.UsdLoadError, match=r"/M: points contain NaN"):
        load('def Mesh "M"\n{\n    int[] faceVertexCounts = [3]\n    int[] faceVertexIndices = [0, 1, 2]\n'
             '    point3f[] points = [(0, 0, 0), (1, inf, 0), (0, 1, 0)]\n}\n')


def test_non_finite_frame_is_an_error(load):
    with pytest.raises(usd_io.UsdLoadError, match="frame"):
        load('def Sphere "S"\n{\n}\n', frame=float("nan"))


def test_zero_scale_prims_are_skipped_with_a_warning(load):
    c = load('def Sphere "Flat"\n{\n    float3 xformOp:scale = (1, 0, 1)\n    uniform token[] xformOpOrder = '
             '["xformOp:scale"]\n}\ndef Sphere "S"\n{\n}\n')
    assert c.scene.shapes.names == ("/S",)
    assert "zero-scale (singular) transform: /Flat (1 prim) skipped" in c.warnings
