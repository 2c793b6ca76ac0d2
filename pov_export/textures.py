"""Texture rows -> image files beside the SDL and the ``image_map`` pigments that read them.

POV-Ray 3.7 reads each texture as a float EXR of the tracer's own texels (`tracer.textures.texel_table`:
decoded, scaled, biased, clipped at 0), so both renderers interpolate the same numbers. Measured
with POV-Ray 3.7.0.10 (tests/pov_export/test_textures_sdl.py): ``uv_mapping`` + ``image_map { ...
interpolate 2 }`` is bilinear between texel centres at ((i + 1/2)/W, (j + 1/2)/H) with v up (the
image's top row at v = 1), and it wraps (repeats) across the image's edges, neighbours included:
exactly the tracer's `repeat`. The other wrap modes are built into the exported image, per axis:

- mirror: the image followed by its reflection (period 2, still repeated by POV-Ray): exact;
- clamp / black: the image padded with its edge texels / the border texel out to whole tiles
  covering the texture coordinates the meshes use, plus one tile on each side (so POV-Ray's own
  wrap never shows): exact inside that range. Ranges wider than `MAX_EXPORT_TEXELS` are cut
  (warned: the image repeats beyond).

The pigment maps the exported image's unit square onto its uv range with ``scale`` and ``translate``,
then a texture's UsdTransform2d (st -> A st + t) as ``matrix`` of its inverse, so the image is read
at A st + t as the tracer reads it. A scalar input's map (roughness, metallic; specularColor's mean)
is also exported as a grey image normalised to [0, 1] over its texels' range (`pattern_textures`),
read by ``pigment_pattern`` (`ExportedTexture.pattern`) to choose between textures (a texture_map).
File names carry a hash of the pixels, so the same scene always writes the same names.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pov_export.literals import num
from tracer import scene as S
from tracer.scene import (MAP_DIFFUSE, MAP_EMISSIVE, MAP_METALLIC, MAP_NORMAL, MAP_OPACITY, MAP_ROUGHNESS,
                          MAP_SPECULAR,
                          WRAP_BLACK, WRAP_CLAMP, WRAP_MIRROR, WRAP_NAMES, Scene)
from tracer.texture_data import border_texel, drawn_uv_prototypes, texel_table, transformed_uvs, used_textures

#: Largest exported image side (texels) for clamp/black padding.
MAX_EXPORT_TEXELS = 4096


@dataclass(frozen=True)
class ExportedTexture:
    """One texture as POV-Ray reads it."""

    filename: str
    pixels: np.ndarray       # (H', W', 3) float32, row 0 = top, what the EXR holds
    scale: tuple             # (su, sv): uv extent of the exported image
    translate: tuple         # (tu, tv): uv of its bottom-left corner
    truncated: bool          # a clamp/black range was cut at MAX_EXPORT_TEXELS
    source: str              # the texture's shader prim
    uv_transform: np.ndarray = None   # (2, 3) the texture's st transform (None: identity)

    def _image(self) -> str:
        return f'image_map {{ exr "{self.filename}" gamma 1.0 interpolate 2 }}'

    def _placement(self) -> str:
        """``scale translate [matrix]``: the image's unit square onto its uv range, then st -> A st + t."""
        text = (f"scale <{num(self.scale[0])}, {num(self.scale[1])}, 1> "
                f"translate <{num(self.translate[0])}, {num(self.translate[1])}, 0>")
        if self.uv_transform is None or np.array_equal(self.uv_transform, np.eye(2, 3)):
            return text
        a = np.linalg.inv(self.uv_transform[:, :2])
        c = -a @ self.uv_transform[:, 2]
        # POV-Ray's matrix maps a point as a row vector: x' = m0 x + m3 y + m9, y' = m1 x + m4 y + m10
        m = [a[0, 0], a[1, 0], 0, a[0, 1], a[1, 1], 0, 0, 0, 1, c[0], c[1], 0]
        return text + " matrix <" + ", ".join(num(float(x)) for x in m) + ">"

    def pattern(self) -> str:
        """``pigment_pattern { uv_mapping image_map {...} scale translate }``: the image's grey as a pattern."""
        return f"pigment_pattern {{ uv_mapping {self._image()} {self._placement()} }}"

    def pigment(self, transmit: float = 0.0) -> str:
        """``pigment { uv_mapping image_map {...} scale translate }``; with transmit t > 0 the image is
        averaged with a clear pigment, ``average pigment_map { [1-t image] [t rgbt 1] }``: colour (1-t) P,
        transmit t. (``image_map { transmit all t }`` lets light through but, measured, does not scale
        local shading by 1 - t.) The caller divides its diffuse by 1 - t."""
        image = self._image()
        if transmit > 0:
            image = (f"average pigment_map {{ [{num(1.0 - transmit)} {image}] "
                     f"[{num(transmit)} rgbt <0, 0, 0, 1>] }}")
        return f"pigment {{ uv_mapping {image} {self._placement()} }}"


def uv_ranges(scene: Scene) -> dict[int, tuple[np.ndarray, np.ndarray]]:
    """Per texture row: (min, max) of the corner uvs, as that texture looks them up (its UsdTransform2d
    applied), of the drawn triangles whose material uses it on any input."""
    maps = scene.materials.maps
    out: dict[int, tuple[np.ndarray, np.ndarray]] = {}
    for _, proto in drawn_uv_prototypes(scene):
        for k in np.unique(maps[proto.material][maps[proto.material] >= 0]):
            uses = (maps[proto.material] == k).any(axis=1)
            uv = transformed_uvs(scene, int(k), proto.corner_uvs[uses].reshape(-1, 2))
            lo, hi = uv.min(axis=0), uv.max(axis=0)
            if int(k) in out:
                lo, hi = np.minimum(out[int(k)][0], lo), np.maximum(out[int(k)][1], hi)
            out[int(k)] = (lo, hi)
    return out


def _axis(n: int, mode: int, lo: float, hi: float) -> tuple[np.ndarray, float, float, bool]:
    """Texel indices (-1 = border) of the exported axis, its uv start and extent, whether it was cut."""
    if mode == WRAP_MIRROR:
        return np.concatenate([np.arange(n), np.arange(n)[::-1]]), 0.0, 2.0, False
    if mode not in (WRAP_CLAMP, WRAP_BLACK):
        return np.arange(n), 0.0, 1.0, False
    a = int(min(np.floor(lo), 0)) - 1
    b = int(max(np.ceil(hi), 1)) + 1
    cut = (b - a) * n > MAX_EXPORT_TEXELS
    if cut:   # keep [0,1] and as much around it as fits
        tiles = max(MAX_EXPORT_TEXELS // n, 3)
        a = max(a, -(tiles - 1) // 2)
        b = a + tiles
    idx = np.arange(a * n, b * n)
    idx = np.clip(idx, 0, n - 1) if mode == WRAP_CLAMP else np.where((idx >= 0) & (idx < n), idx, -1)
    return idx, float(a), float(b - a), cut


def _export(scene: Scene, k: int, texels: np.ndarray, border: np.ndarray, lo, hi, prefix: str) -> ExportedTexture:
    """Texels (H, W, 3) of texture row k, file order, with its wraps built in over the uv range [lo, hi]."""
    tx = scene.textures
    texels = texels[::-1]                                      # row 0 = bottom (v up)
    h, w, _ = texels.shape
    si, su0, sul, cut_s = _axis(w, int(tx.wrap_s[k]), lo[0], hi[0])
    ti, tv0, tvl, cut_t = _axis(h, int(tx.wrap_t[k]), lo[1], hi[1])
    img = texels[np.clip(ti, 0, None)][:, np.clip(si, 0, None)]
    img[(ti < 0)[:, None] | (si < 0)[None, :]] = border
    pixels = np.ascontiguousarray(img[::-1], dtype=np.float32)   # file order: top row first
    digest = hashlib.sha1(pixels.tobytes() + np.array(pixels.shape).tobytes()).hexdigest()[:12]
    return ExportedTexture(f"{prefix}{k}_{digest}.exr", pixels, (sul, tvl), (su0, tv0), cut_s or cut_t,
                           tx.names[k], tx.uv_transform[k])


def exported_textures(scene: Scene) -> dict[int, ExportedTexture]:
    """Every texture row some drawn mesh with texture coordinates reads as a colour (diffuseColor,
    emissiveColor), as POV-Ray will read it."""
    ranges = uv_ranges(scene)
    colour = set(int(k) for k in scene.materials.maps[:, list(COLOUR_SLOTS)].ravel())
    return {k: _export(scene, k, texel_table(scene, k), border_texel(scene, k), *ranges[k], "tex")
            for k in (int(k) for k in used_textures(scene)) if k in colour}


def cutout_slot(scene: Scene, i: int) -> bool:
    """Whether material i is a cut-out with an opacity map (`tracer.cutouts`)."""
    return bool(scene.materials.opacity_threshold[i] > 0 and scene.materials.maps[i, MAP_OPACITY] >= 0)


def scalar_map_slots(scene: Scene, i: int) -> list[int]:
    """The scalar maps of material i that change its shading: roughness; metallic (metallic workflow);
    specularColor (specular workflow: its mean sets the highlight)."""
    maps, spec_wf = scene.materials.maps[i], bool(scene.materials.use_specular_workflow[i])
    return [slot for slot in PATTERN_SLOTS if maps[slot] >= 0
            and not (slot == MAP_METALLIC and spec_wf) and not (slot == MAP_SPECULAR and not spec_wf)]


#: Inputs exported as colour images.
COLOUR_SLOTS = (MAP_DIFFUSE, MAP_EMISSIVE)
#: Scalar inputs exported as patterns: slot -> (how a texel becomes the input's value, its range).
PATTERN_SLOTS = {MAP_ROUGHNESS: "roughness", MAP_METALLIC: "metallic", MAP_SPECULAR: "specular"}


@dataclass(frozen=True)
class PatternTexture:
    """A scalar input's map as POV-Ray reads it: a grey image of (value - lo) / (hi - lo)."""

    image: ExportedTexture
    lo: float
    hi: float
    mean: float              # the mean of the values (what POV-Ray draws where it cannot use the map)


def scalar_texels(scene: Scene, k: int, slot: int) -> tuple[np.ndarray, float]:
    """(H, W) the values input `slot` takes at texture row k's texels, and outside a black-wrapped image:
    roughness and opacity their channel; metallic clipped to [0, 1]; specularColor the mean of rgb clipped to 1."""
    texels, border = texel_table(scene, k), border_texel(scene, k)
    if slot == MAP_SPECULAR:
        return np.minimum(texels, 1.0).mean(axis=2), float(np.minimum(border, 1.0).mean())
    if slot == MAP_METALLIC:
        return np.clip(texels[:, :, 0], 0.0, 1.0), float(np.clip(border[0], 0.0, 1.0))
    return texels[:, :, 0], float(border[0])   # roughness; opacity (compared with the threshold as it is)


def pattern_textures(scene: Scene) -> dict[tuple[int, int], PatternTexture]:
    """{(texture row, slot): its pattern} for every scalar map a drawn mesh with uvs reads."""
    ranges = uv_ranges(scene)
    used = set(int(k) for k in used_textures(scene))
    out = {}
    pairs = {(int(scene.materials.maps[i, slot]), slot) for i in range(len(scene.materials))
             for slot in scalar_map_slots(scene, i)}
    pairs |= {(int(scene.materials.maps[i, MAP_OPACITY]), MAP_OPACITY) for i in range(len(scene.materials))
              if cutout_slot(scene, i)}
    for k, slot in sorted(pairs):
        if k in used:
            values, border = scalar_texels(scene, k, slot)
            lo, hi = float(values.min()), float(values.max())
            if WRAP_BLACK in (int(scene.textures.wrap_s[k]), int(scene.textures.wrap_t[k])):
                lo, hi = min(lo, border), max(hi, border)
            span = hi - lo if hi > lo else 1.0
            grey = np.repeat(((values - lo) / span)[:, :, None], 3, axis=2)
            image = _export(scene, k, grey, np.full(3, (border - lo) / span), *ranges[k], f"pat{slot}_")
            out[(k, slot)] = PatternTexture(image, lo, hi, float(values.mean()))
    return out


def texture_files(scene: Scene) -> dict[str, np.ndarray]:
    """{file name: pixels} of the images the scene's SDL reads."""
    files = {t.filename: t.pixels for t in exported_textures(scene).values()}
    files.update({p.image.filename: p.image.pixels for p in pattern_textures(scene).values()})
    return files


def write_texture_files(scene: Scene, directory) -> list[Path]:
    """Write the scene's texture images (float EXR, linear) into `directory`; their paths."""
    from tracer.image import write_image
    paths = []
    for name, pixels in texture_files(scene).items():
        paths.append(write_image(Path(directory) / name, pixels, half=False))
    return paths


def texture_warnings(scene: Scene) -> list[str]:
    """What the SDL cannot express of the scene's textures, one message each."""
    tx = scene.textures
    out = [f"texture {t.source}: texture coordinates span more than {MAX_EXPORT_TEXELS} texels of "
           f"{WRAP_NAMES[int(tx.wrap_s[k])]}/{WRAP_NAMES[int(tx.wrap_t[k])]} padding; POV-Ray repeats the "
           "image beyond the exported range"
           for k, t in exported_textures(scene).items() if t.truncated]
    used = set(int(k) for k in used_textures(scene))
    mats = scene.materials
    for i, name in enumerate(mats.names):
        scalars = [S.MAP_INPUTS[slot] for slot in scalar_map_slots(scene, i) if int(mats.maps[i, slot]) in used]
        glows = int(mats.maps[i, MAP_EMISSIVE]) in used or np.any(mats.emissive[i] > 0)
        if cutout_slot(scene, i) and int(mats.maps[i, MAP_OPACITY]) in used and glows:
            out.append(f"material {name}: POV-Ray cannot layer emission over the texture_map of its cut-out: "
                       "the SDL has no emission")
        elif scalars and glows and mats.opacity[i] > 0:
            out.append(f"material {name}: POV-Ray cannot layer emission over the texture_map of its "
                       f"{' and '.join(scalars)} map: the SDL uses each map's mean")
        if int(mats.maps[i, MAP_NORMAL]) in used:
            out.append(f"material {name}: its normal map is not expressed in SDL (POV-Ray shades with the "
                       "mesh's own normals)")
    return out
