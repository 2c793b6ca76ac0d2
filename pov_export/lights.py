"""Lights -> ``light_source`` (docs/shading.md, section Lights; numbers from `tracer.light_terms`).

Point light: C(d) = J / (pi (fd^2 + d^2)). POV-Ray's fade law multiplies the
colour by 2 / (1 + (d/fd)^2), so the colour is J / (2 pi fd^2) with
``fade_distance fd fade_power 2``: the same function, not an approximation.
Distant light: C = E / pi, a ``parallel`` light with no fade. POV-Ray only lets
objects between a point and the plane through the light's ``location`` cast
shadows, so that location is put beyond the scene's bounding sphere.

Area lights (docs/shading.md, "Soft shadows"), N = settings.light_samples per axis, always with
``area_illumination on`` (each sample's direction and distance shade) and no jitter:
- SphereLight: ``area_light <2r,0,0>, <0,2r,0>, N, N circular orient``;
- RectLight: ``area_light width*X, height*Y, N, N`` and DiskLight the same with 2r and
  ``circular``, both as area spotlights ``spotlight radius 89.99 falloff 89.99 tightness 1``
  pointing along the light's -Z: POV-Ray's spotlight law cos^tightness gives the one-sided
  Lambertian J(theta) = J0 cos(theta), zero behind (without it every sub-light would radiate
  both ways);
- DistantLight with an angle: the parallel light with ``area_light`` of size 2 D tan(angle/2)
  at its distance D, ``circular orient``: sample directions fill the sun's cone.
N = 1 writes no area_light (the light's centre). With settings.light_adaptive L >= 0 every area
light also says ``adaptive L``: POV-Ray's quad-tree, which the tracer's shadow reproduces
(`tracer.shade.quadtree_visibility`), so its weights are uniform for every N and no N is warned. ShapingAPI: ``spotlight radius = falloff =
cone angle, tightness = focus`` (+1 for rect/disk); what that cannot say is warned.

POV-Ray keeps colours in single precision: a light colour beyond the largest 32-bit float
becomes infinite there, so such a light is refused (`pov_export.literals.emitted`), never
written (docs/pov_mapping.md, "Numbers POV-Ray cannot hold").
"""

from __future__ import annotations

import numpy as np

from pov_export.errors import PovrayExportError
from pov_export.literals import emitted, num, vec
from pov_export.names import comment
from tracer.lightfacts import ONE_SIDED_DEGREES, fixed_axes, is_power_of_two, orient_size
from tracer.light_terms import light_terms
from tracer.printable import printable
from tracer.scene import DISK_LIGHT, DISTANT_LIGHT, LIGHT_KIND_NAMES, POINT_LIGHT, RECT_LIGHT, Scene

#: POV-Ray ignores fade_distance at or below its EPSILON (point.cpp: fabs(Fade_Distance) > EPSILON).
POV_EPSILON = 1.0e-10


def _perpendicular_pair(size: float) -> str:
    return f"{vec((size, 0.0, 0.0))}, {vec((0.0, size, 0.0))}"


def _spotlight(position, direction, cone_deg: float, softness: float, tightness: float) -> str:
    """``spotlight`` with radius/falloff from the cone (capped at 89.99) and the tightness."""
    falloff = min(cone_deg, ONE_SIDED_DEGREES)
    radius = min(cone_deg * (1.0 - softness), falloff)
    target = np.asarray(position) + np.asarray(direction)
    return (f" spotlight radius {num(radius)} falloff {num(falloff)} tightness {num(tightness)} "
            f"point_at {vec(target)}")


def _area(axes: str, n: int, adaptive: int, extra: str = "") -> str:
    """``area_light`` with n x n samples (none for n <= 1), ``adaptive`` when it is >= 0."""
    if n <= 1:
        return ""
    level = f" adaptive {adaptive}" if adaptive >= 0 else ""
    return f" area_light {axes}, {n}, {n}{level}{extra} area_illumination on"


def parallel_light_anchor(bounds, direction) -> tuple[np.ndarray, np.ndarray]:
    """(location, point_at) of a parallel light travelling along `direction`, outside `bounds`."""
    if bounds is None:
        centre, radius = np.zeros(3), 0.0
    else:
        lo, hi = bounds
        with np.errstate(over="ignore", invalid="ignore"):   # bounds near float64's limit: see lights_sdl
            centre, radius = 0.5 * lo + 0.5 * hi, 0.5 * float(np.linalg.norm(hi - lo))
    with np.errstate(over="ignore", invalid="ignore"):
        location = centre - np.asarray(direction) * (10.0 * radius + 1.0)
    return location, centre


def lights_sdl(scene: Scene, bounds) -> str:
    """One ``light_source`` per light, each under a ``// <source path>`` comment."""
    lights = scene.lights
    terms = light_terms(lights)
    n = scene.settings.light_samples
    adaptive = scene.settings.light_adaptive
    blocks = []
    for i in range(len(lights)):
        kind = int(lights.kind[i])
        head = f"// light {comment(lights.names[i])}"
        fd = float(lights.fade_distance[i])
        pos = lights.position[i]
        cone = float(np.degrees(lights.cone_angle[i]))
        soft = float(lights.cone_softness[i])
        focus = float(lights.focus[i])
        if kind == POINT_LIGHT:
            colour = terms.intensity[i] / (2.0 * np.pi * fd * fd)
            extra = _spotlight(pos, lights.direction[i], cone, soft, focus) if lights.is_shaped(i) else ""
            if lights.is_area(i):
                extra += _area(_perpendicular_pair(orient_size(lights, i)), n, adaptive, " circular orient")
            blocks.append(f"{head}\nlight_source {{ {vec(pos)}, {emitted(colour, 'light ' + lights.names[i], scene.source)}{extra} "
                          f"fade_distance {num(fd)} fade_power 2 }}")
        elif kind in (RECT_LIGHT, DISK_LIGHT):
            colour = terms.intensity[i] / (2.0 * np.pi * fd * fd)
            shaped = lights.is_shaped(i)
            extra = _spotlight(pos, lights.direction[i], cone if shaped else 90.0, soft if shaped else 0.0,
                               1.0 + (focus if shaped else 0.0))
            axis1, axis2 = fixed_axes(lights, i)
            extra += _area(f"{vec(axis1)}, {vec(axis2)}", n, adaptive, "" if kind == RECT_LIGHT else " circular")
            blocks.append(f"{head}\nlight_source {{ {vec(pos)}, {emitted(colour, 'light ' + lights.names[i], scene.source)}{extra} "
                          f"fade_distance {num(fd)} fade_power 2 }}")
        elif kind == DISTANT_LIGHT:
            location, target = parallel_light_anchor(bounds, lights.direction[i])
            if not (np.all(np.isfinite(location)) and np.all(np.isfinite(target))):
                raise PovrayExportError(printable(
                    f"{scene.source}: light {lights.names[i]}: the scene's bounds are too large to place this "
                    "DistantLight outside them in double precision: not exported"))
            extra = ""
            if lights.is_area(i):
                dist = float(np.linalg.norm(location - target))
                extra = _area(_perpendicular_pair(dist * orient_size(lights, i)), n, adaptive, " circular orient")
            blocks.append(f"{head}\nlight_source {{ {vec(location)}, "
                          f"{emitted(terms.irradiance[i] / np.pi, 'light ' + lights.names[i], scene.source)} "
                          f"parallel point_at {vec(target)}{extra} }}")
        else:
            blocks.append(f"{head}: skipped, kind {kind} is not exported")
    return "\n".join(blocks)


def light_warnings(scene: Scene) -> list[str]:
    """What POV-Ray's lights cannot carry, naming the source path."""
    out = []
    lights = scene.lights
    for i in range(len(lights)):
        kind = int(lights.kind[i])
        if kind != DISTANT_LIGHT and lights.fade_distance[i] <= POV_EPSILON:
            out.append(f"{lights.names[i]}: fade_distance {lights.fade_distance[i]} <= 1e-10: POV-Ray would "
                       f"ignore it and not attenuate the light at all")
        if lights.is_shaped(i):
            cone = float(np.degrees(lights.cone_angle[i]))
            if lights.cone_softness[i] > 0:
                out.append(f"{lights.names[i]}: shaping:cone:softness {lights.cone_softness[i]:g}: POV-Ray's "
                           "spotlight falloff is a cubic in cos(angle), USD's a smoothstep in the angle; "
                           "the cone edges differ")
            if cone >= 90.0:
                out.append(f"{lights.names[i]}: shaping cone angle {cone:g} degrees: POV-Ray's spotlight cuts "
                           f"at {ONE_SIDED_DEGREES} degrees and gives nothing behind the light")
    if (any(lights.is_area(i) for i in range(len(lights))) and not is_power_of_two(scene.settings.light_samples)
            and scene.settings.light_adaptive < 0):
        out.append(f"light_samples {scene.settings.light_samples} is not a power of two: POV-Ray's area-light "
                   "shadow average weights its grid unevenly")
    return out
