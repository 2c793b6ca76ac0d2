"""POV-Ray renders cached by a hash of the SDL, the options and POV-Ray's version.

POV-Ray is deterministic with anti-aliasing off or without jitter (the adaptive
options of `tracer.adaptive.povray_options` say ``-J``), so an unchanged scene need not
be rendered again: the key covers everything that changes its pixels, its
anti-aliasing options too. The cache
lives in $WHITTED_CACHE (default ~/.cache/whitted/povray); entries are written
atomically and a corrupt entry is treated as a miss.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pov_export.povray import find_povray, render_povray
from pov_export.sdl import scene_to_sdl
from tracer.adaptive import povray_options
from tracer.image import ImageError, read_image, write_image
from tracer.scene import Scene

CACHE_VERSION = 1


@dataclass(frozen=True)
class CachedPov:
    image: np.ndarray
    trace_seconds: float | None
    wall_seconds: float
    cached: bool
    key: str


def cache_dir() -> Path:
    return Path(os.environ.get("WHITTED_CACHE", Path.home() / ".cache" / "whitted")) / "povray"


@functools.cache
def povray_version() -> str:
    """POV-Ray's version line (part of the cache key)."""
    out = subprocess.run([find_povray(), "--version"], capture_output=True, text=True, timeout=30)
    text = out.stdout + out.stderr
    match = re.search(r"POV-Ray\s+\d+\.\d+[\w.+-]*", text)   # skip notes such as a missing user povray.conf
    return match.group(0) if match else "unknown"


def cache_key(scene: Scene, antialias: tuple = ()) -> str:
    s = scene.settings
    h = hashlib.sha256()
    h.update(f"whitted-povcache {CACHE_VERSION}\n{povray_version()}\n".encode())
    h.update(f"{s.width}x{s.height} spp {s.spp}\n".encode())
    if antialias:   # -A (the default) keeps the keys of the entries written before this line
        h.update(f"antialias {' '.join(antialias)}\n".encode())
    h.update(scene_to_sdl(scene).encode())
    return h.hexdigest()


def render_cached(scene: Scene, *, threads: int | None = None, timeout: float = 600,
                  directory: Path | None = None, antialias: tuple | None = None) -> CachedPov:
    """POV-Ray's render of `scene`, from the cache when the same SDL was rendered before.

    antialias: POV-Ray's anti-aliasing options (`pov_export.povray.render_povray`); None: those
    that match the scene's settings (`tracer.adaptive.povray_options`: none for stratified sampling)."""
    directory = Path(directory) if directory is not None else cache_dir()
    antialias = tuple(povray_options(scene.settings) if antialias is None else antialias)
    key = cache_key(scene, antialias)
    exr, meta = directory / f"{key}.exr", directory / f"{key}.json"
    if exr.is_file() and meta.is_file():
        try:
            info = json.loads(meta.read_text())
            image = read_image(exr)
            if image.shape == (scene.settings.height, scene.settings.width, 3):
                return CachedPov(image, info.get("trace_seconds"), info.get("wall_seconds", 0.0), True, key)
        except (ImageError, ValueError, OSError):
            pass   # corrupt entry: render again and overwrite it
    res = render_povray(scene, threads=threads, timeout=timeout, antialias=antialias)
    directory.mkdir(parents=True, exist_ok=True)
    write_image(exr, res.image, {"Software": povray_version()}, half=False)
    tmp = meta.with_suffix(f".json.{os.getpid()}.tmp")
    tmp.write_text(json.dumps({"trace_seconds": res.trace_seconds, "wall_seconds": res.wall_seconds}))
    os.replace(tmp, meta)
    return CachedPov(res.image, res.trace_seconds, res.wall_seconds, False, key)
