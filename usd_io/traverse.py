"""Walk a stage (or one PointInstancer prototype) and sort the prims that will be drawn.

Rules, the ones a batch renderer must honour (docs/usd_mapping.md):
- instanceable prims are entered through their instance proxies
  (`Usd.TraverseInstanceProxies`), so scene-graph instances are found like any prim;
- an invisible prim hides its whole subtree: the walk stops there. Checking each
  prim's own `visibility` on the way down is what `ComputeVisibility` does for a
  walk from the pseudo-root; for a prototype walk it makes visibility relative
  to the prototype root (ancestors of a prototype, often an invisible "Prototypes"
  scope, do not hide its instances);
- purpose: only `default` and `render` prims are drawn (`ComputePurpose`, so an
  inherited `guide` or `proxy` purpose counts);
- nothing below a PointInstancer is drawn in place: its prototypes are drawn
  through the instancer only;
- a prim of a geometric type that is not supported is skipped, with one warning
  per type listing the prims.

Only visibility depends on the time code (purpose is uniform, the prims and their types are
not time-varying), so with a `usd_io.stage_cache.StageCache` a walk none of whose visibility
attributes might vary over time is made once for the batch.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pxr import Usd, UsdGeom, UsdLux

from usd_io.report import Report
from usd_io.stage_cache import StageCache

# The gprim types `usd_io.geometry` converts.
SUPPORTED_GPRIMS = frozenset({"Sphere", "Cube", "Cylinder", "Cylinder_1", "Cone", "Capsule", "Capsule_1",
                              "Plane", "Mesh"})
DRAWN_PURPOSES = frozenset({UsdGeom.Tokens.default_, UsdGeom.Tokens.render})

# Prototypes are often kept under an `over` or a `class` (so that they are not
# drawn in place): a prototype walk requires neither a defining specifier nor
# a concrete one.
PROTOTYPE_PREDICATE = Usd.PrimIsActive & Usd.PrimIsLoaded


@dataclass
class Found:
    """The prims of one walk, in traversal order."""

    gprims: list = field(default_factory=list)      # supported geometry
    instancers: list = field(default_factory=list)  # PointInstancers
    lights: list = field(default_factory=list)      # prims with UsdLux.LightAPI


def walk(root: Usd.Prim, time: Usd.TimeCode, report: Report, *, prototype: bool = False,
         cache: StageCache | None = None) -> Found:
    """Sort the drawable prims under `root` (inclusive); `prototype` for a PointInstancer prototype.
    `cache`: a walk whose visibilities cannot vary is made once (its warnings come every time)."""
    key = ("walk", str(root.GetPath()), prototype)
    if cache is None or cache.facts.get(key) == "varies":
        return _walk(root, time, report, prototype)[0]
    found, varying = cache.remember(cache.results, key, report,
                                    lambda recording: _walk(root, time, recording, prototype, check=True),
                                    keep=lambda result: not result[1])
    if varying:
        cache.facts[key] = "varies"
        return found
    return Found(list(found.gprims), list(found.instancers), list(found.lights))


def _walk(root: Usd.Prim, time: Usd.TimeCode, report: Report, prototype: bool,
          check: bool = False) -> tuple[Found, bool]:
    """The walk, and (with `check`) whether a visibility it read might vary over time."""
    predicate = PROTOTYPE_PREDICATE if prototype else Usd.PrimDefaultPredicate
    found = Found()
    varying = False
    it = iter(Usd.PrimRange(root, Usd.TraverseInstanceProxies(predicate)))
    for prim in it:
        type_name = str(prim.GetTypeName())
        imageable = UsdGeom.Imageable(prim)
        if not imageable:
            if not _known_type(type_name):
                report.note(f"unsupported prim type {type_name}", str(prim.GetPath()), tail="skipped")
            continue
        visibility = imageable.GetVisibilityAttr()
        varying = varying or (check and visibility.ValueMightBeTimeVarying())
        if visibility.Get(time) == UsdGeom.Tokens.invisible:
            it.PruneChildren()
            continue
        if prim.IsA(UsdGeom.PointInstancer):
            it.PruneChildren()
        if imageable.ComputePurpose() not in DRAWN_PURPOSES:
            continue
        if prim.HasAPI(UsdLux.LightAPI):
            found.lights.append(prim)
        if prim.IsA(UsdGeom.PointInstancer):
            found.instancers.append(prim)
        elif type_name in SUPPORTED_GPRIMS:
            found.gprims.append(prim)
        elif prim.IsA(UsdGeom.Gprim):
            report.note(f"unsupported prim type {type_name}", str(prim.GetPath()), tail="skipped")
    return found, varying


def _known_type(type_name: str) -> bool:
    """Whether a prim type name is a registered schema (typeless prims count as known)."""
    return not type_name or Usd.SchemaRegistry().FindConcretePrimDefinition(type_name) is not None
