"""Image textures, the scene's side: which textures are drawn, their texels, the kernel argument `textures`.

Scale, bias and the clip at 0 (not for a signed row: a normal map) are applied to the texels here,
once (docs/shading.md, Textures), so the kernel only transforms st, wraps and interpolates, and
POV-Ray, which interpolates the exported texels (`pov_export.textures`), sees the same numbers. No
Numba here: the exporter imports this module; the kernel's lookup is `tracer.textures`.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from tracer.columns import X_BORDER, X_COLS, X_HEIGHT, X_OFF, X_WIDTH, X_WRAP, X_XFORM
from tracer.material_terms import texture_inputs
from tracer.scene import MAP_COUNT, MAP_NORMAL, Scene
from tracer.tangents import world_tangents

#: pixels (P,3) all textures' texels (scale, bias, clip applied), row-major from the top row;
#: head (N, X_COLS) float64 each texture's header (`tracer.columns`: where it starts in pixels, its
#: size, wrap modes (s, t), the texel outside a black-wrapped image, its st transform
#: (a00, a01, a02, a10, a11, a12): st' = (a00 s + a01 t + a02, a10 s + a11 t + a12));
#: m_tex (M, MAP_COUNT) int32 kernel texture of each material's input (-1 none), m_any (M,) uint8
#: whether a material has any; m_in (M, T_COLS) its raw inputs (`tracer.columns`); tri_uv (T,3,2)
#: packed triangles' corner uvs; tri_has_uv (T,) uint8; tri_tan (T,3,6) world tangent and
#: bitangent at each corner (zeros without a normal map: `tracer.tangents.world_tangents`).
TextureData = namedtuple("TextureData", "pixels head m_tex m_any m_in tri_uv tri_has_uv tri_tan")


def drawn_uv_prototypes(scene: Scene):
    """(prototype index, prototype) of every drawn mesh prototype with texture coordinates."""
    drawn = set(int(p) for p in scene.meshes.prototype)
    return [(i, p) for i, p in enumerate(scene.meshes.prototypes) if i in drawn and len(p.corner_uvs)]


def used_textures(scene: Scene) -> np.ndarray:
    """Sorted texture rows that some drawn mesh triangle with texture coordinates samples (any input)."""
    maps = scene.materials.maps
    used = set()
    for _, proto in drawn_uv_prototypes(scene):
        t = maps[np.unique(proto.material)]
        used.update(int(k) for k in np.unique(t[t >= 0]))
    return np.array(sorted(used), dtype=np.int64)


def transformed_uvs(scene: Scene, k: int, uv: np.ndarray) -> np.ndarray:
    """Texture coordinates (..., 2) as texture row k looks them up (its UsdTransform2d applied)."""
    a = scene.textures.uv_transform[k]
    return uv @ a[:, :2].T + a[:, 2]


def texel_table(scene: Scene, k: int) -> np.ndarray:
    """Texture k's texels as the kernel reads them: pixels * scale + bias, clipped at 0 unless signed, (H,W,3)."""
    tx = scene.textures
    texels = tx.pixels[k] * tx.scale[k] + tx.bias[k]
    return texels if tx.signed[k] else np.maximum(texels, 0.0)


def border_texel(scene: Scene, k: int) -> np.ndarray:
    """The texel outside a black-wrapped image: black, then the bias (clipped unless signed)."""
    tx = scene.textures
    return tx.bias[k].copy() if tx.signed[k] else np.maximum(tx.bias[k], 0.0)


def kernel_textures(scene: Scene, packed, force: bool = False, sources: list | None = None):
    """The `textures` argument for `scene` packed as `packed`, or None when no texture applies.

    sources: what `tracer.pack.pack(..., sources=...)` recorded for `packed` (recomputed if None).
    force: a neutral value (textures that change no pixel) when the scene has none.
    """
    used = used_textures(scene)
    if len(used) == 0 and not force:
        return None
    if sources is None:
        from tracer.pack import pack
        sources = []
        pack(scene, None, sources)
    return texture_record(scene, used, len(packed.tri_v), sources)


def blank_heads(n: int) -> np.ndarray:
    """(max(n, 1), X_COLS) texture headers of 1 x 1 images at offset 0, repeat wrap, black border,
    identity st transform: filled in per texture, or (no texture) the one black texel nobody samples."""
    head = np.zeros((max(n, 1), X_COLS))
    head[:, X_WIDTH] = head[:, X_HEIGHT] = 1.0
    head[:, X_XFORM:X_XFORM + 6] = np.eye(2, 3).reshape(6)
    return head


def texture_record(scene: Scene, rows, n_tri: int, sources: list) -> TextureData:
    """`TextureData` of texture rows `rows` (the others read as absent) for `n_tri` packed triangles
    whose prototype triangles `sources` lists (`tracer.pack.pack`)."""
    tx = scene.textures
    remap = {int(k): r for r, k in enumerate(rows)}
    maps = scene.materials.maps
    m_tex = np.array([[remap.get(int(k), -1) for k in row] for row in maps], dtype=np.int32).reshape(-1, MAP_COUNT)
    parts = []
    head = blank_heads(len(rows))     # no rows (force): one black texel nobody samples
    start = 0
    for r, k in enumerate(rows):
        texels = texel_table(scene, int(k))
        h, w, _ = texels.shape
        parts.append(texels.reshape(-1, 3))
        head[r, X_OFF], head[r, X_WIDTH], head[r, X_HEIGHT] = start, w, h
        head[r, X_WRAP], head[r, X_WRAP + 1] = int(tx.wrap_s[k]), int(tx.wrap_t[k])
        head[r, X_BORDER:X_BORDER + 3] = border_texel(scene, int(k))
        head[r, X_XFORM:X_XFORM + 6] = tx.uv_transform[k].reshape(6)
        start += h * w
    if not parts:
        parts = [np.zeros((1, 3))]
    tri_uv, tri_has, tri_tan = _triangle_tables(scene, n_tri, sources, m_tex)
    return TextureData(
        pixels=np.ascontiguousarray(np.concatenate(parts), dtype=np.float64), head=head, m_tex=m_tex,
        m_any=np.ascontiguousarray((m_tex >= 0).any(axis=1), dtype=np.uint8),
        m_in=np.ascontiguousarray(texture_inputs(scene.materials)),
        tri_uv=tri_uv, tri_has_uv=tri_has, tri_tan=tri_tan)


def _triangle_tables(scene: Scene, n_tri: int, sources: list, m_tex: np.ndarray):
    """Per packed triangle, in the BVH's order: corner uvs, whether it has them, corner tangent frames."""
    normal_mapped = m_tex[:, MAP_NORMAL] >= 0
    uv_parts, has_parts, tan_parts = [], [], []
    for k, (proto, src) in enumerate(zip(scene.meshes.prototypes, sources)):
        has = len(proto.corner_uvs) > 0
        uv_parts.append(proto.corner_uvs[src] if has else np.zeros((len(src), 3, 2)))
        has_parts.append(np.full(len(src), int(has), dtype=np.uint8))
        mapped = has and len(src) and normal_mapped[proto.material].any()
        tan_parts.append(world_tangents(scene, k)[src] if mapped else np.zeros((len(src), 3, 6)))
    tri_uv = np.concatenate(uv_parts) if uv_parts else np.zeros((0, 3, 2))
    if len(tri_uv) != n_tri:
        raise ValueError(f"textures: {len(tri_uv)} triangle uvs for {n_tri} packed triangles (stale sources?)")
    if n_tri == 0:
        return np.zeros((1, 3, 2)), np.zeros(1, dtype=np.uint8), np.zeros((1, 3, 6))
    return (np.ascontiguousarray(tri_uv, dtype=np.float64), np.ascontiguousarray(np.concatenate(has_parts)),
            np.ascontiguousarray(np.concatenate(tan_parts), dtype=np.float64))
