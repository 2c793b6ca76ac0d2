"""UsdPreviewSurface inputs -> the closed-form shading coefficients of docs/shading.md.

One function, used by the kernel's scene packer and by the SDL writer, so both
renderers shade with exactly the same numbers. Pure numpy, no Numba.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracer.columns import (T_COLS, T_DIFFUSE, T_EMISSIVE, T_F0D, T_METALLIC, T_OPACITY, T_ROUGHNESS, T_SPECULAR,
                            T_SPECWF)
from tracer.scene import Materials

#: Cap on the Blinn exponent: keeps mirror highlights a visible dot rather than a 1e10 spike.
MAX_HIGHLIGHT_EXPONENT = 1.0e4
#: Roughness floor before squaring, as Storm's previewSurface clamps it.
MIN_ROUGHNESS = 1.0e-3


@dataclass(frozen=True)
class MaterialTerms:
    """Per material (M rows): what the shading model multiplies, see docs/shading.md."""

    albedo: np.ndarray        # (M,3) rho: diffuse reflectance
    f0: np.ndarray            # (M,3) Schlick reflectance at normal incidence
    f90: np.ndarray           # (M,3) Schlick reflectance at grazing incidence
    gloss: np.ndarray         # (M,)  g: weight of the perfect-mirror ray
    highlight: np.ndarray     # (M,)  ks: Blinn highlight weight
    exponent: np.ndarray      # (M,)  n: Blinn highlight exponent
    opacity: np.ndarray       # (M,)  local-shading weight; 1 - opacity is transmitted
    ior: np.ndarray           # (M,)
    emission: np.ndarray      # (M,3)
    transparent: np.ndarray   # (M,) bool: opacity < 1 -> refraction, exact Fresnel

    def __len__(self):
        return len(self.opacity)


def dielectric_f0(ior: np.ndarray) -> np.ndarray:
    """Normal-incidence Fresnel reflectance of an interface with relative index `ior`."""
    ior = np.asarray(ior, dtype=np.float64)
    return ((ior - 1.0) / (ior + 1.0)) ** 2


def highlight_exponent(roughness: np.ndarray) -> np.ndarray:
    """Blinn exponent n = 2/alpha^2 - 2 with alpha = roughness^2 (GGX peak match), capped."""
    r = np.maximum(np.asarray(roughness, dtype=np.float64), MIN_ROUGHNESS)
    alpha = r * r
    return np.clip(2.0 / (alpha * alpha) - 2.0, 1.0, MAX_HIGHLIGHT_EXPONENT)


def gloss_weight(roughness: np.ndarray) -> np.ndarray:
    """Weight g of the single mirror ray: 1 at roughness 0, falling to 0 at roughness 0.5."""
    return np.clip(1.0 - 2.0 * np.asarray(roughness, dtype=np.float64), 0.0, 1.0)


def albedo_factor(materials: Materials) -> np.ndarray:
    """(M,) f, what turns a colour that replaces diffuseColor (a texel, a vertex colour) into rho:
    1 - metallic in the metallic workflow, 1 in the specular workflow."""
    return np.where(materials.use_specular_workflow, 1.0, 1.0 - materials.metallic.clip(0.0, 1.0))


def material_terms(materials: Materials) -> MaterialTerms:
    """Derive the shading coefficients of every material (docs/shading.md, section Materials)."""
    m = materials.metallic.clip(0.0, 1.0)[:, None]
    diffuse = materials.diffuse.clip(0.0, None)
    # a cut-out is opaque wherever it is drawn (`cut_everywhere`: where its constant opacity removes it)
    opacity = np.where(materials.opacity_threshold > 0, 1.0, materials.opacity.clip(0.0, 1.0))
    f0_dielectric = dielectric_f0(materials.ior)[:, None]

    # Metallic workflow, as Storm's previewSurface.glslfx: specColor = mix(1, albedo, metallic).
    spec_color = (1.0 - m) + m * diffuse
    f0_metal = (1.0 - m) * f0_dielectric * spec_color + m * spec_color
    albedo_metal = (1.0 - m) * diffuse

    spec_wf = materials.use_specular_workflow[:, None]
    f0 = np.where(spec_wf, materials.specular.clip(0.0, 1.0), f0_metal)
    f90 = np.where(spec_wf, 1.0, spec_color)
    albedo = np.where(spec_wf, diffuse, albedo_metal)

    n = highlight_exponent(materials.roughness)
    ks = f0.mean(axis=1) * (n + 2.0) / 8.0
    return MaterialTerms(
        albedo=np.ascontiguousarray(albedo),
        f0=np.ascontiguousarray(f0),
        f90=np.ascontiguousarray(np.broadcast_to(f90, f0.shape)),
        gloss=gloss_weight(materials.roughness),
        highlight=ks,
        exponent=n,
        opacity=opacity,
        ior=materials.ior.copy(),
        emission=materials.emissive.clip(0.0, None).copy(),
        transparent=opacity < 1.0,
    )


def cut_everywhere(materials: Materials) -> np.ndarray:
    """(M,) cut-out materials (opacityThreshold > 0) whose constant opacity is below the threshold: no
    surface wherever no opacity map applies (analytic shapes, meshes without uvs). Both renderers drop them."""
    return (materials.opacity_threshold > 0) & (materials.opacity.clip(0.0, 1.0) < materials.opacity_threshold)


def texture_inputs(materials: Materials) -> np.ndarray:
    """(M, T_COLS) the inputs, clipped as `material_terms` clips them, that a hit's texture maps are
    combined with (`tracer.textures.hit_terms` repeats the formulas above per hit)."""
    t = np.zeros((len(materials), T_COLS))
    t[:, T_DIFFUSE:T_DIFFUSE + 3] = materials.diffuse.clip(0.0, None)
    t[:, T_SPECULAR:T_SPECULAR + 3] = materials.specular.clip(0.0, 1.0)
    t[:, T_EMISSIVE:T_EMISSIVE + 3] = materials.emissive.clip(0.0, None)
    t[:, T_METALLIC] = materials.metallic.clip(0.0, 1.0)
    t[:, T_ROUGHNESS] = materials.roughness
    t[:, T_OPACITY] = materials.opacity.clip(0.0, 1.0)
    t[:, T_F0D] = dielectric_f0(materials.ior)
    t[:, T_SPECWF] = materials.use_specular_workflow
    return t


def row_terms(materials: Materials, i: int, **inputs) -> MaterialTerms:
    """The terms of material i alone with some inputs (SceneBuilder keywords: roughness, metallic,
    specular) replaced: what a hit whose texture maps give those values is shaded with."""
    fields = {key: getattr(materials, key)[i:i + 1] for key in
              ("diffuse", "specular", "use_specular_workflow", "metallic", "roughness", "opacity", "ior", "emissive",
               "opacity_threshold")}
    for key, value in inputs.items():
        fields[key] = np.broadcast_to(np.asarray(value, dtype=np.float64), fields[key].shape)
    return material_terms(Materials(names=(materials.names[i],), **fields))
