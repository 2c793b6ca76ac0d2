"""Image textures, the scene's side: which textures are drawn, their texels, the kernel argument `textures`.

Scale, bias and the clip at 0 are applied to the texels here, once (docs/shading.md, Textures), so
the kernel only wraps and interpolates and POV-Ray, which interpolates the exported texels
(`pov_export.textures`), sees the same numbers. No Numba here: the exporter imports this module;
the kernel's lookup is `tracer.textures`.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from tracer.material_terms import albedo_factor
from tracer.scene import Scene

#: pixels (P,3) all textures' texels (scale, bias, clip applied), row-major from the top row;
#: off/width/height (N,) where texture k starts and its size; wrap (N,2) int32 (s, t);
#: border (N,3) the texel outside a black-wrapped image; m_tex (M,) texture of each material (-1);
#: m_factor (M,) what multiplies the texel into rho; tri_uv (T,3,2) packed triangles' corner uvs;
#: tri_has_uv (T,) uint8.
TextureData = namedtuple("TextureData", "pixels off width height wrap border m_tex m_factor tri_uv tri_has_uv")


def used_textures(scene: Scene) -> np.ndarray:
    """Sorted texture rows that some drawn mesh triangle with texture coordinates samples."""
    dt = scene.materials.diffuse_texture
    drawn = set(int(p) for p in scene.meshes.prototype)
    used = set()
    for i, proto in enumerate(scene.meshes.prototypes):
        if i in drawn and len(proto.corner_uvs):
            t = dt[proto.material]
            used.update(int(k) for k in np.unique(t[t >= 0]))
    return np.array(sorted(used), dtype=np.int64)


def texel_table(scene: Scene, k: int) -> np.ndarray:
    """Texture k's texels as the kernel reads them: max(pixels * scale + bias, 0), (H,W,3)."""
    tx = scene.textures
    return np.maximum(tx.pixels[k] * tx.scale[k] + tx.bias[k], 0.0)


def kernel_textures(scene: Scene, packed, force: bool = False, sources: list | None = None):
    """The `textures` argument for `scene` packed as `packed`, or None when no texture applies.

    sources: what `tracer.pack.pack(..., sources=...)` recorded for `packed` (recomputed if None).
    force: a neutral value (textures that change no pixel) when the scene has none.
    """
    used = used_textures(scene)
    if len(used) == 0 and not force:
        return None
    from tracer.pack import per_packed_triangle
    tx = scene.textures
    n_mat = len(scene.materials)
    m_tex = np.full(n_mat, -1, dtype=np.int32)
    remap = {int(k): r for r, k in enumerate(used)}
    for i, k in enumerate(scene.materials.diffuse_texture):
        if int(k) in remap:
            m_tex[i] = remap[int(k)]
    m_factor = albedo_factor(scene.materials)
    parts, off, width, height, wrap, border = [], [], [], [], [], []
    start = 0
    for k in used:
        texels = texel_table(scene, int(k))
        h, w, _ = texels.shape
        parts.append(texels.reshape(-1, 3))
        off.append(start), width.append(w), height.append(h)
        wrap.append((int(tx.wrap_s[k]), int(tx.wrap_t[k])))
        border.append(np.maximum(tx.bias[k], 0.0))
        start += h * w
    if not parts:   # force: one black texel nobody samples
        parts, off, width, height, wrap, border = [np.zeros((1, 3))], [0], [1], [1], [(0, 0)], [np.zeros(3)]
    # per packed triangle: its prototype's corner uvs, in the BVH's order
    tri_uv, tri_has = per_packed_triangle(scene, packed, sources,
                                          lambda proto, src: proto.corner_uvs[src] if len(proto.corner_uvs) else None,
                                          (3, 2))
    return TextureData(
        pixels=np.ascontiguousarray(np.concatenate(parts), dtype=np.float64),
        off=np.array(off, dtype=np.int64), width=np.array(width, dtype=np.int64),
        height=np.array(height, dtype=np.int64), wrap=np.array(wrap, dtype=np.int32).reshape(-1, 2),
        border=np.array(border, dtype=np.float64).reshape(-1, 3), m_tex=m_tex,
        m_factor=np.ascontiguousarray(m_factor, dtype=np.float64),
        tri_uv=np.ascontiguousarray(tri_uv, dtype=np.float64), tri_has_uv=np.ascontiguousarray(tri_has))
