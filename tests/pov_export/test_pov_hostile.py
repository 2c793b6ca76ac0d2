"""Hostile source names cannot inject SDL: the file parses, renders, and holds only our directives."""

import re

import numpy as np

from pov_export import render_povray, scene_to_sdl
from pov_export.names import string_literal
from pov_export.povray import run_sdl
from pov_export.sdl import OWN_DIRECTIVES, directives
from povtest import HOSTILE, needs_povray, unexpected_warnings
from tracer.builder import SceneBuilder, look_at_camera, translate
from tracer.scene import Settings


def hostile_scene():
    b = SceneBuilder()
    for k, name in enumerate(HOSTILE):
        m = b.material(f"/Looks/{name}" if name else "/Looks/", diffuse=(0.2 + 0.05 * k, 0.5, 0.5))
        b.sphere((k % 4 - 1.5, k // 4 - 1.0, 0), 0.3, material=m, name=f"/World/{name}")
        b.point_light((k, 5, 5), radiance=(2, 2, 2), name=f"/Lights/{name}")
    b.mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], material=0, xform=translate((2.5, 1, 0)),
           name='/World/mesh "\n#include "x"')
    b.mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], material=1, name='/World/mesh "_#include "x"')
    cam = look_at_camera((0, 0, 8), (0, 0, 0), name='cam */ #fopen')
    return b.build(cam, Settings(width=64, height=48), source='/tmp/evil"\n#include "/etc/passwd".usda')


def test_hostile_names_leave_only_our_directives():
    sdl = scene_to_sdl(hostile_scene(), source_note='note */\n#macro M()')
    assert sdl.isascii()
    assert set(directives(sdl)) <= set(OWN_DIRECTIVES)
    # Every '#' in the file starts one of our directives at the beginning of a line.
    for line in sdl.splitlines():
        if "#" in line:
            assert re.match(r"#(version|declare|default) ", line), line
    idents = re.findall(r"#declare (\w+) =", sdl)
    assert len(idents) == len(set(idents))
    assert all(len(i) <= 64 for i in idents)


@needs_povray
def test_hostile_scene_parses_and_renders():
    result = render_povray(hostile_scene(), threads=2)
    assert unexpected_warnings(result) == [] and result.image.max() > 0


@needs_povray
def test_string_literals_reach_povray_unchanged():
    text = 'a"b\\c\nd\té #include "/etc/passwd"'
    sdl = (f"#version 3.7;\n#declare S = {string_literal(text)};\n"
           f"#if (strlen(S) != {len(text)}) #error \"length\" #end\n"
           "global_settings { assumed_gamma 1.0 }\n"
           "camera { orthographic location <0,0,5> direction <0,0,-1> right <4,0,0> up <0,3,0> }\n")
    image, *_ = run_sdl(sdl, 8, 6)
    assert np.all(image == 0)
