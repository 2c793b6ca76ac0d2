"""Write scenes/assets/sky_latlong.exr: a small synthetic latlong sky for the `dome` scene.

64 x 32 texels, float EXR, OpenEXR latlong convention (column u = 0 faces -Z, u = 1/4 faces +X,
the top row +Y; texel centres at ((j + 0.5)/64, (i + 0.5)/32)). Above the horizon a gradient
from a deep blue zenith to a pale horizon, below it a warm grey ground darkening to the nadir,
and a sun-ish blob (a Gaussian of 7 degrees, peak 12) at u = 0.625, 35 degrees up.

    python scenes/assets/make_sky.py        (from the repository root)
"""

from pathlib import Path

import numpy as np

W, H = 64, 32
SUN_U, SUN_ELEVATION_DEG, SUN_WIDTH_DEG, SUN_PEAK = 0.625, 35.0, 7.0, 12.0


def direction(u, elevation):
    """Unit direction of latlong coordinate u and elevation (radians), OpenEXR convention."""
    phi = 2.0 * np.pi * u
    return np.stack([np.sin(phi) * np.cos(elevation), np.sin(elevation), -np.cos(phi) * np.cos(elevation)], -1)


def sky() -> np.ndarray:
    u = (np.arange(W) + 0.5) / W
    elevation = np.pi / 2 - (np.arange(H) + 0.5) / H * np.pi
    uu, ee = np.meshgrid(u, elevation)
    s = np.sin(ee)[..., None]
    zenith, horizon = np.array([0.12, 0.25, 0.75]), np.array([0.85, 0.9, 1.0])
    ground_near, ground_far = np.array([0.35, 0.3, 0.25]), np.array([0.08, 0.07, 0.06])
    up = horizon + (zenith - horizon) * np.sqrt(np.clip(s, 0, 1))
    down = ground_near + (ground_far - ground_near) * np.sqrt(np.clip(-s, 0, 1))
    img = np.where(s >= 0, up, down)
    sun = direction(SUN_U, np.radians(SUN_ELEVATION_DEG))
    cos_angle = np.clip(direction(uu, ee) @ sun, -1, 1)
    blob = SUN_PEAK * np.exp(-0.5 * (np.degrees(np.arccos(cos_angle)) / SUN_WIDTH_DEG) ** 2)
    return (img + blob[..., None] * np.array([1.0, 0.9, 0.7])).astype(np.float32)


if __name__ == "__main__":
    import sys
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from tracer.image import write_image
    out = Path(__file__).with_name("sky_latlong.exr")
    write_image(out, sky(), half=False)
    print(f"wrote {out}")
