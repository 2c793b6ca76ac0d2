"""What the fuzzer found (benchmarks/fuzz.py, tests/bad_input/stagegen.py), each reduced to a small stage:
before the fix each ended in a Python exception or a NumPy RuntimeWarning instead of one clear line."""

import re
import warnings
from pathlib import Path

import pytest

from badinput import RES, check, material, says, write_stage

OK, FAILED = 0, 1



HUGE = '''def Xform "Far"
{
    double3 xformOp:translate = (1e300, 1e300, 1e300)
    uniform token[] xformOpOrder = ["xformOp:translate"]
    def Sphere "Ball"
    {
    }
}
def Sphere "Near"
{
    double3 xformOp:translate = (-1e300, -1e300, -1e300)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}'''

#: (id, stage parts, command, exit code, the line)
CASES = [
    ("radius-authored-as-string", dict(geometry='def Sphere "Ball"\n{\n    string radius = "big"\n}'), "render",
     FAILED, says("stage.usda", "/Ball", "radius holds the string 'big', not a number")),
    ("light-intensity-authored-as-asset", dict(light='def SphereLight "Key"\n{\n'
                                                     '    asset inputs:intensity = @./x.exr@\n}'), "render", FAILED,
     says("stage.usda", "/Key", "inputs:intensity holds the asset path @./x.exr@, not a number")),
    ("camera-focal-authored-as-token", dict(camera='def Camera "Cam"\n{\n    token focalLength = "wide"\n'
                                                   '    double3 xformOp:translate = (0, 1, 8)\n'
                                                   '    uniform token[] xformOpOrder = ["xformOp:translate"]\n}'),
     "render", FAILED, says("stage.usda", "/Cam", "focalLength holds the string 'wide'")),
    ("axis-token-unknown", dict(extra='def Cylinder "C"\n{\n    uniform token axis = "W"\n}'), "render", OK,
     says("axis 'W' is not X, Y or Z: Z is used", "/C")),
    ("plane-axis-empty", dict(extra='def Plane "P"\n{\n    uniform token axis = ""\n}'), "render", OK,
     says("axis '' is not X, Y or Z: Z is used", "/P")),
    ("plane-axis-wrong-type", dict(extra='def Plane "P"\n{\n    string axis = "a string"\n}'), "render", OK,
     says("axis 'a string' is not X, Y or Z", "/P")),
    ("surface-input-wrong-type", dict(looks=material("asset inputs:ior = @./glass.exr@")), "render", OK,
     says("input ior holds the asset path @./glass.exr@", "its fallback is used", "/Looks/Red/Surface")),
    ("surface-colour-as-float", dict(looks=material("float inputs:diffuseColor = 0.5")), "render", OK,
     says("input diffuseColor holds a float (0.5)", "/Looks/Red/Surface")),
    ("textured-colour-authored-as-string", dict(looks=material('string inputs:diffuseColor = "a"\n'
                                                              '            string inputs:diffuseColor.connect = '
                                                              '</Looks/Red/Tex.outputs:rgb>').replace(
        '        def Shader "Surface"', '        def Shader "Tex"\n        {\n'
        '            uniform token info:id = "UsdUVTexture"\n            asset inputs:file = @./missing.png@\n'
        '            float3 outputs:rgb\n        }\n        def Shader "Surface"')), "render", OK,
     says("input diffuseColor holds the string 'a'", "/Looks/Red/Surface")),
    ("settings-resolution-wrong-type", dict(extra='def RenderSettings "S"\n{\n    string resolution = "hd"\n}'),
     "render", None, None),
    ("default-camera-for-huge-bounds", dict(camera="", geometry=HUGE), "render", FAILED,
     says("stage.usda", "no camera in the stage", "too large for a default camera")),
    ("distant-light-outside-huge-bounds", dict(geometry=HUGE, light='def DistantLight "Sun"\n{\n}'), "export",
     FAILED, says("stage.usda", "light /Sun", "bounds are too large to place this DistantLight")),
    ("instancer-prototype-is-its-ancestor", dict(extra='def Xform "Group"\n{\n    def PointInstancer "Inst"\n    {\n'
                                                      '        rel prototypes = [</Group>]\n        int[] protoIndices = []\n'
                                                      '        point3f[] positions = []\n    }\n}'), "render", FAILED,
     says("stage.usda", "/Group/Inst", "instances itself through its prototypes")),
    ("instancers-instancing-each-other", dict(extra='def PointInstancer "A"\n{\n    rel prototypes = [</B>]\n}\n'
                                                    'def PointInstancer "B"\n{\n    rel prototypes = [</A>]\n}'),
     "export", FAILED, says("stage.usda", "/A", "instances itself through its prototypes (/A -> /B -> /A)")),
    ("light-of-overflowing-scale", dict(light='def RectLight "Key"\n{\n    matrix4d xformOp:transform = ((1, 0, 0, 0), '
                                              '(0, 1, 0, 0), (0, 0, -1e300, 0), (0, 0, 0, 1))\n'
                                              '    uniform token[] xformOpOrder = ["xformOp:transform"]\n}'),
     "render", OK, says("RectLight with a zero-scale (or overflowing) transform", "/Key")),
    ("instancer-prototype-of-huge-scale", dict(extra='def PointInstancer "Inst"\n{\n'
                                                     '    rel prototypes = [</Big>]\n    int[] protoIndices = [0]\n'
                                                     '    point3f[] positions = [(0, 0, 0)]\n}\n'
                                                     'def Sphere "Big"\n{\n    float3 xformOp:scale = (1e30, 1e30, 1e30)\n'
                                                     '    uniform token[] xformOpOrder = ["xformOp:scale"]\n}'),
     "render", None, None),
]


@pytest.mark.parametrize("parts, command, code, line", [pytest.param(p, c, k, ln, id=name)
                                                        for name, p, c, k, ln in CASES])
def test_fuzz_finding(tmp_path, capsys, parts, command, code, line):
    path = write_stage(tmp_path, **parts)
    out = tmp_path / ("o.pov" if command == "export" else "o.exr")
    argv = [command, path, "-o", out] + (RES if command == "render" else [])
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)   # a NumPy warning is noise before (or instead of) a message
        if code is None:   # the case only had to stop crashing: a clear failure or a render, never an exception
            text = check(capsys, argv, tmp_path, code=_code_of(capsys, argv), line=None,
                         outputs=[out.name])
            assert "internal error" not in text
            return
        check(capsys, argv, tmp_path, code=code, line=line, outputs=[out.name] if code == OK else [])
    assert out.exists() == (code == OK)


def _code_of(capsys, argv) -> int:
    """The exit code a dry run gives (0 or 1), to check the real run against it."""
    from cli_run import run_split
    code, _, _ = run_split(argv, capsys)
    assert code in (0, 1, 2)
    return code


@pytest.mark.povray
@pytest.mark.skipif(not __import__("shutil").which("povray"), reason="povray is not installed")
@pytest.mark.parametrize("prim", ['def Capsule "Thin"\n{\n    double height = 1e-45\n}',
                                  'def Cylinder "Thin"\n{\n    double height = 1e-12\n}',
                                  'def Cone "Thin"\n{\n    double height = 1e-11\n}'],
                         ids=["capsule", "cylinder", "cone"])
def test_a_shape_shorter_than_povray_epsilon_renders_in_povray(tmp_path, capsys, prim):
    """POV-Ray refused these ("Degenerate cylinder, base point = apex point": a fatal parse error)."""
    path = write_stage(tmp_path, extra=prim)
    check(capsys, ["render", path, "-o", tmp_path / "o.exr", "--engine", "povray", *RES], tmp_path, code=OK,
          line=r"frame 0 stage\.usda: done", outputs=["o.exr"])


SELF_INSTANCER = """#usda 1.0
def PointInstancer "Loop"
{
    rel prototypes = [</Loop>]
    int[] protoIndices = []
    point3f[] positions = []
}
"""


def test_a_self_instancing_instancer_is_an_error_not_a_crash(tmp_path):
    """USD's extent of this instancer recursed until the process died with SIGSEGV (a real subprocess:
    the crash is the point). Now one line names the instancer, exit code 1."""
    import subprocess
    import sys
    from pathlib import Path
    path = tmp_path / "loop.usda"
    path.write_text(SELF_INSTANCER)
    root = Path(__file__).resolve().parents[2]
    res = subprocess.run([sys.executable, "-m", "whitted.cli", "render", str(path), "-o", str(tmp_path / "o.exr"),
                          *RES], cwd=root, env={**__import__("os").environ, "PYTHONPATH": str(root)},
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == FAILED, (res.returncode, res.stderr[-2000:])
    assert re.search(r"loop\.usda: /Loop: PointInstancer instances itself through its prototypes "
                     r"\(/Loop -> /Loop\)", res.stderr)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["loop.usda"]


DATA = Path(__file__).parent / "data"
#: The fuzzer's own reproducers (benchmarks/fuzz.py output, kept as found), run through its property.
REPRODUCERS = [
    pytest.param("fuzz_degenerate_cylinder.usda", id="degenerate-cylinder-in-povray"),
    pytest.param("fuzz_light_scale_overflow.usda", id="light-scale-overflow"),
    pytest.param("fuzz_distant_light_huge_bounds.usda", id="distant-light-huge-bounds"),
    pytest.param("fuzz_povray_half_overflow.usda", id="povray-half-overflow"),
    pytest.param("fuzz_distant_light_direction_overflow.usda", id="distant-light-direction-overflow"),
    # was a NumPy overflow warning in the packing's zero-area test (tracer/meshfacts.py) on this stage's
    # huge coordinates (a Cylinder of radius 3.5e38 among them); the packing's compiled pass
    # (tracer/meshpack.py) computes the same mask without numpy's warning
    pytest.param("fuzz_bounds_overflow.usda", id="shape-bounds-overflow"),
]


@pytest.mark.parametrize("name", REPRODUCERS)
def test_fuzz_reproducer(name):
    from pxr import Usd
    from fuzzrun import run_stage
    outcome = run_stage(Usd.Stage.Open(str(DATA / name)))
    assert outcome.kind in ("image", "error"), outcome.detail
