"""Image textures on meshes: the texel lookup and the per-hit shading terms the kernel compiles
(the argument: `tracer.texture_data`).

What: a material whose inputs are driven by UsdUVTextures (`Materials.maps`) takes them, at a
mesh hit, from the textures at the hit's texture coordinates (docs/shading.md, Textures):

    st = b0 st0 + b1 st1 + b2 st2           (the triangle's corner uvs, barycentrics of the hit)
    (u, v) = A st + t                       (the texture's UsdTransform2d; identity without one)
    x = u W - 1/2,  y = (1 - v) H - 1/2     (texel centres at (i + 1/2)/W; st (0,0) = bottom-left)
    texel(i, j) = max(pixel(wrap_s(i), wrap_t(j)) * scale + bias, 0)   (black wrap outside: max(bias, 0))

then `hit_terms` combines them as `tracer.material_terms` combines the constants.

Why a separate argument: textures stay specialised (`tracer.effects.SPECIALISED`): a scene with no
texture on a mesh with texture coordinates passes None, and that code is pruned at compile time.
Compiled in and switched off (`textures_off`: every material's `m_any` 0), they cost the kernel
1.9x on a mesh scene (README, "Only the effects a scene calls for").
Scale, bias and the clip at 0 are applied to the texels once, by `tracer.texture_data`, so the kernel only
transforms, wraps and interpolates, and POV-Ray (which interpolates the exported, already scaled
texels) sees the same numbers. Analytic shapes and meshes without texture coordinates keep the
material's constants (which usd_io sets to each texture's fallback).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from tracer.columns import (T_COLS, T_DIFFUSE, T_F0D, T_METALLIC, T_ROUGHNESS, T_SPECULAR, T_SPECWF, X_BORDER,
                            X_HEIGHT, X_OFF, X_WIDTH, X_WRAP, X_XFORM)
from tracer.material_terms import MAX_HIGHLIGHT_EXPONENT, MIN_ROUGHNESS
from tracer.scene import (MAP_COUNT, MAP_DIFFUSE, MAP_EMISSIVE, MAP_METALLIC, MAP_NORMAL, MAP_ROUGHNESS, MAP_SPECULAR,
                          WRAP_BLACK, WRAP_CLAMP, WRAP_MIRROR)
# The scene's side (no Numba: pov_export reads it too), re-exported for the kernel's callers.
from tracer.texture_data import TextureData, blank_heads, kernel_textures, texel_table, used_textures  # noqa: F401
from tracer.vec import HOT, JIT


def textures_off(n_materials: int) -> TextureData:
    """The `textures` argument of a scene without textures: the type of a textured scene's, every
    material without maps (`m_any` 0), one black texel and one triangle that nothing reads."""
    return TextureData(
        pixels=np.zeros((1, 3)), head=blank_heads(1),
        m_tex=np.full((max(n_materials, 1), MAP_COUNT), -1, dtype=np.int32),
        m_any=np.zeros(max(n_materials, 1), dtype=np.uint8), m_in=np.zeros((1, T_COLS)),
        tri_uv=np.zeros((1, 3, 2)), tri_has_uv=np.zeros(1, dtype=np.uint8), tri_tan=np.zeros((1, 3, 6)))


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


@njit(**HOT)
def sample(pixels, head, k, s, t):
    """Bilinear texel of kernel texture k (its header head[k], `tracer.columns` X_*) at texture
    coordinates (s, t), its st transform applied: (r, g, b), texel centres at ((i + 1/2)/W, 1 - (j + 1/2)/H)."""
    u = head[k, X_XFORM] * s + head[k, X_XFORM + 1] * t + head[k, X_XFORM + 2]
    v = head[k, X_XFORM + 3] * s + head[k, X_XFORM + 4] * t + head[k, X_XFORM + 5]
    w = int(head[k, X_WIDTH])
    h = int(head[k, X_HEIGHT])
    x = u * w - 0.5
    y = (1.0 - v) * h - 0.5
    if not (math.isfinite(x) and math.isfinite(y)):
        return head[k, X_BORDER], head[k, X_BORDER + 1], head[k, X_BORDER + 2]
    x0 = math.floor(x)
    y0 = math.floor(y)
    fx = x - x0
    fy = y - y0
    wrap_s = int(head[k, X_WRAP])
    wrap_t = int(head[k, X_WRAP + 1])
    ix0 = wrap_index(np.int64(x0), w, wrap_s)
    ix1 = wrap_index(np.int64(x0) + 1, w, wrap_s)
    iy0 = wrap_index(np.int64(y0), h, wrap_t)
    iy1 = wrap_index(np.int64(y0) + 1, h, wrap_t)
    base = int(head[k, X_OFF])
    r = 0.0
    g = 0.0
    b = 0.0
    for c in range(4):
        ix = ix0 if c % 2 == 0 else ix1
        iy = iy0 if c < 2 else iy1
        wgt = (1.0 - fx if c % 2 == 0 else fx) * (1.0 - fy if c < 2 else fy)
        if ix < 0 or iy < 0:
            r += wgt * head[k, X_BORDER]
            g += wgt * head[k, X_BORDER + 1]
            b += wgt * head[k, X_BORDER + 2]
        else:
            p = base + iy * w + ix
            r += wgt * pixels[p, 0]
            g += wgt * pixels[p, 1]
            b += wgt * pixels[p, 2]
    return r, g, b


@njit(inline="always", **JIT)
def highlight_exponent(roughness):
    """`tracer.material_terms.highlight_exponent` for one value: n = 2/alpha^2 - 2, alpha = r^2, capped."""
    r = max(roughness, MIN_ROUGHNESS)
    alpha = r * r
    return min(max(2.0 / (alpha * alpha) - 2.0, 1.0), MAX_HIGHLIGHT_EXPONENT)


@njit(inline="always", **JIT)
def corner_st(tri_uv, tri, b1, b2):
    """Texture coordinates (s, t) at barycentrics (b1, b2) of packed triangle `tri`, from its corner
    uvs tri_uv (T, 3, 2): what the texture maps and the cut-outs look up."""
    b0 = 1.0 - b1 - b2
    return (b0 * tri_uv[tri, 0, 0] + b1 * tri_uv[tri, 1, 0] + b2 * tri_uv[tri, 2, 0],
            b0 * tri_uv[tri, 0, 1] + b1 * tri_uv[tri, 1, 1] + b2 * tri_uv[tri, 2, 1])


@njit(**HOT)
def hit_terms(T, mat, tri, b1, b2, ar, ag, ab, ks, n_exp, er, eg, eb, nx, ny, nz):
    """The shading terms at a hit on packed triangle `tri` (-1: not a mesh) with barycentrics (b1, b2)
    where material `mat`'s texture maps apply (a mesh with uvs), else the constants given: albedo,
    highlight ks and exponent, emission, shading normal. docs/shading.md, Textures: the formulas of
    `tracer.material_terms` on the hit's inputs; F0 keeps the constant diffuseColor."""
    if tri < 0 or T.m_any[mat] == 0 or T.tri_has_uv[tri] == 0:
        return ar, ag, ab, ks, n_exp, er, eg, eb, nx, ny, nz
    s, t = corner_st(T.tri_uv, tri, b1, b2)
    inp = T.m_in
    slot = T.m_tex
    px = T.pixels
    hd = T.head
    spec_wf = inp[mat, T_SPECWF] > 0.0
    metallic = inp[mat, T_METALLIC]
    if slot[mat, MAP_METALLIC] >= 0:
        metallic = min(max(sample(px, hd, slot[mat, MAP_METALLIC], s, t)[0], 0.0), 1.0)
    if slot[mat, MAP_DIFFUSE] >= 0 or slot[mat, MAP_METALLIC] >= 0:
        dr, dg, db = inp[mat, T_DIFFUSE], inp[mat, T_DIFFUSE + 1], inp[mat, T_DIFFUSE + 2]
        if slot[mat, MAP_DIFFUSE] >= 0:
            dr, dg, db = sample(px, hd, slot[mat, MAP_DIFFUSE], s, t)
        f = 1.0 if spec_wf else 1.0 - metallic
        ar, ag, ab = f * dr, f * dg, f * db
    if slot[mat, MAP_EMISSIVE] >= 0:
        er, eg, eb = sample(px, hd, slot[mat, MAP_EMISSIVE], s, t)
    if slot[mat, MAP_ROUGHNESS] >= 0 or slot[mat, MAP_METALLIC] >= 0 or (spec_wf and slot[mat, MAP_SPECULAR] >= 0):
        rough = inp[mat, T_ROUGHNESS]
        if slot[mat, MAP_ROUGHNESS] >= 0:
            rough = sample(px, hd, slot[mat, MAP_ROUGHNESS], s, t)[0]
        if spec_wf:
            f0r, f0g, f0b = inp[mat, T_SPECULAR], inp[mat, T_SPECULAR + 1], inp[mat, T_SPECULAR + 2]
            if slot[mat, MAP_SPECULAR] >= 0:
                f0r, f0g, f0b = sample(px, hd, slot[mat, MAP_SPECULAR], s, t)
                f0r, f0g, f0b = min(f0r, 1.0), min(f0g, 1.0), min(f0b, 1.0)
        else:
            m = metallic
            d = inp[mat, T_F0D]
            cr = (1.0 - m) + m * inp[mat, T_DIFFUSE]
            cg = (1.0 - m) + m * inp[mat, T_DIFFUSE + 1]
            cb = (1.0 - m) + m * inp[mat, T_DIFFUSE + 2]
            f0r = (1.0 - m) * d * cr + m * cr
            f0g = (1.0 - m) * d * cg + m * cg
            f0b = (1.0 - m) * d * cb + m * cb
        n_exp = highlight_exponent(rough)
        ks = (f0r + f0g + f0b) / 3.0 * (n_exp + 2.0) / 8.0
    if slot[mat, MAP_NORMAL] >= 0:
        mx, my, mz = sample(px, hd, slot[mat, MAP_NORMAL], s, t)
        nx, ny, nz = mapped_normal(T.tri_tan, tri, 1.0 - b1 - b2, b1, b2, mx, my, mz, nx, ny, nz)
    return ar, ag, ab, ks, n_exp, er, eg, eb, nx, ny, nz


@njit(**HOT)
def mapped_normal(tan, tri, b0, b1, b2, mx, my, mz, nx, ny, nz):
    """The shading normal n perturbed by the tangent-space normal (mx, my, mz): normalize(mx T + my B + mz n)
    with T the corner tangents of packed triangle tri (tan (T,3,6): T, B per corner) interpolated and
    made orthogonal to n, and B = sign (n x T), the sign of the interpolated bitangent (MikkTSpace's
    per-pixel reconstruction).
    n unchanged where the frame or the result is degenerate (no uvs, a black texel)."""
    tx = b0 * tan[tri, 0, 0] + b1 * tan[tri, 1, 0] + b2 * tan[tri, 2, 0]
    ty = b0 * tan[tri, 0, 1] + b1 * tan[tri, 1, 1] + b2 * tan[tri, 2, 1]
    tz = b0 * tan[tri, 0, 2] + b1 * tan[tri, 1, 2] + b2 * tan[tri, 2, 2]
    bx = b0 * tan[tri, 0, 3] + b1 * tan[tri, 1, 3] + b2 * tan[tri, 2, 3]
    by = b0 * tan[tri, 0, 4] + b1 * tan[tri, 1, 4] + b2 * tan[tri, 2, 4]
    bz = b0 * tan[tri, 0, 5] + b1 * tan[tri, 1, 5] + b2 * tan[tri, 2, 5]
    d = tx * nx + ty * ny + tz * nz
    tx, ty, tz = tx - d * nx, ty - d * ny, tz - d * nz
    lt = math.sqrt(tx * tx + ty * ty + tz * tz)
    if lt == 0.0:
        return nx, ny, nz
    tx, ty, tz = tx / lt, ty / lt, tz / lt
    cx, cy, cz = ny * tz - nz * ty, nz * tx - nx * tz, nx * ty - ny * tx
    if cx * bx + cy * by + cz * bz < 0.0:
        cx, cy, cz = -cx, -cy, -cz
    px = mx * tx + my * cx + mz * nx
    py = mx * ty + my * cy + mz * ny
    pz = mx * tz + my * cz + mz * nz
    lp = math.sqrt(px * px + py * py + pz * pz)
    if lp == 0.0:
        return nx, ny, nz
    return px / lp, py / lp, pz / lp
