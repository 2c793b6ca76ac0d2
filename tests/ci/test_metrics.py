"""Facts about ci.metrics: Delta E 2000, ITP, FLIP, statistics and the compare guards."""

import numba  # noqa: F401  (before colour: colour-science + numba import trap)
import numpy as np
import pytest

import colour
from ci.metrics import (
    ImageMismatch,
    compare,
    delta_e_2000,
    delta_e_itp,
    flip,
    statistics,
)

H, W = 24, 32
N = H * W


def uniform(rgb, h=H, w=W):
    return np.broadcast_to(np.asarray(rgb, dtype=np.float32), (h, w, 3)).copy()


def random_image(seed=0, scale=1.0):
    return (np.random.default_rng(seed).random((H, W, 3)) * scale).astype(np.float32)


# --------------------------------------------------------------------------- #
# Delta E 2000
# --------------------------------------------------------------------------- #


# Sharma, Wu & Dalal (2005), "The CIEDE2000 Color-Difference Formula:
# Implementation Notes, Supplementary Test Data, and Mathematical Observations",
# Table 1, pairs 1, 7, 13, 17 and 34 (the last is near black).
SHARMA_2005 = [
    ((50.0000, 2.6772, -79.7751), (50.0000, 0.0000, -82.7485), 2.0425),
    ((50.0000, 0.0000, 0.0000), (50.0000, -1.0000, 2.0000), 2.3669),
    ((50.0000, 2.4900, -0.0010), (50.0000, -2.4900, 0.0009), 7.1792),
    ((50.0000, 2.5000, 0.0000), (73.0000, 25.0000, -18.0000), 27.1492),
    ((2.0776, 0.0795, -1.1350), (0.9033, -0.0636, -0.5514), 0.9082),
]


@pytest.mark.parametrize("lab1, lab2, expected", SHARMA_2005)
def test_colour_delta_e_2000_reproduces_sharma_2005(lab1, lab2, expected):
    assert colour.delta_E(np.array(lab1), np.array(lab2), method="CIE 2000") == pytest.approx(
        expected, abs=5e-5
    )


def test_black_against_white_is_100_so_lab_is_on_the_0_to_100_scale():
    de = delta_e_2000(uniform([0, 0, 0]), uniform([1, 1, 1]))
    assert de.shape == (H, W) and de.dtype == np.float64
    np.testing.assert_allclose(de, 100.0, atol=0.02)


def _lab_by_hand(rgb):
    """Linear sRGB -> D65 Lab from the IEC 61966-2-1 matrix and the CIE formula."""
    m = np.array(
        [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
    )
    xyz, white = m @ np.asarray(rgb, float), m @ np.ones(3)
    t = xyz / white
    f = np.where(t > (6 / 29) ** 3, np.cbrt(t), t / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.array([116 * f[1] - 16, 500 * (f[0] - f[1]), 200 * (f[1] - f[2])])


@pytest.mark.parametrize(
    "ref, test",
    [([0.2, 0.4, 0.6], [0.25, 0.35, 0.7]), ([0.02, 0.01, 0.005], [0.03, 0.01, 0.004])],
)
def test_uniform_shift_gives_the_delta_e_of_that_single_pair(ref, test):
    expected = colour.delta_E(_lab_by_hand(ref), _lab_by_hand(test), method="CIE 2000")
    c = compare(uniform(ref), uniform(test))
    np.testing.assert_allclose(c.de2000, expected, rtol=1e-3)
    assert c.stats["mean"] == pytest.approx(expected, rel=1e-3)
    assert c.stats["max"] == pytest.approx(expected, rel=1e-3)


def test_delta_e_2000_clips_at_display_white_after_exposure():
    assert delta_e_2000(uniform([1.0, 0.2, 0.1]), uniform([1.5, 0.2, 0.1])).max() == 0.0
    half = delta_e_2000(uniform([0.4, 0.2, 0.1]), uniform([0.6, 0.2, 0.1]))
    doubled = delta_e_2000(uniform([0.2, 0.1, 0.05]), uniform([0.3, 0.1, 0.05]), exposure=2.0)
    np.testing.assert_allclose(doubled, half, rtol=1e-12)


# --------------------------------------------------------------------------- #
# statistics and solid area
# --------------------------------------------------------------------------- #


def test_identical_images_give_all_zero_statistics():
    image = random_image(scale=2.0)  # values above 1, so ITP runs too
    c = compare(image, image.copy())
    assert c.problems == ()
    for key in ("mean", "median", "p95", "p99", "max", "over_1", "over_2_3", "over_5",
                "over_10", "solid_5", "solid_10", "flip_mean", "flip_max", "itp_mean",
                "itp_p99"):
        assert c.stats[key] == 0.0, key
    assert [c.stats[f"mean_ratio_{ch}"] for ch in "rgb"] == [1.0, 1.0, 1.0]


def test_over_fractions_count_pixels_strictly_above_each_threshold():
    de = np.zeros((10, 10))
    de.flat[:10] = 1.0  # exactly at the threshold: not over
    de.flat[10:20] = 2.0
    de.flat[20:30] = 4.0
    de.flat[30:40] = 7.0
    de.flat[40:50] = 12.0
    s = statistics(de)
    assert (s["over_1"], s["over_2_3"], s["over_5"], s["over_10"]) == (0.4, 0.3, 0.2, 0.1)


def test_an_isolated_bad_pixel_is_over_5_but_not_solid():
    de = np.zeros((H, W))
    de[10, 10] = 50.0
    s = statistics(de)
    assert s["over_5"] == 1 / N
    assert s["solid_5"] == 0.0 and s["solid_10"] == 0.0


def test_a_5x5_bad_block_is_solid_on_its_3x3_interior():
    de = np.zeros((H, W))
    de[8:13, 10:15] = 20.0
    s = statistics(de)
    assert s["over_5"] == 25 / N
    assert s["solid_5"] == 9 / N and s["solid_10"] == 9 / N


def test_solid_border_convention_is_edge_replication():
    # A 3x3 block in the corner: with the neighbourhood edge-replicated the
    # pixels of rows 0-1 x columns 0-1 see only bad pixels.
    de = np.zeros((H, W))
    de[0:3, 0:3] = 20.0
    assert statistics(de)["solid_5"] == 4 / N
    assert statistics(np.full((H, W), 20.0))["solid_5"] == 1.0


def test_excluded_nan_pixels_break_solidity_and_leave_the_denominator():
    de = np.full((H, W), 20.0)
    de[5, 5] = np.nan
    s = statistics(de)
    assert s["over_5"] == 1.0
    assert s["solid_5"] == (N - 9) / (N - 1)


def test_solid_threshold_is_per_level():
    de = np.zeros((H, W))
    de[5:10, 5:10] = 7.0  # solid over 5, not over 10
    s = statistics(de)
    assert s["solid_5"] == 9 / N and s["solid_10"] == 0.0


def test_compare_finds_a_wrong_colour_block_as_solid_area():
    ref = uniform([0.18, 0.18, 0.18])
    test = ref.copy()
    test[4:9, 6:11] = [0.8, 0.05, 0.05]
    c = compare(ref, test)
    assert c.stats["solid_5"] == 9 / N
    assert c.stats["over_5"] >= 25 / N


# --------------------------------------------------------------------------- #
# guards: non-finite pixels, black images, channels, shapes
# --------------------------------------------------------------------------- #


def test_a_nan_pixel_is_a_named_problem_and_does_not_spread():
    ref = random_image()
    test = ref.copy()
    test[3, 7, 1] = np.nan  # row 3, column 7 -> (x, y) = (7, 3)
    c = compare(ref, test)
    assert c.problems == ("NaN in test image at 1 pixels, first at (7, 3)",)
    numeric = {k: v for k, v in c.stats.items() if v is not None}
    assert all(np.isfinite(v) for v in numeric.values())
    # Apart from the NaN pixel the images are identical: nothing leaks into
    # the statistics, not even through FLIP's spatial filters.
    assert c.stats["max"] == 0.0 and c.stats["flip_max"] == 0.0
    assert np.isnan(c.de2000[3, 7]) and np.isnan(c.flip[3, 7])
    assert np.count_nonzero(np.isnan(c.de2000)) == 1
    assert c.stats["pixels"] == N - 1 and c.stats["invalid_pixels"] == 1


def test_inf_in_the_reference_reports_count_and_first_pixel_in_row_major_order():
    ref = random_image(scale=2.0)
    ref[5, 2] = np.inf
    ref[4, 20, 0] = -np.inf
    c = compare(ref, random_image(seed=1))
    assert c.problems == ("Inf in reference image at 2 pixels, first at (20, 4)",)
    assert np.isfinite(c.stats["mean"]) and np.isfinite(c.stats["itp_mean"])


def test_both_images_black_compare_as_identical():
    black = np.zeros((H, W, 3), np.float32)
    c = compare(black, black)
    assert c.problems == ()
    assert not np.isnan(c.flip).any() and not np.isnan(c.de2000).any()
    assert c.stats["mean"] == 0.0 and c.stats["flip_mean"] == 0.0
    assert c.stats["mean_ratio_g"] == 1.0


def test_one_black_image_is_a_large_error():
    c = compare(np.zeros((H, W, 3)), uniform([1, 1, 1]))
    assert c.problems == ()
    assert c.stats["mean"] == pytest.approx(100.0, abs=0.02)
    assert c.stats["solid_10"] == 1.0
    assert c.stats["flip_mean"] > 0.5
    assert c.stats["mean_ratio_r"] == float("inf")


@pytest.mark.parametrize("shape", [(H, W), (H, W, 1)])
def test_grayscale_arrays_are_promoted_to_rgb(shape):
    gray = np.random.default_rng(2).random((H, W))
    gray2 = np.clip(gray + 0.05, 0, 1)
    c = compare(gray.reshape(shape), gray2.reshape(shape))
    rgb = compare(np.repeat(gray[..., None], 3, 2), np.repeat(gray2[..., None], 3, 2))
    np.testing.assert_array_equal(c.de2000, rgb.de2000)
    np.testing.assert_array_equal(c.flip, rgb.flip)


def test_four_channel_input_is_rejected_with_its_shape():
    with pytest.raises(ValueError, match=r"test image must be .*\(24, 32, 4\)"):
        compare(np.zeros((H, W, 3)), np.zeros((H, W, 4)))


def test_shape_mismatch_raises_naming_both_shapes():
    with pytest.raises(ImageMismatch, match=r"\(24, 32, 3\).*\(32, 24, 3\)"):
        compare(np.zeros((H, W, 3)), np.zeros((W, H, 3)))
    assert issubclass(ImageMismatch, ValueError)


@pytest.mark.parametrize("exposure", [0.0, -1.0, float("nan")])
def test_exposure_must_be_positive(exposure):
    with pytest.raises(ValueError, match="exposure"):
        compare(np.zeros((H, W, 3)), np.zeros((H, W, 3)), exposure=exposure)


def test_channel_mean_ratio_reveals_a_global_scale():
    ref = random_image()
    c = compare(ref, ref * np.float32(1.1))
    for ch in "rgb":
        assert c.stats[f"mean_ratio_{ch}"] == pytest.approx(1.1, rel=1e-6)


# --------------------------------------------------------------------------- #
# FLIP
# --------------------------------------------------------------------------- #


def test_flip_of_identical_images_is_zero():
    image = random_image()
    per_pixel, mean = flip(image, image)
    assert per_pixel.shape == (H, W) and per_pixel.dtype == np.float32
    assert mean == 0.0 and per_pixel.max() == 0.0


def test_flip_of_different_images_is_positive():
    per_pixel, mean = flip(random_image(0), random_image(1))
    assert per_pixel.shape == (H, W)
    assert mean > 0.0 and per_pixel.min() >= 0.0 and per_pixel.max() <= 1.0
    assert mean == pytest.approx(float(per_pixel.mean()), rel=1e-4)


# --------------------------------------------------------------------------- #
# ITP
# --------------------------------------------------------------------------- #


def test_itp_is_skipped_when_nothing_exceeds_display_white():
    c = compare(random_image(0), random_image(1))
    assert c.itp is None
    assert c.stats["itp_mean"] is None and c.stats["itp_p99"] is None


def test_itp_runs_when_one_pixel_exceeds_1_after_exposure():
    ref, test = random_image(0), random_image(1)
    test[0, 0] = 1.5
    assert compare(ref, test).itp.shape == (H, W)
    assert compare(ref, test, exposure=0.5).itp is None


def test_itp_sees_a_difference_above_white_that_the_clip_hides():
    c = compare(uniform([2.0, 2.0, 2.0]), uniform([3.0, 3.0, 3.0]))
    assert c.stats["max"] == 0.0
    assert c.stats["itp_mean"] > 10.0


def test_itp_maps_scene_1_to_white_nits_through_pq():
    # For grey input I = PQ(luminance in cd/m2) and Ct = Cp = 0, so
    # Delta E ITP = 720 |PQ(1.01 * 100) - PQ(100)|.
    expected = 720 * abs(
        colour.models.eotf_inverse_ST2084(101.0) - colour.models.eotf_inverse_ST2084(100.0)
    )
    de = delta_e_itp(uniform([1.0, 1.0, 1.0]), uniform([1.01, 1.01, 1.01]), white_nits=100)
    np.testing.assert_allclose(de, expected, rtol=1e-4)
