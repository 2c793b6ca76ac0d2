"""The environment effect (a DomeLight): what escaping rays see, and the ambient term it adds.

What: every camera, reflected or refracted ray that leaves the scene returns the
environment's radiance in its direction (shadow rays are not affected), and every
local shading adds the unshadowed ambient term `opacity * rho * Lbar`
(docs/shading.md, "Environment"). Why this way: a Whitted tracer has no way to
integrate a dome's light over the hemisphere; the constant ambient term is the
one approximation POV-Ray 3.7 can reproduce exactly without radiosity
(``ambient_light rgb Lbar`` with ``finish { ambient ... }``), so the two renderers
stay comparable.

The latlong lookup (`env_radiance`) reproduces POV-Ray's ``image_map { map_type 1
interpolate 2 }`` on a ``sky_sphere`` rotated by ``<0,90,0>`` operation for operation
(3.7 ``support/imageutil.cpp``: spherical_image_map, map_pos, Interp, bilinear), which
is the OpenEXR latlong convention with texel centres at ((j + 0.5)/W, (i + 0.5)/H).
Like POV-Ray, the bilinear filter wraps in both directions (within half a row of a
pole it blends in the opposite pole's row).

The kernel argument is `EnvKernel`; `environment_off()` (`on` False) for a scene without a dome,
which the kernel tests at run time (the test costs noise: README, "Only the effects a scene calls for").
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
from numba import njit

from tracer.vec import HOT, JIT

#: The kernel's environment: radiance L (3,), latlong texels (H, W, 3) float32 ((1, 1, 3) zeros when
#: the dome is a constant colour), has_texture (0/1), rotation world -> dome frame (3, 3) (the
#: transpose of the scene's dome-to-world rotation), mean radiance Lbar (3,) for the ambient term;
#: on: False for no environment (escaping rays are black, no ambient term).
EnvKernel = namedtuple("EnvKernel", "radiance texels has_texture to_dome mean on")

#: POV-Ray's EPSILON, which map_pos adds to both image coordinates before wrapping.
POV_EPSILON = 1.0e-10


def kernel_environment(scene, packed=None, force: bool = False):
    """The kernel argument for `scene`'s environment: None when the scene has no DomeLight;
    with force=True and no dome, a neutral one (black, no ambient) that changes no pixel."""
    env = scene.environment
    if env is None:
        if not force:
            return None
        return environment_off()._replace(on=True)
    if env.texture is None:
        texels, has = np.zeros((1, 1, 3), dtype=np.float32), 0
    else:
        texels, has = np.array(env.texture, dtype=np.float32), 1     # a writable copy: one type for every dome
    return EnvKernel(np.array(env.radiance, dtype=np.float64), texels, has,
                     np.ascontiguousarray(env.rotation.T, dtype=np.float64),
                     np.array(env.mean_radiance, dtype=np.float64), True)


def environment_off() -> EnvKernel:
    """The environment argument of a scene without a dome: switched off, the type of a dome's."""
    return EnvKernel(np.zeros(3), np.zeros((1, 1, 3), dtype=np.float32), 0, np.eye(3), np.zeros(3), False)


@njit(**HOT)
def latlong_lookup(texels, x, y, z):
    """Bilinear latlong texel (r, g, b) in dome-frame direction (x, y, z), exactly as POV-Ray
    looks up a spherical image_map at the point (-z, y, x) (the sky_sphere's rotate <0,90,0>)."""
    h = texels.shape[0]
    w = texels.shape[1]
    px, py, pz = -z, y, x
    n = math.sqrt(px * px + py * py + pz * pz)
    if n == 0.0:
        return 0.0, 0.0, 0.0
    px, py, pz = px / n, py / n, pz / n
    phi = 0.5 + math.asin(min(max(py, -1.0), 1.0)) / math.pi
    lxz = math.sqrt(px * px + pz * pz)
    if lxz == 0.0:
        theta = 0.0
    elif pz == 0.0:
        theta = 0.0 if px > 0.0 else 0.5
    else:
        theta = math.acos(min(max(px / lxz, -1.0), 1.0))
        if pz < 0.0:
            theta = 2.0 * math.pi - theta
        theta /= 2.0 * math.pi
    # map_pos: offset, wrap, flip the rows (row 0 is the top of the image)
    xc = theta * w + POV_EPSILON
    yc = phi * h + POV_EPSILON
    xc -= int(xc / w) * w
    yc -= int(yc / h) * h
    yc = h - yc
    if xc < 0.0:
        xc += w
    elif xc >= w:
        xc -= w
    if yc < 0.0:
        yc += h
    elif yc >= h:
        yc -= h
    # Interp + bilinear: corners (ix, iy), (ix-1, iy), (ix, iy-1), (ix-1, iy-1), wrapping
    xc += 0.5
    yc += 0.5
    ix = int(xc)
    iy = int(yc)
    p = xc - ix
    q = yc - iy
    x0 = ix % w
    x1 = (ix - 1) % w
    y0 = iy % h
    y1 = (iy - 1) % h
    f00 = p * q
    f10 = (1.0 - p) * q
    f01 = p * (1.0 - q)
    f11 = (1.0 - p) * (1.0 - q)
    r = (f00 * texels[y0, x0, 0] + f10 * texels[y0, x1, 0] + f01 * texels[y1, x0, 0] + f11 * texels[y1, x1, 0])
    g = (f00 * texels[y0, x0, 1] + f10 * texels[y0, x1, 1] + f01 * texels[y1, x0, 1] + f11 * texels[y1, x1, 1])
    b = (f00 * texels[y0, x0, 2] + f10 * texels[y0, x1, 2] + f01 * texels[y1, x0, 2] + f11 * texels[y1, x1, 2])
    return r, g, b


@njit(**HOT)
def env_radiance(env, dx, dy, dz):
    """Radiance (r, g, b) the environment sends back along the escaping world direction (dx, dy, dz)."""
    lr, lg, lb = env.radiance[0], env.radiance[1], env.radiance[2]
    if env.has_texture == 0:
        return lr, lg, lb
    m = env.to_dome
    x = m[0, 0] * dx + m[0, 1] * dy + m[0, 2] * dz
    y = m[1, 0] * dx + m[1, 1] * dy + m[1, 2] * dz
    z = m[2, 0] * dx + m[2, 1] * dy + m[2, 2] * dz
    r, g, b = latlong_lookup(env.texels, x, y, z)
    return lr * r, lg * g, lb * b
