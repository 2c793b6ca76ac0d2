"""Cut-outs (opacityThreshold > 0, docs/shading.md "Cut-outs"): where the opacity map is below the threshold
there is no surface, for camera and shadow rays alike; a constant opacity below it removes the surface.

The scene: a red quad at z = 1 over [0,1]^2 in front of a green backdrop at z = 0, seen head-on by an
orthographic camera framing [0,1]^2; the quad's opacity map is 2x1 texels (0 | 1), clamped, so the
bilinear opacity is 2u - 1/2 between the texel centres and the threshold 1/2 cuts exactly u < 1/2.
"""

import numpy as np

from tracer import scene as S
from tracer.builder import SceneBuilder
from tracer.material_terms import material_terms
from tracer.pack import pack
from tracer.render import render

N = 32
RED, GREEN = (0.8, 0.1, 0.1), (0.1, 0.7, 0.2)


def _scene(light_from, threshold=0.5, opacity=1.0, with_map=True):
    b = SceneBuilder()
    rows = {}
    if with_map:
        rows[S.MAP_OPACITY] = b.texture(np.array([[[0.0] * 3, [1.0] * 3]]), S.WRAP_CLAMP, S.WRAP_CLAMP,
                                        name="/Looks/Cut/O")
    cut = b.material("/Looks/Cut", diffuse=RED, specular=(0, 0, 0), use_specular_workflow=True, roughness=1.0,
                     opacity=opacity, opacity_threshold=threshold, maps=rows)
    back = b.material("/Looks/Back", diffuse=GREEN, specular=(0, 0, 0), use_specular_workflow=True, roughness=1.0)
    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    b.mesh(quad + [0, 0, 1], tri, cut, corner_uvs=quad[tri][:, :, :2], name="/Front")
    b.mesh(quad * 3 - [1, 1, 0], tri, back, name="/Back")
    d = np.asarray(light_from, float) / np.linalg.norm(light_from)
    b.distant_light(-d, radiance=(np.pi,) * 3, angle=0.0)
    cam = S.Camera(eye=[0.5, 0.5, 5.0], right=[1, 0, 0], up=[0, 1, 0], forward=[0, 0, -1],
                   projection=S.ORTHOGRAPHIC, h_aperture=1.0, v_aperture=1.0)
    return b.build(cam, S.Settings(N, N, 1, 0))


def test_camera_rays_pass_where_the_map_is_below_the_threshold():
    img = render(_scene((0, 0, 1))).image
    np.testing.assert_allclose(img[:, :16], np.broadcast_to(GREEN, (N, 16, 3)), atol=1e-12)   # u < 1/2: cut
    np.testing.assert_allclose(img[:, 16:], np.broadcast_to(RED, (N, 16, 3)), atol=1e-12)


def test_shadow_rays_pass_the_cut_part_and_stop_at_the_kept_part():
    # light from (-1, 0, 4): a backdrop point at x meets the quad's plane at x - 1/4, in the cut part: lit
    lit = render(_scene((-1, 0, 4))).image
    np.testing.assert_allclose(lit[16, 4:16], np.broadcast_to(np.array(GREEN) * 4 / np.sqrt(17), (12, 3)),
                               atol=1e-12)
    # light from (1, 0, 2): it meets the plane at x + 1/2, in the kept part: shadowed
    dark = render(_scene((1, 0, 2))).image
    np.testing.assert_allclose(dark[16, 1:15], 0.0, atol=1e-12)
    # without the threshold the whole quad is a surface: the first backdrop pixels are in its shadow too
    solid = render(_scene((-1, 0, 4), threshold=0.0)).image
    np.testing.assert_allclose(solid[:, :16], np.broadcast_to(RED, (N, 16, 3)) * 4 / np.sqrt(17), atol=1e-12)


def test_a_kept_cut_out_is_opaque_and_a_constant_below_the_threshold_removes_it():
    scene = _scene((0, 0, 1), opacity=0.3, with_map=False)
    assert material_terms(scene.materials).opacity[0] == 1.0      # a cut-out is opaque where drawn
    assert len(pack(scene).obj_kind) == 1                         # the quad: opacity 0.3 < 0.5, not packed
    np.testing.assert_allclose(render(scene).image, np.broadcast_to(GREEN, (N, N, 3)), atol=1e-12)
    kept = _scene((0, 0, 1), opacity=0.6, with_map=False)
    assert pack(kept).cut is None                                 # no map: no per-hit test compiled
    np.testing.assert_allclose(render(kept).image, np.broadcast_to(RED, (N, N, 3)), atol=1e-12)

