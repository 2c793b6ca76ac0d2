"""UsdGeom gprims -> analytic shapes or triangle meshes, in the prim's object space.

Analytic shapes (Sphere, Cube, Cylinder, Cylinder_1, Cone, Capsule, Capsule_1)
become one canonical `tracer.scene` shape (axis +Z, centred at the origin) plus
`local`, the matrix that turns that canonical frame into the prim's `axis`;
the caller composes it with the prim's world transform. Plane and Mesh become a
`TriMesh`. Every fallback comes from the schema (an unauthored attribute's
`Get` returns it).

Mesh rules (docs/usd_mapping.md): n-gons are fan-triangulated when the fan is
valid (convex faces, and any face star-shaped from its first vertex); other
faces are ear-clipped in their best-fit (Newell) plane. Faces in holeIndices and
faces with fewer than 3 vertices are skipped, zero-area triangles dropped, each
with a count in one warning per mesh. Normals: `primvars:normals` wins over
`normals`; any interpolation becomes per-triangle-corner normals; none authored
means faceted. The texture-coordinate primvar (`primvars:st`, or the varname the
mesh's textures read) becomes per-corner uvs, any interpolation, indexed or not; so does
primvars:displayColor when the caller asks for corner colours (a mesh drawn with its display colour,
varying over it), and a colour array whose size does not fit its interpolation is warned once and
left to the caller (the mean colour). Subdivision surfaces
(subdivisionScheme other than none) are refined by `usd_io.subdiv` and drawn with its smooth normals
(authored normals ignored, as usdview does). An attribute of a type UsdGeom does not allow skips the mesh
(`usd_io.valuetypes`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
from pxr import Usd, UsdGeom

from tracer import scene as S
from tracer.meshfacts import zero_area
from usd_io import subdiv, valuetypes
from usd_io.report import Report, UsdLoadError
from usd_io.values import finite_number



@dataclass(frozen=True)
class Analytic:
    """One canonical analytic shape; `local` maps its +Z frame to the prim's axis."""

    kind: int
    params: tuple
    local: np.ndarray


@dataclass(frozen=True)
class TriMesh:
    """Triangles of one gprim in object space, each remembering the face it came from."""

    points: np.ndarray          # (V,3)
    triangles: np.ndarray       # (T,3) indices into points
    faces: np.ndarray           # (T,) source face index (for GeomSubset materials)
    face_count: int
    corner_normals: np.ndarray  # (T,3,3) or (0,3,3) when faceted
    corner_uvs: np.ndarray      # (T,3,2) or (0,3,2)
    corner_colours: np.ndarray = field(default_factory=lambda: np.zeros((0, 3, 3)))   # (T,3,3) or (0,3,3)


#: What a per-corner primvar holds, by name: (components, what the warnings call it, what is done without it).
_UV = (2, "float2", "ignored")
_COLOUR = (3, "colour", "the prim is drawn with its mean colour")
DISPLAY_COLOR = "displayColor"


def _axis_frame(axis: str) -> np.ndarray:
    """A rotation (det +1) taking +Z to the USD `axis` token's direction."""
    m = np.eye(4)
    if axis == "X":    # x->y, y->z, z->x
        m[:3, :3] = [[0, 0, 1], [1, 0, 0], [0, 1, 0]]
    elif axis == "Y":  # x->z, y->x, z->y
        m[:3, :3] = [[0, 1, 0], [0, 0, 1], [1, 0, 0]]
    return m


def axis_token(prim: Usd.Prim, time: Usd.TimeCode, report: Report) -> str:
    """The prim's `axis` (X, Y or Z); anything else (another token, a wrong type) is warned naming the
    prim and read as the schema's fallback, Z."""
    value = prim.GetAttribute("axis").Get(time)
    if value in ("X", "Y", "Z"):
        return str(value)
    report.note(f"axis {value!r} is not X, Y or Z: Z is used", str(prim.GetPath()))
    return "Z"


def _values(prim: Usd.Prim, time: Usd.TimeCode, *names: str) -> list[float]:
    """The named float attributes at `time` (schema fallbacks when unauthored); NaN, or a value that
    is not a number (an attribute authored with the wrong type), is an error naming the prim."""
    return [finite_number(prim, prim.GetAttribute(name), time) for name in names]


def analytic(prim: Usd.Prim, time: Usd.TimeCode, report: Report) -> Analytic | None:
    """The canonical shape of an analytic gprim, or None (with a warning) if it is degenerate."""
    t = str(prim.GetTypeName())
    path = str(prim.GetPath())
    axis_attr = prim.GetAttribute("axis")  # absent on Sphere and Cube
    axis = _axis_frame(axis_token(prim, time, report)) if axis_attr else np.eye(4)
    if t == "Sphere":
        (r,) = _values(prim, time, "radius")
        shape = Analytic(S.SPHERE, (r,), axis) if r > 0 else None
    elif t == "Cube":
        (size,) = _values(prim, time, "size")
        shape = Analytic(S.BOX, (size / 2,) * 3, axis) if size > 0 else None
    elif t in ("Cylinder", "Cone"):
        r, h = _values(prim, time, "radius", "height")
        shape = Analytic(S.FRUSTUM, (r, r if t == "Cylinder" else 0.0, h / 2), axis) if r > 0 and h > 0 else None
    elif t == "Cylinder_1":
        rt, rb, h = _values(prim, time, "radiusTop", "radiusBottom", "height")
        ok = rt >= 0 and rb >= 0 and rt + rb > 0 and h > 0
        shape = Analytic(S.FRUSTUM, (rb, rt, h / 2), axis) if ok else None
    elif t in ("Capsule", "Capsule_1"):
        if t == "Capsule":
            r, h = _values(prim, time, "radius", "height")
        else:
            rt, rb, h = _values(prim, time, "radiusTop", "radiusBottom", "height")
            r = 0.5 * (rt + rb)
            if rt != rb:
                report.note("Capsule_1 with unequal radiusTop/radiusBottom is drawn as a capsule of "
                            "their mean radius", path)
        shape = Analytic(S.CAPSULE, (r, h / 2), axis) if r > 0 and h >= 0 else None
    else:
        raise ValueError(f"{path}: {t} is not an analytic gprim")
    if shape is None:
        report.note(f"degenerate {t} (zero or negative size)", path, tail="skipped")
    return shape


# Plane: the (width, length) directions per axis (UsdGeom.Plane's attribute docs).
_PLANE_AXES = {"X": (2, 1), "Y": (0, 2), "Z": (0, 1)}


def plane(prim: Usd.Prim, time: Usd.TimeCode, report: Report) -> TriMesh | None:
    """A UsdGeom.Plane as two triangles wound to face +axis (finite; drawn double-sided like all)."""
    w, length = _values(prim, time, "width", "length")
    if w <= 0 or length <= 0:
        report.note("degenerate Plane (zero or negative size)", str(prim.GetPath()), tail="skipped")
        return None
    axis = axis_token(prim, time, report)
    wi, li = _PLANE_AXES[axis]
    points = np.zeros((4, 3))
    points[:, wi] = np.array([-1, 1, 1, -1]) * w / 2
    points[:, li] = np.array([-1, -1, 1, 1]) * length / 2
    # width x length is +Z for axis Z but -X / -Y for axes X / Y: wind those the other way.
    triangles = np.array([[0, 1, 2], [0, 2, 3]]) if axis == "Z" else np.array([[0, 2, 1], [0, 3, 2]])
    return TriMesh(points, triangles, np.zeros(2, dtype=np.int64), 1, np.zeros((0, 3, 3)), np.zeros((0, 3, 2)))


def face_count(prim: Usd.Prim, time: Usd.TimeCode) -> int:
    """Number of faces of a Mesh (faceVertexCounts) or Plane (1), before any conversion."""
    if prim.GetTypeName() != "Mesh":
        return 1
    counts = UsdGeom.Mesh(prim).GetFaceVertexCountsAttr().Get(time)
    return 0 if counts is None else len(counts)


def mesh(prim: Usd.Prim, time: Usd.TimeCode, report: Report, uv_name: str = "st",
         subdiv_level: int | Callable[[np.ndarray, int], int] = 0, colours: bool = False) -> TriMesh | None:
    """A UsdGeom.Mesh as triangles with per-corner normals and uvs (from primvars:<uv_name>),
    or None if nothing drawable is left (or an attribute has a type UsdGeom does not allow).
    colours: also per-corner primvars:displayColor (`TriMesh.corner_colours`; empty when unusable).

    subdiv_level: how often a subdivision surface is refined, or a function of its
    (points, face count) giving it (`usd_io.subdiv_level`).
    """
    m = UsdGeom.Mesh(prim)
    path = str(prim.GetPath())
    scheme = str(m.GetSubdivisionSchemeAttr().Get(time))
    checks = [(m.GetPointsAttr(), valuetypes.POINTS), (_primvar_attr(prim, uv_name), valuetypes.TEXCOORDS)]
    if scheme == UsdGeom.Tokens.none:
        checks += [(_primvar_attr(prim, "normals"), valuetypes.NORMALS), (m.GetNormalsAttr(), valuetypes.NORMALS)]
    for attr, kind in checks:
        problem = valuetypes.mistyped(attr, kind)
        if problem:
            report.warn(f"mesh {path}: {problem}: skipped")
            return None
    points = _array(m.GetPointsAttr().Get(time), np.float64, 3)
    counts = _array(m.GetFaceVertexCountsAttr().Get(time), np.int64)
    indices = _array(m.GetFaceVertexIndicesAttr().Get(time), np.int64)
    if not np.all(np.isfinite(points)):
        raise UsdLoadError.at(prim, "points contain NaN or infinity")
    problem = _topology_problem(len(points), counts, indices)
    if problem:
        report.warn(f"mesh {path}: {problem}: skipped")
        return None
    if np.any(counts < 3):
        report.warn(f"mesh {path}: {int(np.sum(counts < 3))} face(s) with fewer than 3 vertices skipped")
    if scheme != UsdGeom.Tokens.none:
        if scheme == subdiv.LOOP and np.any(counts[counts >= 3] != 3):
            report.note("loop subdivision needs triangles: drawn as the control cage", path)
        else:
            level = subdiv_level(points, int(np.sum(counts >= 3))) if callable(subdiv_level) else subdiv_level
            return _subdivided(prim, time, report, points, counts, indices, uv_name, scheme, level, colours)
    holes = _array(m.GetHoleIndicesAttr().Get(time), np.int64)
    keep = counts >= 3
    keep[holes[(holes >= 0) & (holes < len(counts))]] = False
    corners, faces = _triangulate(points, counts, indices, keep)
    where = _finish(path, points, indices, corners, faces, len(counts), report)
    if where is None:
        return None
    return TriMesh(points, where.triangles, where.faces, len(counts), _normals(prim, m, time, where, report),
                   _corner_primvar(prim, time, where, report, uv_name, _UV),
                   _corner_primvar(prim, time, where, report, DISPLAY_COLOR, _COLOUR) if colours
                   else np.zeros((0, 3, 3)))


def _subdivided(prim: Usd.Prim, time: Usd.TimeCode, report: Report, points: np.ndarray, counts: np.ndarray,
                indices: np.ndarray, uv_name: str, scheme: str, level: int, colours: bool = False) -> TriMesh | None:
    """A subdivision surface refined `level` times (usd_io.subdiv), as triangles with smooth normals."""
    m = UsdGeom.Mesh(prim)
    path = str(prim.GetPath())
    if m.GetNormalsAttr().HasAuthoredValue() or _primvar_attr(prim, "normals"):
        report.note("authored normals are ignored on subdivision surfaces (smooth normals of the refined mesh "
                    "are used, as usdview does)", path)
    keep = counts >= 3
    if not keep.any():
        report.warn(f"mesh {path}: no face with 3 or more vertices: skipped")
        return None
    corner_kept = np.repeat(keep, counts)
    new_face = np.cumsum(keep) - 1
    holes = _array(m.GetHoleIndicesAttr().Get(time), np.int64)
    holes = holes[(holes >= 0) & (holes < len(counts))]
    read = lambda attr, dtype: _array(attr.Get(time), dtype)   # noqa: E731
    cage = subdiv.Cage(counts[keep], indices[corner_kept], len(points), scheme,
                       _token(m.GetInterpolateBoundaryAttr(), time, subdiv.BOUNDARY_RULES, path, report),
                       _token(m.GetFaceVaryingLinearInterpolationAttr(), time, subdiv.FVAR_RULES, path, report),
                       read(m.GetCreaseIndicesAttr(), np.int64), read(m.GetCreaseLengthsAttr(), np.int64),
                       read(m.GetCreaseSharpnessesAttr(), np.float64), read(m.GetCornerIndicesAttr(), np.int64),
                       read(m.GetCornerSharpnessesAttr(), np.float64), new_face[holes[keep[holes]]])
    if str(m.GetTriangleSubdivisionRuleAttr().Get(time)) != "catmullClark" and scheme == subdiv.CATMULL_CLARK:
        report.note("triangleSubdivisionRule smooth is not applied (Catmull-Clark weights are used)", path)
    carried = {"uv": _subdiv_primvar(prim, time, report, uv_name, _UV, keep, corner_kept, len(points))}
    if colours:
        carried["colour"] = _subdiv_primvar(prim, time, report, DISPLAY_COLOR, _COLOUR, keep, corner_kept,
                                            len(points))
    refined = subdiv.refine(cage, level, points, {k: v for k, v in carried.items() if v is not None})
    if refined.problems:
        report.warn(f"mesh {path} ({valuetypes.authoring_file(m.GetFaceVertexIndicesAttr())}): "
                    + "; ".join(refined.problems))
    corners, faces = _triangulate(refined.points, refined.counts, refined.indices, np.ones(len(refined.counts), bool))
    source = np.flatnonzero(keep)[refined.root_face]
    where = _finish(path, refined.points, refined.indices, corners, faces, len(refined.counts), report)
    if where is None:
        return None
    normals = refined.normals[where.corners]
    per_corner = {k: refined.primvars[k][where.corners] for k in refined.primvars}
    return TriMesh(refined.points, where.triangles, source[where.faces], len(counts), normals,
                   per_corner.get("uv", np.zeros((0, 3, 2))), per_corner.get("colour", np.zeros((0, 3, 3))))


def _token(attr: Usd.Attribute, time: Usd.TimeCode, allowed: tuple, path: str, report: Report) -> str:
    """A token attribute's value, or its schema fallback (warned) when it is not one of `allowed`."""
    value = str(attr.Get(time))
    if value in allowed:
        return value
    fallback = str(Usd.SchemaRegistry().FindConcretePrimDefinition("Mesh").GetAttributeFallbackValue(attr.GetName()))
    report.warn(f"mesh {path}: {attr.GetName()} '{value}' is not one of {', '.join(allowed)}: {fallback} is used")
    return fallback


def _finish(path, points, indices, corners, faces, face_count, report) -> "_Corners | None":
    """The triangles (as corners of the faces) with a non-zero area, warning about the rest; None if none."""
    triangles = indices[corners]
    valid = ~zero_area(points[triangles])
    if not np.any(valid):
        report.warn(f"mesh {path}: no triangle with a non-zero area ({face_count} faces): skipped")
        return None
    if not np.all(valid):
        report.warn(f"mesh {path}: {int(np.sum(~valid))} zero-area triangle(s) dropped")
        corners, faces, triangles = corners[valid], faces[valid], triangles[valid]
    return _Corners(corners, triangles, faces, len(points), face_count, len(indices))


def _primvar_attr(prim: Usd.Prim, name: str) -> Usd.Attribute | None:
    """The attribute of primvars:<name>, or None when there is none."""
    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar(name)
    return pv.GetAttr() if pv and pv.HasAuthoredValue() else None


def _subdiv_primvar(prim, time, report: Report, name: str, kind: tuple, keep, corner_kept,
                    point_count) -> "subdiv.Primvar | None":
    """primvars:<name> (`kind`: _UV or _COLOUR) of the kept faces as a subdiv.Primvar (faceVarying keeps its
    indices), or None."""
    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar(name)
    if not pv or not pv.HasAuthoredValue():
        return None
    interpolation = pv.GetInterpolation()
    indexed = interpolation == UsdGeom.Tokens.faceVarying and pv.IsIndexed()
    raw = pv.Get(time) if indexed else pv.ComputeFlattened(time)
    values = np.asarray(raw if raw is not None else [], np.float64)
    if not _usable(prim, name, kind, values, report):
        return None
    if indexed:
        index = np.asarray(pv.GetIndices(time), np.int64)
        if index.size and (index.min() < 0 or index.max() >= len(values)):
            report.warn(f"mesh {prim.GetPath()}: primvars:{name}:indices out of range for {len(values)} values: "
                        f"{kind[2]}")
            return None
        if len(index) != len(corner_kept):
            report.warn(f"mesh {prim.GetPath()}: {len(index)} primvars:{name}:indices for {len(corner_kept)} face "
                        f"corners: {kind[2]}")
            return None
        fits, index = True, index[corner_kept]
    else:
        expected = {UsdGeom.Tokens.constant: 1, UsdGeom.Tokens.uniform: len(keep), UsdGeom.Tokens.vertex: point_count,
                    UsdGeom.Tokens.varying: point_count, UsdGeom.Tokens.faceVarying: len(corner_kept)}
        fits, index = len(values) == expected.get(interpolation, -1), None
        if fits and interpolation == UsdGeom.Tokens.uniform:
            values = values[keep]
        elif fits and interpolation == UsdGeom.Tokens.faceVarying:
            values = values[corner_kept]
    if not fits:
        _misfit(prim, name, kind, len(values), interpolation, report)
        return None
    return subdiv.Primvar(values, str(interpolation), index)


def _usable(prim, name: str, kind: tuple, values: np.ndarray, report: Report) -> bool:
    """True when `values` are finite rows of kind's width; else one warning naming the prim."""
    if values.ndim == 2 and values.shape[1] == kind[0] and np.all(np.isfinite(values)):
        return True
    report.warn(f"mesh {prim.GetPath()}: primvars:{name} is not finite {kind[1]} data: {kind[2]}")
    return False


def _misfit(prim, name: str, kind: tuple, count: int, interpolation: str, report: Report) -> None:
    report.warn(f"mesh {prim.GetPath()}: {count} {name} values do not fit interpolation '{interpolation}': "
                f"{kind[2]}")


def _array(value, dtype, width: int | None = None) -> np.ndarray:
    """A Vt array (or None when unauthored) as a numpy array, (N, width) if `width` is given."""
    arr = np.asarray(value if value is not None else [], dtype=dtype)
    return arr.reshape(-1, width) if width else arr.reshape(-1)


def _topology_problem(point_count: int, counts: np.ndarray, indices: np.ndarray) -> str:
    """Why the face lists cannot describe faces over `point_count` points, or ''."""
    if np.any(counts < 0):
        return "negative faceVertexCounts"
    if counts.sum() != len(indices):
        return f"faceVertexCounts add up to {counts.sum()} but there are {len(indices)} faceVertexIndices"
    if indices.size and (indices.min() < 0 or indices.max() >= point_count):
        return f"faceVertexIndices out of range for {point_count} points"
    return ""


def _triangulate(points, counts, indices, keep) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of the kept faces, as (T,3) face-vertex (corner) numbers and (T,) face numbers.

    A fan from each face's first vertex, except for faces where some fan triangle
    turns against the face's normal (the fan would fold over): those are
    ear-clipped. The sum of a face's fan cross products is its Newell normal
    (twice its vector area), exact for any simple polygon, planar or not.
    """
    starts = np.cumsum(counts) - counts
    kept = np.flatnonzero(keep)
    n_tri = counts[kept] - 2
    faces = np.repeat(kept, n_tri)
    first = np.repeat(starts[kept], n_tri)
    k = np.arange(int(n_tri.sum())) - np.repeat(np.cumsum(n_tri) - n_tri, n_tri) + 1
    corners = np.stack([first, first + k, first + k + 1], axis=1)
    if len(corners) == 0:
        return corners, faces

    p = points[indices[corners]]
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    normal = np.add.reduceat(cross, np.cumsum(n_tri) - n_tri)  # per kept face
    turned = np.einsum("ij,ij->i", cross, np.repeat(normal, n_tri, axis=0)) < 0
    folded = np.unique(np.repeat(np.arange(len(kept)), n_tri)[turned])
    if folded.size == 0:
        return corners, faces
    clipped = []
    for j in folded:
        f = kept[j]
        poly = points[indices[starts[f]:starts[f] + counts[f]]]
        clipped.append(starts[f] + np.array(_ear_clip(_plane_coords(poly, normal[j]))))
    rest = ~np.isin(faces, kept[folded])
    corners = np.concatenate([corners[rest], *clipped])
    faces = np.concatenate([faces[rest], *(np.full(len(c), kept[j]) for c, j in zip(clipped, folded))])
    order = np.argsort(faces, kind="stable")
    return corners[order], faces[order]


def _plane_coords(poly: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """2-D coordinates of a polygon in the plane normal to `normal`, counter-clockwise about it."""
    n = normal / np.linalg.norm(normal)
    u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    d = poly - poly[0]
    return np.stack([d @ u, d @ v], axis=1)


def _ear_clip(xy: np.ndarray) -> list[tuple[int, int, int]]:
    """Triangulate a simple counter-clockwise polygon by ear clipping (O(n^2)); local vertex numbers.

    If no ear can be found (a self-intersecting face) the remaining vertices are fanned.
    """
    remaining = list(range(len(xy)))
    out = []

    def cross(a, b, c):
        return (xy[b, 0] - xy[a, 0]) * (xy[c, 1] - xy[a, 1]) - (xy[b, 1] - xy[a, 1]) * (xy[c, 0] - xy[a, 0])

    while len(remaining) > 3:
        n = len(remaining)
        for i in range(n):
            a, b, c = remaining[i - 1], remaining[i], remaining[(i + 1) % n]
            if cross(a, b, c) <= 0:
                continue  # reflex or flat corner: not an ear
            others = (q for q in remaining if q not in (a, b, c))
            if not any(cross(a, b, q) >= 0 and cross(b, c, q) >= 0 and cross(c, a, q) >= 0 for q in others):
                out.append((a, b, c))
                remaining.pop(i)
                break
        else:
            out.extend((remaining[0], remaining[j], remaining[j + 1]) for j in range(1, len(remaining) - 1))
            return out
    out.append(tuple(remaining))
    return out


@dataclass(frozen=True)
class _Corners:
    """Where each triangle corner reads a primvar of each interpolation."""

    corners: np.ndarray    # (T,3) face-vertex numbers (faceVarying)
    triangles: np.ndarray  # (T,3) point numbers (vertex, varying)
    faces: np.ndarray      # (T,) face numbers (uniform)
    point_count: int
    face_count: int
    corner_count: int

    def gather(self, values: np.ndarray, interpolation: str) -> np.ndarray | None:
        """Per-corner values (T,3,k) of a primvar, or None if its size does not fit its interpolation."""
        expected, index = {
            UsdGeom.Tokens.constant: (1, np.zeros_like(self.triangles)),
            UsdGeom.Tokens.uniform: (self.face_count, np.repeat(self.faces[:, None], 3, axis=1)),
            UsdGeom.Tokens.vertex: (self.point_count, self.triangles),
            UsdGeom.Tokens.varying: (self.point_count, self.triangles),
            UsdGeom.Tokens.faceVarying: (self.corner_count, self.corners),
        }.get(interpolation, (-1, None))
        return values[index] if len(values) == expected else None


def _authored_primvar(prim: Usd.Prim, name: str, time: Usd.TimeCode):
    """(flattened values, interpolation) of an authored primvar, or None."""
    pv = UsdGeom.PrimvarsAPI(prim).GetPrimvar(name)
    if not pv or not pv.HasAuthoredValue():
        return None
    values = pv.ComputeFlattened(time)
    return None if values is None else (np.asarray(values, dtype=np.float64), pv.GetInterpolation())


def _normals(prim, m: UsdGeom.Mesh, time, where: _Corners, report: Report) -> np.ndarray:
    """Unit per-corner normals (T,3,3) from primvars:normals or normals; (0,3,3) (faceted) if none."""
    source = _authored_primvar(prim, "normals", time)
    if source is None and m.GetNormalsAttr().HasAuthoredValue():
        values = m.GetNormalsAttr().Get(time)
        if values is not None:
            source = (np.asarray(values, dtype=np.float64), m.GetNormalsInterpolation())
    faceted = np.zeros((0, 3, 3))
    if source is None:
        return faceted
    values, interpolation = source
    if not np.all(np.isfinite(values)):
        raise UsdLoadError.at(prim, "normals contain NaN or infinity")
    normals = where.gather(values.reshape(-1, 3), interpolation)
    if normals is None:
        report.warn(f"mesh {prim.GetPath()}: {len(values)} normals do not fit interpolation "
                    f"'{interpolation}': drawn faceted")
        return faceted
    length = np.linalg.norm(normals, axis=2, keepdims=True)
    if np.any(length == 0):
        report.warn(f"mesh {prim.GetPath()}: zero-length normals: drawn faceted")
        return faceted
    return normals / length


def _corner_primvar(prim, time, where: _Corners, report: Report, name: str, kind: tuple) -> np.ndarray:
    """Per-corner values (T,3,k) of primvars:<name> (`kind`: _UV or _COLOUR, k its width), any interpolation,
    indices flattened; (0,3,k) when it is not authored or not usable (warned)."""
    source = _authored_primvar(prim, name, time)
    none = np.zeros((0, 3, kind[0]))
    if source is None:
        return none
    values, interpolation = source
    if not _usable(prim, name, kind, values, report):
        return none
    gathered = where.gather(values, interpolation)
    if gathered is None:
        _misfit(prim, name, kind, len(values), interpolation, report)
        return none
    return gathered
