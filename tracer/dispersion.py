"""Dispersion: the kernel data for splitting white light into wavelengths at dispersive glass.

What: a transparent material with `dispersion` D != 1 (POV-Ray's meaning: the ratio of its ior at
the violet end of the visible range to its ior at the red end) bends each wavelength by its own
index. The renderer follows POV-Ray 3.7's model (`Trace::ComputeRefraction`, `SpectralBand` in
core/colour/spectral.h) so that both renderers bend every sample the same way:

- N = `Settings.spectral_samples` bands of equal width over [380, 730] nm; band k has the centre
  lambda_k = 380 + 350 (k + 0.5) / N nm, rounded to float32 as POV-Ray stores it;
- a medium of nominal index I and dispersion D has, in band k, the index
  n_k = I * D^x_k with x_k = -(lambda_k - 555) / 350 (so n_violet / n_red = D over the full range);
  across an interface the relative index is n_k(outside) / n_k(inside) (POV-Ray:
  `GetDispersionIOR(ior_rel, dispersion_rel)`, the same number);
- band k carries the colour c_k (RGB, per channel summing to 1 over the N bands): the CIE 1931
  2-degree colour matching functions integrated over the band, XYZ -> linear Rec.709 (no
  chromatic adaptation), negative components clipped to 0, then each channel divided by its sum
  over the bands, so white light stays white when nothing disperses.

Why here: the colour science (colour-science) runs once, in Python, outside the kernels; the
kernel receives only arrays (`Spectral`), and only when the scene has a dispersive transparent
material that some geometry uses. Otherwise the argument is None and Numba compiles the kernel
without any of the spectral code (docs/shading.md, "Dispersion"): dispersion stays specialised
(`tracer.effects.SPECIALISED`), since its four arrays would ride on every sample's and every
scatter's call (README, "Only the effects a scene calls for"). `dispersion_off` is its switched-off
form, which `benchmarks/effect_switches.py` measures.
"""

from __future__ import annotations

from collections import namedtuple
from functools import cache

import numpy as np

from tracer.colour_science import import_colour

#: POV-Ray's spectral range (core/colour/spectral.h): violet and red ends, centre, width, in nm.
SPECTRAL_VIOLET = 380.0
SPECTRAL_RED = 730.0
SPECTRAL_BANDWIDTH = SPECTRAL_RED - SPECTRAL_VIOLET
SPECTRAL_CENTER = 0.5 * (SPECTRAL_VIOLET + SPECTRAL_RED)
#: POV-Ray's EPSILON: an interface disperses when |D_outside / D_inside - 1| >= this.
DISPERSION_EPSILON = 1.0e-10

#: The kernel argument `spectral` (None when the scene does not disperse):
#: weights (N,3) colour c_k of each band; expo (N,) x_k, the exponent of D in n_k = I D^x_k;
#: m_disp (M,) each material's D; obj_disp (objects,) the D of each object's transparent material
#: (for camera rays that start inside glass; a mesh: its first transparent triangle's, as
#: `tracer.pack.transparent_materials` finds it); on: False when no ray disperses (`dispersion_off`).
Spectral = namedtuple("Spectral", "weights expo m_disp obj_disp on")


def band_wavelengths(n: int) -> np.ndarray:
    """(n,) centre wavelengths in nm, float32-rounded as POV-Ray's `SpectralBand(band, bands)`."""
    k = np.arange(n, dtype=np.float64)
    return np.array(SPECTRAL_VIOLET + SPECTRAL_BANDWIDTH * ((k + 0.5) / n), dtype=np.float32).astype(np.float64)


def band_exponents(n: int) -> np.ndarray:
    """(n,) x_k = -(lambda_k - 555) / 350: band k's index is I * D^x_k (positive at the violet end)."""
    return -(band_wavelengths(n) - SPECTRAL_CENTER) / SPECTRAL_BANDWIDTH


def band_iors(ior: float, dispersion: float, n: int) -> np.ndarray:
    """(n,) the index of a medium (nominal ior, dispersion) in each of the n bands, violet first."""
    return float(ior) * float(dispersion) ** band_exponents(n)


@cache
def _cmfs() -> tuple[np.ndarray, np.ndarray]:
    colour = import_colour()
    cmfs = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"]
    xyz_to_rgb = np.asarray(colour.RGB_COLOURSPACES["sRGB"].matrix_XYZ_to_RGB, dtype=np.float64)
    return np.asarray(cmfs.wavelengths, dtype=np.float64), np.asarray(cmfs.values, dtype=np.float64), xyz_to_rgb


def band_xyz(n: int, step: float = 0.05) -> np.ndarray:
    """(n,3) CIE 1931 XYZ of each band: the colour matching functions (1 nm table, linearly
    interpolated) integrated over [380 + 350 k/n, 380 + 350 (k+1)/n] nm by the trapezoid rule."""
    wl, cmf, _ = _cmfs()
    edges = SPECTRAL_VIOLET + SPECTRAL_BANDWIDTH * np.arange(n + 1) / n
    out = np.empty((n, 3))
    for k in range(n):
        m = max(2, int(np.ceil((edges[k + 1] - edges[k]) / step)) + 1)
        x = np.linspace(edges[k], edges[k + 1], m)
        for c in range(3):
            out[k, c] = np.trapezoid(np.interp(x, wl, cmf[:, c]), x)
    return out


@cache
def band_weights(n: int) -> np.ndarray:
    """(n,3) linear Rec.709 colour c_k of each band, each channel summing to exactly 1 over the bands
    (module docstring). Read-only."""
    _, _, m = _cmfs()
    rgb = np.maximum(band_xyz(n) @ m.T, 0.0)
    w = rgb / rgb.sum(axis=0)
    w.flags.writeable = False
    return w


def dispersive_materials(scene) -> np.ndarray:
    """(M,) mask of the materials that disperse: transparent (opacity < 1) with |D - 1| >= EPSILON."""
    mats = scene.materials
    return (np.clip(mats.opacity, 0.0, 1.0) < 1.0) & (np.abs(mats.dispersion - 1.0) >= DISPERSION_EPSILON)


def kernel_dispersion(scene, packed, force: bool = False):
    """The kernel argument `spectral`: None when no geometry uses a dispersive transparent material
    (or the trace depth is 0), else a `Spectral`. force=True always gives a Spectral; when the scene
    does not disperse, a neutral one (every D = 1: no ray ever splits, no pixel changes)."""
    from tracer.effects import _used_materials
    used = _used_materials(scene)
    on = bool(np.any(dispersive_materials(scene) & used)) and scene.settings.max_depth > 0
    if not on and not force:
        return None
    n = scene.settings.spectral_samples
    m_disp = np.array(scene.materials.dispersion, dtype=np.float64)     # writable: the type of dispersion_off's
    if not on:
        m_disp = np.ones_like(m_disp)
    obj_disp = np.ones(len(packed.obj_kind))
    from tracer.pack import transparent_materials
    for obj, mat in transparent_materials(packed):
        obj_disp[obj] = m_disp[mat]
    return Spectral(weights=np.array(band_weights(n)), expo=band_exponents(n),
                    m_disp=m_disp, obj_disp=obj_disp, on=True)


def dispersion_off(scene, packed) -> Spectral:
    """The `spectral` argument switched off, the type of a dispersive scene's: no bands (the ray
    stack keeps its size), every D = 1, and no colour science imported."""
    return Spectral(weights=np.zeros((0, 3)), expo=np.zeros(0), m_disp=np.ones(len(scene.materials)),
                    obj_disp=np.ones(len(packed.obj_kind)), on=False)
