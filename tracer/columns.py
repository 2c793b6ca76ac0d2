"""Column layout of the kernel's material and light tables (`tracer.records`), named once.

Materials (M, M_COLS) float64, the docs/shading.md coefficients of each material:
albedo rho, Schlick f0 and f90 (rgb each), mirror weight g, Blinn highlight ks and exponent n,
opacity, ior, emission (rgb), and 1.0 where the material transmits (opacity < 1).
Textured materials (M, T_COLS) float64, `tracer.texture_data.TextureData.m_in`: the raw
UsdPreviewSurface inputs a hit's texture maps are combined with (diffuse, specular, emissive rgb,
metallic, roughness, opacity, the dielectric f0 of the ior, 1.0 in the specular workflow).
Texture headers (N, X_COLS) float64, `tracer.texture_data.TextureData.head`, one row per kernel
texture: where its texels start in `pixels`, its width and height, its wrap modes (s, t), the texel
outside a black-wrapped image (rgb), its st transform (a00, a01, a02, a10, a11, a12). One table, so
a texel lookup passes two arrays (pixels, head) instead of seven.
Lights (L, L_COLS) float64: kind (tracer.scene constants), position, direction, intensity J,
irradiance E_perp (rgb each) and the fade distance of docs/shading.md's falloff.
"""

M_ALBEDO, M_F0, M_F90, M_GLOSS, M_KS, M_EXP, M_OPACITY, M_IOR, M_EMISSION, M_TRANSPARENT = (
    0, 3, 6, 9, 10, 11, 12, 13, 14, 17)
M_COLS = 18

L_KIND, L_POS, L_DIR, L_INTENSITY, L_IRRADIANCE, L_FADE = 0, 1, 4, 7, 10, 13
L_COLS = 14

T_DIFFUSE, T_SPECULAR, T_EMISSIVE, T_METALLIC, T_ROUGHNESS, T_OPACITY, T_F0D, T_SPECWF = 0, 3, 6, 9, 10, 11, 12, 13
T_COLS = 14

X_OFF, X_WIDTH, X_HEIGHT, X_WRAP, X_BORDER, X_XFORM = 0, 1, 2, 3, 5, 8
X_COLS = 14
