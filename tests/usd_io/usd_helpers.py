"""Helpers for the usd_io tests: small stages as .usda text, and USD's own answers.

Tests compare the converted scene with what USD itself computes (XformCache,
Gf.Frustum, the schema docs), never with usd_io's own helpers.
"""

from __future__ import annotations

import textwrap

import numpy as np
from pxr import Gf, Usd, UsdGeom

CAMERA = """
def Camera "Camera"
{
    double3 xformOp:translate = (0, 0, 20)
    uniform token[] xformOpOrder = ["xformOp:translate"]
}
"""
LIGHT = """
def DistantLight "Sun"
{
    float inputs:intensity = 1
}
"""


def usda(body: str, *, with_camera: bool = True, with_light: bool = True, metadata: str = "",
         up_axis: str = "Y") -> str:
    """A .usda text: header (up axis, metres, extra metadata), `body`, a /Camera and a /Sun unless told not to."""
    text = f'#usda 1.0\n(\n    upAxis = "{up_axis}"\n    metersPerUnit = 1\n{textwrap.indent(metadata, "    ")}\n)\n'
    text += textwrap.dedent(body)
    if with_camera:
        text += CAMERA
    if with_light:
        text += LIGHT
    return text


def usd_world(path, prim_path: str, time=Usd.TimeCode.Default()) -> Gf.Matrix4d:
    """USD's own local-to-world matrix of a prim (row-vector Gf)."""
    stage = Usd.Stage.Open(str(path))
    return UsdGeom.XformCache(time).GetLocalToWorldTransform(stage.GetPrimAtPath(prim_path))


def gf_point(matrix: Gf.Matrix4d, p) -> np.ndarray:
    """A point transformed by a Gf matrix (row-vector convention)."""
    return np.array(matrix.Transform(Gf.Vec3d(*map(float, p))))


def apply(m: np.ndarray, p) -> np.ndarray:
    """A point transformed by a scene (column-vector) matrix."""
    return m[:3, :3] @ np.asarray(p, dtype=np.float64) + m[:3, 3]


def shape(conversion, name: str) -> int:
    """Index of the shape named `name` (a prim path)."""
    return conversion.scene.shapes.names.index(name)
