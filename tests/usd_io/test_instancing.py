"""PointInstancer expansion and scene-graph instancing (shared mesh prototypes)."""

import numpy as np
import pytest
from pxr import Gf
from usd_helpers import apply, gf_point, usd_world

import usd_io

QUAD = """
            uniform token subdivisionScheme = "none"
            int[] faceVertexCounts = [4]
            int[] faceVertexIndices = [0, 1, 2, 3]
            point3f[] points = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)]
"""
POSITIONS = [(0, 0, 0), (3, 0, 0), (0, 3, 0), (0, 0, 3), (-3, 0, 0)]
ORIENTATIONS = [(1, 0, 0, 0), (0.70710678, 0, 0.70710678, 0), (0.5, 0.5, 0.5, 0.5), (1, 0, 0, 0), (0, 0, 0, 1)]
SCALES = [(1, 1, 1), (2, 2, 2), (1, 2, 3), (1, 1, 1), (0.5, 0.5, 0.5)]
INSTANCER = f"""
def PointInstancer "PI"
{{
    point3f[] positions = {POSITIONS}
    quath[] orientations = {ORIENTATIONS}
    float3[] scales = {SCALES}
    int[] protoIndices = [0, 1, 0, 1, 0]
    int64[] invisibleIds = [3]
    rel prototypes = [</PI/Protos/Ball>, </PI/Protos/Tile>]
    double3 xformOp:translate = (10, 0, 0)
    float xformOp:rotateZ = 90
    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateZ"]

    def Scope "Protos"
    {{
        def Sphere "Ball"
        {{
            double radius = 0.5
            double3 xformOp:translate = (0, 0.25, 0)
            uniform token[] xformOpOrder = ["xformOp:translate"]
        }}
        def Xform "Tile"
        {{
            double3 xformOp:translate = (100, 100, 100)
            uniform token[] xformOpOrder = ["xformOp:translate"]
            def Mesh "Quad"
            {{
{QUAD}
                double3 xformOp:translate = (0, 0, 1)
                uniform token[] xformOpOrder = ["xformOp:translate"]
            }}
        }}
    }}
}}
"""


def expected_instance(i: int, proto_local: Gf.Matrix4d, below_root: Gf.Matrix4d, instancer: Gf.Matrix4d):
    """USD's documented instance transform: (below root) * root local * scale * orient * translate * instancer."""
    w, x, y, z = ORIENTATIONS[i]
    orient = Gf.Quatd(Gf.Quath(w, x, y, z))  # authored as quath: half precision
    srt = (Gf.Matrix4d().SetScale(Gf.Vec3d(*SCALES[i])) * Gf.Matrix4d().SetRotate(orient) *
           Gf.Matrix4d().SetTranslate(Gf.Vec3d(*POSITIONS[i])))
    return below_root * proto_local * srt * instancer


def translation(t):
    return Gf.Matrix4d().SetTranslate(Gf.Vec3d(*t))


def test_point_instancer_places_analytic_prototypes(load, write):
    c = load(INSTANCER)
    instancer = usd_world(write(INSTANCER), "/PI")
    assert c.scene.shapes.names == ("/PI[0]:/PI/Protos/Ball", "/PI[2]:/PI/Protos/Ball", "/PI[4]:/PI/Protos/Ball")
    for row, i in enumerate((0, 2, 4)):
        expected = expected_instance(i, translation((0, 0.25, 0)), Gf.Matrix4d(1), instancer)
        for p in [(0, 0, 0), (0.5, 0, 0), (0, 0.5, 0), (0, 0, 0.5)]:
            np.testing.assert_allclose(apply(c.scene.shapes.xform[row], p), gf_point(expected, p), atol=1e-6)
    assert np.all(c.scene.shapes.params[:, 0] == 0.5)


def test_point_instancer_mesh_prototype_is_shared(load, write):
    c = load(INSTANCER)
    assert len(c.scene.meshes.prototypes) == 1 and len(c.scene.meshes) == 1  # instance 3 is invisible
    assert c.scene.meshes.names == ("/PI[1]:/PI/Protos/Tile/Quad",)
    instancer = usd_world(write(INSTANCER), "/PI")
    expected = expected_instance(1, translation((100, 100, 100)), translation((0, 0, 1)), instancer)
    proto = c.scene.meshes.prototypes[0]
    for p in proto.points:
        np.testing.assert_allclose(apply(c.scene.meshes.xform[0], p), gf_point(expected, p), atol=1e-6)


def test_prototypes_are_not_drawn_in_place(load):
    c = load(INSTANCER)
    assert not any(name.startswith("/PI/") for name in c.scene.shapes.names + c.scene.meshes.names)


def test_invisible_ids_are_honoured(load):
    body = INSTANCER.replace("int64[] invisibleIds = [3]", "int64[] invisibleIds = [0, 1, 3, 4]")
    c = load(body)
    assert c.scene.shapes.names == ("/PI[2]:/PI/Protos/Ball",) and len(c.scene.meshes) == 0


def test_prototypes_under_an_over_a_class_or_an_invisible_scope_are_still_instanced(load):
    c = load("""
over "Library"
{
    def Sphere "Ball"
    {
    }
}
class Xform "Templates"
{
    def Cone "Spike"
    {
    }
}
def Scope "Hidden"
{
    token visibility = "invisible"
    def Cube "Box"
    {
    }
}
def PointInstancer "PI"
{
    point3f[] positions = [(0, 0, 0), (2, 0, 0), (4, 0, 0)]
    int[] protoIndices = [0, 1, 2]
    rel prototypes = [</Library/Ball>, </Hidden/Box>, </Templates/Spike>]
}
""")
    assert c.scene.shapes.names == ("/PI[0]:/Library/Ball", "/PI[1]:/Hidden/Box", "/PI[2]:/Templates/Spike")


def test_nested_point_instancers_compose(load):
    c = load("""
def PointInstancer "Outer"
{
    point3f[] positions = [(0, 0, 0), (10, 0, 0)]
    int[] protoIndices = [0, 0]
    rel prototypes = [</Outer/Inner>]
    def PointInstancer "Inner"
    {
        point3f[] positions = [(0, 1, 0), (0, 2, 0), (0, 3, 0)]
        int[] protoIndices = [0, 0, 0]
        rel prototypes = [</Outer/Inner/Ball>]
        def Sphere "Ball"
        {
        }
    }
}
""")
    centres = {tuple(np.round(m[:3, 3], 9)) for m in c.scene.shapes.xform}
    assert centres == {(x, y, 0) for x in (0, 10) for y in (1, 2, 3)}
    assert "/Outer[1]:/Outer/Inner[2]:/Outer/Inner/Ball" in c.scene.shapes.names


def test_inconsistent_instancer_is_skipped_with_a_warning(load):
    c = load('def PointInstancer "PI"\n{\n    point3f[] positions = [(0, 0, 0)]\n    int[] protoIndices = [0, 1]\n'
             '    rel prototypes = [</PI/Ball>]\n    def Sphere "Ball"\n    {\n    }\n}\ndef Sphere "S"\n{\n}\n')
    assert c.scene.shapes.names == ("/S",)
    assert any(w.startswith("PointInstancer /PI:") for w in c.warnings)


def test_self_instancing_is_an_error(load):
    with pytest.raises(usd_io.UsdLoadError, match="instances itself"):
        load('def Xform "Root"\n{\n    def PointInstancer "PI"\n    {\n        point3f[] positions = [(0, 0, 0)]\n'
             '        int[] protoIndices = [0]\n        rel prototypes = [</Root>]\n    }\n}\n')


ASSET = f"""
class Xform "Asset"
{{
    def Mesh "Tile"
    {{
{QUAD}
    }}
}}
"""


def instances(count, binding=None):
    """`count` instanceable references to /Asset, instance k bound to material binding[k] if given."""
    out = ""
    for k in range(count):
        api = '    prepend apiSchemas = ["MaterialBindingAPI"]\n' if binding else ""
        rel = f"    rel material:binding = </Looks/{binding[k]}>\n" if binding else ""
        out += (f'def Xform "I{k}" (\n    instanceable = true\n    references = </Asset>\n{api})\n{{\n{rel}'
                f"    double3 xformOp:translate = ({2 * k}, 0, 0)\n    float xformOp:rotateY = {10 * k}\n"
                '    uniform token[] xformOpOrder = ["xformOp:translate", "xformOp:rotateY"]\n}\n')
    return out


LOOKS = """
def Scope "Looks"
{
    def Material "A"
    {
        token outputs:surface.connect = </Looks/A/S.outputs:surface>
        def Shader "S"
        {
            uniform token info:id = "UsdPreviewSurface"
            color3f inputs:diffuseColor = (1, 0, 0)
            token outputs:surface
        }
    }
    def Material "B"
    {
        token outputs:surface.connect = </Looks/B/S.outputs:surface>
        def Shader "S"
        {
            uniform token info:id = "UsdPreviewSurface"
            color3f inputs:diffuseColor = (0, 0, 1)
            token outputs:surface
        }
    }
}
"""


def test_instance_proxies_share_one_mesh_prototype(load, write):
    body = ASSET + instances(5)
    c = load(body)
    assert len(c.scene.meshes.prototypes) == 1 and len(c.scene.meshes) == 5
    assert c.scene.meshes.names == tuple(f"/I{k}/Tile" for k in range(5))
    path = write(body)
    for k in range(5):
        world = usd_world(path, f"/I{k}/Tile")
        for p in c.scene.meshes.prototypes[0].points:
            np.testing.assert_allclose(apply(c.scene.meshes.xform[k], p), gf_point(world, p), atol=1e-12)


def test_instances_with_different_materials_get_different_prototypes(load):
    c = load(ASSET + LOOKS + instances(4, binding=["A", "B", "A", "B"]))
    assert len(c.scene.meshes.prototypes) == 2 and len(c.scene.meshes) == 4
    colours = [tuple(c.scene.materials.diffuse[c.scene.meshes.prototypes[p].material[0]])
               for p in c.scene.meshes.prototype]
    assert colours == [(1, 0, 0), (0, 0, 1), (1, 0, 0), (0, 0, 1)]


def test_lights_inside_prototypes_are_skipped_with_a_warning(load):
    c = load('def PointInstancer "PI"\n{\n    point3f[] positions = [(0, 0, 0)]\n    int[] protoIndices = [0]\n'
             '    rel prototypes = [</PI/Lamp>]\n    def Xform "Lamp"\n    {\n        def SphereLight "Bulb"\n'
             '        {\n        }\n        def Sphere "Shade"\n        {\n        }\n    }\n}\n')
    assert c.scene.lights.names == ("/Sun",) and c.scene.shapes.names == ("/PI[0]:/PI/Lamp/Shade",)
    assert "lights inside PointInstancer prototypes are not instanced: /PI/Lamp/Bulb (1 light) skipped" in c.warnings
