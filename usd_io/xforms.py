"""World transforms at the conversion's time code, as column-vector numpy matrices.

USD's Gf matrices are row-vector (p' = p M, translation in the last row); the
scene's are column-vector (p' = M p), so every matrix crossing over is
transposed here and nowhere else. A transform with NaN or infinity is an
error naming the prim: nothing sensible can be drawn from it.
"""

from __future__ import annotations

import numpy as np
from pxr import Gf, Usd, UsdGeom

from usd_io.report import UsdLoadError


def to_column(matrix: Gf.Matrix4d) -> np.ndarray:
    """A Gf (row-vector) 4x4 matrix as a column-vector numpy matrix."""
    return np.array(matrix, dtype=np.float64).T


def to_row(m: np.ndarray) -> Gf.Matrix4d:
    """A column-vector numpy matrix as a Gf (row-vector) matrix."""
    return Gf.Matrix4d(np.asarray(m, dtype=np.float64).T.tolist())


def invertible(m: np.ndarray) -> bool:
    """Whether a column-vector affine matrix can be inverted safely (no zero scale)."""
    linear = m[:3, :3]
    scale = np.abs(linear).max()
    # det(linear / scale) = det(linear) / scale^3, without scale^3 overflowing for huge scales
    return bool(scale > 0 and np.isfinite(scale) and abs(np.linalg.det(linear / scale)) > 1e-12)


class Transforms:
    """Local-to-world transforms of prims, cached for one time code (`UsdGeom.XformCache`); with a
    `usd_io.stage_cache.StageCache`, a transform that cannot vary is computed once for the batch."""

    def __init__(self, time: Usd.TimeCode, stage_cache=None):
        self._cache = UsdGeom.XformCache(time)
        self._stage_cache = stage_cache

    def world(self, prim: Usd.Prim) -> np.ndarray:
        """The prim's local-to-world matrix (its own xformOps included, `!resetXformStack!` honoured);
        read-only when it is kept for the batch."""
        fixed = self._stage_cache is not None and self._stage_cache.transform_fixed(prim)
        if fixed:
            m = self._stage_cache.worlds.get(str(prim.GetPath()))
            if m is not None:
                return m
        m = checked(prim, to_column(self._cache.GetLocalToWorldTransform(prim)), "transform")
        if fixed:
            m.flags.writeable = False
            self._stage_cache.worlds[str(prim.GetPath())] = m
        return m


def checked(prim: Usd.Prim, m: np.ndarray, what: str) -> np.ndarray:
    """`m` itself, or a UsdLoadError naming `prim` if it holds NaN or infinity."""
    if not np.all(np.isfinite(m)):
        raise UsdLoadError.at(prim, f"the {what} contains NaN or infinity")
    return m
