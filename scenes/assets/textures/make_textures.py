"""Write the texture files of scenes/textured.usda (run from the repository root; deterministic).

checker.png   64x64 8-bit sRGB: 8x8 checks, the bottom-left check red (shows st (0,0) = bottom-left)
tiles16.png   32x32 16-bit: a 4x4 tile pattern with thin grout lines (read with sourceColorSpace sRGB)
panel.exr     64x64 float, linear: a colour ramp with rings and a frame (raw)
roughness.png 64x64 8-bit grey: concentric rings of roughness 0.5 to 0.95 and a smooth (0.5) band
              across the middle (scenes/tex_maps_plane.usda reads it raw, channel r)
normal.png    64x64 8-bit tangent-space normal map: a 4x4 grid of round bumps, (n + 1) / 2 per channel
              (read raw with scale 2, bias -1: scenes/tex_normal_plane.usda)
fence.png     64x64 8-bit RGBA: planks with a 3x3 grid of round holes and a slot, alpha 0 in the holes
              (scenes/tex_cutout_fence.usda: opacity from a, opacityThreshold 0.5)
"""

from pathlib import Path

import numpy as np
import OpenImageIO as oiio

HERE = Path(__file__).resolve().parent


def _write(path: Path, pixels: np.ndarray, fmt) -> None:
    h, w, c = pixels.shape
    out = oiio.ImageOutput.create(str(path))
    spec = oiio.ImageSpec(w, h, c, fmt)
    if not out.open(str(path), spec) or not out.write_image(pixels) or not out.close():
        raise SystemExit(f"{path}: {oiio.geterror()}")


def checker() -> np.ndarray:
    y, x = np.mgrid[0:64, 0:64]
    odd = ((x // 8) + (y // 8)) % 2 == 1
    img = np.where(odd[..., None], np.array([70, 90, 120]), np.array([230, 220, 200]))
    img[56:, :8] = (200, 60, 50)           # file rows 56..63 = the bottom of the image
    return img.astype(np.uint8)


def tiles16() -> np.ndarray:
    y, x = np.mgrid[0:32, 0:32]
    grout = (x % 8 == 0) | (y % 8 == 0)
    tone = 0.35 + 0.5 * (((x // 8) * 3 + (y // 8) * 5) % 7) / 6.0
    img = np.stack([tone, 0.75 * tone, 0.45 * tone], axis=-1)
    img[grout] = (0.9, 0.9, 0.85)
    return np.round(img * 65535).astype(np.uint16)


def panel() -> np.ndarray:
    y, x = np.mgrid[0:64, 0:64]
    u, v = (x + 0.5) / 64, 1.0 - (y + 0.5) / 64
    r = np.hypot(u - 0.5, v - 0.5)
    ring = 0.5 + 0.5 * np.cos(r * 40.0)
    img = np.stack([0.1 + 0.8 * u, 0.1 + 0.6 * v * ring, 0.2 + 0.6 * ring * (1 - u)], axis=-1)
    frame = (x < 3) | (x > 60) | (y < 3) | (y > 60)
    img[frame] = (0.05, 0.05, 0.05)
    return img.astype(np.float32)


def roughness() -> np.ndarray:
    y, x = np.mgrid[0:64, 0:64]
    u, v = (x + 0.5) / 64, 1.0 - (y + 0.5) / 64
    ring = 0.5 + 0.5 * np.cos(np.hypot(u - 0.5, v - 0.5) * 30.0)
    rough = 0.5 + 0.45 * ring
    rough[28:36, :] = 0.5
    return np.repeat(np.round(rough * 255)[..., None], 3, axis=2).astype(np.uint8)


def normal() -> np.ndarray:
    y, x = np.mgrid[0:64, 0:64]
    u, v = (x + 0.5) / 64, 1.0 - (y + 0.5) / 64
    du, dv = (u * 4) % 1.0 - 0.5, (v * 4) % 1.0 - 0.5   # offsets from the bump centres, in cells
    r2 = du * du + dv * dv
    inside = r2 < 0.16
    # height h = 0.16 - r2 inside each cap: slopes dh/du = -2 du, dh/dv = -2 dv (cells), scaled
    n = np.stack([np.where(inside, 2.5 * du, 0.0), np.where(inside, 2.5 * dv, 0.0), np.ones_like(du)], axis=-1)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    return np.round((n + 1.0) * 0.5 * 255).astype(np.uint8)


def fence() -> np.ndarray:
    y, x = np.mgrid[0:64, 0:64]
    u, v = (x + 0.5) / 64, 1.0 - (y + 0.5) / 64
    plank = 0.55 + 0.25 * ((x // 16) % 2) + 0.1 * np.sin(y * 0.7 + x // 16)
    rgb = np.stack([plank, 0.7 * plank, 0.45 * plank], axis=-1)
    du, dv = (u * 3) % 1.0 - 0.5, (v * 3) % 1.0 - 0.5
    hole = (du * du + dv * dv < 0.09) | ((np.abs(v - 0.5) < 0.04) & (np.abs(u - 0.5) < 0.45))
    alpha = np.where(hole, 0.0, 1.0)[..., None]
    return np.round(np.concatenate([rgb, alpha], axis=-1) * 255).astype(np.uint8)


if __name__ == "__main__":
    _write(HERE / "checker.png", checker(), oiio.UINT8)
    _write(HERE / "tiles16.png", tiles16(), oiio.UINT16)
    _write(HERE / "panel.exr", panel(), oiio.FLOAT)
    _write(HERE / "roughness.png", roughness(), oiio.UINT8)
    _write(HERE / "normal.png", normal(), oiio.UINT8)
    _write(HERE / "fence.png", fence(), oiio.UINT8)
    for name in ("checker.png", "tiles16.png", "panel.exr", "roughness.png", "normal.png", "fence.png"):
        print(HERE / name, (HERE / name).stat().st_size, "bytes")
