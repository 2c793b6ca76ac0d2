"""Vertex colours, the scene's side: the kernel argument `colours` (`vertex_colours_off()` when no mesh
has corner colours: a run-time switch, whose cost is noise, so they need no kernel of their own).

A mesh prototype's `corner_colours` (displayColor per vertex, per face or per face corner) replace
its triangles' diffuseColor D by the colour interpolated with the hit's barycentrics, so the
albedo at a hit on packed triangle t is (docs/shading.md, "Vertex colours")

    rho = f (b0 c0 + b1 c1 + b2 c2),   f = 1 - metallic (metallic workflow) or 1 (specular workflow)

Only rho changes (as for image textures): F0, F90 and the highlight keep the row's constant colour,
and an image texture on the material wins (`tracer.shade.local_shading` looks it up after).
The record holds f c per corner, already in the BVH's triangle order, so the kernel only
interpolates. No Numba here: the kernel's few lines are in `local_shading`.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from tracer.material_terms import albedo_factor
from tracer.scene import Scene

#: rho (T,3,3) f times the corner colours of every packed triangle; has (T,) uint8: 1 where the
#: triangle's prototype has corner colours (else its material's albedo stands); on: False when no
#: mesh has corner colours (`COLOURS_OFF`: one dummy triangle, never read).
VertexColours = namedtuple("VertexColours", "rho has on")


def has_vertex_colours(scene: Scene) -> bool:
    """True when some drawn mesh prototype has corner colours."""
    drawn = set(int(p) for p in scene.meshes.prototype)
    return any(len(proto.corner_colours) for i, proto in enumerate(scene.meshes.prototypes) if i in drawn)


def kernel_vertex_colours(scene: Scene, packed, force: bool = False, sources: list | None = None):
    """The `colours` argument for `scene` packed as `packed`, or None when no mesh has corner colours.

    sources: what `tracer.pack.pack(..., sources=...)` recorded for `packed` (recomputed if None).
    force: a neutral value (every triangle keeps its material's albedo) when the scene has none.
    """
    if not has_vertex_colours(scene) and not force:
        return None
    from tracer.pack import per_packed_triangle
    factor = albedo_factor(scene.materials)

    def rho(proto, src):
        if not len(proto.corner_colours):
            return None
        return proto.corner_colours[src] * factor[proto.material[src]][:, None, None]

    values, has = per_packed_triangle(scene, packed, sources, rho, (3, 3))
    return VertexColours(rho=values, has=has, on=True)


def vertex_colours_off() -> VertexColours:
    """The `colours` argument of a scene without corner colours: switched off, the type of one with them."""
    return VertexColours(rho=np.zeros((1, 3, 3)), has=np.zeros(1, dtype=np.uint8), on=False)
