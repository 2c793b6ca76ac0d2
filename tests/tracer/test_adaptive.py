"""Adaptive sampling: POV-Ray's +AM2 anti-aliasing and `adaptive L` area lights (tracer.adaptive, tracer.shade).

The anti-aliasing cases look through an orthographic camera whose film is the image itself (one
world unit per pixel) at an emissive white slab with a straight edge, so every sample is 0 or 1 and
the samples a pixel takes, and the value it gets, follow by hand from the rule: a square is split
when two of its corners differ by the threshold or more, and is the mean of its corners otherwise.
"""

import numba
import numpy as np
import pytest

from tests.tracer.test_soft_shadows import _radiance_at, _rect_scene, _unshadowed
from tracer.builder import SceneBuilder, look_at_camera, translate
from tracer.kernel import TILE
from tracer.render import render
from tracer.scene import AA_ADAPTIVE, ORTHOGRAPHIC, Camera, Settings

W, H = 40, 20


def _film_camera():
    """Orthographic, pixel (X, Y) from the top-left corner at world (X - W/2, H/2 - Y), looking down -z."""
    return Camera(eye=(0.0, 0.0, 10.0), right=(1.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), forward=(0.0, 0.0, -1.0),
                  projection=ORTHOGRAPHIC, h_aperture=float(W), v_aperture=float(H), name="/Film")


def _slab_scene(edge_px, depth=3, threshold=0.1):
    """An emissive slab covering film x >= edge_px (all of it for edge_px <= 0), black elsewhere."""
    b = SceneBuilder()
    white = b.material("white", diffuse=(0.0,) * 3, emissive=(1.0,) * 3)
    left = edge_px - W / 2
    b.box((100.0, 100.0, 0.5), translate((left + 100.0, 0.0, 0.0)), white, name="/slab")
    return b.build(_film_camera(), Settings(W, H, 1, 0, aa=AA_ADAPTIVE, aa_depth=depth, aa_threshold=threshold))


def _tile_corners(width, height):
    """Corner samples of the tiles: each tile traces the (w + 1) x (h + 1) corners of its pixels."""
    cols = [min(TILE, width - x) for x in range(0, width, TILE)]
    rows = [min(TILE, height - y) for y in range(0, height, TILE)]
    return sum((c + 1) * (r + 1) for c in cols for r in rows)


def _split_samples(depth):
    """Samples added in a pixel crossed by one vertical edge: at split k the 2^k squares stacked
    along the edge become 2 x 2^(k+1), adding 3 (2^(k+1) + 1) - 2 (2^k + 1) = 2^(k+2) + 1 points."""
    return sum(2 ** (k + 2) + 1 for k in range(depth))


def test_a_flat_image_takes_exactly_the_corner_samples():
    r = render(_slab_scene(-5.0))
    assert np.all(r.image == 1.0)
    assert r.split is not None and not r.split.any()
    assert r.stats.camera_rays == _tile_corners(W, H) == 43 * 22


@pytest.mark.parametrize("depth", [1, 3])
def test_a_hard_edge_is_refined_only_along_the_edge(depth):
    r = render(_slab_scene(7.3, depth=depth))
    S = 2 ** depth
    expected = np.zeros((H, W), dtype=np.int32)
    expected[:, 7] = _split_samples(depth)
    assert np.array_equal(r.split, expected)
    assert r.stats.camera_rays == _tile_corners(W, H) + H * _split_samples(depth)
    # pixel 7: the sub-squares right of the edge are white, the one it crosses is half its corners
    covered = int(np.floor(S - 0.3 * S))          # sub-columns wholly right of x = 7.3
    assert r.image[:, 7, 0] == pytest.approx((covered + 0.5) / S, abs=1e-15)
    assert abs(r.image[0, 7, 0] - 0.7) <= 0.5 / S
    assert np.all(r.image[:, :7] == 0.0) and np.all(r.image[:, 8:] == 1.0)


def test_below_the_threshold_nothing_is_split():
    r = render(_slab_scene(7.3, threshold=3.5))    # black against white is 3.0 (three channels)
    assert not r.split.any()
    assert r.image[0, 7, 0] == 0.5                 # two black corners, two white


def test_the_same_image_on_one_and_two_threads():
    scene = _slab_scene(7.3)
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        one = render(scene)
        numba.set_num_threads(max(2, before))
        two = render(scene)
    finally:
        numba.set_num_threads(before)
    assert np.array_equal(one.image, two.image) and np.array_equal(one.split, two.split)


def test_settings_refuse_bad_adaptive_values():
    from tracer.scene import SceneError
    with pytest.raises(SceneError, match="aa must be"):
        Settings(aa="jittered")
    with pytest.raises(SceneError, match="aa_threshold must be finite"):
        Settings(aa=AA_ADAPTIVE, aa_threshold=float("nan"))
    with pytest.raises(SceneError, match="aa_depth must be in"):
        Settings(aa=AA_ADAPTIVE, aa_depth=7)
    with pytest.raises(SceneError, match="light_adaptive must be"):
        Settings(light_adaptive=-2)


# -- adaptive area lights ---------------------------------------------------------------------

def _rect(n, adaptive):
    return _rect_scene().build(look_at_camera((0, 8, 8), (0, 0, 0)),
                               Settings(16, 12, 1, 0, light_samples=n, light_adaptive=adaptive))


def test_adaptive_area_light_gives_the_quad_tree_penumbra():
    """RectLight 5 x 5 over a floor half shaded by a slab; at x = 0.3 the grid's rows along x see
    the light through 0, 0, 1, 1, 1 of their samples. `adaptive 0`: the whole grid's corners (0 and
    1) differ, so it splits; its x-half [0, 2] again (0 against 1) into [0, 1] (0, 0) and [1, 2]
    (0, 1: one cell wide, the mean 1/2); the half [2, 4] agrees (1, 1). Visibility
    (2 (0 + 1/2) / 4 + 2 * 1) / 4 = 0.625 (the uniform grid says 0.6), from 18 of the 25 rays."""
    scene = _rect(5, 0)
    p = np.array([0.3, 0.0, 0.3])
    got = _radiance_at(scene, 0.3, 0.3)
    assert got == pytest.approx([0.625 * _unshadowed(p, n=5)] * 3, rel=1e-9)
    uniform = _radiance_at(_rect(5, -1), 0.3, 0.3)
    assert uniform == pytest.approx([0.6 * _unshadowed(p, n=5)] * 3, rel=1e-9)


def test_adaptive_area_light_traces_only_the_rays_it_needs():
    from tracer.kernel import trace_ray
    from tracer.pack import pack
    from tracer.raystack import C_SHADOW
    from tracer.soft_shadows import kernel_soft_shadows
    for adaptive, rays in ((0, 18), (-1, 25), (100, 25)):
        scene = _rect(5, adaptive)
        P = pack(scene)
        _, _, counters = trace_ray(P, (0.3, 0.05, 0.3), (0.0, -1.0, 0.0), 0, soft_shadows=kernel_soft_shadows(scene, P))
        assert counters[C_SHADOW] == rays, adaptive


@pytest.mark.parametrize("x", [-1.5, -0.5, 0.3, 0.5, 1.5])
def test_full_depth_quad_tree_is_the_uniform_grid_for_a_power_of_two(x):
    """POV-Ray's quad-tree weights every sample alike when N is a power of two: forced to full depth
    it equals the uniform grid."""
    assert _radiance_at(_rect(4, 100), x, 0.3) == pytest.approx(_radiance_at(_rect(4, -1), x, 0.3), rel=1e-12,
                                                               abs=1e-300)
