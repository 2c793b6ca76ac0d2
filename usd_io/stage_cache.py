"""What the conversions of one open stage at many time codes share: the parts that cannot change with time.

A batch converts every frame from one open stage (`usd_io.load_scene(..., cache=StageCache(stage))`).
Only what is proved not to depend on the time code is kept, so a frame converted with the cache is the
same Scene, array for array, as the frame converted on its own:

- a UsdPreviewSurface material without textures whose prims (the Material and everything below it)
  have no attribute that might vary over time (`UsdAttribute.ValueMightBeTimeVarying`) and no
  connection leaving that subtree: its resolved inputs and the warnings met reading them, replayed
  into each frame's material table (`usd_io.materials`); material bindings are relationships, which
  have no time samples;
- decoded texture files, by path, colour space and the file's size and modification time.

Anything else (transforms, points, lights, the camera, textured materials) is read again each frame.
"""

from __future__ import annotations

import os

from pxr import Usd


class StageCache:
    """Time-independent conversion results of one open stage, reused from frame to frame."""

    def __init__(self, stage: Usd.Stage):
        self.stage = stage
        self.materials: dict = {}   # material key -> (recorded report calls, resolved values or None)
        self._static: dict[str, bool] = {}
        self._decoded: dict = {}

    def is_static(self, prim: Usd.Prim) -> bool:
        """Whether nothing under `prim` (inclusive) can change with time: no attribute that might vary
        over time, no connection to a prim outside the subtree. Checked once per prim."""
        path = str(prim.GetPath())
        if path not in self._static:
            self._static[path] = static_subtree(prim)
        return self._static[path]

    def decoded(self, file_path: str, space: str, decode):
        """`decode()` (a texture's pixels, or the ImageError reading it gave) once per file, colour
        space and file version (size, modification time)."""
        try:
            st = os.stat(file_path)
            version = (st.st_size, st.st_mtime_ns)
        except OSError:
            version = None
        key = (file_path, space, version)
        if key not in self._decoded:
            self._decoded[key] = decode()
        return self._decoded[key]


def static_subtree(prim: Usd.Prim) -> bool:
    """No attribute of `prim` or of a prim below it might vary over time, and none is connected to an
    attribute outside that subtree (a value read through it could come from something animated)."""
    root = prim.GetPath()
    for p in Usd.PrimRange(prim, Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate)):
        for attr in p.GetAttributes():
            if attr.ValueMightBeTimeVarying():
                return False
            if any(not target.GetPrimPath().HasPrefix(root) for target in attr.GetConnections()):
                return False
    return True
