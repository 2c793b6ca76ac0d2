"""The integrator's explicit ray stack: one table of pending rays, and the IOR scratch rows.

A stack entry is a ray with its weight, its depth (bounces after the camera hit), how it was
made (`tag` = 4 * parent log row + kind, for `tracer.kernel.trace_ray`), its band (-1: white light,
dispersion only) and the transparent objects it is inside, innermost last, with their indices and
dispersions (the IOR stack of docs/shading.md). One row of R_COLS float64 per ray: the stack is two
arrays for the whole Whitted tree instead of twelve (each array a call passes costs machine words).

Capacity: depth-first, each ray leaves at most one sibling waiting per level, except at a dispersive
split, which leaves up to n_split (the number of bands); a path splits at most once, so
max_depth + n_split + 2 entries suffice; `new_ray_stack` makes 2 max_depth + 4 + n_split.
"""

import math

import numpy as np
from numba import njit

from tracer.accel import new_traversal_stack
from tracer.pack import MAX_MEDIA
from tracer.shade import light_grid_size
from tracer.vec import JIT

R_O, R_D, R_W, R_DEPTH, R_NMED, R_TAG, R_WAVE = 0, 3, 6, 9, 10, 11, 12
R_MEDIA = 13                      # object ids (exact in float64)
R_MIOR = R_MEDIA + MAX_MEDIA      # their indices of refraction
R_MDISP = R_MIOR + MAX_MEDIA      # their dispersions D (dispersion only)
R_COLS = R_MDISP + MAX_MEDIA
#: Scratch rows (`new_ray_stack`): the popped ray's media, iors, dispersions, and the transmitted ray's.
S_MEDIA, S_MIOR, S_NEW_MEDIA, S_NEW_MIOR, S_MDISP, S_NEW_MDISP = 0, 1, 2, 3, 4, 5

# counters (one row per tile)
C_CAMERA, C_SECONDARY, C_SHADOW, C_NONFINITE, C_MEDIA_OVERFLOW, C_ENERGY_GAIN, C_BAD_RAY = 0, 1, 2, 3, 4, 5, 6
N_COUNTERS = 7


@njit(**JIT)
def new_ray_stack(max_depth, n_split=0, n_grid=0):
    """(rays (cap, R_COLS), IOR scratch (6, MAX_MEDIA), traversal scratch, light-grid scratch): one
    render call's scratch. n_grid: the largest area-light grid (N per axis) the lights are sampled on;
    the light-grid scratch holds its N^2 transmittances, the quad-tree's stack and the samples'
    directions (`tracer.shade.light_grid_size`)."""
    cap = 2 * max_depth + 4 + n_split
    rays = np.zeros((cap, R_COLS))
    scratch = np.ones((6, MAX_MEDIA))
    lgrid = np.zeros(light_grid_size(n_grid))
    return rays, scratch, new_traversal_stack(), lgrid


@njit(**JIT)
def light_grid_side(soft_shadows):
    """The largest area-light grid side N the lights are sampled on (0 without soft shadows): what
    `new_ray_stack`'s light-grid scratch must hold."""
    n = 0
    if soft_shadows is not None:
        for li in range(soft_shadows.n.shape[0]):
            n = max(n, soft_shadows.n[li])
    return n


@njit(inline="always", **JIT)
def push(rays, sp, ox, oy, oz, dx, dy, dz, wr, wg, wb, depth, scratch, row, nmed, tag, wave, disp_row, counters):
    """Push a ray whose media are scratch rows (row, row + 1)[:nmed] and, with disp_row >= 0, their
    dispersions scratch[disp_row] and band `wave`. A ray with a zero or non-finite direction is
    counted and dropped (it cannot be traced). Returns the new stack pointer."""
    if not (math.isfinite(dx) and math.isfinite(dy) and math.isfinite(dz)) or (dx == 0.0 and dy == 0.0
                                                                                  and dz == 0.0):
        counters[C_BAD_RAY] += 1
        return sp
    rays[sp, R_O], rays[sp, R_O + 1], rays[sp, R_O + 2] = ox, oy, oz
    rays[sp, R_D], rays[sp, R_D + 1], rays[sp, R_D + 2] = dx, dy, dz
    rays[sp, R_W], rays[sp, R_W + 1], rays[sp, R_W + 2] = wr, wg, wb
    rays[sp, R_DEPTH] = depth
    rays[sp, R_NMED] = nmed
    rays[sp, R_TAG] = tag
    rays[sp, R_WAVE] = wave
    for k in range(nmed):        # entries past nmed are never read
        rays[sp, R_MEDIA + k] = scratch[row, k]
        rays[sp, R_MIOR + k] = scratch[row + 1, k]
    if disp_row >= 0:
        for k in range(MAX_MEDIA):
            rays[sp, R_MDISP + k] = scratch[disp_row, k]
    counters[C_SECONDARY] += 1
    return sp + 1


@njit(inline="always", **JIT)
def pop_media(rays, sp, scratch, spectral_on):
    """Copy ray sp's media (and dispersions) into the scratch rows S_MEDIA, S_MIOR (S_MDISP)."""
    nmed = int(rays[sp, R_NMED])
    for k in range(nmed):
        scratch[S_MEDIA, k] = rays[sp, R_MEDIA + k]
        scratch[S_MIOR, k] = rays[sp, R_MIOR + k]
    if spectral_on:
        for k in range(MAX_MEDIA):
            scratch[S_MDISP, k] = rays[sp, R_MDISP + k]
    return nmed
