"""Depth of field: USD's thin-lens camera, as the kernel argument `lens`.

What: a perspective camera with `f_stop > 0` and `focus_distance > 0` has an
entrance pupil of diameter D = focal_length / f_stop (scene units; USD's
focalLength * 0.1 / fStop) centred on the eye, in the plane spanned by the
camera's right and up vectors. The camera sample through film point (sx, sy)
(film offsets included) aims at the point of the focus plane
P = eye + (forward*f + right*sx + up*sy) * focus_distance / f, which lies on the
plane perpendicular to `forward` at depth focus_distance; the ray starts at a
point L of the pupil and runs along P - L. Points on the focus plane are
therefore sharp (every lens point reaches the same P), and a point at depth s
is spread over a disc on the film of radius (D/2) f |1/focus - 1/s|, the thin
lens circle of confusion (docs/shading.md, Camera and pixels).

Sampling: one lens sample per camera sample, so `--spp` controls both. Sample
k of the pixel's n x n sub-pixel strata takes lens point m = (k + s) mod n^2 of a
Hammersley set ((m + 0.5)/N, radical_inverse_2(m)), Cranley-Patterson rotated
by (u0, v0) and mapped to the disc with Shirley and Chiu's concentric map;
(u0, v0, s) come from a fixed integer hash of the pixel (x, y). So each pixel
sees a stratified lens pattern, neighbouring pixels see decorrelated ones (the
residual noise is fine-grained rather than a repeated pattern), and the image
is the same on any thread count.

Why a namedtuple argument: one extra argument of two floats; a pinhole camera passes a Lens of
radius 0, which the kernel tests at run time (noise: README, "Only the effects a scene calls
for"), so depth of field needs no kernel of its own. Orthographic cameras ignore depth of field
(a warning names the camera).
"""

from __future__ import annotations

import math

from numba import njit

# The camera's facts and the kernel argument live in tracer.lens (no Numba: pov_export reads them too).
from tracer.lens import Lens, circle_of_confusion_px, dof_requested, dof_warning, kernel_depth_of_field  # noqa: F401
from tracer.lens import pupil_diameter  # noqa: F401
from tracer.vec import JIT

_MASK = 0xFFFFFFFF


@njit(inline="always", **JIT)
def _hash32(x):
    """Chris Wellons' lowbias32 integer hash on the low 32 bits of x (int64 arithmetic, masked)."""
    x &= _MASK
    x ^= x >> 16
    x = (x * 0x7FEB352D) & _MASK
    x ^= x >> 15
    x = (x * 0x846CA68B) & _MASK
    x ^= x >> 16
    return x


@njit(inline="always", **JIT)
def pixel_lens_seed(x, y, n_samples):
    """(u0, v0, shift) of pixel (x, y): the rotation in [0, 1)^2 and index shift of its lens pattern."""
    h1 = _hash32(x ^ _hash32(y + 0x9E3779B9))
    h2 = _hash32(h1 + 0x632BE5AB)
    h3 = _hash32(h2 + 0x85157AF5)
    return h1 * (1.0 / 4294967296.0), h2 * (1.0 / 4294967296.0), h3 % n_samples


@njit(inline="always", **JIT)
def _radical_inverse2(m):
    r = 0.0
    f = 0.5
    while m > 0:
        if m & 1:
            r += f
        m >>= 1
        f *= 0.5
    return r


@njit(inline="always", **JIT)
def concentric_disc(u, v):
    """Shirley and Chiu's concentric map of [0,1)^2 to the unit disc (area-preserving)."""
    a = 2.0 * u - 1.0
    b = 2.0 * v - 1.0
    if a == 0.0 and b == 0.0:
        return 0.0, 0.0
    if abs(a) > abs(b):
        r = a
        phi = 0.25 * math.pi * (b / a)
    else:
        r = b
        phi = 0.5 * math.pi - 0.25 * math.pi * (a / b)
    return r * math.cos(phi), r * math.sin(phi)


@njit(inline="always", **JIT)
def lens_point(k, n_samples, u0, v0, shift):
    """Lens sample k of n_samples on the unit disc, for a pixel with seed (u0, v0, shift)."""
    m = (k + shift) % n_samples
    u = (m + 0.5) / n_samples + u0
    v = _radical_inverse2(m) + v0
    if u >= 1.0:
        u -= 1.0
    if v >= 1.0:
        v -= 1.0
    return concentric_disc(u, v)
