"""Soft shadows from area lights: the kernel argument `soft_shadows` (docs/shading.md, "Soft shadows").

What: SphereLights with a radius (not treatAsPoint), RectLights, DiskLights and DistantLights
with an angle are sampled on an N x N grid per shading point (N = `Settings.light_samples`, per
axis). Each sample's direction and distance drive the diffuse and highlight terms; the mean
transmittance of the N^2 shadow rays scales the light as a whole. Lights with a ShapingAPI cone
or focus take the same path (one sample when they are points), so that the shaping law is applied.

Why this exact pattern: it is POV-Ray 3.7's own `area_light` grid with `area_illumination on`
(trace.cpp ComputeFullAreaDiffuseLight / TraceAreaLightShadowRay): samples u_i = i/(N-1) - 0.5
on the edges of the light, the `circular` square-to-disc mapping (with its +0.001 offset) for
discs, spheres and sun discs, `orient` axes (perpendicular to the direction to the light's
centre) for spheres and distant lights, and a shadow fraction that multiplies the averaged
unshadowed shading. So the two renderers agree at equal N, deterministically (no jitter).
POV-Ray's quad-tree shadow average is uniform only for N a power of two; other N are warned.
With `Settings.light_adaptive` L >= 0 the shadow is POV-Ray's adaptive quad-tree itself
(`adaptive L`: corners first, split where they disagree; tracer.shade.quadtree_visibility), whose
weights equal POV-Ray's for every N, so no N is warned then.

A scene without such lights gets None: the kernel is exactly the one-shadow-ray-per-light kernel
(Numba prunes every `soft_shadows is not None` branch), and `force=True` returns a neutral value
(every light on the point path) that changes no pixel.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from tracer.lightfacts import AREA_DISK, AREA_DISTANT, AREA_MODE, AREA_RECT, AREA_SPHERE  # noqa: F401
from tracer.lightfacts import fixed_axes, is_one_sided, is_power_of_two, orient_size  # noqa: F401
from tracer.scene import Scene

SoftShadows = namedtuple("SoftShadows", [
    "mode",       # (L,) int64: 0 = point/distant path (one shadow ray), AREA_* = sampled (tracer.lightfacts)
    "n",          # (L,) int64: samples per axis (1 for a shaped point light)
    "size",       # (L,) float64: length of both `orient` axes (sphere 2r, distant 2 tan(angle/2))
    "axis1",      # (L,3) fixed axes (rect: width * X, height * Y; disk: 2r X, 2r Y)
    "axis2",
    "emit",       # (L,3) unit axis the light emits along (its -Z)
    "one_sided",  # (L,) bool: Lambertian one-sided emitter (rect, disk)
    "shaped",     # (L,) bool: ShapingAPI law applies
    "cone",       # (L,) cone half-angle, radians
    "softness",   # (L,)
    "focus",      # (L,)
    "adaptive",   # (L,) int64: -1 = the full grid, uniformly; L >= 0 = POV-Ray's `adaptive L` (tracer.shade)
])


def has_area_lights(scene: Scene) -> bool:
    lights = scene.lights
    return any(lights.is_area(i) or lights.is_shaped(i) for i in range(len(lights)))


def kernel_soft_shadows(scene: Scene, packed=None, force: bool = False, warnings: list | None = None):
    """The `soft_shadows` kernel argument for `scene`: None when no light has an extent or a shape
    (and not `force`); with `force`, a neutral value when none has."""
    lights = scene.lights
    n_lights = len(lights)
    if not has_area_lights(scene) and not force:
        return None
    N = scene.settings.light_samples
    adaptive = scene.settings.light_adaptive
    if warnings is not None and has_area_lights(scene) and not is_power_of_two(N) and adaptive < 0:
        warnings.append(f"light_samples {N} is not a power of two: POV-Ray's area-light shadow average "
                        "weights the grid unevenly, so the renderers will differ in penumbrae")
    mode = np.zeros(n_lights, dtype=np.int64)
    n = np.ones(n_lights, dtype=np.int64)
    size = np.zeros(n_lights)
    axis1 = np.zeros((n_lights, 3))
    axis2 = np.zeros((n_lights, 3))
    one_sided = np.zeros(n_lights, dtype=np.bool_)
    shaped = np.zeros(n_lights, dtype=np.bool_)
    for i in range(n_lights):
        area = lights.is_area(i)
        shaped[i] = lights.is_shaped(i)
        if not (area or shaped[i]):
            continue
        n[i] = N if area else 1
        kind = int(lights.kind[i])
        mode[i] = AREA_MODE.get(kind, 0)
        size[i] = orient_size(lights, i)
        axis1[i], axis2[i] = fixed_axes(lights, i)
        one_sided[i] = is_one_sided(kind)
    return SoftShadows(mode=mode, n=n, size=size, axis1=axis1, axis2=axis2,
                       emit=np.ascontiguousarray(lights.direction, dtype=np.float64).copy(),
                       one_sided=one_sided, shaped=shaped, cone=lights.cone_angle.copy(),
                       softness=lights.cone_softness.copy(), focus=lights.focus.copy(),
                       adaptive=np.where((mode > 0) & (n > 1), adaptive, -1).astype(np.int64))
