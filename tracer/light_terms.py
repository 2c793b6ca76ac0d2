"""UsdLux lights -> what reaches a surface, per docs/shading.md (section Lights).

Shared by the kernel packer and the SDL writer so both renderers light with
the same numbers. POV-Ray's diffuse has no 1/pi, so the quantity both carry is
C = E_perp / pi: the irradiance on a surface facing the light, over pi.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tracer.scene import DISK_LIGHT, DISTANT_LIGHT, POINT_LIGHT, RECT_LIGHT, Lights


@dataclass(frozen=True)
class LightTerms:
    """Per light (L rows).

    Point (sphere) lights: C(d) = intensity / (pi * (fade^2 + d^2)), intensity = J, the radiant
    intensity. Rect and disk lights (one-sided Lambertian emitters): J(theta) = intensity * cos theta,
    intensity = L * area (normalize: L), theta from the light's -Z. Distant lights: C = irradiance / pi.
    """

    intensity: np.ndarray   # (L,3) J for sphere lights, the on-axis J for rect/disk, 0 for distant
    irradiance: np.ndarray  # (L,3) E_perp for distant lights, 0 for point


def light_terms(lights: Lights) -> LightTerms:
    n = len(lights)
    intensity = np.zeros((n, 3))
    irradiance = np.zeros((n, 3))
    for i in range(n):
        L = lights.radiance[i]
        if lights.kind[i] == POINT_LIGHT:
            r = float(lights.radius[i])
            if r <= 0.0:
                intensity[i] = L                       # a true point: intensity is J itself
            elif lights.normalize[i]:
                intensity[i] = L / 4.0                 # L / (4 pi r^2) * pi r^2
            else:
                intensity[i] = L * np.pi * r * r       # projected area of the sphere
        elif lights.kind[i] in (RECT_LIGHT, DISK_LIGHT):
            if lights.kind[i] == RECT_LIGHT:
                area = float(lights.width[i]) * float(lights.height[i])
            else:
                area = np.pi * float(lights.radius[i]) ** 2
            intensity[i] = L if lights.normalize[i] else L * area
        elif lights.kind[i] == DISTANT_LIGHT:
            half = 0.5 * float(lights.angle[i])
            if lights.normalize[i] or half <= 0.0:
                irradiance[i] = L
            else:
                half = min(half, np.pi)
                s2 = np.sin(half) ** 2
                size = np.pi * s2 if half <= np.pi / 2 else (2.0 - s2) * np.pi
                irradiance[i] = L * size
    return LightTerms(intensity=intensity, irradiance=irradiance)


def point_light_colour(intensity: np.ndarray, fade_distance: float, distance: float) -> np.ndarray:
    """C(d) for a point light (reference implementation of the kernel's falloff law)."""
    return intensity / (np.pi * (fade_distance ** 2 + distance ** 2))
