"""Which effects a scene calls for, and the trace depth it can actually reach.

The renderer simulates only what is listed here; `whitted render` prints both
the effects that ran and those skipped, with the reason.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracer.material_terms import material_terms
from tracer.scene import Scene


@dataclass(frozen=True)
class Effects:
    shadows: bool
    reflection: bool
    refraction: bool
    depth: int                 # the max depth the kernel runs with (<= settings.max_depth)
    reasons: tuple = ()        # (effect, "on"/"off", why) for the command line
    dispersion: bool = False   # white light splits into bands at dispersive glass (tracer.dispersion)

    @property
    def active(self) -> tuple[str, ...]:
        return tuple(name for name, on, _ in self.reasons if on)

    @property
    def skipped(self) -> tuple[tuple[str, str], ...]:
        return tuple((name, why) for name, on, why in self.reasons if not on)


def analyse(scene: Scene) -> Effects:
    """Derive the effect set from the materials, lights and settings of `scene`."""
    terms = material_terms(scene.materials)
    used = _used_materials(scene)
    transparent = bool(np.any(terms.transparent[used]))
    mirror = bool(np.any((terms.gloss[used] > 0.0) & ~terms.transparent[used]))
    has_geometry = len(scene.shapes) + len(scene.meshes) > 0
    shadows = len(scene.lights) > 0 and has_geometry
    depth = scene.settings.max_depth if (transparent or mirror) else 0
    from tracer.dispersion import dispersive_materials
    dispersive = bool(np.any(dispersive_materials(scene) & used))
    dispersion = dispersive and depth > 0
    reasons = (
        ("shadows", shadows, "every light casts shadow rays" if shadows else
         ("no lights" if len(scene.lights) == 0 else "no geometry")),
        ("reflection", mirror or transparent,
         "mirror or glass materials" if (mirror or transparent) else
         "no material with roughness < 0.5 or opacity < 1"),
        ("refraction", transparent, "materials with opacity < 1" if transparent else "every material is opaque"),
        ("depth", depth > 0, f"max depth {depth}" if depth > 0 else
         "depth 0: no surface spawns secondary rays" if scene.settings.max_depth > 0 else "--max-depth 0"),
        ("dispersion", dispersion,
         f"glass with dispersion != 1: {scene.settings.spectral_samples} spectral samples" if dispersion else
         "--max-depth 0" if dispersive else "no transparent material with dispersion != 1"),
    )
    return Effects(shadows=shadows, reflection=mirror or transparent, refraction=transparent,
                   depth=depth, reasons=reasons, dispersion=dispersion)


def _used_materials(scene: Scene) -> np.ndarray:
    """Boolean mask of the materials some geometry actually uses."""
    used = np.zeros(len(scene.materials), dtype=bool)
    used[scene.shapes.material] = True
    drawn = set(int(p) for p in scene.meshes.prototype)
    for i, proto in enumerate(scene.meshes.prototypes):
        if i in drawn:
            used[proto.material] = True
    return used
