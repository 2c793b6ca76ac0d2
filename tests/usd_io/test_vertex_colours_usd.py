"""displayColor per vertex, face or face corner on meshes: corner colours, and where the mean is drawn instead."""

import numpy as np
import pytest

MESH = """
    uniform token subdivisionScheme = "none"
    int[] faceVertexCounts = [4, 3, 3]
    int[] faceVertexIndices = [0, 1, 4, 3, 1, 2, 4, 2, 5, 4]
    point3f[] points = [(0,0,0), (1,0,0), (2,0,0), (0,1,0), (1,1,0), (2,1,0)]
"""
SIX = np.array([(1, 0, 0), (0, 1, 0), (0, 0, 1), (1, 1, 0), (0, 1, 1), (1, 0, 1)], dtype=float) * 0.75


def colours(values, interpolation, extra=""):
    listed = ", ".join("(%r, %r, %r)" % tuple(float(x) for x in v) for v in values)
    return (f'    color3f[] primvars:displayColor = [{listed}] (\n        interpolation = "{interpolation}"\n    )\n'
            + extra)


def mesh(body="", name="M", head=""):
    return f'def Mesh "{name}"{head}\n{{\n{MESH}{body}}}\n'


def only_prototype(c):
    (proto,) = c.scene.meshes.prototypes
    return proto


def row_diffuse(c, proto):
    (m,) = np.unique(proto.material)
    return c.scene.materials.diffuse[m]


def test_vertex_colours_become_the_corners_of_every_triangle(load):
    c = load(mesh(colours(SIX, "vertex")))
    proto = only_prototype(c)
    np.testing.assert_allclose(proto.corner_colours, SIX[proto.triangles], rtol=1e-7)
    np.testing.assert_allclose(row_diffuse(c, proto), SIX.mean(axis=0), rtol=1e-7)   # the row: the mean
    assert c.warnings == ()


def test_uniform_colours_give_each_face_one_flat_colour(load):
    faces = SIX[:3]
    c = load(mesh(colours(faces, "uniform")))
    proto = only_prototype(c)
    assert len(proto.triangles) == 4
    np.testing.assert_array_equal(proto.corner_colours, proto.corner_colours[:, :1].repeat(3, axis=1))  # flat
    quad = np.isin(proto.triangles, [0, 3]).any(axis=1)      # the quad's two triangles touch points 0 or 3
    np.testing.assert_allclose(proto.corner_colours[quad, 0], [faces[0]] * 2, rtol=1e-7)
    np.testing.assert_allclose(sorted(map(tuple, proto.corner_colours[~quad, 0])),
                               sorted(map(tuple, faces[1:])), rtol=1e-7)


def test_indexed_vertex_colours_read_the_palette_through_their_indices(load):
    palette = SIX[:2]
    indices = [0, 1, 1, 0, 0, 1]
    c = load(mesh(colours(palette, "vertex", "    int[] primvars:displayColor:indices = [0, 1, 1, 0, 0, 1]\n")))
    proto = only_prototype(c)
    np.testing.assert_allclose(proto.corner_colours, palette[np.array(indices)][proto.triangles], rtol=1e-7)


def test_face_varying_colours_follow_each_face_corner(load):
    # corner k of face f holds (its point / 10, f / 10, 0.5): each triangle corner must find its own
    points = [0, 1, 4, 3, 1, 2, 4, 2, 5, 4]
    face = [0, 0, 0, 0, 1, 1, 1, 2, 2, 2]
    values = [(p / 10, f / 10, 0.5) for p, f in zip(points, face)]
    c = load(mesh(colours(values, "faceVarying")))
    proto = only_prototype(c)
    np.testing.assert_allclose(proto.corner_colours[:, :, 0] * 10, proto.triangles, atol=1e-6)
    assert np.all(proto.corner_colours[:, :, 1] == proto.corner_colours[:, :1, 1])   # one face per triangle
    assert sorted(np.round(proto.corner_colours[:, 0, 1] * 10).astype(int)) == [0, 0, 1, 2]


def test_wrong_length_colours_warn_once_naming_the_prim_and_draw_the_mean(load):
    four = SIX[:4]
    c = load(mesh(colours(four, "vertex")))
    proto = only_prototype(c)
    assert proto.corner_colours.shape == (0, 3, 3)
    np.testing.assert_allclose(row_diffuse(c, proto), four.mean(axis=0), rtol=1e-7)
    assert c.warnings == ("mesh /M: 4 displayColor values do not fit interpolation 'vertex': the prim is drawn "
                          "with its mean colour",)


def test_a_mesh_with_geomsubset_materials_draws_the_mean_with_a_warning(load):
    subset = ('    def GeomSubset "Reds" (\n        prepend apiSchemas = ["MaterialBindingAPI"]\n    )\n    {\n'
              '        uniform token elementType = "face"\n        uniform token familyName = "materialBind"\n'
              '        int[] indices = [1]\n        rel material:binding = </Looks/Red>\n    }\n')
    looks = ('def Scope "Looks"\n{\n    def Material "Red"\n    {\n'
             '        token outputs:surface.connect = </Looks/Red/S.outputs:surface>\n'
             '        def Shader "S"\n        {\n            uniform token info:id = "UsdPreviewSurface"\n'
             '            token outputs:surface\n        }\n    }\n}\n')
    c = load(looks + mesh(colours(SIX, "vertex") + subset))
    assert only_prototype(c).corner_colours.shape == (0, 3, 3)
    assert ("primvars:displayColor varies over the prim, but GeomSubsets bind other materials to some faces "
            "(drawn with its mean): /M (1 prim)") in c.warnings


def test_a_bound_material_ignores_varying_display_colours(load):
    looks = ('def Scope "Looks"\n{\n    def Material "Grey"\n    {\n'
             '        token outputs:surface.connect = </Looks/Grey/S.outputs:surface>\n'
             '        def Shader "S"\n        {\n            uniform token info:id = "UsdPreviewSurface"\n'
             '            token outputs:surface\n        }\n    }\n}\n')
    c = load(looks + mesh(colours(SIX, "vertex") + "    rel material:binding = </Looks/Grey>\n",
                          head=' (\n    prepend apiSchemas = ["MaterialBindingAPI"]\n)'))
    assert only_prototype(c).corner_colours.shape == (0, 3, 3) and c.warnings == ()


def test_negative_corner_channels_are_clamped_with_a_warning(load):
    values = SIX.copy()
    values[2] = (-0.5, 0.25, 0.5)
    c = load(mesh(colours(values, "vertex")))
    proto = only_prototype(c)
    assert proto.corner_colours.min() == 0.0
    assert "primvars:displayColor has negative channels: clamped to 0: /M (1 prim)" in c.warnings


def test_varying_display_opacity_is_still_its_mean_with_a_warning(load):
    opacity = ('    float[] primvars:displayOpacity = [1, 1, 1, 0.5, 0.5, 0.5] (\n'
               '        interpolation = "vertex"\n    )\n')
    c = load(mesh(colours(SIX, "vertex") + opacity))
    proto = only_prototype(c)
    assert len(proto.corner_colours) == 4
    assert c.scene.materials.opacity[int(proto.material[0])] == pytest.approx(0.75)
    assert "primvars:displayOpacity varies over the prim (drawn with its mean): /M (1 prim)" in c.warnings
    assert not any("displayColor" in w for w in c.warnings)


def test_a_subdivision_surface_carries_its_vertex_colours_through_refinement(load):
    body = MESH.replace('"none"', '"catmullClark"')
    c = load(f'def Mesh "M"\n{{\n{body}{colours(SIX, "vertex")}}}\n', subdiv_level=1)
    proto = only_prototype(c)
    assert len(proto.corner_colours) == len(proto.triangles) > 4
    assert SIX.min() - 1e-9 <= proto.corner_colours.min() and proto.corner_colours.max() <= SIX.max() + 1e-9
    assert len(np.unique(proto.corner_colours.reshape(-1, 3), axis=0)) > len(SIX)    # blended between vertices
