"""The render metadata written into every image: software, date, source, frame, settings, camera, tile.

EXR keeps it as header attributes (read back by `whitted stitch`, by
--skip-existing's checks and by people with oiiotool --info); the names
follow OIIO's (`Software`, `DateTime`) and ours (`whitted:*`).
"""

from __future__ import annotations

import datetime

from whitted import __version__
from whitted.tiles import TILE_ATTR, WINDOW_ATTR


def render_metadata(scene, seconds: float, engine: str, tile=None) -> dict:
    """The attributes of an image of `scene` rendered by `engine` in `seconds` (a tile's window too)."""
    cam = scene.camera
    metadata = {
        "Software": f"whitted {__version__} ({engine})",
        "DateTime": datetime.datetime.now().strftime("%Y:%m:%d %H:%M:%S"),
        "whitted:source": scene.source,
        "whitted:frame": "default" if scene.frame is None else repr(scene.frame),
        "whitted:render_seconds": float(seconds),
        "whitted:spp": scene.settings.spp,
        "whitted:max_depth": scene.settings.max_depth,
        "whitted:light_samples": scene.settings.light_samples,
        "whitted:light_adaptive": scene.settings.light_adaptive,
        "whitted:aa": (scene.settings.aa if scene.settings.aa == "stratified" else
                       f"adaptive threshold {scene.settings.aa_threshold:g} depth {scene.settings.aa_depth}"),
        "whitted:camera": cam.name,
        "whitted:camera_eye": " ".join(repr(float(v)) for v in cam.eye),
        "whitted:camera_basis": " ".join(repr(float(v)) for v in (*cam.right, *cam.up, *cam.forward)),
    }
    if tile is not None:
        metadata[TILE_ATTR] = f"{tile.index} of {tile.nx} x {tile.ny}"
        metadata[WINDOW_ATTR] = tile.window_text
    return metadata
