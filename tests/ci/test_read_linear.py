"""Facts about ci.images.read_linear: linear EXR as is, sRGB files decoded, clear errors."""

import numpy as np
import OpenImageIO as oiio
import pytest

from ci.heatmap import encode_srgb
from ci.images import ImageReadError, read_linear


def write(path, pixels, fmt, colorspace=None):
    """Write an (H, W, C) array with OIIO in pixel format ``fmt``."""
    h, w, c = pixels.shape
    spec = oiio.ImageSpec(w, h, c, fmt)
    if colorspace:
        spec.attribute("oiio:ColorSpace", colorspace)
    out = oiio.ImageOutput.create(str(path))
    assert out.open(str(path), spec), out.geterror()
    assert out.write_image(pixels)
    out.close()


def srgb_decode(v):
    return ((v + 0.055) / 1.055) ** 2.4


def test_exr_round_trip_is_exact(tmp_path):
    pixels = (np.random.default_rng(0).random((12, 16, 3)) * 4 - 0.5).astype(np.float32)
    path = tmp_path / "render.exr"
    write(path, pixels, oiio.FLOAT)
    read = read_linear(path)
    assert read.dtype == np.float32 and read.shape == (12, 16, 3)
    np.testing.assert_array_equal(read, pixels)


def test_exr_alpha_is_dropped(tmp_path):
    pixels = np.random.default_rng(1).random((6, 8, 4)).astype(np.float32)
    pixels[..., 3] = 1.0
    write(tmp_path / "rgba.exr", pixels, oiio.HALF)
    read = read_linear(tmp_path / "rgba.exr")
    assert read.shape == (6, 8, 3)
    np.testing.assert_allclose(read, pixels[..., :3], rtol=1e-3)


def test_png_188_reads_back_as_linear_one_half(tmp_path):
    write(tmp_path / "grey.png", np.full((4, 5, 3), 188, np.uint8), oiio.UINT8)
    read = read_linear(tmp_path / "grey.png")
    np.testing.assert_allclose(read, srgb_decode(188 / 255), atol=1e-5)
    np.testing.assert_allclose(read, 0.5, atol=3e-3)


def test_grayscale_png_becomes_three_channels(tmp_path):
    write(tmp_path / "y.png", np.full((4, 5, 1), 188, np.uint8), oiio.UINT8)
    read = read_linear(tmp_path / "y.png")
    assert read.shape == (4, 5, 3)
    np.testing.assert_allclose(read, srgb_decode(188 / 255), atol=1e-5)


def test_a_float_file_tagged_srgb_is_decoded(tmp_path):
    write(tmp_path / "tagged.exr", np.full((2, 3, 3), 188 / 255, np.float32), oiio.FLOAT,
          colorspace="srgb_rec709_scene")
    np.testing.assert_allclose(read_linear(tmp_path / "tagged.exr"), srgb_decode(188 / 255),
                               atol=1e-5)


def test_an_untagged_integer_file_is_taken_as_srgb(tmp_path):
    write(tmp_path / "untagged.tif", np.full((2, 3, 3), 188, np.uint8), oiio.UINT8)
    np.testing.assert_allclose(read_linear(tmp_path / "untagged.tif"), srgb_decode(188 / 255),
                               atol=1e-5)


def test_encode_srgb_then_read_linear_round_trips_within_8_bits(tmp_path):
    linear = np.random.default_rng(2).random((10, 10, 3))
    write(tmp_path / "preview.png", encode_srgb(linear), oiio.UINT8)
    read = read_linear(tmp_path / "preview.png")
    # Half an 8-bit step of the sRGB curve is at most ~0.0045 in linear (near white).
    np.testing.assert_allclose(read, linear, atol=5e-3)


def test_missing_file_names_the_file(tmp_path):
    with pytest.raises(ImageReadError, match="nothere.exr"):
        read_linear(tmp_path / "nothere.exr")


def test_unreadable_file_names_the_file(tmp_path):
    (tmp_path / "broken.exr").write_text("not an image")
    with pytest.raises(ImageReadError, match="broken.exr.*cannot read"):
        read_linear(tmp_path / "broken.exr")
    assert issubclass(ImageReadError, OSError)
