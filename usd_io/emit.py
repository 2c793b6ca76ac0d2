"""Put the gprims a walk found into the scene builder, expanding PointInstancers.

Analytic shapes become one Shapes row per drawn copy (they are cheap); meshes
become one MeshPrototype per (source mesh, per-face materials) and one instance
per drawn copy, so the instance proxies of one scene-graph prototype (keyed by
the prim's path in the prototype) and the instances of a PointInstancer
prototype all share a single MeshPrototype. PointInstancers nest: a prototype
may hold instancers of its own, whose placements compose with the outer ones.

A mesh drawn with a displayColor that varies over it (`MaterialTable.wants_corner_colours`) gets
it per triangle corner (`TriMesh.corner_colours`), unless GeomSubsets bind other materials to
some of its faces (then the mean, warned); negative channels are clamped to 0 (warned).

Names: a prim drawn in place is named by its path; an instance of a
PointInstancer prototype by "<instancer>[<instance number>]:<prim path>".
"""

from __future__ import annotations

import numpy as np
from pxr import Usd, UsdGeom

from tracer.builder import SceneBuilder
from usd_io import geometry, instancer
from usd_io.materials import MaterialTable
from usd_io.report import Report
from usd_io.stage_cache import StageCache, reuse
from usd_io.subdiv_level import SubdivLevels
from usd_io.traverse import Found, walk
from usd_io.xforms import Transforms, invertible

IN_PLACE = (np.eye(4)[None], ("",))  # placements and name prefixes of prims drawn where they are


class GeometryEmitter:
    """Adds gprims to a SceneBuilder, sharing mesh prototypes between copies."""

    def __init__(self, builder: SceneBuilder, materials: MaterialTable, transforms: Transforms,
                 time: Usd.TimeCode, report: Report, levels: SubdivLevels | None = None,
                 cache: StageCache | None = None):
        self._builder, self._materials, self._transforms = builder, materials, transforms
        self._time, self._report, self._levels = time, report, levels
        self._cache = cache   # static meshes' triangles from earlier frames (usd_io.stage_cache)
        self._meshes: dict[tuple, geometry.TriMesh | None] = {}  # (source, uv primvar, colours) -> triangles
        self._prototypes: dict[tuple, int] = {}                # (source path, materials) -> prototype

    def add(self, found: Found, placements: np.ndarray = IN_PLACE[0], prefixes: tuple = IN_PLACE[1],
            enclosing: tuple[str, ...] = ()) -> None:
        """Draw `found` once per placement (n,4,4), naming each copy with its prefix."""
        for prim in found.gprims:
            self._gprim(prim, placements, prefixes)
        for prim in found.instancers:
            instancer.require_acyclic(prim, enclosing)
            path = str(prim.GetPath())
            for group in instancer.expand(prim, self._time, self._transforms, self._report):
                inner = walk(group.root, self._time, self._report, prototype=True, cache=self._cache)
                for light in inner.lights:
                    self._report.note("lights inside PointInstancer prototypes are not instanced", str(light.GetPath()),
                                      noun="light", tail="skipped")
                composed = np.einsum("aij,bjk->abik", placements, group.placements).reshape(-1, 4, 4)
                names = tuple(f"{outer}{path}[{i}]:" for outer in prefixes for i in group.ids)
                self.add(inner, composed, names, enclosing + (path,))

    def _gprim(self, prim: Usd.Prim, placements: np.ndarray, prefixes: tuple) -> None:
        world = placements @ self._transforms.world(prim)
        path = str(prim.GetPath())
        if str(prim.GetTypeName()) in ("Mesh", "Plane"):
            prototype = self._prototype(prim, world)
            if prototype is None:
                return
            for xform, prefix in zip(world, prefixes):
                if self._drawable(xform, path):
                    self._builder.instance(prototype, xform, prefix + path)
            return
        shape = reuse(self._cache, ("shape", path), prim, self._report,
                      lambda report: geometry.analytic(prim, self._time, report))
        if shape is None:
            return
        material = self._materials.for_prim(prim)
        if self._materials.uv_name(material):
            self._report.note("textured material on an analytic shape (no texture coordinates): drawn with "
                              "the texture's fallback colour", path)
        for xform, prefix in zip(world, prefixes):
            if self._drawable(xform, path):
                self._builder.shape(shape.kind, shape.params, xform @ shape.local, material, prefix + path)

    def _prototype(self, prim: Usd.Prim, worlds: np.ndarray) -> int | None:
        """The shared MeshPrototype of a Mesh or Plane with its current materials, or None if undrawable.

        A subdivision surface's level is chosen for the copies at `worlds` (n,4,4) it is first drawn with.
        """
        source = str(prim.GetPrimInPrototype().GetPath() if prim.IsInstanceProxy() else prim.GetPath())
        faces = reuse(self._cache, ("face count", str(prim.GetPath())), prim, self._report,
                      lambda report: geometry.face_count(prim, self._time))
        rows = self._materials.for_faces(prim, faces)
        uv_names = sorted({n for n in (self._materials.uv_name(int(r)) for r in np.unique(rows)) if n})
        uv_name = uv_names[0] if uv_names else "st"
        if len(uv_names) > 1:
            self._report.note(f"textures read different primvars {uv_names}: primvars:{uv_name} is used for "
                              "all", str(prim.GetPath()))
        colours = self._corner_colours_apply(prim, rows)
        key = (source, uv_name, colours)
        if key not in self._meshes:
            if prim.GetTypeName() == "Mesh":
                level = self._levels.for_copies(str(prim.GetPath()), worlds) if self._levels else 0
                self._meshes[key] = self._mesh(prim, uv_name, level, colours)
            else:
                self._meshes[key] = reuse(self._cache, ("plane", str(prim.GetPath())), prim, self._report,
                                          lambda report: geometry.plane(prim, self._time, report))
        tri = self._meshes[key]
        if tri is None:
            return None
        if uv_names and len(tri.corner_uvs) == 0:
            self._report.note(f"textured material on a mesh without usable primvars:{uv_name}: drawn with the "
                              "texture's fallback colour", str(prim.GetPath()))
        material = rows[tri.faces]
        key = (source, material.tobytes(), colours)
        if key not in self._prototypes:
            self._prototypes[key] = self._builder.prototype(
                tri.points, tri.triangles, material, corner_normals=tri.corner_normals,
                corner_uvs=tri.corner_uvs, name=source, corner_colours=self._clamped(tri.corner_colours, prim))
        return self._prototypes[key]

    def _mesh(self, prim: Usd.Prim, uv_name: str, level, colours: bool) -> geometry.TriMesh | None:
        """geometry.mesh, reused from an earlier frame (usd_io.stage_cache) when the mesh is static and its
        level cannot follow the camera: a fixed level, or a mesh that is not a subdivision surface."""
        def make(report):
            return geometry.mesh(prim, self._time, report, uv_name, level, colours)
        if callable(level):
            if UsdGeom.Mesh(prim).GetSubdivisionSchemeAttr().Get(self._time) != UsdGeom.Tokens.none:
                return make(self._report)   # the default level depends on where the camera is
            level = None                   # never asked for
        return reuse(self._cache, ("mesh", str(prim.GetPath()), uv_name, colours, level), prim, self._report, make)

    def _corner_colours_apply(self, prim: Usd.Prim, rows: np.ndarray) -> bool:
        """Whether the mesh takes its varying displayColor per corner: every face draws the display row."""
        if not self._materials.wants_corner_colours(prim):
            return False
        if np.all(rows == rows[0]):
            return True
        self._report.note("primvars:displayColor varies over the prim, but GeomSubsets bind other materials to "
                          "some faces (drawn with its mean)", str(prim.GetPath()))
        return False

    def _clamped(self, colours: np.ndarray, prim: Usd.Prim) -> np.ndarray:
        if np.any(colours < 0):
            self._report.note("primvars:displayColor has negative channels: clamped to 0", str(prim.GetPath()))
        return np.maximum(colours, 0.0)

    def _drawable(self, xform: np.ndarray, path: str) -> bool:
        if invertible(xform):
            return True
        self._report.note("zero-scale (singular) transform", path, tail="skipped")
        return False
