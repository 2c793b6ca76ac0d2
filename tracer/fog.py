"""The fog argument of the kernel: POV-Ray's constant fog (``fog_type 1``), applied per ray segment.

What: `tracer.scene.Atmosphere` (distance D, colour, filter f, transmit t) as the
one extra kernel argument `fog` (docs/shading.md, "Fog"). For a segment of
length d outside every transparent object,

    a = max(exp(-d/D), t),   out = (1 - a) fog + a ((1 - f) + f fog) in,

with d = infinity for a ray that hits nothing. Why a separate argument with a switch: a scene without fog
passes `FOG_OFF` (`on` False), and the kernel skips the segment's fog at run time, which
costs noise (README, "Only the effects a scene calls for"), so fog needs no kernel of its
own; the fields are plain floats so the kernel reads them without indexing.

The values are precomputed here: `inv_distance` = 1/D (0 for the neutral fog),
`k*` = (1 - f) + f fog per channel (what multiplies the light seen through
the fog), `transmit` = t.
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

from tracer.scene import Scene

#: The kernel's fog argument (float64 values; `on` False: the kernel applies no fog).
FogArg = namedtuple("FogArg", ["inv_distance", "fog_r", "fog_g", "fog_b", "k_r", "k_g", "k_b", "transmit", "on"])

#: The fog argument of a scene without fog: switched off, the same type as a fog.
FOG_OFF = FogArg(0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.0, False)


def kernel_fog(scene: Scene, packed=None, force: bool = False) -> FogArg | None:
    """The kernel's `fog` argument: None when the scene has no fog; with `force`, a neutral
    fog (infinite distance, colour 0, no filter), switched on, that changes no pixel, bit for bit."""
    atm = scene.atmosphere
    if atm is None:
        if not force:
            return None
        return FOG_OFF._replace(on=True)
    f = atm.filter
    c = [float(v) for v in atm.color]
    k = [(1.0 - f) + f * v for v in c]
    return FogArg(1.0 / atm.distance, c[0], c[1], c[2], k[0], k[1], k[2], float(atm.transmit), True)


def fog_transmittance(fog: FogArg, d: float) -> float:
    """The share `a` of a segment of length d (math.inf for a miss) that passes (Python reference)."""
    if fog.inv_distance == 0.0:
        e = 1.0
    elif math.isinf(d):
        e = 0.0
    else:
        e = math.exp(-d * fog.inv_distance)
    return max(e, fog.transmit)


@njit(inline="always", cache=True, error_model="numpy", nogil=True)
def fog_segment(fog, t, hit, rr, rg, rb, wr, wg, wb):
    """The fog of one segment of length t (`hit` False: the ray escaped, t is infinite) applied to the
    pixel sum (rr, rg, rb) and the ray's weight (wr, wg, wb): the sum gains w (1 - a) fog and the
    weight becomes w a k (module docstring). Returns the six new values."""
    if fog.inv_distance == 0.0:
        a = 1.0
    elif not hit:
        a = 0.0
    else:
        a = math.exp(-t * fog.inv_distance)   # directions are unit: t is the length
    a = max(a, fog.transmit)
    return (rr + wr * (1.0 - a) * fog.fog_r, rg + wg * (1.0 - a) * fog.fog_g, rb + wb * (1.0 - a) * fog.fog_b,
            wr * (a * fog.k_r), wg * (a * fog.k_g), wb * (a * fog.k_b))
