"""Batch rendering, step 1: frame specs (against OpenUSD's own parser), output templates, usage
errors before anything renders, several scenes and directories, and animation read at each frame."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pxr import UsdUtils

from tracer.image import read_image
from usd_io import load_scene
from usd_io.framespec import FrameSpecError, husk_frames, parse_frame_spec
from whitted.cli import EXIT_OK, EXIT_USAGE
from whitted.errors import UsageError
from whitted.outputs import Template

from cli_run import ANIM, SMALL, run as _run


# -- frame specs ---------------------------------------------------------------------------------

@pytest.mark.parametrize("spec", ["123", "101:105", "105:101", "101:109x2", "101:110x2", "101:104x0.5",
                                  "1:2x0.5", "-3:-1", "5:1x-1", "1.5", "1e1"])
def test_frame_spec_matches_usdutils(spec):
    expected = [t.GetValue() for t in UsdUtils.TimeCodeRange.CreateFromFrameSpec(spec)]
    assert parse_frame_spec(spec) == expected


def test_comma_list_is_the_parts_in_order():
    parts = ["1:3", "10", "20:30x5", "2"]
    expected = [t.GetValue() for p in parts for t in UsdUtils.TimeCodeRange.CreateFromFrameSpec(p)]
    assert parse_frame_spec(",".join(parts)) == expected == [1, 2, 3, 10, 20, 25, 30, 2]


@pytest.mark.parametrize("spec,message", [
    ("1:", "expected START[:END[xSTRIDE]]"),        # usd-core 26.11 segfaults on this one
    ("abc", "expected START[:END[xSTRIDE]]"),
    ("1:5x0", "stride cannot be zero"),
    ("1:5x-1", "negative stride"),
    ("1,,2", "expected START"),
    ("inf", "expected START"),
    ("1:1e9", "more than 100,000 frames"),
])
def test_bad_frame_specs(spec, message):
    with pytest.raises(FrameSpecError) as exc:
        parse_frame_spec(spec)
    assert message in str(exc.value)


def test_husk_frames():
    assert husk_frames(1001, 3, 2) == [1001, 1003, 1005]
    assert husk_frames(1, 3, 0.5) == [1, 1.5, 2]
    with pytest.raises(FrameSpecError, match="at least 1"):
        husk_frames(1, 0)
    with pytest.raises(FrameSpecError, match="non-zero"):
        husk_frames(1, 3, 0)


# -- templates -----------------------------------------------------------------------------------

@pytest.mark.parametrize("text,frame,expected", [
    ("out/a.####.exr", 12, "out/a.0012.exr"),
    ("out/a.#.exr", 12, "out/a.12.exr"),
    ("out/a.######.exr", 1001, "out/a.001001.exr"),
    ("out/a.####.exr", 1.5, "out/a.0001.5.exr"),       # a fraction is never dropped
    ("out/a.####.##.exr", 1.5, "out/a.0001.50.exr"),
    ("out/a.$F4.exr", 7, "out/a.0007.exr"),
    ("out/a.$F.exr", 7, "out/a.7.exr"),
    ("out/a.$F.exr", 1.25, "out/a.1.25.exr"),
    ("out/a.$F4.exr", -3, "out/a.-003.exr"),
    ("out/{stem}.####.exr", 2, "out/shot.0002.exr"),
    ("out/still.exr", 2, "out/still.exr"),
])
def test_template_expansion(text, frame, expected):
    assert Template(text).expand(frame, "shot") == expected


def test_template_errors():
    with pytest.raises(UsageError, match="more than one frame placeholder"):
        Template("a.####.$F4.exr")
    with pytest.raises(UsageError, match="needs 2 decimal places, the placeholder has 1"):
        Template("a.####.#.exr").expand(1.25)
    assert not Template("a.exr").has_frame and Template("a.$F.exr").has_frame


# -- usage errors: exit 2, the message, nothing written --------------------------------------------

@pytest.mark.parametrize("argv,message", [
    (["--frames", "1:3", "-o", "{d}/still.exr"], "has no frame placeholder and 3 frames are asked for"),
    (["-f", "1", "-n", "2", "-o", "{d}/still.exr"], "has no frame placeholder and 2 frames"),
    (["--frames", "1:3", "-f", "2", "-o", "{d}/a.####.exr"], "are exclusive"),
    (["--frames", "1:", "-o", "{d}/a.####.exr"], "bad frame spec '1:'"),
    (["--frames", "1:5x0", "-o", "{d}/a.####.exr"], "stride cannot be zero"),
    (["--frames", "1:2", "-o", "{d}/nodir/a.####.exr"], "does not exist"),
    (["--frames", "1:2x0.25", "-o", "{d}/a.####.#.exr"], "decimal places"),
    (["--frames", "1:2", "-o", "{d}/a.####.gif"], "unsupported output format"),
    (["--tile-index", "1", "-o", "{d}/a.exr"], "--tile-index needs --tile-count"),
    (["--tile-count", "2", "2", "--tile-index", "4", "-o", "{d}/a.exr"], "outside 0..3"),
])
def test_usage_errors_before_anything_renders(tmp_path, capsys, argv, message):
    argv = [a.replace("{d}", str(tmp_path)) for a in argv]
    code, text = _run(["render", ANIM, *argv, *SMALL], capsys)
    assert code == EXIT_USAGE, text
    assert message in text and "error:" in text
    assert ": done in" not in text                  # no frame was rendered
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_two_scenes_one_output_is_a_usage_error(tmp_path, capsys):
    other = tmp_path / "other.usda"
    other.write_text(ANIM.read_text())
    code, text = _run(["render", ANIM, other, "-o", tmp_path / "x.####.exr", *SMALL], capsys)
    assert code == EXIT_USAGE and "written by two renders" in text and "{stem} for scenes" in text
    assert not list(tmp_path.glob("*.exr"))


def test_empty_directory_is_a_usage_error(tmp_path, capsys):
    (tmp_path / "shots").mkdir()
    code, text = _run(["render", tmp_path / "shots", "-o", tmp_path / "{stem}.exr"], capsys)
    assert code == EXIT_USAGE and "no .usd, .usda, .usdc or .usdz file" in text


# -- rendering frames and scenes -------------------------------------------------------------------

def test_frame_range_writes_one_file_per_frame(tmp_path, capsys):
    code, text = _run(["render", ANIM, "-o", tmp_path / "a.####.exr", "--frames", "1:3x2,2", *SMALL], capsys)
    assert code == EXIT_OK, text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.0001.exr", "a.0002.exr", "a.0003.exr"]
    for frame in (1, 3, 2):
        assert f"frame {frame} anim.usda: done in" in text and f"a.{frame:04d}.exr" in text
    # the ball moves and changes colour: frames differ, and frame 2 lies between 1 and 3
    f1, f2, f3 = (read_image(tmp_path / f"a.{f:04d}.exr") for f in (1, 2, 3))
    assert not np.array_equal(f1, f3)
    assert f1[..., 0].sum() > f3[..., 0].sum() and f3[..., 2].sum() > f1[..., 2].sum()


def test_husk_style_frames_and_fractional_names(tmp_path, capsys):
    code, text = _run(["render", ANIM, "-o", tmp_path / "a.$F4.exr", "-f", "1", "-n", "3", "-i", "0.5",
                       *SMALL], capsys)
    assert code == EXIT_OK, text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.0001.5.exr", "a.0001.exr", "a.0002.exr"]


def test_several_scenes_and_a_directory(tmp_path, capsys):
    shots = tmp_path / "shots"
    shots.mkdir()
    for name in ("b.usda", "a.usda"):
        (shots / name).write_text(ANIM.read_text())
    (shots / "notes.txt").write_text("not a stage")
    out = tmp_path / "out"
    out.mkdir()
    code, text = _run(["render", shots, ANIM, "-o", out / "{stem}.####.exr", "--frames", "1", *SMALL], capsys)
    assert code == EXIT_OK, text
    assert sorted(p.name for p in out.iterdir()) == ["a.0001.exr", "anim.0001.exr", "b.0001.exr"]
    assert text.index("a.usda") < text.index("b.usda") < text.index("anim.usda")   # sorted, then in order


def test_console_script_frames(tmp_path):
    r = subprocess.run([sys.executable, "-m", "whitted.cli", "render", str(ANIM), "-o",
                        str(tmp_path / "a.####.png"), "--frames", "2:3", *SMALL, "--progress", "none"],
                       capture_output=True, text=True, cwd=Path(__file__).resolve().parents[2])
    assert r.returncode == EXIT_OK, r.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.0002.png", "a.0003.png"]


# -- animation is read at the frame, for every kind the reader supports ----------------------------

def test_each_animated_kind_is_read_at_the_frame():
    values = {}
    for frame in (1, 2, 3):
        s = load_scene(ANIM, frame=frame).scene
        values[frame] = (s.shapes.xform[0][:3, 3].copy(), s.camera.focal_length, s.lights.radiance[0].copy(),
                         s.materials.diffuse[0].copy())
    xform, focal, light, colour = zip(*(values[f] for f in (1, 2, 3)))
    np.testing.assert_allclose(xform, [[0, 0, 0], [0.5, 0, 0], [1, 0, 0]])      # transform
    np.testing.assert_allclose(focal, [5.0, 6.0, 7.0])                          # camera (tenths of a unit)
    np.testing.assert_allclose([l[0] for l in light], [100, 200, 300])          # light intensity
    np.testing.assert_allclose(colour, [[1, 0, 0], [0.5, 0, 0.5], [0, 0, 1]])   # material diffuseColor


def test_an_open_stage_converts_like_a_fresh_one():
    from usd_io.report import Report
    from usd_io.stage import open_stage
    stage = open_stage(ANIM, Report())
    for frame in (3, 1, 2):
        a = load_scene(ANIM, frame=frame, stage=stage).scene
        b = load_scene(ANIM, frame=frame).scene
        np.testing.assert_array_equal(a.shapes.xform, b.shapes.xform)
        np.testing.assert_array_equal(a.materials.diffuse, b.materials.diffuse)
        assert a.camera.focal_length == b.camera.focal_length
        np.testing.assert_array_equal(a.lights.radiance, b.lights.radiance)
