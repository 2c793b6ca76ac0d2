"""Material bindings -> rows of the scene's material table (UsdPreviewSurface inputs).

A gprim's material is `ComputeBoundMaterial` (purpose `full`, falling back to
all-purpose bindings; collection bindings and binding strength resolved by USD),
its surface the shader `ComputeSurfaceSource` finds. GeomSubsets of family
`materialBind` give per-face materials. Rows are deduplicated: one per bound
Material (a Material inside a scene-graph instance counts once, by its path in
the prototype), one per distinct displayColor/displayOpacity, one `<default>`.

Values: an authored input is read at the conversion's time (through connections
to material interface inputs); an unauthored one takes the fallback the Sdr
registry gives for UsdPreviewSurface, as does an input connected to another
shader (warned), except the inputs of `tracer.scene.MAP_INPUTS` driven by a UsdUVTexture
(`usd_io.textures`): the material row's `maps` then point at the textures, and its constant
inputs are the textures' fallbacks. A prim without a material uses
its (possibly inherited) primvars:displayColor / displayOpacity, else the
UsdPreviewSurface fallbacks (0.18 grey). A displayColor that varies over a prim (interpolation
uniform, vertex, varying or faceVarying) gives the row its mean; a Mesh draws it per corner
(`wants_corner_colours`, `usd_io.geometry`), any other prim with the mean (warned), as does a
varying displayOpacity (the kernel's opacity is one per material). Inputs the shading contract does not
honour are warned when a material authors a value other than the fallback.

Dispersion (UsdPreviewSurface has none): the custom attribute `float whitted:dispersion`
on the Material prim, else on its UsdPreviewSurface shader prim, POV-Ray's meaning (the
ratio of the ior at the violet end of the visible range to the ior at the red end;
1 = none, the fallback). It must be a finite number > 0 (else an error naming the prim);
on an opaque material (opacity 1) it has no effect (warned).

Out of range: roughness, metallic and opacity outside [0, 1] (UsdPreviewSurface's range) are
clamped and negative colour channels set to 0, each warned naming the material; an ior <= 0
and non-finite values are errors (`tracer.scene.Materials`).
"""

from __future__ import annotations

from functools import cache

import numpy as np
from pxr import Sdr, Usd, UsdGeom, UsdShade

from tracer import scene as S
from tracer.builder import SceneBuilder
from usd_io import materialx, valuetypes
from usd_io.report import Report, UsdLoadError
from usd_io.stage_cache import StageCache, fact, reuse
from usd_io.textures import TextureReader
from usd_io.values import describe, same_kind

# UsdPreviewSurface input -> SceneBuilder.material keyword.
INPUTS = {"diffuseColor": "diffuse", "specularColor": "specular", "useSpecularWorkflow": "use_specular_workflow",
          "metallic": "metallic", "roughness": "roughness", "opacity": "opacity", "ior": "ior",
          "emissiveColor": "emissive", "opacityThreshold": "opacity_threshold"}
# Inputs docs/shading.md does not honour: warned when authored with an effect.
UNSUPPORTED_INPUTS = ("clearcoat", "clearcoatRoughness", "normal", "displacement", "occlusion", "opacityMode")
DEFAULT_NAME = "<default>"
DISPLAY_KINDS = {"displayColor": valuetypes.COLORS, "displayOpacity": valuetypes.SCALARS}
#: The custom attribute that carries a material's dispersion (docs/usd_mapping.md).
DISPERSION_ATTR = "whitted:dispersion"


def _face_subsets(prim: Usd.Prim) -> list:
    """The prim's GeomSubsets of family materialBind whose elements are faces (elementType is uniform)."""
    return [subset for subset in UsdShade.MaterialBindingAPI(prim).GetMaterialBindSubsets()
            if subset.GetElementTypeAttr().Get() == UsdGeom.Tokens.face]


@cache
def preview_fallback(name: str):
    """The Sdr registry's fallback for a UsdPreviewSurface input."""
    node = Sdr.Registry().GetShaderNodeByIdentifier("UsdPreviewSurface")
    return node.GetShaderInput(name).GetDefaultValue()


class MaterialTable:
    """Assigns material rows to prims, adding each distinct material to the builder once."""

    def __init__(self, builder: SceneBuilder, time: Usd.TimeCode, report: Report,
                 looks: materialx.Looks | None = None, cache: StageCache | None = None):
        self._builder, self._time, self._report = builder, time, report
        self._looks = looks   # MaterialX documents the stage references (usd_io.materialx)
        self._cache = cache   # what earlier frames of the stage converted that time cannot change
        self._rows: dict = {}
        self._textures = TextureReader(builder, time, report, cache)
        self._uv_names: dict[int, str] = {}   # textured row -> primvar its texture coordinates come from
        self._corner_colours: set[str] = set()   # meshes drawn with their display colour per corner

    def uv_name(self, row: int) -> str | None:
        """The primvar a textured material row reads texture coordinates from; None if not textured."""
        return self._uv_names.get(row)

    def wants_corner_colours(self, prim: Usd.Prim) -> bool:
        """True when `for_prim` gave the mesh its display colour and that colour varies over it: the mesh's
        triangles should take primvars:displayColor per corner (the row holds its mean, unwarned)."""
        return str(prim.GetPath()) in self._corner_colours

    def for_prim(self, prim: Usd.Prim) -> int:
        """The row of the material bound to `prim`, or of its display colour, or `<default>`."""
        # bindings are relationships and collections: no time code changes them
        material, rel = fact(self._cache, ("binding", str(prim.GetPath())), lambda: UsdShade.MaterialBindingAPI(
            prim).ComputeBoundMaterial(UsdShade.Tokens.full))
        look = self._look(material, rel, prim)
        if look is not None:
            return self._mtlx(look)
        return self._material(material) if material else self._display(prim)

    def for_faces(self, prim: Usd.Prim, face_count: int) -> np.ndarray:
        """(F,) material rows per face of a mesh: GeomSubset bindings over the prim's own."""
        rows = np.full(face_count, self.for_prim(prim), dtype=np.int32)
        for subset in fact(self._cache, ("face subsets", str(prim.GetPath())), lambda: _face_subsets(prim)):
            faces = reuse(self._cache, ("subset faces", str(subset.GetPath()), face_count), subset.GetPrim(),
                          self._report, lambda report: self._subset_faces(subset, face_count, report))
            rows[faces] = self.for_prim(subset.GetPrim())
        return rows

    def _subset_faces(self, subset: UsdGeom.Subset, face_count: int, report) -> np.ndarray:
        """The subset's face indices below `face_count` (the others warned and ignored)."""
        faces = np.asarray(subset.GetIndicesAttr().Get(self._time) or [], dtype=np.int64)
        inside = (faces >= 0) & (faces < face_count)
        if not np.all(inside):
            report.note("GeomSubset indices out of range (ignored)", str(subset.GetPath()), noun="subset")
        return faces[inside]

    # -- MaterialX ----------------------------------------------------------
    def _look(self, material: UsdShade.Material, rel: Usd.Relationship, prim: Usd.Prim):
        """The MaterialX material the binding names (the bound path need not exist on the stage)."""
        if not self._looks:
            return None
        if material:
            path = str(material.GetPath())
        else:
            targets = [t for t in (rel.GetTargets() if rel else []) if t.IsPrimPath()]
            if not targets:
                return None
            path = str(targets[0])
        return self._looks.find(path, str(prim.GetPath()))

    def _mtlx(self, look: materialx.Look) -> int:
        key = ("mtlx", look.path)
        if key in self._rows:
            return self._rows[key]
        from usd_io import mtlx_surface   # loads MaterialX: only for a stage with MaterialX looks
        surface = mtlx_surface.surface(look, self._report)
        if surface is None:
            self._rows[key] = self._default()
            return self._rows[key]
        values = dict(surface.values, dispersion=1.0)
        image = surface.image
        texture = -1 if image is None else self._textures.file_row(
            image.file, image.space, image.channel, image.wraps, (image.scale,) * 3, (0.0, 0.0, 0.0),
            image.name, values["diffuse"])
        row = self._row(key, look.path, dict(values, maps={S.MAP_DIFFUSE: texture}) if texture >= 0 else values)
        if texture >= 0:
            self._uv_names[row] = image.varname
        return row

    # -- rows -------------------------------------------------------------
    def _row(self, key, name: str, values: dict) -> int:
        if key not in self._rows:
            self._rows[key] = self._builder.material(name, **_in_range(values, name, self._report))
        return self._rows[key]

    def _default(self) -> int:
        return self._row(DEFAULT_NAME, DEFAULT_NAME, _preview_values(preview_fallback))

    def _material(self, material: UsdShade.Material) -> int:
        prim = material.GetPrim()
        path = str(prim.GetPath())
        key = ("material", str(prim.GetPrimInPrototype().GetPath()) if prim.IsInstanceProxy() else path)
        if key in self._rows:
            return self._rows[key]
        values, bindings = reuse(self._cache, key, prim, self._report, lambda report: self._surface(
            material, prim, path, report), keep=lambda result: not any(result[1].values()))   # no textures
        if values is None:
            self._rows[key] = self._default()
            return self._rows[key]
        maps = {slot: b.row for slot, b in enumerate(bindings.get(n) for n in S.MAP_INPUTS) if b and b.row >= 0}
        if S.MAP_OPACITY in maps and not values["opacity_threshold"] > 0:
            self._report.note(f"an opacity map without opacityThreshold > 0 is not drawn (only cut-outs are): "
                              "the constant opacity is used", path, noun="material")
            del maps[S.MAP_OPACITY]
        if not maps:
            return self._row(key, path, values)
        row = self._row(key, path, dict(values, maps=maps))
        names = [bindings[S.MAP_INPUTS[slot]].varname for slot in sorted(maps)]
        if len(set(names)) > 1:
            self._report.note(f"the textures read different primvars {sorted(set(names))}: primvars:{names[0]} "
                              "is used for all", path, noun="material")
        self._uv_names[row] = names[0]
        return row

    def _surface(self, material: UsdShade.Material, prim: Usd.Prim, path: str, report) -> tuple[dict | None, dict]:
        """The material's UsdPreviewSurface values (None: no such surface, drawn with the default) and
        the texture bindings of its mapped inputs (`usd_io.textures`); its warnings go to `report`."""
        saved, self._report = self._report, report
        try:
            return self._read_surface(material, prim, path)
        finally:
            self._report = saved

    def _read_surface(self, material: UsdShade.Material, prim: Usd.Prim, path: str) -> tuple[dict | None, dict]:
        shader, _, _ = material.ComputeSurfaceSource()
        if not shader or shader.GetShaderId() != "UsdPreviewSurface":
            what = f"shader {shader.GetShaderId() or shader.GetPath()}" if shader else "no surface shader"
            self._report.note(f"material with {what} (only UsdPreviewSurface is supported): drawn with "
                              "the default material", path, noun="material")
            return None, {}
        bindings = {name: self._textures.binding(shader, name, preview_fallback(name)) for name in S.MAP_INPUTS}
        for name in UNSUPPORTED_INPUTS:
            value, driven = self._resolve(shader, name)
            if name == "normal" and bindings[name] is not None:
                continue
            if driven or (value is not None and value != preview_fallback(name)):
                self._report.note(f"UsdPreviewSurface input {name} is not supported (ignored)", path,
                                  noun="material")
        values = _preview_values(lambda name: (bindings[name].colour if bindings.get(name)
                                               else self._input(shader, name, path)))
        values["dispersion"] = self._dispersion(prim, shader.GetPrim(), values["opacity"])
        return values, bindings

    def _dispersion(self, material: Usd.Prim, shader: Usd.Prim, opacity: float) -> float:
        """`whitted:dispersion` of the Material prim, else of its surface shader, else 1 (none)."""
        for prim in (material, shader):
            attr = prim.GetAttribute(DISPERSION_ATTR)
            if not (attr and attr.HasAuthoredValue()):
                continue
            value = attr.Get(self._time)
            try:
                d = float(value)
            except (TypeError, ValueError):
                raise UsdLoadError.at(prim, f"{DISPERSION_ATTR} must be a number, got {value!r}") from None
            if not (np.isfinite(d) and d > 0.0):
                raise UsdLoadError.at(prim, f"{DISPERSION_ATTR} must be a finite number > 0 "
                                            f"(1 = no dispersion), got {d}")
            if d != 1.0 and not opacity < 1.0:
                self._report.note(f"{DISPERSION_ATTR} on an opaque material (opacity 1) has no effect",
                                  str(material.GetPath()), noun="material")
            return d
        return 1.0

    def _resolve(self, shader: UsdShade.Shader, name: str):
        """(value at the conversion's time or None if unauthored, whether another shader drives the input).

        Connections to material interface inputs are followed (GetValueProducingAttributes).
        """
        inp = shader.GetInput(name)
        sources = inp.GetValueProducingAttributes() if inp else []
        if not sources:
            return None, False
        if UsdShade.Utils.GetType(sources[0].GetName()) == UsdShade.AttributeType.Output:
            return None, True
        value = sources[0].Get(self._time)
        if value is not None and not same_kind(value, preview_fallback(name)):
            self._report.note(f"UsdPreviewSurface input {name} holds {describe(value)}, not a value of its type: "
                              "its fallback is used", str(shader.GetPath()), noun="shader")
            return None, False
        if value is not None and not isinstance(value, str) and not np.all(np.isfinite(np.asarray(value, float))):
            raise UsdLoadError.at(shader.GetPrim(), f"input {name} is not finite ({value})")
        return value, False

    def _input(self, shader: UsdShade.Shader, name: str, material_path: str):
        """An honoured input's value, or its Sdr fallback when unauthored or driven by a shader (warned)."""
        value, driven = self._resolve(shader, name)
        if driven:
            self._report.note(f"UsdPreviewSurface input {name} is connected to a shader (only a UsdUVTexture "
                              f"on {', '.join(S.MAP_INPUTS)} is supported): its fallback is used", material_path,
                              noun="material")
        return preview_fallback(name) if value is None else value

    def _display(self, prim: Usd.Prim) -> int:
        per_corner = _varies_per_corner(prim, self._time)
        if per_corner:
            self._corner_colours.add(str(prim.GetPath()))
        colour = self._display_primvar(prim, "displayColor", quiet=per_corner)
        opacity = self._display_primvar(prim, "displayOpacity")
        if colour is None and opacity is None:
            return self._default()
        values = _preview_values(preview_fallback)
        if colour is not None:
            values["diffuse"] = tuple(float(c) for c in colour)
        if opacity is not None:
            values["opacity"] = float(opacity[0])
        key = ("display", values["diffuse"], values["opacity"])
        name = "<displayColor ({:.4g}, {:.4g}, {:.4g})".format(*values["diffuse"])
        name += (f" displayOpacity {values['opacity']:.4g}>" if opacity is not None else ">")
        return self._row(key, name, values)

    def _display_primvar(self, prim: Usd.Prim, name: str, quiet: bool = False) -> np.ndarray | None:
        """A display primvar (found with inheritance) as one value; a varying one gives its mean (warned
        unless `quiet`: the mesh draws it per corner)."""
        primvar = UsdGeom.PrimvarsAPI(prim).FindPrimvarWithInheritance(name)
        problem = primvar and valuetypes.mistyped(primvar.GetAttr(), DISPLAY_KINDS[name])
        if problem:   # the geometry is still good: only the colour is unusable
            self._report.warn(f"{prim.GetPath()}: {problem}: ignored (drawn with the default material)")
            return None
        value = primvar.ComputeFlattened(self._time) if primvar else None
        if value is None or len(value) == 0:
            return None
        values = np.asarray(value, dtype=np.float64).reshape(len(value), -1)
        if not np.all(np.isfinite(values)):
            raise UsdLoadError.at(prim, f"primvars:{name} is not finite")
        if np.any(values != values[0]) and not quiet:
            self._report.note(f"primvars:{name} varies over the prim (drawn with its mean)", str(prim.GetPath()))
        return values.mean(axis=0)


def _varies_per_corner(prim: Usd.Prim, time: Usd.TimeCode) -> bool:
    """True for a Mesh whose own primvars:displayColor, well typed and finite, is not constant
    (uniform, vertex, varying or faceVarying interpolation) and holds more than one colour."""
    primvar = UsdGeom.PrimvarsAPI(prim).GetPrimvar("displayColor")
    if (prim.GetTypeName() != "Mesh" or not primvar or not primvar.HasAuthoredValue()
            or primvar.GetInterpolation() == UsdGeom.Tokens.constant
            or valuetypes.mistyped(primvar.GetAttr(), DISPLAY_KINDS["displayColor"])):
        return False
    value = primvar.ComputeFlattened(time)
    values = np.asarray(value if value is not None else [], dtype=np.float64).reshape(-1, 3)
    return len(values) > 1 and bool(np.all(np.isfinite(values))) and bool(np.any(values != values[0]))


#: UsdPreviewSurface inputs with a documented range [0, 1], by SceneBuilder.material keyword.
UNIT_RANGE = {"roughness": "roughness", "metallic": "metallic", "opacity": "opacity",
              "opacity_threshold": "opacityThreshold"}
#: Colours that cannot be negative.
COLOURS = {"diffuse": "diffuseColor", "specular": "specularColor", "emissive": "emissiveColor"}


def _in_range(values: dict, name: str, report: Report) -> dict:
    """`values` with roughness, metallic and opacity clamped to [0, 1] and negative colour channels to 0,
    each clamp warned once naming the material (a value out of range is a mistake in the stage, and
    the shading contract defines nothing there). NaN and infinity are left for the scene to refuse."""
    out = dict(values)
    for key, attr in UNIT_RANGE.items():
        v = out.get(key)
        if v is not None and np.isfinite(v) and not 0.0 <= v <= 1.0:
            out[key] = min(max(v, 0.0), 1.0)
            report.note(f"UsdPreviewSurface inputs:{attr} outside [0, 1]: clamped", name, noun="material")
    for key, attr in COLOURS.items():
        c = out.get(key)
        if c is not None and any(x < 0 for x in c):
            out[key] = tuple(max(x, 0.0) for x in c)
            report.note(f"UsdPreviewSurface inputs:{attr} has negative channels: clamped to 0", name,
                        noun="material")
    return out


def _preview_values(read) -> dict:
    """SceneBuilder.material keywords from `read(input name)` for every honoured input."""
    values = {key: read(name) for name, key in INPUTS.items()}
    out = {key: (tuple(float(c) for c in v) if key in ("diffuse", "specular", "emissive") else float(v))
           for key, v in values.items()}
    out["use_specular_workflow"] = bool(values["use_specular_workflow"])
    return out
