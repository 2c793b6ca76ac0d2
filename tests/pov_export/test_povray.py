"""pov_export.povray: errors with one clear message, timeouts, the file-I/O sandbox, sampling."""

import os
from pathlib import Path

import numpy as np
import pytest

import pov_export.povray as povray
import povscenes
from pov_export import (PovrayNotFound, PovrayParseError, PovrayTimeout, render_povray)
from pov_export.povray import box_downsample, run_sdl
from pov_export.sandbox import UNCONFINED_NOTE, landlock_abi
from povtest import needs_povray
from tracer.builder import SceneBuilder, look_at_camera
from tracer.scene import Settings

MINIMAL = """#version 3.7;
global_settings { assumed_gamma 1.0 }
camera { orthographic location <0, 0, 5> direction <0, 0, -1> right <4, 0, 0> up <0, 3, 0> }
sphere { <0, 0, 0>, 1 pigment { rgb 1 } finish { ambient 0 diffuse 0 emission 1 } }
"""


def test_povray_missing_says_how_to_install(monkeypatch, tmp_path):
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(PovrayNotFound, match="apt-get install povray"):
        render_povray(povscenes.oblique_camera())


def test_box_downsample_is_the_block_mean():
    img = np.arange(4 * 6 * 3, dtype=np.float32).reshape(4, 6, 3)
    out = box_downsample(img, 2)
    assert out.shape == (2, 3, 3) and out.dtype == np.float32
    np.testing.assert_allclose(out[1, 2], img[2:4, 4:6].reshape(-1, 3).mean(axis=0))


@needs_povray
def test_parse_error_names_line_and_text(tmp_path):
    broken = MINIMAL.replace("sphere {", "sphere { oops")
    with pytest.raises(PovrayParseError) as info:
        run_sdl(broken, 16, 12, workdir=tmp_path)
    assert info.value.line == 4
    assert "line 4" in str(info.value) and "sphere { oops" in str(info.value)
    assert list(tmp_path.iterdir()) == []


@needs_povray
def test_parse_error_through_render_povray(monkeypatch, tmp_path):
    real = povray.scene_to_sdl
    monkeypatch.setattr(povray, "scene_to_sdl", lambda scene: real(scene) + "sphere { <0,0,0> 1 bogus }\n")
    keep = tmp_path / "kept.pov"
    with pytest.raises(PovrayParseError, match=r"line \d+") as info:
        render_povray(povscenes.oblique_camera(), workdir=tmp_path, keep_sdl=keep)
    assert keep.read_text().splitlines()[info.value.line - 1].startswith("sphere { <0,0,0> 1 bogus")
    assert [p.name for p in tmp_path.iterdir()] == ["kept.pov"]  # the whole SDL, nothing half-written


def _processes_mentioning(text: str) -> list[int]:
    pids = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and text in (entry / "cmdline").read_bytes().decode(errors="replace"):
                pids.append(int(entry.name))
        except OSError:
            continue
    return pids


@needs_povray
def test_timeout_kills_povray_and_leaves_nothing(tmp_path):
    b = SceneBuilder()
    glass = b.material("glass", opacity=0.1, roughness=0.0)
    for k in range(30):
        b.sphere((k % 6 - 2.5, k // 6 - 2.5, 0), 0.45, material=glass)
    b.point_light((0, 0, 9), radiance=(50, 50, 50))
    # A binary ray tree 20 levels deep: about 30 s in POV-Ray (measured), killed after 1 s.
    scene = b.build(look_at_camera((0, 0, 9), (0, 0, 0)), Settings(width=160, height=120, max_depth=20))
    with pytest.raises(PovrayTimeout, match=r"within 1 s"):
        render_povray(scene, timeout=1, workdir=tmp_path, threads=1)
    assert list(tmp_path.iterdir()) == []
    assert _processes_mentioning(str(tmp_path)) == []


@needs_povray
@pytest.mark.skipif(landlock_abi() < 1, reason="Linux Landlock is unavailable: POV-Ray runs unconfined here")
@pytest.mark.parametrize("directive", ['#fopen F "{outside}" write', '#fopen F "/etc/passwd" read',
                                       '#include "{outside_read}"'])
def test_file_io_outside_the_run_directory_is_refused(tmp_path, directive):
    outside, outside_read = tmp_path / "escaped.txt", tmp_path / "secret.inc"
    outside_read.write_text("#declare Secret = 1;\n")
    run_parent = tmp_path / "runs"
    run_parent.mkdir()
    sdl = directive.format(outside=outside, outside_read=outside_read) + "\n" + MINIMAL
    with pytest.raises(PovrayParseError, match="[Cc]annot open"):
        run_sdl(sdl, 16, 12, workdir=run_parent)
    assert not outside.exists()


@needs_povray
def test_file_io_inside_the_run_directory_works(tmp_path):
    sdl = '#fopen F "inside.txt" write\n#write (F, "ok")\n#fclose F\n' + MINIMAL
    image, trace_seconds, wall, command, log = run_sdl(sdl, 16, 12, workdir=tmp_path)
    assert image.shape == (12, 16, 3) and image.max() == pytest.approx(1.0)
    assert trace_seconds is not None and (landlock_abi() < 1) == (UNCONFINED_NOTE in log)
    assert command[1:4] == ("+Iscene.pov", "+Oout.exr", "+FE") and "-A" in command


@needs_povray
def test_spp_renders_larger_and_downsamples():
    b = SceneBuilder()
    glow = b.material("glow", diffuse=(1, 1, 1), emissive=(1, 1, 1))
    b.box((0.5, 5, 1), material=glow)  # a bright band covering x in [-0.5, 0.5]
    cam = look_at_camera((0.1, 0, 5), (0.1, 0, 0), projection=1, h_aperture=4.0, v_aperture=3.0)
    result = render_povray(b.build(cam, Settings(width=8, height=6, spp=16)), threads=1)
    # pixel 3 spans x in [-0.5, 0] + 0.1 shift: its sub-pixel centres at x0 = (3 + (i + 0.5)/4)/8 - 0.5
    xs = np.array([0.1 + ((3 + (i + 0.5) / 4) / 8 - 0.5) * 4.0 for i in range(4)])
    assert result.image.shape == (6, 8, 3)
    assert result.image[2, 3, 0] == pytest.approx(np.mean(np.abs(xs) <= 0.5), abs=1e-3)
    assert "+W32" in result.command and "+H24" in result.command


@needs_povray
def test_threads_option_reaches_povray():
    result = render_povray(povscenes.oblique_camera(), threads=1)
    assert "+WT1" in result.command and "using 1 thread" in result.log


def test_environment_does_not_leak(monkeypatch):
    monkeypatch.setenv("POVINI", "/etc/povray/3.7/povray.ini")
    captured = {}

    class FakePopen:
        def __init__(self, args, cwd, env, **kw):
            captured.update(args=args, cwd=cwd, env=env)
            self.pid, self.returncode = os.getpid(), 0

        def communicate(self, timeout=None):
            return b"", b""

    monkeypatch.setattr(povray.subprocess, "Popen", FakePopen)
    log, _ = povray._run(("povray", "+Ix.pov"), "/tmp/run-dir", 5)
    env = captured["env"]
    assert env["HOME"] == "/tmp/run-dir" and env["POVINI"] == "/tmp/run-dir/povray.ini"
    assert captured["args"][2].endswith("sandbox.py") and captured["args"][3:5] == ["--rw", "/tmp/run-dir"]
