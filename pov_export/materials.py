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

A material with an image texture (`pov_export.textures`) gets a second declaration, used by
meshes with texture coordinates: P is the uv-mapped image (transmit all 1 - opacity) with
``diffuse`` = the factor that turns texels into rho (1 - metallic, or 1); any emission goes on
a layer of its own (P varies, so e/P is no constant).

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
from pov_export.textures import ExportedTexture, exported_textures
from tracer.dispersion import DISPERSION_EPSILON
from tracer.material_terms import MaterialTerms, albedo_factor, material_terms
from tracer.scene import Scene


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
    mats = scene.materials
    factor = albedo_factor(mats)
    blocks, refs = [], []
    for i, source in enumerate(mats.names):
        tex = names.identifier("T", source)
        interior = names.identifier("I", source) if terms.transparent[i] else None
        lines = [f"// material {comment(source)}", f"#declare {tex} = {_texture(terms, i, ambient)};"]
        uv_tex = None
        image = images.get(int(mats.diffuse_texture[i]))
        if image is not None:
            uv_tex = names.identifier("TU", source)
            lines.append(f"#declare {uv_tex} = {_image_texture(terms, i, image, float(factor[i]), ambient)};")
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


def _image_texture(terms: MaterialTerms, i: int, image: ExportedTexture, factor: float, ambient: bool = False) -> str:
    """The material with its albedo from the image (see the docstring). With transmit t the pigment's
    colour is (1-t) P (`ExportedTexture.pigment`), so diffuse is divided by 1 - t once more."""
    op, e = float(terms.opacity[i]), terms.emission[i]
    if not (op > 0 and np.any(e > 0)):
        diffuse = factor / op if op > 0 else 0.0
        finish = _finish(terms, i, diffuse=diffuse, highlight_scale=1.0, emission=np.zeros(3), ambient=ambient)
        return f"texture {{ {image.pigment(1.0 - op)} {finish} }}"
    t = 1.0 - 0.5 * op   # two layers, as `_layered_texture`
    tb = (1.0 - op) / t
    top = f"texture {{ pigment {{ rgbt {vec([*(2.0 * e), t])} }} finish {{ diffuse 0 emission 1 }} }}"
    finish = _finish(terms, i, diffuse=2.0 * factor / (1.0 - tb), highlight_scale=1.0 / t, emission=np.zeros(3),
                     ambient=ambient)
    return f"texture {{ {image.pigment(tb)} {finish} }}\n  {top}"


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
            ambient: bool = False) -> str:
    """ambient: the scene has a dome; POV-Ray's ambient (ambient * ambient_light * pigment, weighted
    like diffuse) must equal the tracer's rho * Lbar, so the finish's ambient equals its diffuse."""
    parts = [f"diffuse {num(diffuse)}"]
    if ambient:
        parts.insert(0, f"ambient {num(diffuse)}")
    ks = float(terms.highlight[i]) * highlight_scale
    if ks > 0:
        parts.append(f"specular {num(ks)} roughness {num(1.0 / float(terms.exponent[i]))}")
    if np.any(emission > 0):
        parts.append(f"emission {rgb(emission)}")
    g = float(terms.gloss[i])
    if g > 0 and terms.transparent[i]:
        parts.append(f"reflection {{ 0, {num(g)} fresnel on }} conserve_energy")
    elif g > 0 and np.any(np.maximum(terms.f0[i], terms.f90[i]) > 0):
        parts.append(f"reflection {{ {rgb(g * terms.f0[i])}, {rgb(g * terms.f90[i])} falloff 5 }}")
    return "finish { " + " ".join(parts) + " }"
