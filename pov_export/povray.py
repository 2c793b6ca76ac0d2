"""Render a scene with POV-Ray: write the SDL, run ``povray`` confined to a temporary directory, read the EXR.

Sampling matches the tracer exactly: anti-aliasing off (one ray through each
pixel centre) and, for spp = n*n > 1, a render at n*W x n*H box-downsampled by
n, which places POV-Ray's rays on the tracer's stratified n x n sub-pixel
centres (docs/shading.md, Camera and pixels). A camera with depth of field is
rendered at W x H: POV-Ray's focal blur spreads its blur_samples over the whole
pixel itself (`pov_export.camera`). So is a render given POV-Ray's own
anti-aliasing options (`antialias`, e.g. `tracer.adaptive.povray_options`: +AM2 is
the tracer's adaptive rule), which take the place of ``-A``. The EXR is linear half float.

Isolation: POV-Ray runs with its own empty ini (``POVINI``) and ``HOME`` (so no
user or Debian ini changes the options), in a fresh run directory (`pov_export.rundir`:
stale ones of killed runs are removed at the next run), and under `pov_export.sandbox`
(Linux Landlock) so that its file I/O (``#fopen``, ``#include``, image output...) can
only read system files and read/write that directory. Its temporary file, which
POV-Ray 3.7 on Unix opens as ``<temppath>/povNNNN`` for large images (about 7
million pixels and up; temppath defaults to /tmp, outside the sandbox), goes into the
run directory through ``POV_TEMP_DIR`` (vfe/unix/unixoptions.cpp, option
general.temppath). The sandbox makes POV-Ray die with this process
(``PR_SET_PDEATHSIG``), so a killed Whitted leaves no POV-Ray running. POV-Ray's own ``povray.conf`` restriction is written too, but it is
ineffective in POV-Ray 3.7 on Unix (see `pov_export.sandbox`).
"""

from __future__ import annotations

import os
import re
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pov_export import sandbox
from pov_export.rundir import run_directory
from pov_export.errors import (PovrayError, PovrayFailed, PovrayNotFound, PovrayParseError,  # noqa: F401
                               PovrayRangeError, PovrayTimeout)
from pov_export.environment import environment_files, write_files
from pov_export.camera import focal_blur
from pov_export.sdl import OWN_DIRECTIVES, directives, scene_to_sdl, write_text_atomic
from pov_export.textures import texture_files, write_texture_files
from tracer.scene import AA_ADAPTIVE, Scene

#: Executable looked up on PATH.
POVRAY_EXECUTABLE = "povray"
#: Warning POV-Ray prints for a camera with film offsets (oblique direction); expected, see pov_export.camera.
CAMERA_WARNING = "Camera vectors are not perpendicular"

_USER_CONF = """[File I/O Security]
restricted
[Shellout Security]
forbidden
[Permitted Paths]
read+write* = {workdir}
"""


@dataclass(frozen=True)
class PovResult:
    image: np.ndarray            # float32 (H, W, 3), linear Rec.709
    trace_seconds: float | None  # POV-Ray's own "Trace Time" statistic
    wall_seconds: float          # the povray process, start to exit
    sdl_path: Path | None        # where the SDL was kept (keep_sdl), else None
    command: tuple               # the povray command line (inside the sandbox wrapper)
    log: str                     # POV-Ray's stdout + stderr

    @property
    def warnings(self) -> list[str]:
        return pov_warnings(self.log)


def find_povray() -> str:
    exe = shutil.which(POVRAY_EXECUTABLE)
    if exe is None:
        raise PovrayNotFound(f"povray is not installed (no {POVRAY_EXECUTABLE!r} on PATH): "
                             f"apt-get install povray")
    return exe


def pov_warnings(log: str, *, ignore: tuple = ()) -> list[str]:
    """POV-Ray's warning lines in `log` ("...Warning: ..."), minus those containing any of `ignore`."""
    lines = [ln.strip() for ln in log.splitlines() if re.search(r"\bWarning\b", ln) and "Warning Stream" not in ln]
    return [ln for ln in lines if not any(s in ln for s in ignore)]


def render_povray(scene: Scene, *, threads: int | None = None, timeout: float = 600,
                  workdir=None, keep_sdl=None, antialias: tuple = ()) -> PovResult:
    """Render `scene` with POV-Ray (see the module docstring).

    antialias: POV-Ray's anti-aliasing options (e.g. ``+AM2 +A0.1 +R4 -J``) in place of ``-A``; POV-Ray
    then samples each pixel itself at W x H. Required when the scene's settings ask for adaptive
    anti-aliasing: pass `tracer.adaptive.povray_options(scene.settings)` (a Numba module, which
    pov_export may not import).
    threads: POV-Ray render threads (default: the CPUs this process may use).
    timeout: seconds before the povray process group is killed (PovrayTimeout).
    workdir: parent directory of the temporary run directory (default: the system's).
    keep_sdl: a path to keep the SDL at (written atomically before rendering).
    """
    if scene.settings.aa == AA_ADAPTIVE and not antialias:
        raise ValueError("the scene's settings ask for adaptive anti-aliasing, and render_povray was given no "
                         "antialias options: pass tracer.adaptive.povray_options(scene.settings)")
    exe = find_povray()
    sdl = scene_to_sdl(scene)
    foreign = sorted(set(directives(sdl)) - set(OWN_DIRECTIVES))
    if foreign:  # cannot happen unless pov_export.names is broken; never run such a file
        raise PovrayFailed(f"refusing to run SDL with directives the writer does not emit: {foreign}")
    kept = None
    if keep_sdl is not None:   # the SDL as run, and the images it reads beside it
        write_texture_files(scene, Path(keep_sdl).parent)
        write_files(environment_files(scene), Path(keep_sdl).parent)
        kept = write_text_atomic(keep_sdl, sdl)
    # with focal blur or its own anti-aliasing POV-Ray samples the whole pixel itself: render at 1x
    n = 1 if focal_blur(scene.camera) or antialias else scene.settings.samples_per_axis
    raw, trace, wall, command, log = run_sdl(sdl, scene.settings.width * n, scene.settings.height * n,
                                             threads=threads, timeout=timeout, workdir=workdir, executable=exe,
                                             files={**texture_files(scene), **environment_files(scene)},
                                             antialias=tuple(antialias))
    image = box_downsample(raw, n)
    return PovResult(image, trace, wall, kept, command, log)


def box_downsample(image: np.ndarray, n: int) -> np.ndarray:
    """Mean of each n x n block (n = 1: unchanged), float32."""
    if n == 1:
        return image.astype(np.float32, copy=False)
    h, w, c = image.shape
    blocks = image.reshape(h // n, n, w // n, n, c).astype(np.float64)
    return blocks.mean(axis=(1, 3)).astype(np.float32)


def run_sdl(sdl: str, width: int, height: int, *, threads: int | None = None, timeout: float = 600,
            workdir=None, executable: str | None = None, files: dict | None = None, antialias: tuple = ()):
    """Render SDL text at width x height in a fresh temporary directory (removed afterwards).

    antialias: POV-Ray's anti-aliasing options in place of ``-A`` (anti-aliasing off).
    files: images the SDL reads, {file name: linear (H, W, 3) pixels}, written into that directory
    as float EXR (the only place the sandboxed POV-Ray may read).

    Returns (image float32 HxWx3, trace_seconds, wall_seconds, command, log).
    """
    exe = executable or find_povray()
    threads = threads or len(os.sched_getaffinity(0))
    with run_directory(workdir) as tmp:
        tmp = str(tmp)
        (Path(tmp) / "scene.pov").write_text(sdl, encoding="ascii")
        if files:
            from tracer.image import write_image
            for name, pixels in files.items():
                write_image(Path(tmp) / Path(name).name, pixels, half=False)
        (Path(tmp) / "povray.ini").write_text("", encoding="ascii")
        write_files(files or {}, tmp)
        conf = Path(tmp) / ".povray" / "3.7"
        conf.mkdir(parents=True)
        (conf / "povray.conf").write_text(_USER_CONF.format(workdir=tmp), encoding="ascii")
        command = (exe, "+Iscene.pov", "+Oout.exr", "+FE", f"+W{width}", f"+H{height}",
                   "-D", "-P", *(antialias or ("-A",)), "+GS", "+GW", f"+WT{threads}")
        log, wall = _run(command, tmp, timeout)
        out = Path(tmp) / "out.exr"
        _raise_on_failure(log, out, sdl)
        image = _read_exr(out, width, height)
    return image, _trace_seconds(log), wall, command, log


def _run(command: tuple, cwd: str, timeout: float) -> tuple[str, float]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "POVINC", "POVRAYOPT")}
    # POV_TEMP_DIR: POV-Ray's temporary file (vfe/unix: <temppath>/povNNNN, else /tmp) in the sandbox
    env.update(HOME=cwd, POVINI=os.path.join(cwd, "povray.ini"), POV_TEMP_DIR=cwd + "/", LC_ALL="C")
    wrapped = [sys.executable, "-I", sandbox.__file__, "--rw", cwd, "--parent", str(os.getpid()), "--", *command]
    start = time.monotonic()
    proc = subprocess.Popen(wrapped, cwd=cwd, env=env, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise PovrayTimeout(f"povray did not finish within {timeout:g} s and was killed") from None
    except BaseException:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise
    wall = time.monotonic() - start
    log = out.decode("utf-8", "replace")
    if proc.returncode != 0:
        log += f"\n[povray exit code {proc.returncode}]"
    return log, wall


_PARSE_ERROR = re.compile(r"File '[^']*' line (\d+): (?:Parse Error|Error): (.*)")


def _raise_on_failure(log: str, out: Path, sdl: str) -> None:
    code = re.search(r"\[povray exit code (-?\d+)\]", log)
    m = _PARSE_ERROR.search(log)
    if m:
        line = int(m.group(1))
        lines = sdl.splitlines()
        text = lines[line - 1].strip() if 0 < line <= len(lines) else "?"
        raise PovrayParseError(f"POV-Ray could not parse the SDL: line {line}: {m.group(2).strip()}\n"
                               f"  line {line}: {text[:200]}", line)
    if code or not out.exists():
        tail = "\n".join(log.strip().splitlines()[-12:])
        status = f"exit code {code.group(1)}" if code else "no output image"
        raise PovrayFailed(f"povray failed ({status}):\n{tail}")


def _read_exr(path: Path, width: int, height: int) -> np.ndarray:
    """POV-Ray's EXR as linear float32 RGB (read directly, not through OIIO's shared image cache)."""
    import OpenImageIO as oiio
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        raise PovrayFailed(f"cannot read POV-Ray's output {path.name}: {oiio.geterror()}")
    try:
        pixels = inp.read_image(0, 0, 0, 3, oiio.FLOAT)
    finally:
        inp.close()
    if pixels is None or pixels.shape != (height, width, 3):
        shape = None if pixels is None else pixels.shape
        raise PovrayFailed(f"POV-Ray wrote an unreadable or {shape} image, expected {height}x{width}x3")
    bad = int(np.count_nonzero(~np.isfinite(pixels).all(axis=2)))
    if bad:
        raise PovrayRangeError(f"POV-Ray's image has {bad} pixels that are infinite or NaN: its EXR output is half "
                               f"float, whose largest value is 65504 (is a light or an emissive surface far "
                               "too bright?)")
    return np.ascontiguousarray(pixels, dtype=np.float32)


def sample_counts(log: str) -> tuple[int, int] | None:
    """POV-Ray's (pixels, samples) statistic: the rays it traced at pixel positions, and the extra
    anti-aliasing samples (all camera rays = their sum); None if the log has no statistics. Pixels
    counts every render block's corners, so it is a little more than (W+1) x (H+1)."""
    m = re.search(r"Pixels:\s+(\d+)\s+Samples:\s+(\d+)", log)
    return (int(m.group(1)), int(m.group(2))) if m else None


def _trace_seconds(log: str) -> float | None:
    m = re.search(r"Trace Time:.*\(\s*([\d.]+) seconds\)", log)
    return float(m.group(1)) if m else None
