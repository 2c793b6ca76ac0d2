"""Image textures on meshes: the kernel argument `textures` and the bilinear texel lookup.

What: a material whose diffuseColor is driven by a UsdUVTexture takes its albedo, at a mesh
hit, from the texture at the hit's texture coordinates (docs/shading.md, Textures):

    uv = b0 uv0 + b1 uv1 + b2 uv2          (the triangle's corner uvs, barycentrics of the hit)
    x = u W - 1/2,  y = (1 - v) H - 1/2    (texel centres at (i + 1/2)/W; st (0,0) = bottom-left)
    texel(i, j) = max(pixel(wrap_s(i), wrap_t(j)) * scale + bias, 0)   (black wrap outside: max(bias, 0))
    rho = factor * bilinear(texel, x, y)   (factor: 1 - metallic, or 1 in the specular workflow)

Why a separate argument: the kernel's specialisation convention (one argument, None when the
scene has no texture on a mesh with texture coordinates, so that code is pruned at compile time).
Scale, bias and the clip at 0 are applied to the texels here, once, so the kernel only wraps and
interpolates, and POV-Ray (which interpolates the exported, already scaled texels) sees the same
numbers. Analytic shapes and meshes without texture coordinates keep the material's constant
albedo (`Materials.diffuse`, which usd_io sets to the texture's fallback).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from tracer.scene import WRAP_BLACK, WRAP_CLAMP, WRAP_MIRROR, Scene
from tracer.vec import JIT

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
    if sources is None:
        from tracer.pack import pack
        sources = []
        pack(scene, None, sources)
    tx = scene.textures
    n_mat = len(scene.materials)
    m_tex = np.full(n_mat, -1, dtype=np.int32)
    remap = {int(k): r for r, k in enumerate(used)}
    for i, k in enumerate(scene.materials.diffuse_texture):
        if int(k) in remap:
            m_tex[i] = remap[int(k)]
    metallic = scene.materials.metallic.clip(0.0, 1.0)
    m_factor = np.where(scene.materials.use_specular_workflow, 1.0, 1.0 - metallic)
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
    uv_parts, has_parts = [], []
    for proto, src in zip(scene.meshes.prototypes, sources):
        if len(proto.corner_uvs):
            uv_parts.append(proto.corner_uvs[src])
            has_parts.append(np.ones(len(src), dtype=np.uint8))
        else:
            uv_parts.append(np.zeros((len(src), 3, 2)))
            has_parts.append(np.zeros(len(src), dtype=np.uint8))
    n_tri = len(packed.tri_v)
    tri_uv = np.concatenate(uv_parts) if uv_parts else np.zeros((0, 3, 2))
    tri_has = np.concatenate(has_parts) if has_parts else np.zeros(0, dtype=np.uint8)
    if len(tri_uv) != n_tri:
        raise ValueError(f"textures: {len(tri_uv)} triangle uvs for {n_tri} packed triangles (stale sources?)")
    if n_tri == 0:
        tri_uv, tri_has = np.zeros((1, 3, 2)), np.zeros(1, dtype=np.uint8)
    return TextureData(
        pixels=np.ascontiguousarray(np.concatenate(parts), dtype=np.float64),
        off=np.array(off, dtype=np.int64), width=np.array(width, dtype=np.int64),
        height=np.array(height, dtype=np.int64), wrap=np.array(wrap, dtype=np.int32).reshape(-1, 2),
        border=np.array(border, dtype=np.float64).reshape(-1, 3), m_tex=m_tex,
        m_factor=np.ascontiguousarray(m_factor, dtype=np.float64),
        tri_uv=np.ascontiguousarray(tri_uv, dtype=np.float64), tri_has_uv=np.ascontiguousarray(tri_has))


@njit(inline="always", **JIT)
def wrap_index(i, n, mode):
    """Texel index i of an axis of n texels under a wrap mode; -1 = outside (black)."""
    if mode == WRAP_CLAMP:
        return min(max(i, 0), n - 1)
    if mode == WRAP_BLACK:
        return i if 0 <= i < n else -1
    if mode == WRAP_MIRROR:
        m = i % (2 * n)          # Python semantics: non-negative
        return 2 * n - 1 - m if m >= n else m
    return i % n                 # repeat


@njit(**JIT)
def sample(T, k, u, v):
    """Bilinear texel of texture row k at (u, v): (r, g, b), texel centres at ((i + 1/2)/W, 1 - (j + 1/2)/H)."""
    w = T.width[k]
    h = T.height[k]
    x = u * w - 0.5
    y = (1.0 - v) * h - 0.5
    if not (math.isfinite(x) and math.isfinite(y)):
        return T.border[k, 0], T.border[k, 1], T.border[k, 2]
    x0 = math.floor(x)
    y0 = math.floor(y)
    fx = x - x0
    fy = y - y0
    ix0 = wrap_index(np.int64(x0), w, T.wrap[k, 0])
    ix1 = wrap_index(np.int64(x0) + 1, w, T.wrap[k, 0])
    iy0 = wrap_index(np.int64(y0), h, T.wrap[k, 1])
    iy1 = wrap_index(np.int64(y0) + 1, h, T.wrap[k, 1])
    base = T.off[k]
    r = 0.0
    g = 0.0
    b = 0.0
    for c in range(4):
        ix = ix0 if c % 2 == 0 else ix1
        iy = iy0 if c < 2 else iy1
        wgt = (1.0 - fx if c % 2 == 0 else fx) * (1.0 - fy if c < 2 else fy)
        if ix < 0 or iy < 0:
            r += wgt * T.border[k, 0]
            g += wgt * T.border[k, 1]
            b += wgt * T.border[k, 2]
        else:
            p = base + iy * w + ix
            r += wgt * T.pixels[p, 0]
            g += wgt * T.pixels[p, 1]
            b += wgt * T.pixels[p, 2]
    return r, g, b


@njit(**JIT)
def textured_albedo(T, mat, tri, b1, b2, ar, ag, ab):
    """The albedo at a hit on packed triangle `tri` (-1: not a mesh) with barycentrics (b1, b2):
    the texture's, if material `mat` has one and the triangle has uvs, else (ar, ag, ab)."""
    if tri < 0:
        return ar, ag, ab
    k = T.m_tex[mat]
    if k < 0 or T.tri_has_uv[tri] == 0:
        return ar, ag, ab
    uv = T.tri_uv[tri]
    b0 = 1.0 - b1 - b2
    u = b0 * uv[0, 0] + b1 * uv[1, 0] + b2 * uv[2, 0]
    v = b0 * uv[0, 1] + b1 * uv[1, 1] + b2 * uv[2, 1]
    r, g, b = sample(T, k, u, v)
    f = T.m_factor[mat]
    return f * r, f * g, f * b
