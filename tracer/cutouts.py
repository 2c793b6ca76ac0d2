"""Cut-outs (UsdPreviewSurface opacityThreshold > 0, docs/shading.md "Cut-outs"): the packed triangles
that test an opacity map, and the test the traversal compiles.

A cut-out material is opaque where its opacity (the map's channel, bilinear at the hit) is at least
the threshold and absent where it is below: a hit there is no hit, so camera, secondary and shadow
rays pass on. Where no map applies its constant opacity decides for the whole surface
(`tracer.material_terms.cut_everywhere`: `tracer.pack` drops such shapes and triangles).

The record rides on the geometry record (`tracer.accel.GeometryCut`, only for scenes with a mapped
cut-out); `cut_record(G)` hands the triangle walks that record, or None for the plain `Geometry`, for
which `cut_out` is the constant False: a scene without cut-outs compiles the traversal it always had
(the walks keep their few array arguments: each costs a call about 8 ns).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba.extending import overload

from tracer.scene import MAP_OPACITY, Scene
from tracer.texture_data import texture_record, used_textures
from tracer.textures import corner_st, sample

#: The texture lookup's arrays (`tracer.texture_data.TextureData` names) for the opacity maps of cut-outs,
#: and tri_cut (T, 2): per packed triangle the threshold (0: not a cut-out) and its opacity map.
CutOuts = namedtuple("CutOuts", "pixels head tri_uv tri_cut")


def cutout_record(scene: Scene, tri_mat: np.ndarray, sources: list) -> CutOuts | None:
    """The cut-out record of the packed triangles (materials `tri_mat`, prototype triangles `sources`),
    or None when no drawn triangle with uvs has a cut-out material with an opacity map."""
    mats = scene.materials
    thr = mats.opacity_threshold
    used = set(int(k) for k in used_textures(scene))
    rows = sorted({int(k) for k in mats.maps[thr > 0, MAP_OPACITY] if int(k) in used})
    if not rows:
        return None
    T = texture_record(scene, np.array(rows, dtype=np.int64), len(tri_mat), sources)
    tex = T.m_tex[tri_mat, MAP_OPACITY]
    cut = (thr[tri_mat] > 0) & (tex >= 0) & (T.tri_has_uv > 0)
    if len(tri_mat) == 0 or not np.any(cut):
        return None
    tri_cut = np.zeros((len(tri_mat), 2))
    tri_cut[cut, 0] = thr[tri_mat][cut]
    tri_cut[cut, 1] = tex[cut]
    return CutOuts(T.pixels, T.head, T.tri_uv, np.ascontiguousarray(tri_cut))


def _has_cutouts(G) -> bool:
    return "tri_cut" in getattr(G, "fields", ())


def cut_record(G):
    """The geometry record `G` if it carries cut-outs, else None (compiled only)."""
    raise NotImplementedError("cut_record runs compiled, inside the traversal")


def cut_out(G, tri, b1, b2):
    """Whether the hit on packed triangle `tri` at barycentrics (b1, b2) is cut out (compiled only)."""
    raise NotImplementedError("cut_out runs compiled, inside the traversal")


@overload(cut_record, inline="always")
def _cut_record(G):
    if _has_cutouts(G):
        return lambda G: G
    return lambda G: None


@overload(cut_out, inline="always")
def _cut_out(G, tri, b1, b2):
    if not _has_cutouts(G):
        return lambda G, tri, b1, b2: False

    def impl(G, tri, b1, b2):
        thr = G.tri_cut[tri, 0]
        if thr <= 0.0:
            return False
        s, t = corner_st(G.tri_uv, tri, b1, b2)
        return sample(G.pixels, G.head, int(G.tri_cut[tri, 1]), s, t)[0] < thr
    return impl
