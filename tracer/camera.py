"""Camera rays and their inverse, the projection of a world point to a pixel.

Film point (x0, y0) in [-0.5, 0.5]^2, y0 up; pixel (px, py) with row 0 at the top
has its centre at x0 = (px + 0.5)/W - 0.5, y0 = 0.5 - (py + 0.5)/H (POV-Ray's
formula, so both renderers sample the same rays). See `tracer.scene.Camera`.
"""

from __future__ import annotations

import numpy as np

from tracer.scene import ORTHOGRAPHIC, Camera


def camera_ray(camera: Camera, x0: float, y0: float) -> tuple[np.ndarray, np.ndarray]:
    """Origin and (unnormalised) direction of the ray through film point (x0, y0)."""
    sx = camera.h_offset + x0 * camera.h_aperture
    sy = camera.v_offset + y0 * camera.v_aperture
    if camera.projection == ORTHOGRAPHIC:
        return camera.eye + camera.right * sx + camera.up * sy, camera.forward.copy()
    return camera.eye.copy(), camera.forward * camera.focal_length + camera.right * sx + camera.up * sy


def project_point(camera: Camera, width: int, height: int, point) -> tuple[float, float, float]:
    """Continuous pixel coordinates (x right, y down, pixel centres at +0.5) and depth of a world point.

    Depth is the distance along `forward`; points with depth <= 0 are behind a
    perspective camera and give NaN coordinates.
    """
    v = np.asarray(point, dtype=np.float64) - camera.eye
    depth = float(v @ camera.forward)
    a, b = float(v @ camera.right), float(v @ camera.up)
    if camera.projection == ORTHOGRAPHIC:
        sx, sy = a, b
    else:
        if depth <= 0:
            return float("nan"), float("nan"), depth
        sx, sy = a * camera.focal_length / depth, b * camera.focal_length / depth
    x0 = (sx - camera.h_offset) / camera.h_aperture
    y0 = (sy - camera.v_offset) / camera.v_aperture
    return (x0 + 0.5) * width, (0.5 - y0) * height, depth


def conform_aperture(h_aperture: float, v_aperture: float, image_aspect: float,
                     policy: str = "expandAperture") -> tuple[float, float]:
    """Fit the film window to the image aspect (width/height), as UsdRender's conform policies do.

    expandAperture grows one aperture so the whole authored window stays visible;
    cropAperture shrinks one; adjustApertureWidth/Height change only that one.
    """
    window_aspect = h_aperture / v_aperture
    if policy == "adjustApertureWidth":
        return v_aperture * image_aspect, v_aperture
    if policy == "adjustApertureHeight":
        return h_aperture, h_aperture / image_aspect
    if policy == "cropAperture":
        if window_aspect > image_aspect:
            return v_aperture * image_aspect, v_aperture
        return h_aperture, h_aperture / image_aspect
    if policy in ("expandAperture", "adjustPixelAspectRatio"):
        if window_aspect > image_aspect:
            return h_aperture, h_aperture / image_aspect
        return v_aperture * image_aspect, v_aperture
    raise ValueError(f"unknown aspectRatioConformPolicy {policy!r}")
