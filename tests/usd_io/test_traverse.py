"""Which prims are drawn: visibility, purpose, activation, unsupported types."""

import pytest


def names(conversion):
    return set(conversion.scene.shapes.names)


def test_invisible_prims_and_their_subtrees_are_skipped(load):
    c = load("""
def Sphere "Shown"
{
}
def Sphere "Hidden"
{
    token visibility = "invisible"
}
def Xform "HiddenGroup"
{
    token visibility = "invisible"
    def Sphere "Child"
    {
        token visibility = "inherited"
    }
}
""")
    assert names(c) == {"/Shown"}


def test_visibility_is_read_at_the_time_code(load):
    body = ('def Sphere "Blink"\n{\n    token visibility.timeSamples = {\n'
            '        1: "inherited",\n        2: "invisible",\n    }\n}\n')
    assert names(load(body, frame=1)) == {"/Blink"}
    assert names(load(body, frame=2)) == set()


@pytest.mark.parametrize("purpose, drawn", [("default", True), ("render", True), ("proxy", False), ("guide", False)])
def test_purpose(load, purpose, drawn):
    c = load(f'def Sphere "S"\n{{\n    uniform token purpose = "{purpose}"\n}}\n')
    assert names(c) == ({"/S"} if drawn else set())


def test_inherited_guide_purpose_is_skipped(load):
    c = load('def Xform "Guides"\n{\n    uniform token purpose = "guide"\n    def Sphere "S"\n    {\n    }\n}\n')
    assert names(c) == set()


def test_inactive_and_abstract_prims_are_skipped(load):
    c = load('def Sphere "Off" (\n    active = false\n)\n{\n}\nclass Sphere "Template"\n{\n}\n'
             'over "Overridden"\n{\n    def Sphere "S"\n    {\n    }\n}\n')
    assert names(c) == set()


def test_unsupported_prim_types_warn_once_per_type_and_the_rest_converts(load):
    c = load("""
def BasisCurves "a"
{
}
def BasisCurves "b"
{
}
def Points "p"
{
}
def Sphere "s"
{
}
""")
    assert names(c) == {"/s"}
    assert "unsupported prim type BasisCurves: /a, /b (2 prims) skipped" in c.warnings
    assert "unsupported prim type Points: /p (1 prim) skipped" in c.warnings


def test_unknown_prim_type_warns_but_its_children_are_drawn(load):
    c = load('def NotASchema "x"\n{\n    def Sphere "s"\n    {\n    }\n}\n')
    assert names(c) == {"/x/s"}
    assert "unsupported prim type NotASchema: /x (1 prim) skipped" in c.warnings


def test_a_long_list_of_prims_is_cut_in_the_warning(load):
    c = load("".join(f'def BasisCurves "c{i:02d}"\n{{\n}}\n' for i in range(13)))
    (warning,) = c.warnings
    assert warning == ("unsupported prim type BasisCurves: " + ", ".join(f"/c{i:02d}" for i in range(10))
                       + ", ... (3 more) (13 prims) skipped")
