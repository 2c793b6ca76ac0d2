"""The command line: what a user sees, the exit codes, and that bad input leaves no partial file."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tracer.image import read_image
from whitted.cli import EXIT_FAILED, EXIT_OK, EXIT_USAGE, main

from cli_run import SMALL, run as _run

ROOT = Path(__file__).resolve().parents[2]
SCENES = ROOT / "scenes"

STAGE = """#usda 1.0
(
    upAxis = "Y"
)
def Camera "Camera"
{
    double3 xformOp:translate = (0, 0, 10)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
def Sphere "Ball"
{
    double radius = 2
}
def SphereLight "Light"
{
    float inputs:intensity = 200
    double3 xformOp:translate = (3, 4, 8)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
"""


@pytest.fixture
def stage(tmp_path):
    path = tmp_path / "ball.usda"
    path.write_text(STAGE)
    return path


def test_render_writes_exr_and_png_and_reports(stage, tmp_path, capsys):
    exr, png = tmp_path / "o.exr", tmp_path / "o.png"
    code, text = _run(["render", stage, "-o", exr, "-o", png, *SMALL], capsys)
    assert code == EXIT_OK, text
    img = read_image(exr)
    assert img.shape == (24, 32, 3)
    assert img[12, 16].max() > 0.0           # the ball is in the middle
    assert img[0, 0].max() == 0.0            # black background in the corner
    assert png.exists()
    for expected in ("effects:", "jit", "trace", "M rays/s", f"wrote {exr}"):
        assert expected in text


def test_missing_scene_file(tmp_path, capsys):
    out = tmp_path / "o.exr"
    code, text = _run(["render", tmp_path / "nope.usda", "-o", out, *SMALL], capsys)
    assert code == EXIT_FAILED
    assert "nope.usda" in text and text.count("error:") == 1
    assert not out.exists()


def test_unreadable_stage(tmp_path, capsys):
    bad = tmp_path / "broken.usda"
    bad.write_text("#usda 1.0\ndef Sphere \"A\" {\n  double radius = \n")
    out = tmp_path / "o.exr"
    code, text = _run(["render", bad, "-o", out, *SMALL], capsys)
    assert code == EXIT_FAILED
    assert "broken.usda" in text
    assert not out.exists()


def test_camera_that_does_not_exist(stage, tmp_path, capsys):
    out = tmp_path / "o.exr"
    code, text = _run(["render", stage, "-o", out, "--camera", "/NoSuchCam", *SMALL], capsys)
    assert code == EXIT_FAILED
    assert "/NoSuchCam" in text
    assert not out.exists()


def test_output_directory_that_does_not_exist(stage, tmp_path, capsys):
    out = tmp_path / "missing" / "o.exr"
    code, text = _run(["render", stage, "-o", out, *SMALL], capsys)
    assert code == EXIT_USAGE
    assert "does not exist" in text and str(out.parent) in text
    assert not out.parent.exists()


@pytest.mark.parametrize("argv,message", [
    (["--spp", "5"], "perfect square"),
    (["--res", "0", "10"], "must be positive"),
    (["--max-depth", "-1"], "must be >= 0"),
])
def test_bad_options_are_usage_errors(stage, tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as exc:
        main(["render", str(stage), "-o", str(tmp_path / "o.exr"), *argv])
    assert exc.value.code == EXIT_USAGE
    assert message in capsys.readouterr().err
    assert list(tmp_path.glob("o.*")) == []


def test_unsupported_output_format(stage, tmp_path, capsys):
    code, text = _run(["render", stage, "-o", tmp_path / "o.gif2", *SMALL], capsys)
    assert code == EXIT_USAGE and "unsupported output format" in text


def test_depth_zero_reports_reflection_skipped(tmp_path, capsys):
    out = tmp_path / "w.exr"
    code, text = _run(["render", SCENES / "whitted.usda", "-o", out, "--max-depth", "0", *SMALL], capsys)
    assert code == EXIT_OK, text
    assert "skipped depth" in text


def test_console_script_help_and_exit_code(tmp_path):
    exe = Path(sys.executable).with_name("whitted")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "whitted.cli"]
    help_text = subprocess.run(cmd + ["render", "--help"], capture_output=True, text=True, check=True).stdout
    for flag in ("--res", "--spp", "--max-depth", "--camera", "--frame", "--threads", "--engine"):
        assert flag in help_text
    r = subprocess.run(cmd + ["render", str(tmp_path / "x.usda"), "-o", str(tmp_path / "o.exr")],
                       capture_output=True, text=True)
    assert r.returncode == EXIT_FAILED and "x.usda" in r.stderr


@pytest.mark.povray
@pytest.mark.skipif(subprocess.run(["which", "povray"], capture_output=True).returncode != 0,
                    reason="povray is not installed (apt-get install povray)")
def test_povray_engine_gets_the_adaptive_options(tmp_path, capsys, monkeypatch):
    import pov_export.povray as povray
    calls = []
    real = povray.render_povray

    def spy(scene, **kw):
        calls.append(kw.get("antialias"))
        return real(scene, **kw)

    monkeypatch.setattr(povray, "render_povray", spy)
    out = tmp_path / "pov.exr"
    code, text = _run(["render", SCENES / "whitted.usda", "-o", out, "--engine", "povray", "--aa", "adaptive",
                       "--aa-threshold", "0.2", "--aa-depth", "1", *SMALL], capsys)
    assert code == EXIT_OK, text
    assert calls == [("+AM2", "+A0.2", "+R2", "-J", "Antialias_Gamma=2.5")]
    assert read_image(out).shape == (24, 32, 3)
