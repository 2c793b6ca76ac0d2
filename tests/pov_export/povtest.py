"""Shared helpers for the pov_export tests: the povray marker, cameras, pixel rays, reference formulas."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from pov_export.povray import CAMERA_WARNING, PovResult, pov_warnings
from tracer.builder import look_at_camera
from tracer.camera import camera_ray
from tracer.scene import ORTHOGRAPHIC

HAVE_POVRAY = shutil.which("povray") is not None

#: Source names that try to break out of identifiers, comments and strings.
HOSTILE = ['"', '\n#include "/etc/passwd"', "*/ #fopen F \"/tmp/x\" write", "#macro M() #end", "/* // */",
           "\r#declare X = 1;", "\\", "Grüße/日本/😀", "a" * 300, "#", "\u2028#include", ""]


def needs_povray(test):
    """Mark a test as running povray, and skip it (saying why) where povray is not installed."""
    test = pytest.mark.povray(test)
    return pytest.mark.skipif(not HAVE_POVRAY, reason="povray is not installed (apt-get install povray)")(test)


def ortho_camera(width: int, height: int, eye=(0.0, 0.0, 10.0), target=(0.0, 0.0, 0.0), film_width=8.0,
                 up=(0.0, 1.0, 0.0)):
    """An orthographic camera whose film window has the image's aspect."""
    return look_at_camera(eye, target, up=up, projection=ORTHOGRAPHIC, h_aperture=film_width,
                          v_aperture=film_width * height / width)


def pixel_rays(camera, width: int, height: int, offset=(0.5, 0.5)):
    """Origins and unit directions (H, W, 3) of the rays through each pixel's point `offset` (centre default)."""
    origins = np.zeros((height, width, 3))
    dirs = np.zeros((height, width, 3))
    for py in range(height):
        for px in range(width):
            origins[py, px], dirs[py, px] = camera_ray(camera, (px + offset[0]) / width - 0.5,
                                                       0.5 - (py + offset[1]) / height)
    return origins, dirs / np.linalg.norm(dirs, axis=-1, keepdims=True)


def fresnel(cos_i: float, eta: float) -> float:
    """Exact unpolarised Fresnel reflectance, eta = n_transmitted / n_incident; 1 beyond the critical angle."""
    sin2_t = (1.0 - cos_i * cos_i) / (eta * eta)
    if sin2_t >= 1.0:
        return 1.0
    cos_t = np.sqrt(1.0 - sin2_t)
    rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t)
    rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t)
    return 0.5 * (rs * rs + rp * rp)


def blinn(normal, to_light, to_viewer, exponent):
    """(N.H)^n for unit vectors (broadcasting over leading axes)."""
    h = to_light + to_viewer
    h = h / np.linalg.norm(h, axis=-1, keepdims=True)
    return np.clip(np.sum(h * normal, axis=-1), 0.0, None) ** exponent


def centroid(image: np.ndarray, window=None) -> tuple[float, float]:
    """Intensity-weighted centroid (x, y) in continuous pixel coordinates (centres at +0.5), optionally in a window."""
    img = image.sum(axis=-1) if image.ndim == 3 else image
    ys, xs = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    if window is not None:
        (cx, cy), r = window
        img = np.where((np.abs(xs + 0.5 - cx) <= r) & (np.abs(ys + 0.5 - cy) <= r), img, 0.0)
    total = img.sum()
    return float((img * (xs + 0.5)).sum() / total), float((img * (ys + 0.5)).sum() / total)


def unexpected_warnings(result: PovResult) -> list[str]:
    """POV-Ray's warnings except the expected one for oblique (offset) cameras."""
    return pov_warnings(result.log, ignore=(CAMERA_WARNING,))


def assert_close(pov, expected, rtol=1e-3, atol=1e-5):
    """POV-Ray's EXR is half float (2^-11 relative); 1e-3 relative is the contract tolerance."""
    np.testing.assert_allclose(np.asarray(pov, dtype=np.float64), expected, rtol=rtol, atol=atol)
