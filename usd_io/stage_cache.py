"""What the conversions of one open stage at many time codes share: the parts that cannot change with time.

A batch converts every frame from one open stage (`usd_io.load_scene(..., cache=StageCache(stage))`).
Only what is proved not to depend on the time code is kept, so a frame converted with the cache is the
same Scene, array for array, as the frame converted on its own:

- a UsdPreviewSurface material without textures whose prims (the Material and everything below it)
  have no attribute that might vary over time (`UsdAttribute.ValueMightBeTimeVarying`) and no
  connection leaving that subtree: its resolved inputs (`usd_io.materials`); material bindings are
  relationships, which have no time samples;
- the triangles of a Mesh or Plane whose prim and subsets are static in the same sense, per primvar
  of texture coordinates, subdivision level and corner colours (`usd_io.emit`; where it is drawn,
  its transforms and materials are read each frame);
- decoded texture files and dome light images, by path, colour space and the file's size and
  modification time.

A result reused brings the warnings met computing it (`usd_io.report.Recording`). Anything else
(transforms, lights, the camera, textured materials, bounds) is read again each frame.
"""

from __future__ import annotations

import os

from pxr import Usd

from usd_io.report import Recording, replay


class StageCache:
    """Time-independent conversion results of one open stage, reused from frame to frame."""

    def __init__(self, stage: Usd.Stage):
        self.stage = stage
        self.results: dict = {}   # key -> (the report calls met computing it, the result) of a static prim
        self._static: dict[str, bool] = {}
        self.files: dict = {}       # (key, file, version) -> (the report calls met reading it, the result)

    def is_static(self, prim: Usd.Prim) -> bool:
        """Whether nothing under `prim` (inclusive) can change with time: no attribute that might vary
        over time, no connection to a prim outside the subtree. Checked once per prim."""
        path = str(prim.GetPath())
        if path not in self._static:
            self._static[path] = static_subtree(prim)
        return self._static[path]

    def reuse(self, key, prim: Usd.Prim, report, make, keep=lambda result: True):
        """`make(report)`, computed once while `prim` is static (`is_static`) and `keep(result)`; a
        result reused replays its warnings into `report`."""
        if key in self.results:
            calls, result = self.results[key]
            replay(calls, report)
            return result
        recording = Recording(report)
        result = make(recording)
        if keep(result) and self.is_static(prim):
            self.results[key] = (recording.calls, result)
        return result

    def from_file(self, key, file_path: str, report, read):
        """`read(report)` (a file's pixels, or what reading it gave) once per `key` and version of the file
        (size, modification time); a result reused replays its warnings into `report`."""
        try:
            st = os.stat(file_path)
            version = (st.st_size, st.st_mtime_ns)
        except OSError:
            version = None
        key = (key, file_path, version)
        if key not in self.files:
            recording = Recording(report)
            self.files[key] = (recording.calls, read(recording))
        else:
            replay(self.files[key][0], report)
        return self.files[key][1]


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


def reuse(cache: StageCache | None, key, prim: Usd.Prim, report, make, keep=lambda result: True):
    """`cache.reuse(...)`, or simply `make(report)` without a cache."""
    return make(report) if cache is None else cache.reuse(key, prim, report, make, keep)
