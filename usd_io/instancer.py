"""PointInstancer -> per-prototype placements: where each visible instance of each prototype goes.

A placement P maps a prototype prim's world transform *as if drawn in place*
to the instance's world transform:

    P = instancer_local_to_world @ instance_transform @ inverse(prototype_root_local_to_world)

so that P @ local_to_world(g) = instancer @ instance @ (g relative to the
prototype root) for every prim g of the prototype (column vectors).
`ComputeInstanceTransformsAtTime` gives the instance transforms (positions,
orientations, scales, with the prototype root's own transform included, at
the conversion's time with no velocity extrapolation); `ComputeMaskAtTime`
drops invisibleIds and inactiveIds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pxr import Gf, Usd, UsdGeom

from usd_io import valuetypes
from usd_io.report import Report, UsdLoadError
from usd_io.stage_cache import StageCache, fact
from usd_io.xforms import Transforms, checked, invertible


@dataclass(frozen=True)
class PrototypeInstances:
    """The visible instances of one prototype of one instancer."""

    root: Usd.Prim
    placements: np.ndarray  # (n,4,4) column-vector, see the module docstring
    ids: np.ndarray         # (n,) instance numbers in the instancer's arrays (for names)


def expand(prim: Usd.Prim, time: Usd.TimeCode, transforms: Transforms, report: Report) -> list[PrototypeInstances]:
    """The prototypes of a PointInstancer with the placements of their visible instances."""
    pi = UsdGeom.PointInstancer(prim)
    path = str(prim.GetPath())
    prototypes = pi.GetPrototypesRel().GetForwardedTargets()
    for attr, kind in ((pi.GetPositionsAttr(), valuetypes.POSITIONS), (pi.GetOrientationsAttr(),
                       valuetypes.ORIENTATIONS), (pi.GetScalesAttr(), valuetypes.SCALES)):
        mistyped = valuetypes.mistyped(attr, kind)
        if mistyped:
            report.warn(f"PointInstancer {path}: {mistyped}: skipped")
            return []
    indices = np.asarray(pi.GetProtoIndicesAttr().Get(time) or [], dtype=np.int64)
    positions = pi.GetPositionsAttr().Get(time)
    if len(indices) == 0:
        return []
    problem = ""
    if positions is None or len(positions) != len(indices):
        problem = f"{0 if positions is None else len(positions)} positions for {len(indices)} protoIndices"
    elif indices.min() < 0 or indices.max() >= len(prototypes):
        problem = f"protoIndices outside the {len(prototypes)} prototypes"
    if problem:
        report.warn(f"PointInstancer {path}: {problem}: skipped")
        return []
    roots = [prim.GetStage().GetPrimAtPath(target) for target in prototypes]
    rows = _instance_rows(pi, roots, indices, time)
    if len(rows) != len(indices):
        report.warn(f"PointInstancer {path}: inconsistent instance arrays (orientations, scales): skipped")
        return []
    instance = checked(prim, np.transpose(np.array(rows, dtype=np.float64), (0, 2, 1)), "instance transforms")
    mask = np.asarray(pi.ComputeMaskAtTime(time) or [True] * len(indices), dtype=bool)
    instancer = transforms.world(prim)
    out = []
    for k, (target, root) in enumerate(zip(prototypes, roots)):
        ids = np.flatnonzero((indices == k) & mask)
        if not root:
            plural = "instance is" if ids.size == 1 else "instances are"
            report.warn(f"PointInstancer {path}: prototype {target} does not exist: its {ids.size} {plural} "
                        "skipped")
            continue
        root_world = transforms.world(root)
        if not invertible(root_world):
            report.warn(f"PointInstancer {path}: prototype {target} has a zero-scale transform: skipped")
            continue
        if ids.size:
            out.append(PrototypeInstances(root, instancer @ instance[ids] @ np.linalg.inv(root_world), ids))
    return out


def _instance_rows(pi: UsdGeom.PointInstancer, roots: list, indices: np.ndarray, time: Usd.TimeCode) -> list:
    """The instances' transforms (row-vector Gf matrices), each prototype root's own transform
    included. USD's IncludeProtoXform fails ("Invalid prim: null prim") when a prototype does not
    exist, so then each existing root's local transform is applied here instead (identity for a
    missing one, whose instances are skipped anyway)."""
    if all(roots):
        return pi.ComputeInstanceTransformsAtTime(time, time, UsdGeom.PointInstancer.IncludeProtoXform,
                                                  UsdGeom.PointInstancer.IgnoreMask)
    rows = pi.ComputeInstanceTransformsAtTime(time, time, UsdGeom.PointInstancer.ExcludeProtoXform,
                                              UsdGeom.PointInstancer.IgnoreMask)
    local = [UsdGeom.Xformable(r).GetLocalTransformation(time) if r and r.IsA(UsdGeom.Xformable) else Gf.Matrix4d(1)
             for r in roots]
    return [local[int(k)] * row for k, row in zip(indices, rows)] if len(rows) == len(indices) else rows


def require_acyclic(prim: Usd.Prim, enclosing: tuple[str, ...]) -> None:
    """An instancer that (through its prototypes) instances itself cannot be expanded."""
    if str(prim.GetPath()) in enclosing:
        raise UsdLoadError.at(prim, "PointInstancer instances itself through its prototypes "
                                    f"({' -> '.join(enclosing)})")


def instancer_cycle(stage: Usd.Stage) -> tuple[Usd.Prim, list[str]] | None:
    """A PointInstancer that instances itself through its prototypes (directly, through an ancestor, or
    through other instancers inside them), with the chain of paths; None when there is none.

    Checked before anything asks USD for bounds: USD's extent of such an instancer recurses until the
    stack overflows and the process dies (SIGSEGV; found by the fuzzer), whatever protoIndices hold."""
    instancers = [p for p in stage.Traverse() if p.IsA(UsdGeom.PointInstancer)]
    inside: dict[str, list[str]] = {}   # instancer -> the instancers its prototypes contain (or are)
    for prim in instancers:
        found = []
        for target in UsdGeom.PointInstancer(prim).GetPrototypesRel().GetForwardedTargets():
            root = stage.GetPrimAtPath(target)
            if root:
                found += [str(q.GetPath()) for q in Usd.PrimRange(root) if q.IsA(UsdGeom.PointInstancer)]
            if prim.GetPath().HasPrefix(target):   # the prototype is the instancer or one of its ancestors
                found.append(str(prim.GetPath()))
        inside[str(prim.GetPath())] = found

    def walk(path: str, chain: list[str]):
        if path in chain:
            return chain[chain.index(path):] + [path]
        for nxt in inside.get(path, ()):
            cycle = walk(nxt, chain + [path])
            if cycle:
                return cycle
        return None

    for prim in instancers:
        cycle = walk(str(prim.GetPath()), [])
        if cycle:
            return stage.GetPrimAtPath(cycle[0]), cycle
    return None


def require_no_cycle(stage: Usd.Stage, cache: StageCache | None = None) -> None:
    """UsdLoadError naming the instancer when the stage has an instancer cycle (`instancer_cycle`; no time
    code changes it, so a `usd_io.stage_cache.StageCache` looks once)."""
    found = fact(cache, "instancer cycle", lambda: instancer_cycle(stage))
    if found:
        prim, chain = found
        raise UsdLoadError.at(prim, f"PointInstancer instances itself through its prototypes ({' -> '.join(chain)})")
