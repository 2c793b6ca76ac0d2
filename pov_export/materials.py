"""Material rows -> ``#declare``d POV-Ray textures and interiors (docs/shading.md, SDL columns).

Every number comes from `tracer.material_terms`, so POV-Ray shades with exactly
the coefficients the tracer uses. What POV-Ray computes with them (3.7
``Trace::ComputeLightedTexture``), per texture layer with pigment colour P,
transmit t, accumulated filter f of the layers above (1 for the top layer):

    f * [ (1-t) (P*emission + diffuse P C (N.L)) + specular (N.H)^(1/roughness) C ]
    + reflection weight * reflected ray           (not scaled by f)
    + f * t * (1 - reflection weight, with conserve_energy) * transmitted ray

A single layer with P = rho, t = 1 - opacity, diffuse 1 is the contract; emission
is written as e/rho per channel, because POV-Ray multiplies it by the pigment.
Where a channel has rho = 0 but e > 0 that division is impossible, and the
material becomes two layers (`_layered_texture`), which the contract allows.

A material with texture maps (`pov_export.textures`) gets a second declaration, used by meshes
with texture coordinates (`_mapped_texture`): P is the diffuseColor image or constant (transmit
1 - opacity) with ``diffuse`` = the factor that turns it into rho (1 - metallic, or 1); emission,
constant or an emissiveColor image, goes on a layer of its own (P varies, so e/P is no constant);
scalar maps (roughness, metallic, specularColor) choose between finishes with a ``texture_map``
over their ``pigment_pattern``, one entry per value in `PATTERN_ENTRIES` steps over the map's range
(nested for two maps), each entry the terms `tracer.material_terms.row_terms` gives at that value.

A mesh with corner colours (`MeshPrototype.corner_colours`, displayColor per vertex or face) gets
one texture per distinct corner albedo: the material's declaration with P = f c
(`MaterialRef.coloured`); ``mesh2`` interpolates the three corner textures of each face with the
hit's barycentrics, and POV-Ray's result is linear in P, so it is the contract's interpolated rho.

A dispersive transparent material's interior adds ``dispersion D dispersion_samples N``
(docs/shading.md, "Dispersion").
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from pov_export.literals import num, rgb, vec
from pov_export.names import NameTable, comment
from pov_export.textures import PATTERN_SLOTS, cutout_slot, exported_textures, pattern_textures, scalar_map_slots
from tracer.dispersion import DISPERSION_EPSILON
from tracer.material_terms import MaterialTerms, albedo_factor, cut_everywhere, material_terms, row_terms
from tracer.scene import MAP_DIFFUSE, MAP_EMISSIVE, MAP_OPACITY, MAP_SPECULAR, Scene

#: A surface that is not there: what a cut-out is where its opacity is below the threshold. Transmit 1
#: lets camera and shadow rays through unchanged (no interior: no refraction).
CLEAR = "pigment { rgbt 1 } finish { ambient 0 diffuse 0 }"

#: texture_map entries per scalar map, by how many scalar maps a material has (nested when two).
PATTERN_ENTRIES = {1: 33, 2: 17}


@dataclass(frozen=True)
class MaterialRef:
    """How objects refer to one declared material."""

    texture: str             # identifier of the declared texture
    interior: str | None     # identifier of the declared interior (transparent materials only)
    ior: float
    uv_texture: str | None = None   # identifier of the image-textured declaration (meshes with uvs)
    terms: MaterialTerms | None = field(default=None, repr=False, compare=False)   # for `coloured`
    row: int = -1
    ambient: bool = False
    factor: float = 1.0      # `tracer.material_terms.albedo_factor`: a colour in place of diffuseColor -> rho

    def coloured(self, colour) -> tuple[str, bool]:
        """(SDL, layered): this material's texture with diffuseColor replaced by `colour` (3,) (a vertex
        colour: rho = factor colour), emission and highlight unchanged; layered when it is two
        ``texture`` statements (`needs_layers`), which only a declaration can hold."""
        rho = self.factor * np.asarray(colour, dtype=np.float64)
        return _texture(self.terms, self.row, self.ambient, rho), needs_layers(self.terms, self.row, rho)

    def for_uvs(self, has_uvs: bool) -> str:
        """The texture identifier for a surface with (or without) texture coordinates."""
        return self.uv_texture if (has_uvs and self.uv_texture) else self.texture

    def object_modifiers(self, has_uvs: bool = False) -> str:
        """``texture { T } [interior { I }]`` for an object that uses this material."""
        text = f"texture {{ {self.for_uvs(has_uvs)} }}"
        return text + (f" interior {{ {self.interior} }}" if self.interior else "")


def declare_materials(scene: Scene, names: NameTable) -> tuple[str, list[MaterialRef]]:
    """SDL declaring every material of the scene, and one `MaterialRef` per material row."""
    terms = material_terms(scene.materials)
    ambient = scene.environment is not None   # the dome's ambient term: finish ambient = diffuse
    images = exported_textures(scene)
    patterns = pattern_textures(scene)
    mats = scene.materials
    factor = albedo_factor(mats)
    gone = cut_everywhere(mats)   # cut-outs whose constant opacity removes them where no map applies
    blocks, refs = [], []
    for i, source in enumerate(mats.names):
        tex = names.identifier("T", source)
        interior = names.identifier("I", source) if terms.transparent[i] else None
        plain = f"texture {{ {CLEAR} }}" if gone[i] else _texture(terms, i, ambient)
        lines = [f"// material {comment(source)}", f"#declare {tex} = {plain};"]
        uv_tex = None
        mapped = _mapped_texture(scene, terms, i, images, patterns, ambient)
        if mapped is not None:
            uv_tex = names.identifier("TU", source)
            lines.append(f"#declare {uv_tex} = {mapped};")
        if interior:
            lines.append(f"#declare {interior} = interior {{ {_interior(scene, terms, i)} }};")
        blocks.append("\n".join(lines))
        refs.append(MaterialRef(tex, interior, float(terms.ior[i]), uv_tex, terms, i, ambient, float(factor[i])))
    return "\n\n".join(blocks), refs


def _interior(scene: Scene, terms: MaterialTerms, i: int) -> str:
    """``ior I`` and, for a dispersive material, ``dispersion D dispersion_samples N`` (N: the
    scene's spectral samples, so both renderers split white light into the same bands)."""
    text = f"ior {num(terms.ior[i])}"
    d = float(scene.materials.dispersion[i])
    if abs(d - 1.0) >= DISPERSION_EPSILON:
        text += f" dispersion {num(d)} dispersion_samples {int(scene.settings.spectral_samples)}"
    return text


def needs_layers(terms: MaterialTerms, i: int, rho=None) -> bool:
    """True when emission cannot ride on the pigment: some channel emits with rho = 0 (and opacity > 0).
    rho: the albedo to use instead of the row's (a vertex colour's)."""
    rho = terms.albedo[i] if rho is None else rho
    return bool(terms.opacity[i] > 0 and np.any((terms.emission[i] > 0) & (rho <= 0)))


def _texture(terms: MaterialTerms, i: int, ambient: bool = False, rho=None) -> str:
    if needs_layers(terms, i, rho):
        return _layered_texture(terms, i, ambient, rho)
    return _single_texture(terms, i, ambient, rho)


def _mapped_texture(scene: Scene, terms: MaterialTerms, i: int, images: dict, patterns: dict,
                    ambient: bool = False) -> str | None:
    """Material i as meshes with texture coordinates see it through its maps (see the docstring), or None
    when no map of it is drawn. With transmit t an image pigment's colour is (1-t) P
    (`ExportedTexture.pigment`), so its diffuse is divided by 1 - t once more."""
    mats = scene.materials
    image = images.get(int(mats.maps[i, MAP_DIFFUSE]))
    glow = images.get(int(mats.maps[i, MAP_EMISSIVE]))
    scalars = [(patterns[(int(mats.maps[i, slot]), slot)], slot) for slot in scalar_map_slots(scene, i)
               if (int(mats.maps[i, slot]), slot) in patterns]
    cut = patterns.get((int(mats.maps[i, MAP_OPACITY]), MAP_OPACITY)) if cutout_slot(scene, i) else None
    if image is None and glow is None and not scalars and cut is None:
        return None
    if cut is None and cut_everywhere(mats)[i]:
        return None      # no surface where no opacity map applies: `T_<name>` is CLEAR
    op, e = float(terms.opacity[i]), terms.emission[i]
    # POV-Ray cannot layer over a patterned texture: a cut-out drops its emission (warned)
    layered = op > 0 and (glow is not None or np.any(e > 0)) and cut is None
    fixed = {}
    if layered and scalars:   # POV-Ray cannot layer over a patterned texture: the maps' means (warned)
        fixed = {PATTERN_SLOTS[slot]: ((p.mean,) * 3 if slot == MAP_SPECULAR else p.mean) for p, slot in scalars}
        scalars = []
    t = 1.0 - 0.5 * op if layered else 1.0          # the emission layer's transmit
    tb = (1.0 - op) / t                             # the base layer's, so that the total is 1 - opacity
    if image is not None:
        pigment = image.pigment(tb)
        scale = 0.0 if op <= 0 else 2.0 / (1.0 - tb) if layered else 1.0 / op
    else:
        pigment = f"pigment {{ rgbt {vec([*mats.diffuse[i].clip(0.0, None), tb])} }}"
        scale = 2.0 if layered else 1.0

    def body(level: int, inputs: dict) -> str:
        """The texture body for the scalar maps from `level` on, the maps before it fixed at `inputs`."""
        if level == len(scalars):
            at, row = (row_terms(mats, i, **inputs), 0) if inputs else (terms, i)
            factor = 1.0 if mats.use_specular_workflow[i] else 1.0 - _metallic(mats, i, inputs)
            finish = _finish(terms, i, diffuse=factor * scale, highlight_scale=1.0 / t, emission=np.zeros(3),
                             ambient=ambient, highlight=(float(at.highlight[row]), float(at.exponent[row])))
            return f"{pigment} {finish}"
        pattern, slot = scalars[level]
        n = PATTERN_ENTRIES[len(scalars)] if pattern.hi > pattern.lo else 2   # a constant map: two equal entries
        entries = []
        for j in range(n):
            x = pattern.lo + j / (n - 1) * (pattern.hi - pattern.lo)
            value = (x, x, x) if slot == MAP_SPECULAR else x
            entries.append(f"[{num(j / (n - 1))} {body(level + 1, dict(inputs, **{PATTERN_SLOTS[slot]: value}))}]")
        return f"{pattern.image.pattern()} texture_map {{ {' '.join(entries)} }}"

    base = f"texture {{ {_cut_out(cut, float(mats.opacity_threshold[i]), body(0, fixed))} }}"
    if not layered:
        return base
    if glow is not None:
        top = f"texture {{ {glow.pigment(t)} finish {{ diffuse 0 emission {num(4.0 / op)} }} }}"
    else:
        top = f"texture {{ pigment {{ rgbt {vec([*(2.0 * e), t])} }} finish {{ diffuse 0 emission 1 }} }}"
    return f"{base}\n  {top}"


def _cut_out(cut, threshold: float, body: str) -> str:
    """`body` where the opacity pattern `cut` is at least `threshold`, CLEAR below (a step in a texture_map
    over the normalised opacity: the tracer's test of the bilinear opacity against the threshold)."""
    if cut is None or cut.lo >= threshold:
        return body
    if cut.hi < threshold:
        return CLEAR
    f = num((threshold - cut.lo) / (cut.hi - cut.lo))
    return f"{cut.image.pattern()} texture_map {{ [0 {CLEAR}] [{f} {CLEAR}] [{f} {body}] [1 {body}] }}"


def _metallic(mats, i: int, inputs: dict) -> float:
    """Material i's metallic, or the value a metallic map's entry gives."""
    return float(np.clip(inputs.get("metallic", mats.metallic[i]), 0.0, 1.0))


def _single_texture(terms: MaterialTerms, i: int, ambient: bool = False, rho=None) -> str:
    rho = terms.albedo[i] if rho is None else rho
    op, e = float(terms.opacity[i]), terms.emission[i]
    emission = np.divide(e, rho, out=np.zeros(3), where=rho > 0) if op > 0 else np.zeros(3)
    finish = _finish(terms, i, diffuse=1.0, highlight_scale=1.0, emission=emission, ambient=ambient)
    return f"texture {{ pigment {{ rgbt {vec([*rho, 1.0 - op])} }} {finish} }}"


def _layered_texture(terms: MaterialTerms, i: int, ambient: bool = False, rho=None) -> str:
    """Two layers for emission with rho = 0 somewhere (opacity > 0).

    Top layer: pigment rgbt <2e, t> with t = 1 - opacity/2, finish emission 1,
    nothing else: it adds (1-t) 2e = opacity e, and lets t through.
    Bottom layer, seen through t: transmit (1-opacity)/t (so the total is 1-opacity),
    hence its own opacity is (opacity/2)/t; diffuse 2 and specular ks/t restore
    opacity*rho and ks. Its reflection is not scaled by the layer above.
    """
    rho = terms.albedo[i] if rho is None else rho
    op, e = float(terms.opacity[i]), terms.emission[i]
    t = 1.0 - 0.5 * op
    top = f"texture {{ pigment {{ rgbt {vec([*(2.0 * e), t])} }} finish {{ diffuse 0 emission 1 }} }}"
    finish = _finish(terms, i, diffuse=2.0, highlight_scale=1.0 / t, emission=np.zeros(3), ambient=ambient)
    bottom = f"texture {{ pigment {{ rgbt {vec([*rho, (1.0 - op) / t])} }} {finish} }}"
    return f"{bottom}\n  {top}"  # POV-Ray stacks later textures on top of earlier ones


def _finish(terms: MaterialTerms, i: int, *, diffuse: float, highlight_scale: float, emission,
            ambient: bool = False, highlight: tuple | None = None) -> str:
    """ambient: the scene has a dome; POV-Ray's ambient (ambient * ambient_light * pigment, weighted
    like diffuse) must equal the tracer's rho * Lbar, so the finish's ambient equals its diffuse.
    highlight: (ks, n) where a map sets them, else the material's."""
    parts = [f"diffuse {num(diffuse)}"]
    if ambient:
        parts.insert(0, f"ambient {num(diffuse)}")
    ks, n = highlight if highlight is not None else (float(terms.highlight[i]), float(terms.exponent[i]))
    ks *= highlight_scale
    if ks > 0:
        parts.append(f"specular {num(ks)} roughness {num(1.0 / n)}")
    if np.any(emission > 0):
        parts.append(f"emission {rgb(emission)}")
    g = float(terms.gloss[i])
    if g > 0 and terms.transparent[i]:
        parts.append(f"reflection {{ 0, {num(g)} fresnel on }} conserve_energy")
    elif g > 0 and np.any(np.maximum(terms.f0[i], terms.f90[i]) > 0):
        parts.append(f"reflection {{ {rgb(g * terms.f0[i])}, {rgb(g * terms.f90[i])} falloff 5 }}")
    return "finish { " + " ".join(parts) + " }"
