"""The integrator and the render loop: camera rays, then a Whitted ray tree per sample on an explicit stack.

`trace_samples` is the integrator, in the manner of pbrt's WhittedIntegrator::Li, over a batch of
camera rays (a call per sample cost a third of a textured scene's time): pop a ray, find its
closest hit (`tracer.accel`), apply the fog of its segment (`tracer.fog`), return the environment
for an escaping ray (`tracer.environment`), shade the hit with its lights and shadows
(`tracer.shade`), and push what the hit sends on (`tracer.scatter`). The stack (`tracer.raystack`)
replaces recursion, which Numba's cache cannot hold. Camera rays start with the transparent objects
that contain their origin (`tracer.pack.camera_media`), as POV-Ray initialises a camera ray's
containers.

`render_tiles` renders a range of tiles of TILE x TILE pixels with the GIL released; threads
(`tracer.render.run_kernel`) take ranges one at a time. Each pixel is written by its own tile only
and depends only on its own samples, so the image is the same on any thread count and tile order.
Each call makes its scratch (ray stack, traversal stack) once. Not `prange`: a parallel loop cost
13 s of compile time per specialisation on its own (measured), threads cost nothing to compile.

Invariants checked on every sample and counted (docs/robustness.md, "Invariants"): a sample that is
NaN or infinite is dropped; a scattering event whose children carry more weight than the ray that
caused it is an energy gain; a ray with a zero or non-finite direction is never traced.
`trace_ray` runs the very same `trace_samples` for one ray and returns the whole ray tree (tests).

Fog (`fog` argument; `on` False skips it): POV-Ray's constant fog applies to every ray segment, camera,
reflected and refracted, outside transparent objects (a ray whose media list is empty). On the
explicit stack, this is the invariant: the pixel is the accumulated sum plus, for every entry on
the stack, its weight times the (fogged) radiance arriving along its ray. Popping a ray and fogging
its segment therefore adds weight * (1 - a) fog to the sum and scales the weight by a k before
anything behind the hit (its local shading and its children) is added. Shadow rays are not fogged
(POV-Ray's default, no media_attenuation).

Effect arguments (`tracer.effects.KERNEL_ARGS`): a specialised effect (`tracer.effects.SPECIALISED`)
is None when off, and Numba prunes every `is not None` branch for an argument typed None, so each
combination of those is its own kernel; every other effect is always a value, switched off at run
time (`on` False, or data that selects nothing), so scenes with and without it share a kernel.
"""

import math

import numpy as np
from numba import njit

from tracer.accel import I_KIND, MESH_OBJECT, closest_hit, surface
from tracer.adaptive import contrast, encode
from tracer.borrow import borrowed, keep_alive
from tracer.columns import M_GLOSS, M_TRANSPARENT
from tracer.depth_of_field import lens_point, pixel_lens_seed
from tracer.environment import env_radiance
from tracer.fog import fog_segment
from tracer.pack import MAX_MEDIA
from tracer.raystack import (C_BAD_RAY, C_CAMERA, C_ENERGY_GAIN, C_MEDIA_OVERFLOW, C_NONFINITE,  # noqa: F401
                             C_SECONDARY, C_SHADOW, N_COUNTERS, R_D, R_DEPTH, R_NMED, R_O, R_TAG, R_W, R_WAVE,
                             S_MDISP, S_MEDIA, S_MIOR, light_grid_side, new_ray_stack, pop_media, push)
from tracer.records import kernel_records
from tracer.scene import MAX_AA_DEPTH
from tracer.scatter import KIND_CAMERA, KIND_REFLECT, KIND_TIR, KIND_TRANSMIT, scatter  # noqa: F401
from tracer.shade import hit_material, local_shading
from tracer.vec import HOT, normalize3

# ray-log columns (`trace_ray`): one row per ray popped from the stack
L_O, L_D, L_W, L_DEPTH, L_NMED, L_OBJ, L_T, L_G, L_PARENT, L_KIND, L_LOCAL, L_ETA, L_FRESNEL, L_MEDIA = (
    0, 3, 6, 9, 10, 11, 12, 13, 16, 17, 18, 21, 22, 23)
L_WAVE = L_MEDIA + MAX_MEDIA     # the ray's band (-1: white light)
LOG_FIELDS = L_WAVE + 1

#: Tile edge in pixels: small enough that two threads finish an uneven image together, large enough
#: that a tile's scratch (made once per tile) is noise.
TILE = 16
#: Camera-ray batch (`trace_samples`) columns: origin, direction, the camera media set it starts in.
CR_O, CR_D, CR_MEDIA = 0, 3, 6
CR_COLS = 7
#: Most camera rays one `trace_samples` call traces: a 16 x 16 tile at 4 spp, or a part of a tile;
#: the stop flag is read before every batch, so a batch must stay short (~1 ms a thousand rays).
BATCH = 1024


@njit(**HOT)
def trace_samples(G, mats, lights, cam_rays, n, max_depth, st, counters, shadows, refraction, fog, env,
                  textures, soft_shadows, spectral, cm, out, log, colours):
    """Radiance (r, g, b) into out[k] along camera ray cam_rays[k] (`CR_*` columns), k < n: the
    whole Whitted tree of each, one after another.

    One call traces a batch (a tile's samples, `render_tiles`) because a call is not free: this
    function's ~45 array arguments cost their argument copies and a reference-count call each per
    call (measured with benchmarks/profile_kernel.py --annotate: a third of a textured scene's time
    when it was called per sample). G, mats, lights: `tracer.records`; st:
    `tracer.raystack.new_ray_stack` scratch; counters: the tile's row; cm: the camera rays' media
    (`tracer.pack.CameraMedia`), ray k starting inside set cam_rays[k, CR_MEDIA]. shadows ... colours:
    the effect arguments (None, or switched at run time). log: None in the render loop (pruned), or
    (K, LOG_FIELDS) rows for the first K rays popped (`trace_ray`).
    """
    rays, scratch, stack, lgrid = st
    n_log = 0
    for k in range(n):
        ox, oy, oz = cam_rays[k, CR_O], cam_rays[k, CR_O + 1], cam_rays[k, CR_O + 2]
        dx, dy, dz = cam_rays[k, CR_D], cam_rays[k, CR_D + 1], cam_rays[k, CR_D + 2]
        ms = int(cam_rays[k, CR_MEDIA])
        rr = 0.0
        rg = 0.0
        rb = 0.0
        nmed = cm.nmedia[ms]
        for q in range(nmed):    # entries past nmed are never read (`tracer.raystack.push`)
            scratch[S_MEDIA, q] = cm.media[ms, q]
            scratch[S_MIOR, q] = cm.mior[ms, q]
        disp = -1                # the scratch row of the rays' dispersions: -1 without dispersion
        if spectral is not None and spectral.on:
            disp = S_MDISP
            for q in range(MAX_MEDIA):
                scratch[S_MDISP, q] = spectral.obj_disp[int(cm.media[ms, q])] if q < nmed else 1.0
        sp = push(rays, 0, ox, oy, oz, dx, dy, dz, 1.0, 1.0, 1.0, 0, scratch, S_MEDIA, nmed, -4 + KIND_CAMERA, -1,
                  disp, counters)
        if sp > 0:
            counters[C_SECONDARY] -= 1   # the camera ray is counted apart
        while sp > 0:
            sp -= 1
            ox, oy, oz = rays[sp, R_O], rays[sp, R_O + 1], rays[sp, R_O + 2]
            dx, dy, dz = rays[sp, R_D], rays[sp, R_D + 1], rays[sp, R_D + 2]
            wr, wg, wb = rays[sp, R_W], rays[sp, R_W + 1], rays[sp, R_W + 2]
            depth = int(rays[sp, R_DEPTH])
            tag = int(rays[sp, R_TAG])
            wave = int(rays[sp, R_WAVE])
            nmed = pop_media(rays, sp, scratch, disp >= 0)
            t, obj, part, b1, b2, dt = closest_hit(G, ox, oy, oz, dx, dy, dz, 0.0, math.inf, stack)
            row = -1
            if log is not None and n_log < log.shape[0]:
                row = n_log
                n_log += 1
                _log_ray(log, row, ox, oy, oz, dx, dy, dz, wr, wg, wb, depth, nmed, obj, t, tag, wave, scratch)
            if fog is not None and fog.on and nmed == 0:
                # the segment [origin, hit] (or to infinity) lies outside every transparent object
                rr, rg, rb, wr, wg, wb = fog_segment(fog, t, obj >= 0, rr, rg, rb, wr, wg, wb)
            if obj < 0:
                if env is not None and env.on:   # the ray escapes: the environment's radiance (else black)
                    er, eg, eb = env_radiance(env, dx, dy, dz)
                    rr += wr * er
                    rg += wg * eg
                    rb += wb * eb
                continue
            px, py, pz, gx, gy, gz, nx, ny, nz, mat, err = surface(G, obj, part, b1, b2, ox, oy, oz, dx, dy, dz, t, dt)
            entering = gx * dx + gy * dy + gz * dz < 0.0     # against the outward geometric normal
            # double-sided: each normal is turned to face the incoming ray on its own (POV-Ray turns the
            # interpolated normal itself, so a smooth normal can disagree with the geometric side)
            if gx * dx + gy * dy + gz * dz > 0.0:
                gx, gy, gz = -gx, -gy, -gz
            if nx * dx + ny * dy + nz * dz > 0.0:
                nx, ny, nz = -nx, -ny, -nz
            is_mesh = int(G.inst[obj, I_KIND]) == MESH_OBJECT
            ar, ag, ab, ks, n_exp, er, eg, eb, nx, ny, nz = hit_material(mats, mat, env, textures, colours,
                                                                         part if is_mesh else -1, b1, b2, nx, ny, nz)
            lr, lg, lb, n_sh = local_shading(G, mats, lights, mat, px, py, pz, gx, gy, gz, nx, ny, nz, -dx, -dy, -dz,
                                             err, stack, lgrid, shadows, soft_shadows, ar, ag, ab, ks, n_exp,
                                             er, eg, eb)
            counters[C_SHADOW] += n_sh
            rr += wr * lr
            rg += wg * lg
            rb += wb * lb
            if log is not None and row >= 0:
                log[row, L_G], log[row, L_G + 1], log[row, L_G + 2] = gx, gy, gz
                log[row, L_LOCAL], log[row, L_LOCAL + 1], log[row, L_LOCAL + 2] = lr, lg, lb
            if depth >= max_depth:
                continue
            if mats[mat, M_GLOSS] <= 0.0 and not (refraction is not None and refraction
                                                  and mats[mat, M_TRANSPARENT] != 0.0):
                continue     # opaque, no mirror term: `scatter` would push nothing (a call saved a matte hit)
            sp, eta, fres = scatter(mats, spectral, refraction, rays, sp, scratch, counters, obj, is_mesh, mat,
                                    entering, px, py, pz, gx, gy, gz, nx, ny, nz, dx, dy, dz, err, wr, wg, wb,
                                    depth, nmed, wave, 4 * row)
            if log is not None and row >= 0:
                log[row, L_ETA] = eta
                log[row, L_FRESNEL] = fres
        out[k, 0] = rr
        out[k, 1] = rg
        out[k, 2] = rb


@njit(cache=True, error_model="numpy", nogil=True)
def _log_ray(log, row, ox, oy, oz, dx, dy, dz, wr, wg, wb, depth, nmed, obj, t, tag, wave, scratch):
    """Row `row` of the ray log (`trace_ray`): the popped ray as it came off the stack."""
    lg_ = log[row]
    lg_[:] = np.nan
    lg_[L_O], lg_[L_O + 1], lg_[L_O + 2] = ox, oy, oz
    lg_[L_D], lg_[L_D + 1], lg_[L_D + 2] = dx, dy, dz
    lg_[L_W], lg_[L_W + 1], lg_[L_W + 2] = wr, wg, wb
    lg_[L_DEPTH], lg_[L_NMED], lg_[L_OBJ], lg_[L_T] = depth, nmed, obj, t
    lg_[L_PARENT] = tag // 4
    lg_[L_KIND] = tag % 4
    lg_[L_WAVE] = wave
    for k in range(nmed):
        lg_[L_MEDIA + k] = scratch[S_MEDIA, k]


def tile_count(width, row0, row1):
    """Tiles of TILE x TILE pixels covering rows [row0, row1) of an image `width` wide."""
    return -(-width // TILE) * -(-(row1 - row0) // TILE)


@njit(cache=True, error_model="numpy", nogil=True)
def render_tiles(G, mats, lights, cam, cm, shadows, refraction, fog, env, textures, lens, soft_shadows, spectral,
                 colours, aa, width, height, n_sub, max_depth, row0, row1, tile0, tile1, image, split, counters,
                 stop):
    """Render tiles [tile0, tile1) of rows [row0, row1) into image (H, W, 3) float64; counters
    (tiles, N_COUNTERS) int64, one row per tile (`tile_count`), so no two threads share a row.
    stop (1,) int64: read before every batch of camera rays; non-zero returns at once (a cancelled render, whose
    image is then incomplete: `tracer.render.run_kernel` raises).

    G, mats, lights, cam: the records (`tracer.records`); cm: the camera rays' media
    (`tracer.pack.CameraMedia`); shadows ... colours: the effect arguments in
    `tracer.effects.KERNEL_ARGS` order (None = the effect's code is not compiled in; else a value
    that may switch it off at run time). aa: None
    (stratified, n_sub x n_sub samples a pixel) or `tracer.adaptive.AdaptiveAA` (`adaptive_tile`),
    which writes the samples each pixel's splits traced into split (H, W) int32. Releases the
    GIL: `tracer.render.run_kernel` runs one call per thread on disjoint tile ranges. The caller owns
    every argument for the whole call, so the tiles read borrowed copies (`tracer.borrow`).
    """
    n_split = 0
    if spectral is not None:
        n_split = spectral.weights.shape[0]
    tiles_x = -(-width // TILE)
    # this call's scratch, alive for its whole loop
    st_owner = new_ray_stack(max_depth, n_split, light_grid_side(soft_shadows))
    st = borrowed(st_owner)
    n_lat = 2
    if aa is not None:
        n_lat = (1 << aa.depth) + 1
    corners = np.empty(((TILE + 1) * (TILE + 1), 7))     # adaptive: a tile's pixel corners
    buf = np.empty((n_lat * n_lat, 7))                    # adaptive: one pixel's lattice
    quads = np.empty((3 * MAX_AA_DEPTH + 4, 4), dtype=np.int64)
    n_batch = max(BATCH, corners.shape[0])
    batch_owner = np.empty((n_batch, CR_COLS))            # a batch's camera rays,
    out_owner = np.empty((n_batch, 3))                    # their radiance,
    acc_owner = np.empty((TILE * TILE, 3))                # and the tile's pixel sums
    batch, out, acc = borrowed(batch_owner), borrowed(out_owner), borrowed(acc_owner)
    G, mats, lights, cam, cm = borrowed(G), borrowed(mats), borrowed(lights), borrowed(cam), borrowed(cm)
    fog, env, textures, lens = borrowed(fog), borrowed(env), borrowed(textures), borrowed(lens)
    soft_shadows, spectral, colours = borrowed(soft_shadows), borrowed(spectral), borrowed(colours)
    # counted into this call's own padded row, copied out per tile: the tiles' rows of `counters`
    # are adjacent, and two threads incrementing one cache line per ray ran slower than one thread
    cnt_owner = np.zeros(64, dtype=np.int64)
    cnt = borrowed(cnt_owner)
    for k in range(tile0, tile1):
        for c in range(N_COUNTERS):
            cnt[c] = 0
        ty = k // tiles_x
        tx = k - ty * tiles_x
        y_end = min(row0 + (ty + 1) * TILE, row1)
        x_end = min((tx + 1) * TILE, width)
        if aa is not None:
            done = adaptive_tile(G, mats, lights, cam, cm, shadows, refraction, fog, env, textures, lens,
                                 soft_shadows, spectral, aa, width, height, max_depth, tx * TILE, row0 + ty * TILE,
                                 x_end, y_end, image, split, st, cnt, corners, buf, quads, batch, out, stop, colours)
        else:
            done = stratified_tile(G, mats, lights, cam, cm, shadows, refraction, fog, env, textures, lens,
                                   soft_shadows, spectral, width, height, n_sub, max_depth, tx * TILE,
                                   row0 + ty * TILE, x_end, y_end, image, st, cnt, batch, out, acc, stop, colours)
        if not done:
            return
        for c in range(N_COUNTERS):
            counters[k, c] = cnt[c]
    # Numba frees an array after its last use: the owners outlive their copies
    keep_alive((st_owner, cnt_owner, batch_owner, out_owner, acc_owner))


@njit(**HOT)
def stratified_tile(G, mats, lights, cam, cm, shadows, refraction, fog, env, textures, lens, soft_shadows, spectral,
                    width, height, n_sub, max_depth, x0, y0, x1, y1, image, st, cnt, batch, out, acc, stop, colours):
    """Pixels [x0, x1) x [y0, y1), each the box-filtered mean of its n_sub x n_sub stratified camera
    samples (NaN or infinite samples are dropped and counted). The tile's samples, pixel by pixel,
    are traced in batches of at most BATCH (`trace_samples`); stop is read before each batch.
    batch, out, acc: scratch (`render_tiles`). Returns False when `stop` was raised."""
    ortho = cam[5, 2] > 0.5
    # camera media: one set for every ray, or (orthographic film crossing a transparent object)
    # one per sample, indexed through cm.map (H*n, W*n)
    per_sample = cm.map.size > 1
    n2 = n_sub * n_sub
    w = x1 - x0
    total = (y1 - y0) * w * n2
    for p in range((y1 - y0) * w):
        acc[p, 0] = 0.0
        acc[p, 1] = 0.0
        acc[p, 2] = 0.0
    lu0, lv0, lshift = 0.0, 0.0, 0
    s0 = 0
    while s0 < total:
        if stop[0] != 0:
            return False
        m = min(batch.shape[0], total - s0)
        for q in range(m):
            p = (s0 + q) // n2
            sample = s0 + q - p * n2
            y = y0 + p // w
            x = x0 + p - (p // w) * w
            if sample == 0 or q == 0:
                lu0, lv0, lshift = lens_seed(lens, x, y, n2)
            j = sample // n_sub
            i = sample - j * n_sub
            fy = 0.5 - (y + (j + 0.5) / n_sub) / height
            fx = (x + (i + 0.5) / n_sub) / width - 0.5
            ox, oy, oz, dx, dy, dz = camera_ray(cam, lens, ortho, fx, fy, sample, n2, lu0, lv0, lshift)
            _put_camera_ray(batch, q, ox, oy, oz, dx, dy, dz, cm.map[y * n_sub + j, x * n_sub + i] if per_sample else 0)
        _trace_batch(G, mats, lights, cm, shadows, refraction, fog, env, textures, soft_shadows, spectral, max_depth,
                     st, cnt, batch, out, m, colours)
        for q in range(m):
            p = (s0 + q) // n2
            r, g, b = out[q, 0], out[q, 1], out[q, 2]
            if math.isfinite(r) and math.isfinite(g) and math.isfinite(b):
                acc[p, 0] += r
                acc[p, 1] += g
                acc[p, 2] += b
            else:
                cnt[C_NONFINITE] += 1
        s0 += m
    inv_n2 = 1.0 / n2
    for p in range((y1 - y0) * w):
        y = y0 + p // w
        x = x0 + p - (p // w) * w
        image[y, x, 0] = acc[p, 0] * inv_n2
        image[y, x, 1] = acc[p, 1] * inv_n2
        image[y, x, 2] = acc[p, 2] * inv_n2
    return True


@njit(**HOT)
def adaptive_tile(G, mats, lights, cam, cm, shadows, refraction, fog, env, textures, lens, soft_shadows, spectral, aa,
                  width, height, max_depth, x0, y0, x1, y1, image, split, st, cnt, corners, buf, quads, batch, out,
                  stop, colours):
    """Pixels [x0, x1) x [y0, y1) by adaptive anti-aliasing (`tracer.adaptive`, POV-Ray's +AM2):
    the tile's pixel corners, then each pixel split where its corners differ. split[y, x]: the
    samples pixel (x, y) traced beyond its corners. corners, buf, quads, batch, out: scratch
    (`render_tiles`); the corners are one batch of `trace_samples`, a split's midpoints another.
    Returns False when `stop` was raised (the tile is then incomplete)."""
    depth = aa.depth
    S = 1 << depth                # lattice steps per pixel
    n_lat = S + 1
    cw = x1 - x0 + 1
    if stop[0] != 0:
        return False
    m = 0
    for y in range(y0, y1 + 1):
        for x in range(x0, x1 + 1):
            _lattice_ray(cam, lens, width, height, x * S, y * S, depth, batch, m)
            m += 1
    _trace_batch(G, mats, lights, cm, shadows, refraction, fog, env, textures, soft_shadows, spectral, max_depth,
                 st, cnt, batch, out, m, colours)
    for q in range(m):
        _store_lattice(out, q, cnt, corners, q)
    for y in range(y0, y1):
        for x in range(x0, x1):
            if stop[0] != 0:
                return False
            for p in range(n_lat * n_lat):
                buf[p, 3] = 0.0
            for c in range(4):
                cx = x + (c & 1)
                cy = y + (c >> 1)
                p = (c >> 1) * S * n_lat + (c & 1) * S
                for q in range(7):
                    buf[p, q] = corners[(cy - y0) * cw + (cx - x0), q]
            traced = 0
            quads[0, 0], quads[0, 1], quads[0, 2], quads[0, 3] = 0, 0, S, depth
            qp = 1
            ar = 0.0
            ag = 0.0
            ab = 0.0
            while qp > 0:
                qp -= 1
                bx, by, step, level = quads[qp, 0], quads[qp, 1], quads[qp, 2], quads[qp, 3]
                a = by * n_lat + bx
                b = a + step
                c = a + step * n_lat
                d = c + step
                t = aa.threshold
                if level > 0 and (contrast(buf, a, b) >= t or contrast(buf, a, c) >= t or contrast(buf, a, d) >= t
                                  or contrast(buf, b, c) >= t or contrast(buf, b, d) >= t
                                  or contrast(buf, c, d) >= t):
                    h = step // 2
                    m = 0
                    for mid in range(5):      # left, top, right, bottom midpoints, centre
                        ix, iy = _midpoint(bx, by, step, mid)
                        if buf[iy * n_lat + ix, 3] == 0.0:
                            _lattice_ray(cam, lens, width, height, x * S + ix, y * S + iy, depth, batch, m)
                            m += 1
                    if m > 0:
                        _trace_batch(G, mats, lights, cm, shadows, refraction, fog, env, textures, soft_shadows,
                                     spectral, max_depth, st, cnt, batch, out, m, colours)
                    q = 0
                    for mid in range(5):      # the same midpoints, in the same order
                        ix, iy = _midpoint(bx, by, step, mid)
                        if buf[iy * n_lat + ix, 3] == 0.0:
                            _store_lattice(out, q, cnt, buf, iy * n_lat + ix)
                            q += 1
                    traced += m
                    for q in range(4):
                        quads[qp, 0] = bx + (q & 1) * h
                        quads[qp, 1] = by + (q >> 1) * h
                        quads[qp, 2] = h
                        quads[qp, 3] = level - 1
                        qp += 1
                else:
                    w = 0.25 * (step / S) * (step / S)
                    ar += w * (buf[a, 0] + buf[b, 0] + buf[c, 0] + buf[d, 0])
                    ag += w * (buf[a, 1] + buf[b, 1] + buf[c, 1] + buf[d, 1])
                    ab += w * (buf[a, 2] + buf[b, 2] + buf[c, 2] + buf[d, 2])
            image[y, x, 0] = ar
            image[y, x, 1] = ag
            image[y, x, 2] = ab
            split[y, x] = traced
    return True


@njit(inline="always", cache=True, error_model="numpy", nogil=True)
def _lattice_ray(cam, lens, width, height, lx, ly, depth, batch, q):
    """batch[q]: the camera ray through lattice point (lx, ly), in steps of 2^-depth pixels from the
    image's top-left corner. The lens sample hangs on the point's position on the finest lattice,
    so it is the same whatever the depth."""
    S = 1 << depth
    fx = lx / S / width - 0.5
    fy = 0.5 - ly / S / height
    shift = MAX_AA_DEPTH - depth
    lu0, lv0, _ = lens_seed(lens, lx << shift, ly << shift, 1)
    ox, oy, oz, dx, dy, dz = camera_ray(cam, lens, cam[5, 2] > 0.5, fx, fy, 0, 1, lu0, lv0, 0)
    _put_camera_ray(batch, q, ox, oy, oz, dx, dy, dz, 0)


@njit(inline="always", cache=True, error_model="numpy", nogil=True)
def _midpoint(bx, by, step, mid):
    """Lattice point `mid` of the square of side `step` at (bx, by) that a split adds: 0 left, 1 top,
    2 right, 3 bottom midpoint, 4 centre."""
    h = step // 2
    return bx + (0 if mid == 0 else step if mid == 2 else h), by + (0 if mid == 1 else step if mid == 3 else h)


@njit(inline="always", cache=True, error_model="numpy", nogil=True)
def _put_camera_ray(batch, q, ox, oy, oz, dx, dy, dz, media):
    """batch[q]: a camera ray (`CR_*` columns) starting inside camera media set `media`."""
    batch[q, CR_O], batch[q, CR_O + 1], batch[q, CR_O + 2] = ox, oy, oz
    batch[q, CR_D], batch[q, CR_D + 1], batch[q, CR_D + 2] = dx, dy, dz
    batch[q, CR_MEDIA] = media


@njit(inline="always", cache=True, error_model="numpy", nogil=True)
def _trace_batch(G, mats, lights, cm, shadows, refraction, fog, env, textures, soft_shadows, spectral, max_depth,
                 st, cnt, batch, out, m, colours):
    """`trace_samples` of the first m camera rays of batch into out, counted as camera rays."""
    cnt[C_CAMERA] += m
    trace_samples(G, mats, lights, batch, m, max_depth, st, cnt, shadows, refraction, fog, env, textures,
                  soft_shadows, spectral, cm, out, None, colours)


@njit(inline="always", cache=True, error_model="numpy", nogil=True)
def _store_lattice(out, q, cnt, dst, row):
    """dst[row] from sample out[q]: linear r, g, b, traced flag 1, encoded r, g, b
    (`tracer.adaptive`). A NaN or infinite sample counts as black (and is counted)."""
    r, g, b = out[q, 0], out[q, 1], out[q, 2]
    if not (math.isfinite(r) and math.isfinite(g) and math.isfinite(b)):
        cnt[C_NONFINITE] += 1
        r = g = b = 0.0
    dst[row, 0], dst[row, 1], dst[row, 2], dst[row, 3] = r, g, b, 1.0
    dst[row, 4], dst[row, 5], dst[row, 6] = encode(r), encode(g), encode(b)


@njit(**HOT)
def lens_seed(lens, x, y, n_samples):
    """`tracer.depth_of_field.pixel_lens_seed` of pixel (x, y) for a thin lens (radius > 0), else (0, 0, 0).
    Not inlined: Numba prunes `lens is not None` for a None argument of a compiled function only."""
    if lens is not None:
        if lens.radius > 0.0:
            return pixel_lens_seed(x, y, n_samples)
    return 0.0, 0.0, 0


@njit(**HOT)
def camera_ray(cam, lens, ortho, x0, y0, k, n_samples, lu0, lv0, lshift):
    """The camera ray through film point (x0, y0) in [-1/2, 1/2]^2 (y up): pinhole, orthographic, or
    (lens not None, radius > 0: a switched-off lens has radius 0) thin lens from pupil sample k of n_samples towards the focus-plane
    point eye + (fwd f + right sx + up sy) focus / f (tracer/depth_of_field.py)."""
    focal, h_ap, v_ap, h_off, v_off = cam[4, 0], cam[4, 1], cam[4, 2], cam[5, 0], cam[5, 1]
    sx = h_off + x0 * h_ap
    sy = v_off + y0 * v_ap
    if ortho:
        return (cam[0, 0] + cam[1, 0] * sx + cam[2, 0] * sy, cam[0, 1] + cam[1, 1] * sx + cam[2, 1] * sy,
                cam[0, 2] + cam[1, 2] * sx + cam[2, 2] * sy, cam[3, 0], cam[3, 1], cam[3, 2])
    fx = cam[3, 0] * focal + cam[1, 0] * sx + cam[2, 0] * sy
    fy = cam[3, 1] * focal + cam[1, 1] * sx + cam[2, 1] * sy
    fz = cam[3, 2] * focal + cam[1, 2] * sx + cam[2, 2] * sy
    if lens is not None:
        if lens.radius > 0.0:
            lx, ly = lens_point(k, n_samples, lu0, lv0, lshift)
            lx *= lens.radius
            ly *= lens.radius
            kf = lens.focus / focal
            dx, dy, dz = normalize3(fx * kf - cam[1, 0] * lx - cam[2, 0] * ly,
                                    fy * kf - cam[1, 1] * lx - cam[2, 1] * ly,
                                    fz * kf - cam[1, 2] * lx - cam[2, 2] * ly)
            return (cam[0, 0] + cam[1, 0] * lx + cam[2, 0] * ly, cam[0, 1] + cam[1, 1] * lx + cam[2, 1] * ly,
                    cam[0, 2] + cam[1, 2] * lx + cam[2, 2] * ly, dx, dy, dz)
    dx, dy, dz = normalize3(fx, fy, fz)
    return cam[0, 0], cam[0, 1], cam[0, 2], dx, dy, dz


def trace_ray(P, origin, direction, max_depth, media=(), max_rays=4096, fog=None, env=None, textures=None,
              soft_shadows=None, spectral=None, colours=None):
    """Trace one ray through `trace_samples` (the render loop's own code) and log its ray tree.

    media: the transparent objects containing `origin`, outermost first, as (object id, ior) pairs
    (`tracer.pack.containing(P, origin)` finds them). Returns (rgb (3,), log (n, LOG_FIELDS),
    counters (N_COUNTERS,)): one log row per ray popped, in the order traced; columns L_* above
    (weights as pushed, before the fog of their segment). fog, env, textures, soft_shadows,
    spectral: the effect arguments (`tracer.effects.kernel_args`), None = off (pruned).
    """
    from tracer.pack import no_camera_media
    cm = no_camera_media()
    media = list(media)[:MAX_MEDIA]
    for k, (obj, ior) in enumerate(media):
        cm.media[0, k] = obj
        cm.mior[0, k] = ior
    cm.nmedia[0] = len(media)
    log = np.full((max_rays, LOG_FIELDS), np.nan)
    counters = np.zeros(N_COUNTERS, dtype=np.int64)
    ray = np.zeros((1, CR_COLS))
    ray[0, CR_O:CR_O + 3] = np.asarray(origin, dtype=np.float64)
    ray[0, CR_D:CR_D + 3] = np.asarray(direction, dtype=np.float64)
    rgb = np.zeros((1, 3))
    st = new_ray_stack(max_depth, 0 if spectral is None else spectral.weights.shape[0], light_grid_side(soft_shadows))
    R = kernel_records(P)
    trace_samples(R.geometry, R.mats, R.lights, ray, 1, max_depth, st, counters, True, True, fog, env, textures,
                  soft_shadows, spectral, cm, rgb, log, colours)
    n = int(np.sum(~np.isnan(log[:, 0])))
    return rgb[0], log[:n], counters
