"""Vertex colours in both renderers (tracer/vertex_colours.py, pov_export/meshes.py): a pixel is the
corner colours interpolated at its hit's barycentrics.

The scene: one triangle at z = 0 seen head-on by an orthographic camera framing [0,1]^2, lit by a
distant light with C = 1 along -z, so with no highlight a pixel is its albedo,
rho = f (b0 c0 + b1 c1 + b2 c2) (docs/shading.md, "Vertex colours").
"""

import re
import shutil

import numba
import numpy as np
import pytest

from pov_export import render_povray, scene_to_sdl
from tracer import scene as S
from tracer.builder import SceneBuilder
from tracer.effects import KERNEL_ARGS, analyse, kernel_args
from tracer.material_terms import material_terms
from tracer.pack import pack
from tracer.render import render
from tracer.vertex_colours import kernel_vertex_colours

N = 24
CORNERS = np.array([[0.05, 0.05, 0.0], [0.95, 0.05, 0.0], [0.05, 0.95, 0.0]])
COLOURS = np.array([[0.9, 0.1, 0.2], [0.1, 0.8, 0.3], [0.2, 0.3, 0.9]])
#: pixels whose whole square lies inside the triangle (adaptive AA samples their corners)
PIXELS = [(3, 20), (12, 18), (4, 6), (15, 17), (8, 12)]


def _scene(metallic=0.0, specular_workflow=True, colours=COLOURS, extra_sphere=False, emissive=(0, 0, 0)):
    b = SceneBuilder()
    m = b.material("/M", diffuse=(0.5, 0.5, 0.5), specular=(0, 0, 0), use_specular_workflow=specular_workflow,
                   metallic=metallic, roughness=1.0, emissive=emissive)
    b.mesh(CORNERS, [[0, 1, 2]], m, corner_colours=None if colours is None else colours[None], name="/Tri")
    if extra_sphere:
        b.sphere((0.8, 0.8, 1.0), 0.1, m, name="/Ball")   # an analytic shape keeps the row's albedo
    b.distant_light((0, 0, -1), radiance=(np.pi,) * 3, angle=0.0)
    cam = S.Camera(eye=[0.5, 0.5, 5.0], right=[1, 0, 0], up=[0, 1, 0], forward=[0, 0, -1],
                   projection=S.ORTHOGRAPHIC, h_aperture=1.0, v_aperture=1.0)
    return b.build(cam, S.Settings(N, N, 1, 0))


def _expected(px, py, factor=1.0, colours=COLOURS):
    """f times the corner colours interpolated at the pixel centre's barycentrics (solved analytically)."""
    x, y = (px + 0.5) / N, 1.0 - (py + 0.5) / N
    b1 = (x - 0.05) / 0.9
    b2 = (y - 0.05) / 0.9
    assert b1 > 0 and b2 > 0 and b1 + b2 < 1
    return factor * ((1 - b1 - b2) * colours[0] + b1 * colours[1] + b2 * colours[2])


def test_a_pixel_is_the_analytic_interpolation_of_the_corner_colours():
    image = render(_scene()).image
    for px, py in PIXELS:
        np.testing.assert_allclose(image[py, px], _expected(px, py), rtol=1e-9, atol=1e-12)


def test_adaptive_anti_aliasing_reads_the_same_colours():
    # the colour is linear over the triangle, so a pixel's mean over its corners (and any split) is the
    # value at its centre: the adaptive path (tracer.kernel.adaptive_tile) must pass the colours through
    image = render(_scene().with_settings(aa=S.AA_ADAPTIVE)).image
    for px, py in PIXELS:
        np.testing.assert_allclose(image[py, px], _expected(px, py), rtol=1e-9, atol=1e-12)


def test_the_metallic_workflow_scales_the_colour_by_one_minus_metallic_and_keeps_the_highlight():
    scene = _scene(metallic=0.4, specular_workflow=False)
    ks = material_terms(scene.materials).highlight[0]           # N = H = the light: (N.H)^n = 1, C = 1
    image = render(scene).image
    for px, py in PIXELS:
        np.testing.assert_allclose(image[py, px], _expected(px, py, 0.6) + ks, rtol=1e-9)


def test_analytic_shapes_keep_the_row_albedo():
    image = render(_scene(extra_sphere=True)).image
    px = py = int(0.2 * N)                                         # the ball's pixel (19, 4) from the top right
    dx, dy = (N - px - 0.5) / N - 0.8, 1.0 - (py + 0.5) / N - 0.8  # the pixel centre off the ball's axis
    n_dot_l = np.sqrt(0.1 ** 2 - dx * dx - dy * dy) / 0.1
    np.testing.assert_allclose(image[py, N - px - 1], [0.5 * n_dot_l] * 3, rtol=1e-9)


def test_without_corner_colours_the_argument_is_switched_off_in_the_same_kernel():
    plain = _scene(colours=None)
    effects = analyse(plain)
    assert not effects.vertex_colours and "vertex_colours" not in effects.signature
    off = kernel_args(plain, pack(plain), effects)[KERNEL_ARGS.index("vertex_colours")]
    coloured = _scene()
    assert analyse(coloured).vertex_colours
    record = kernel_vertex_colours(coloured, pack(coloured))
    np.testing.assert_array_equal(record.has, [1])
    assert record.on and not off.on and numba.typeof(off) == numba.typeof(record)
    forced = analyse(plain, force_all=True)                     # --effects all: a neutral record
    neutral = kernel_args(plain, pack(plain), forced)[KERNEL_ARGS.index("vertex_colours")]
    np.testing.assert_array_equal(neutral.has, [0])


def test_the_sdl_gives_every_corner_its_texture_and_povray_interpolates_them():
    sdl = scene_to_sdl(_scene())
    assert re.search(r"texture_list \{ 3,", sdl)
    assert re.search(r"face_indices \{ 1,\s+<0, 1, 2>, \d, \d, \d \}", sdl)
    for colour in COLOURS:                                     # f = 1: the pigment is the colour itself
        assert f"rgbt <{colour[0]:g}, {colour[1]:g}, {colour[2]:g}, 0>" in sdl


needs_povray = pytest.mark.skipif(shutil.which("povray") is None,
                                  reason="povray is not installed: apt-get install povray")


@pytest.mark.povray
@needs_povray
def test_povray_interpolates_the_same_colours():
    image = render_povray(_scene()).image
    for px, py in PIXELS:
        np.testing.assert_allclose(image[py, px], _expected(px, py), rtol=2e-3, atol=1e-3)


@pytest.mark.povray
@needs_povray
def test_an_emissive_corner_with_a_black_channel_is_declared_in_layers_and_agrees():
    # emission e rides on POV-Ray's pigment (e / rho): a corner with rho = 0 in a channel needs two layers,
    # which a texture_list entry can only hold through a declared identifier
    colours = COLOURS.copy()
    colours[1] = (0.0, 0.8, 0.3)
    scene = _scene(colours=colours, emissive=(0.2, 0.1, 0.05))
    assert "#declare C_" in scene_to_sdl(scene)
    theirs = render_povray(scene)
    assert theirs.warnings == []
    ours = render(scene).image
    for px, py in PIXELS:
        expected = _expected(px, py, colours=colours) + (0.2, 0.1, 0.05)
        np.testing.assert_allclose(ours[py, px], expected, rtol=1e-9)
        np.testing.assert_allclose(theirs.image[py, px], expected, rtol=2e-3, atol=1e-3)
