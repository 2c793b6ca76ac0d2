"""Facts about ci.heatmap: fixed-scale colormaps, sRGB encoding and strips."""

import numba  # noqa: F401  (before colour: colour-science + numba import trap)
import numpy as np
import pytest

import colour
from ci.heatmap import GAP, LABEL_BAND, NAN_COLOUR, encode_srgb, heatmap, strip

# matplotlib's _cm_listed.py end points, times 255, rounded.
ENDS = {
    "inferno": ((0, 0, 4), (252, 255, 164)),
    "magma": ((0, 0, 4), (252, 253, 191)),
}


@pytest.mark.parametrize("cmap", sorted(ENDS))
def test_zero_is_the_first_colour_and_vmax_and_above_the_last(cmap):
    first, last = ENDS[cmap]
    rgb = heatmap(np.array([[0.0, -3.0, 10.0, 10.5, 1e9]]), vmax=10.0, cmap=cmap)
    assert rgb.dtype == np.uint8 and rgb.shape == (1, 5, 3)
    assert [tuple(p) for p in rgb[0]] == [first, first, last, last, last]


def test_scale_is_fixed_not_fitted_to_the_image():
    alone = heatmap(np.array([[5.0, 0.0]]), vmax=10.0)
    with_peak = heatmap(np.array([[5.0, 80.0]]), vmax=10.0)
    np.testing.assert_array_equal(alone[0, 0], with_peak[0, 0])
    assert not np.array_equal(heatmap(np.array([[5.0]]), vmax=20.0), alone[:1, :1])


@pytest.mark.parametrize("cmap", sorted(ENDS))
def test_luminance_increases_monotonically_along_the_scale(cmap):
    rgb = heatmap(np.linspace(0.0, 1.0, 256)[None, :], vmax=1.0, cmap=cmap)[0]
    linear = colour.cctf_decoding(rgb / 255.0, function="sRGB")
    luminance = linear @ np.array([0.2126, 0.7152, 0.0722])
    assert np.all(np.diff(luminance) >= -1e-4)  # 8-bit rounding may tie neighbours
    assert luminance[-1] - luminance[0] > 0.9


def test_non_finite_values_are_flagged():
    rgb = heatmap(np.array([[np.nan, 1.0]]), vmax=10.0)
    assert tuple(rgb[0, 0]) == NAN_COLOUR


@pytest.mark.parametrize("vmax", [0.0, -1.0, float("inf")])
def test_heatmap_needs_a_positive_scale(vmax):
    with pytest.raises(ValueError, match="vmax"):
        heatmap(np.zeros((2, 2)), vmax=vmax)


def test_unknown_colormap_is_rejected():
    with pytest.raises(ValueError, match="viridis"):
        heatmap(np.zeros((2, 2)), vmax=1.0, cmap="viridis")


def test_encode_srgb_matches_the_srgb_oetf():
    x = np.array([-1.0, 0.0, 0.001, 0.0031308, 0.2, 0.5029, 0.9, 1.0, 7.0, np.nan])
    expected = np.rint(colour.cctf_encoding(np.clip(np.nan_to_num(x), 0, 1), function="sRGB") * 255)
    got = encode_srgb(x)
    assert got.dtype == np.uint8
    np.testing.assert_array_equal(got, expected)
    assert (got[0], got[1], got[5], got[-3], got[-2], got[-1]) == (0, 0, 188, 255, 255, 0)


def test_strip_places_panels_side_by_side_with_a_gap():
    a = np.full((10, 6, 3), 200, np.uint8)
    b = np.full((8, 4, 3), 100, np.uint8)
    out = strip([a, b])
    assert out.shape == (10, 6 + GAP + 4, 3)
    np.testing.assert_array_equal(out[:10, :6], a)
    np.testing.assert_array_equal(out[:8, 6 + GAP :], b)
    assert (out[:, 6 : 6 + GAP] != 200).all() and (out[:, 6 : 6 + GAP] != 100).all()
    assert (out[8:, 6 + GAP :] != 100).all()  # shorter panel top-aligned


def test_strip_labels_are_drawn_in_a_band_above_the_panels():
    panel = np.zeros((12, 60, 3), np.uint8)
    unlabelled = strip([panel, panel])
    out = strip([panel, panel], labels=["ref", ""])
    assert out.shape == (LABEL_BAND + 12, 2 * 60 + GAP, 3)
    np.testing.assert_array_equal(out[LABEL_BAND:], unlabelled)
    band = out[:LABEL_BAND]
    assert band[:, :60].max() > 128  # text drawn over the first panel
    assert band[:, 60:].max() == band[0, 0, 0]  # nothing over the second


def test_strip_rejects_bad_panels():
    with pytest.raises(ValueError, match="panel 0 must be uint8"):
        strip([np.zeros((4, 4, 3), np.float32)])
    with pytest.raises(ValueError, match="labels"):
        strip([np.zeros((4, 4, 3), np.uint8)], labels=["a", "b"])
