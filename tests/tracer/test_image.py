"""Image output: linear EXR with metadata, sRGB display files, atomic writes."""

import os

import numpy as np
import OpenImageIO as oiio
import pytest

from tracer import image
from tracer.image import ImageError, read_image, write_image


def _ramp():
    img = np.zeros((4, 5, 3))
    img[..., 0] = np.linspace(0.0, 2.0, 5)[None, :]
    img[..., 1] = 0.5
    img[..., 2] = 0.125
    return img


def test_exr_is_linear_half_with_metadata(tmp_path):
    path = write_image(tmp_path / "a.exr", _ramp(), {"Software": "whitted test", "whitted:spp": 4})
    buf = oiio.ImageBuf(str(path))
    spec = buf.spec()
    assert spec.format == oiio.HALF
    assert spec.get_string_attribute("oiio:ColorSpace") in ("lin_rec709_scene", "lin_rec709")
    assert spec.get_string_attribute("Software") == "whitted test"
    assert spec.get_int_attribute("whitted:spp") == 4
    back = read_image(path)
    assert np.allclose(back, _ramp(), rtol=2 ** -11)   # half precision; values above 1 kept


@pytest.mark.parametrize("window", [None, (2, 1, 9, 6)])
def test_exr_bytes_are_those_openimageio_writes_for_its_colour_space_name(tmp_path, window):
    """write_image names the colour space without OIIO's colour configuration (image.EXR_INTEROP_ID):
    the file is byte for byte the one OIIO writes when given oiio:ColorSpace, a frame and a tile."""
    stamp = {"DateTime": "2026:01:01 00:00:00", "Software": "whitted test"}
    ours = write_image(tmp_path / "ours.exr", _ramp(), stamp, window=window)
    buf = image._to_buffer(_ramp(), window)
    for key, value in {"oiio:ColorSpace": image.LINEAR, **stamp}.items():
        buf.specmod().attribute(key, value)
    buf.set_write_format(oiio.HALF)
    assert buf.write(str(tmp_path / "oiio.exr"))
    assert ours.read_bytes() == (tmp_path / "oiio.exr").read_bytes()


def test_png_is_srgb_encoded_and_clipped(tmp_path):
    path = write_image(tmp_path / "a.png", _ramp())
    px = oiio.ImageBuf(str(path)).get_pixels(oiio.UINT8)
    assert px[0, 0, 1] == 188          # linear 0.5 -> sRGB 188/255
    assert px[0, -1, 0] == 255         # 2.0 clipped
    assert px[0, 0, 0] == 0


def test_write_refuses_missing_directory_and_unknown_format(tmp_path):
    with pytest.raises(ImageError, match="does not exist"):
        write_image(tmp_path / "nope" / "a.exr", _ramp())
    with pytest.raises(ImageError, match="unsupported image format"):
        write_image(tmp_path / "a.xyz", _ramp())
    assert list(tmp_path.iterdir()) == []


def test_failed_write_leaves_nothing_behind(tmp_path, monkeypatch):
    target = tmp_path / "a.exr"
    target.write_bytes(b"previous frame")

    def failing_write(self, *args, **kw):
        return False
    monkeypatch.setattr(oiio.ImageBuf, "write", failing_write)
    with pytest.raises(ImageError):
        write_image(target, _ramp())
    assert target.read_bytes() == b"previous frame"            # untouched
    assert sorted(os.listdir(tmp_path)) == ["a.exr"]           # no temp file left


def test_read_missing_file_names_it(tmp_path):
    with pytest.raises(ImageError, match="missing.exr"):
        read_image(tmp_path / "missing.exr")


def test_nan_never_reaches_a_display_image():
    enc = image.encode_display(np.full((2, 2, 3), np.nan))
    assert np.all(enc == 0.0)


def test_an_atomic_write_removes_what_a_killed_writer_of_the_same_file_left(tmp_path):
    from tracer.atomic import write_bytes_atomic
    stale = tmp_path / ".frame.0001.exr.abcd1234.exr"      # mkstemp's name for frame.0001.exr
    stale.write_bytes(b"half a frame")
    other = tmp_path / ".frame.0002.exr.abcd1234.exr"      # another frame's: not ours to remove
    other.write_bytes(b"busy")
    write_bytes_atomic(tmp_path / "frame.0001.exr", b"whole")
    assert sorted(p.name for p in tmp_path.iterdir()) == [".frame.0002.exr.abcd1234.exr", "frame.0001.exr"]
    assert (tmp_path / "frame.0001.exr").read_bytes() == b"whole"
