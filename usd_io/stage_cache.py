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
  its transforms and materials are read each frame); likewise a mesh's face count, a GeomSubset's
  faces and an analytic shape's size;
- the local-to-world transform of a prim whose transform, and every ancestor's up to the nearest
  `!resetXformStack!`, cannot vary (`UsdGeom.Xformable.TransformMightBeTimeVarying`);
- a light (not a textured dome) and a camera that are static in the first sense and whose
  transforms are (`usd_io.lights`, `usd_io.camera`); a camera's lens when only its own xformOps
  might vary (`is_static(prim, but_transform=True)`); the walk of the stage when no visibility it
  reads might vary (`usd_io.traverse`);
- facts no time code changes (`fact`): material bindings and GeomSubsets, the stage's cameras,
  whether its PointInstancers instance themselves; and one UsdGeom.BBoxCache for the world bounds,
  moved to each frame's time (`usd_io.convert.world_bounds`);
- decoded texture files and dome light images, by path, colour space and the file's size and
  modification time.

A result reused brings the warnings met computing it (`usd_io.report.Recording`). Anything else
(animated transforms, lights and cameras, textured materials, bounds) is read again each frame.
"Might vary" speaks of numeric time codes: an attribute with one time sample and a different
default value is constant over them but not at Default, so a conversion at Default uses no cache
(`usd_io.convert`).
"""

from __future__ import annotations

import os

from pxr import Usd, UsdGeom

from usd_io.report import Recording, replay


class StageCache:
    """Time-independent conversion results of one open stage, reused from frame to frame."""

    def __init__(self, stage: Usd.Stage):
        self.stage = stage
        self.results: dict = {}   # key -> (the report calls met computing it, the result) of a static prim
        self._static: dict[tuple[str, bool], bool] = {}
        self._fixed: dict[str, bool] = {}   # prim path -> whether its local-to-world transform cannot vary
        self.worlds: dict = {}      # prim path -> the local-to-world matrix of a prim whose transform is fixed
        self.facts: dict = {}       # key -> a fact of the stage that no time code changes
        self.files: dict = {}       # (key, file, version) -> (the report calls met reading it, the result)

    def is_static(self, prim: Usd.Prim, but_transform: bool = False) -> bool:
        """Whether nothing under `prim` (inclusive) can change with time: no attribute that might vary
        over time, no connection to a prim outside the subtree; `but_transform`: `prim`'s own transform
        (its xformOp attributes) may. Checked once per prim."""
        key = (str(prim.GetPath()), but_transform)
        if key not in self._static:
            self._static[key] = static_subtree(prim, but_transform)
        return self._static[key]

    def transform_fixed(self, prim: Usd.Prim) -> bool:
        """Whether `prim`'s local-to-world transform cannot change with time: no Xformable from `prim` up
        to the root, or to the nearest prim that resets the transform stack, has a transform that might
        vary (`TransformMightBeTimeVarying`). Checked once per prim."""
        chain, fixed = [], True
        while prim and not prim.IsPseudoRoot():
            path = str(prim.GetPath())
            if path in self._fixed:
                fixed = self._fixed[path]
                break
            chain.append(path)
            xformable = UsdGeom.Xformable(prim)
            if xformable and xformable.TransformMightBeTimeVarying():
                fixed = False
                break
            if xformable and xformable.GetResetXformStack():
                break   # nothing above it counts
            prim = prim.GetParent()
        for path in chain:   # each one's transform includes the one that decided
            self._fixed[path] = fixed
        return fixed

    def fact(self, key, compute):
        """`compute()` once per `key`: for what no time code changes (bindings, the stage's cameras)."""
        if key not in self.facts:
            self.facts[key] = compute()
        return self.facts[key]

    def reuse(self, key, prim: Usd.Prim, report, make, keep=lambda result: True, but_transform: bool = False):
        """`make(report)`, computed once while `prim` is static (`is_static`, with `but_transform`) and
        `keep(result)`; a result reused replays its warnings into `report`."""
        return self.remember(self.results, key, report, make,
                             lambda result: keep(result) and self.is_static(prim, but_transform))

    @staticmethod
    def remember(store: dict, key, report, make, keep=lambda result: True):
        """store[key]'s result, its warnings replayed into `report`; else `make(report)`, kept in store
        (with the report calls met computing it) when `keep(result)`."""
        if key in store:
            calls, result = store[key]
            replay(calls, report)
            return result
        recording = Recording(report)
        result = make(recording)
        if keep(result):
            store[key] = (recording.calls, result)
        return result

    def from_file(self, key, file_path: str, report, read):
        """`read(report)` (a file's pixels, or what reading it gave) once per `key` and version of the file
        (size, modification time); a result reused replays its warnings into `report`."""
        try:
            st = os.stat(file_path)
            version = (st.st_size, st.st_mtime_ns)
        except OSError:
            version = None
        return self.remember(self.files, (key, file_path, version), report, read)


def static_subtree(prim: Usd.Prim, but_transform: bool = False) -> bool:
    """No attribute of `prim` or of a prim below it might vary over time, and none is connected to an
    attribute outside that subtree (a value read through it could come from something animated);
    `but_transform`: except `prim`'s own xformOp attributes."""
    root = prim.GetPath()
    for p in Usd.PrimRange(prim, Usd.TraverseInstanceProxies(Usd.PrimAllPrimsPredicate)):
        for attr in p.GetAttributes():
            if but_transform and p == prim and attr.GetName().startswith("xformOp:"):
                continue   # an xformOp (xformOpOrder is uniform)
            if attr.ValueMightBeTimeVarying():
                return False
            if any(not target.GetPrimPath().HasPrefix(root) for target in attr.GetConnections()):
                return False
    return True


def reuse(cache: StageCache | None, key, prim: Usd.Prim, report, make, keep=lambda result: True,
          but_transform: bool = False):
    """`cache.reuse(...)`, or simply `make(report)` without a cache."""
    return make(report) if cache is None else cache.reuse(key, prim, report, make, keep, but_transform)


def fact(cache: StageCache | None, key, compute):
    """`cache.fact(key, compute)`, or simply `compute()` without a cache."""
    return compute() if cache is None else cache.fact(key, compute)
