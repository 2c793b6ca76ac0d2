"""Lights -> ``light_source`` (docs/shading.md, section Lights; numbers from `tracer.light_terms`).

Point light: C(d) = J / (pi (fd^2 + d^2)). POV-Ray's fade law multiplies the
colour by 2 / (1 + (d/fd)^2), so the colour is J / (2 pi fd^2) with
``fade_distance fd fade_power 2``: the same function, not an approximation.
Distant light: C = E / pi, a ``parallel`` light with no fade. POV-Ray only lets
objects between a point and the plane through the light's ``location`` cast
shadows, so that location is put beyond the scene's bounding sphere.
"""

from __future__ import annotations

import numpy as np

from pov_export.literals import num, rgb, vec
from pov_export.names import comment
from tracer.light_terms import light_terms
from tracer.scene import DISTANT_LIGHT, LIGHT_KIND_NAMES, POINT_LIGHT, Scene

#: POV-Ray ignores fade_distance at or below its EPSILON (point.cpp: fabs(Fade_Distance) > EPSILON).
POV_EPSILON = 1.0e-10


def parallel_light_anchor(bounds, direction) -> tuple[np.ndarray, np.ndarray]:
    """(location, point_at) of a parallel light travelling along `direction`, outside `bounds`."""
    if bounds is None:
        centre, radius = np.zeros(3), 0.0
    else:
        lo, hi = bounds
        centre, radius = 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo))
    location = centre - np.asarray(direction) * (10.0 * radius + 1.0)
    return location, centre


def lights_sdl(scene: Scene, bounds) -> str:
    """One ``light_source`` per light, each under a ``// <source path>`` comment."""
    lights = scene.lights
    terms = light_terms(lights)
    blocks = []
    for i in range(len(lights)):
        kind = int(lights.kind[i])
        head = f"// light {comment(lights.names[i])}"
        if kind == POINT_LIGHT:
            fd = float(lights.fade_distance[i])
            colour = terms.intensity[i] / (2.0 * np.pi * fd * fd)
            blocks.append(f"{head}\nlight_source {{ {vec(lights.position[i])}, {rgb(colour)} "
                          f"fade_distance {num(fd)} fade_power 2 }}")
        elif kind == DISTANT_LIGHT:
            location, target = parallel_light_anchor(bounds, lights.direction[i])
            blocks.append(f"{head}\nlight_source {{ {vec(location)}, {rgb(terms.irradiance[i] / np.pi)} "
                          f"parallel point_at {vec(target)} }}")
        else:
            blocks.append(f"{head}: skipped, kind {kind} is not exported")
    return "\n".join(blocks)


def light_warnings(scene: Scene) -> list[str]:
    """What POV-Ray's lights cannot carry, naming the source path."""
    out = []
    lights = scene.lights
    for i in range(len(lights)):
        kind = int(lights.kind[i])
        if kind not in (POINT_LIGHT, DISTANT_LIGHT):
            out.append(f"{lights.names[i]}: light kind {LIGHT_KIND_NAMES.get(kind, kind)} is not exported to POV-Ray")
        elif kind == POINT_LIGHT and lights.fade_distance[i] <= POV_EPSILON:
            out.append(f"{lights.names[i]}: fade_distance {lights.fade_distance[i]} <= 1e-10: POV-Ray would "
                       f"ignore it and not attenuate the light at all")
    return out
