"""Batch rendering, step 5: --tile-count/--tile-index render one tile with its data window, and
`whitted stitch` puts the tiles back bit-identical to a single render of the whole image."""


import numpy as np
import OpenImageIO as oiio
import pytest

from whitted.cli import EXIT_FAILED, EXIT_OK, EXIT_USAGE
from whitted.errors import UsageError
from whitted.tiles import WINDOW_ATTR, tile_path, tile_window

from cli_run import ANIM, SMALL, run as _run


def _native(path):
    """The file's pixels in its own format (no conversion), and its spec."""
    buf = oiio.ImageBuf(str(path))
    assert buf.read(force=True), buf.geterror()
    return buf.get_pixels(buf.spec().format), buf.spec()


@pytest.mark.parametrize("w,h,nx,ny", [(32, 24, 2, 2), (33, 25, 4, 3), (7, 5, 7, 1), (10, 10, 1, 3)])
def test_tiles_cover_the_image_once(w, h, nx, ny):
    count = np.zeros((h, w), dtype=int)
    for i in range(nx * ny):
        t = tile_window(w, h, nx, ny, i)
        assert t.x1 > t.x0 and t.y1 > t.y0
        count[t.y0:t.y1, t.x0:t.x1] += 1
    assert (count == 1).all()
    t0 = tile_window(w, h, nx, ny, 0)
    assert (t0.x0, t0.y0) == (0, 0)                                      # 0 is the top-left tile


def test_tile_geometry_errors():
    with pytest.raises(UsageError, match="outside 0..3"):
        tile_window(32, 24, 2, 2, 4)
    with pytest.raises(UsageError, match="more tiles than pixels"):
        tile_window(4, 4, 5, 1, 0)


def test_tile_names():
    t = tile_window(32, 24, 2, 2, 3)
    assert tile_path("out/a.0001.exr", t, "_tile%d") == "out/a.0001_tile3.exr"
    assert tile_path("out/a.0001.exr", t, ".t%02d") == "out/a.0001.t03.exr"
    assert tile_path("out/a_{tile}.0001.exr", t, "_tile%d") == "out/a_3.0001.exr"


@pytest.mark.parametrize("ext,nx,ny", [(".exr", 2, 2), (".exr", 3, 2), (".png", 1, 3)])
def test_stitched_tiles_are_identical_to_a_full_render(tmp_path, capsys, ext, nx, ny):
    full = tmp_path / f"full{ext}"
    assert _run(["render", ANIM, "-o", full, "--frame", "2", *SMALL], capsys)[0] == EXIT_OK
    tiles = []
    for i in range(nx * ny):
        code, text = _run(["render", ANIM, "-o", tmp_path / f"t{ext}", "--frame", "2", *SMALL,
                           "--tile-count", nx, ny, "--tile-index", i], capsys)
        assert code == EXIT_OK, text
        tiles.append(tmp_path / f"t_tile{i}{ext}")
        assert f"tile {i}" in text and str(tiles[-1]) in text
    pixels, spec = _native(tiles[-1])
    t = tile_window(32, 24, nx, ny, nx * ny - 1)
    assert spec.get_string_attribute(WINDOW_ATTR) == f"{t.x0} {t.y0} {t.x1} {t.y1} 32 24"
    assert (spec.width, spec.height) == (t.x1 - t.x0, t.y1 - t.y0)
    if ext == ".exr":   # the EXR data window sits in the full display window
        assert (spec.x, spec.y, spec.full_width, spec.full_height) == (t.x0, t.y0, 32, 24)
    out = tmp_path / f"stitched{ext}"
    code, text = _run(["stitch", *reversed(tiles), "-o", out], capsys)
    assert code == EXIT_OK, text
    a, sa = _native(full)
    b, sb = _native(out)
    assert sa.format == sb.format and a.dtype == b.dtype and a.shape == b.shape
    assert a.tobytes() == b.tobytes()                      # bit-identical
    assert (sb.x, sb.y, sb.width, sb.height) == (0, 0, 32, 24)
    assert not sb.get_string_attribute(WINDOW_ATTR)


def test_tiles_of_a_frame_range(tmp_path, capsys):
    code, text = _run(["render", ANIM, "-o", tmp_path / "a.####.exr", "--frames", "1:2", *SMALL,
                       "--tile-count", "1", "2", "--tile-index", "1"], capsys)
    assert code == EXIT_OK, text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.0001_tile1.exr", "a.0002_tile1.exr"]


def test_stitch_errors(tmp_path, capsys):
    for i in range(2):
        _run(["render", ANIM, "-o", tmp_path / "t.exr", *SMALL, "--tile-count", "2", "1", "--tile-index", i],
             capsys)
    t0, t1 = tmp_path / "t_tile0.exr", tmp_path / "t_tile1.exr"
    code, text = _run(["stitch", t0, "-o", tmp_path / "o.exr"], capsys)
    assert code == EXIT_FAILED and "do not cover" in text
    code, text = _run(["stitch", t0, t0, t1, "-o", tmp_path / "o.exr"], capsys)
    assert code == EXIT_FAILED and "overlap" in text
    _run(["render", ANIM, "-o", tmp_path / "whole.exr", *SMALL], capsys)
    code, text = _run(["stitch", tmp_path / "whole.exr", "-o", tmp_path / "o.exr"], capsys)
    assert code == EXIT_FAILED and "not a Whitted tile" in text and "whole.exr" in text
    code, text = _run(["stitch", t0, t1, "-o", tmp_path / "o.png"], capsys)
    assert code == EXIT_USAGE and "format" in text
    code, text = _run(["stitch", t0, t1, "-o", tmp_path / "missing" / "o.exr"], capsys)
    assert code == EXIT_USAGE and "does not exist" in text
    assert not (tmp_path / "o.exr").exists() and not (tmp_path / "o.png").exists()
