"""The render loop: camera rays, then a Whitted ray tree per sample on an explicit stack.

`prange` over image rows; each row writes only its own pixels and counters, so
the image is the same on any thread count. A stack entry is a ray with its
weight, its depth (bounces after the camera hit) and the list of transparent
objects it is inside (the IOR stack of docs/shading.md, POV-Ray's rules).
Camera rays start with the transparent objects that contain their origin
(`tracer.pack.camera_media` finds them), as POV-Ray initialises a camera ray's
containers. For analytic shapes (closed, with outward normals) the stack is kept
consistent with the geometry: a crossing that enters a listed shape or leaves an
unlisted one (coincident surfaces, one of them skipped by a spawn offset) does
not change the medium, so the stack stays balanced (reference/numerics.md §4.3).
Meshes, which may be open or wound either way, keep POV-Ray's membership rule.

Dispersion (`spectral`, `tracer.dispersion`; None = off, pruned at compile time): a ray carries
white light (wavelength -1) until it crosses a transparent interface whose two sides have
different dispersions D (POV-Ray's rule); there it splits into N children, one per band k, with
weight w * c_k * T_k and band k's index on both sides (n_k = I D^x_k); the split's reflected ray
stays white, with weight w * sum_k c_k g F_k per channel. From then on a ray keeps its band: every
later interface uses that band's indices, for the direction and for Fresnel. Invariants: only a
white ray splits, so a root-to-leaf path splits at most once and the ray stack needs at most N more
entries (`new_ray_stack`); each IOR-stack entry holds its medium's (I, D); with every D = 1 no ray
splits and the image equals the non-dispersive kernel's exactly.

Invariants checked on every sample and counted (reference/numerics.md §7):
a sample that is NaN or infinite is dropped; a scattering event whose children
carry more weight than the ray that caused it is an energy gain; a ray with a
zero or non-finite direction is never traced. `trace_ray` runs the very same
`trace_sample` for one ray and returns the whole ray tree (for the tests).

Fog (`fog` argument, `tracer.fog`; None prunes it): POV-Ray's constant fog applies to
every ray segment, camera, reflected and refracted, outside transparent objects
(a ray whose media list is empty): out = (1 - a) fog + a k in, a = max(exp(-d/D), t),
k = (1 - f) + f fog, d the hit distance (infinity for a miss). On the explicit stack,
this is the invariant: the pixel is the accumulated sum plus, for every entry on
the stack, its weight times the (fogged) radiance arriving along its ray. Popping
a ray and fogging its segment therefore adds weight * (1 - a) fog to the sum and
scales the weight by a k before anything behind the hit (its local shading and
its children) is added: the fog of a segment multiplies everything behind it.
Shadow rays are not fogged (POV-Ray's default, no media_attenuation).
"""

import math

import numpy as np
from numba import njit, prange

from tracer.environment import env_radiance
from tracer.depth_of_field import lens_point, pixel_lens_seed
from tracer.dispersion import DISPERSION_EPSILON
from tracer.pack import MAX_MEDIA, MESH_OBJECT
from tracer.shade import (fresnel_dielectric, local_shading, offset_point, reflect, schlick,
                          transmitted_ray)
from tracer.trace import closest_hit, new_stack, surface
from tracer.vec import normalize3


# counters per row
C_CAMERA, C_SECONDARY, C_SHADOW, C_NONFINITE, C_MEDIA_OVERFLOW, C_ENERGY_GAIN, C_BAD_RAY = 0, 1, 2, 3, 4, 5, 6
N_COUNTERS = 7

#: Relative slack when comparing the children's weights with their parent's (rounding of 1 - F etc.).
ENERGY_SLACK = 1e-12

# ray-log columns (`trace_ray`): one row per ray popped from the stack
L_O, L_D, L_W, L_DEPTH, L_NMED, L_OBJ, L_T, L_G, L_PARENT, L_KIND, L_LOCAL, L_ETA, L_FRESNEL, L_MEDIA = (
    0, 3, 6, 9, 10, 11, 12, 13, 16, 17, 18, 21, 22, 23)
L_WAVE = L_MEDIA + MAX_MEDIA     # the ray's band (-1: white light)
LOG_FIELDS = L_WAVE + 1
#: How a logged ray was made.
KIND_CAMERA, KIND_REFLECT, KIND_TRANSMIT, KIND_TIR = 0, 1, 2, 3


@njit(inline="always", cache=True, error_model="numpy", nogil=True)
def _push(st, sp, ox, oy, oz, dx, dy, dz, wr, wg, wb, depth, media, mior, nmed, tag, counters):
    """Push a ray on the stack `st` = (origins, directions, weights, depths, media, media iors,
    media counts, tags, IOR scratch, traversal scratch, bands, media dispersions). Rays with a zero or
    non-finite direction are counted and dropped (they cannot be traced). The band and the media's
    dispersions are written by `_tag` (dispersion only)."""
    st_o, st_d, st_w, st_depth, st_media, st_mior, st_nmedia, st_tag, _, _, _, _ = st
    if not (math.isfinite(dx) and math.isfinite(dy) and math.isfinite(dz)) or (dx == 0.0 and dy == 0.0
                                                                                  and dz == 0.0):
        counters[C_BAD_RAY] += 1
        return sp
    st_o[sp, 0], st_o[sp, 1], st_o[sp, 2] = ox, oy, oz
    st_d[sp, 0], st_d[sp, 1], st_d[sp, 2] = dx, dy, dz
    st_w[sp, 0], st_w[sp, 1], st_w[sp, 2] = wr, wg, wb
    st_depth[sp] = depth
    st_nmedia[sp] = nmed
    st_media[sp, :] = media
    st_mior[sp, :] = mior
    st_tag[sp] = tag
    counters[C_SECONDARY] += 1
    return sp + 1


@njit(inline="always", cache=True, error_model="numpy", nogil=True)
def _tag(st, sp_before, sp_after, wave, mdisp):
    """Give the ray just pushed (if `_push` did not drop it) its band and its media's dispersions."""
    if sp_after > sp_before:
        st[10][sp_after - 1] = wave
        st[11][sp_after - 1, :] = mdisp


@njit(cache=True, error_model="numpy", nogil=True)
def trace_sample(P, ox, oy, oz, dx, dy, dz, max_depth, st, counters, shadows, refraction, fog, env,
                 textures, soft_shadows, spectral, cm, ms,
                 log):
    """Radiance along one camera ray (the whole Whitted tree). Returns (r, g, b).

    fog: None (no fog: pruned at compile time) or a `tracer.fog.FogArg` (module docstring).
    cm, ms: the transparent objects containing the ray's origin are set ms of cm
    (`tracer.pack.CameraMedia`, outermost first). env: None (no DomeLight; escaping rays are black)
    or `tracer.environment.EnvKernel` (escaping rays return its radiance, local shading adds its
    ambient term; pruned at compile time when None). Indices, not views: a view of a shared array
    costs two atomic reference-count updates, which two threads contend for (10 % of the demo).
    shadows, refraction: the effect arguments (`tracer.effects.kernel_args`): None when the scene does
    not call for the effect, which prunes its code from this specialisation.
    spectral: None (no dispersion: Numba prunes every spectral branch) or a
    `tracer.dispersion.Spectral` (module docstring: the split and its invariants).
    log: None in the render loop (Numba prunes every logging branch at compile time), or
    (K, LOG_FIELDS) rows to record the first K rays popped (`trace_ray`, a separate specialisation).
    textures: None (pruned), or `tracer.textures.TextureData` for textured albedo on meshes.
    soft_shadows: None (no area lights: pruned) or `tracer.soft_shadows.SoftShadows`.
    """
    st_o, st_d, st_w, st_depth, st_media, st_mior, st_nmedia, st_tag, scratch, stack, st_wave, st_mdisp = st
    rr = 0.0
    rg = 0.0
    rb = 0.0
    # scratch rows: the popped ray's media (0, 1) and the refracted ray's (2, 3); their dispersions (4, 5)
    media = scratch[0]
    mior = scratch[1]
    new_media = scratch[2]
    new_mior = scratch[3]
    mdisp = scratch[4]
    new_mdisp = scratch[5]
    for k in range(MAX_MEDIA):
        media[k] = cm.media[ms, k]
        mior[k] = cm.mior[ms, k]
    nmed0 = cm.nmedia[ms]
    wave = -1
    if spectral is not None:
        for k in range(MAX_MEDIA):
            mdisp[k] = spectral.obj_disp[int(media[k])] if k < nmed0 else 1.0
    n_log = 0
    sp = _push(st, 0, ox, oy, oz, dx, dy, dz, 1.0, 1.0, 1.0, 0, media, mior, nmed0, -4 + KIND_CAMERA, counters)
    if spectral is not None:
        _tag(st, 0, sp, -1, mdisp)
    if sp > 0:
        counters[C_SECONDARY] -= 1   # the camera ray is counted apart
    while sp > 0:
        sp -= 1
        ox, oy, oz = st_o[sp, 0], st_o[sp, 1], st_o[sp, 2]
        dx, dy, dz = st_d[sp, 0], st_d[sp, 1], st_d[sp, 2]
        wr, wg, wb = st_w[sp, 0], st_w[sp, 1], st_w[sp, 2]
        depth = st_depth[sp]
        nmed = st_nmedia[sp]
        tag = st_tag[sp]
        media[:] = st_media[sp]
        mior[:] = st_mior[sp]
        if spectral is not None:
            wave = st_wave[sp]
            mdisp[:] = st_mdisp[sp]
        t, obj, part, b1, b2 = closest_hit(P, ox, oy, oz, dx, dy, dz, 0.0, math.inf, stack)
        row = -1
        if log is not None and n_log < log.shape[0]:
            row = n_log
            n_log += 1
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
                lg_[L_MEDIA + k] = media[k]
        if fog is not None and nmed == 0:
            # the segment [origin, hit] (or to infinity) lies outside every transparent object
            if fog.inv_distance == 0.0:
                a = 1.0
            elif obj < 0:
                a = 0.0
            else:
                a = math.exp(-t * fog.inv_distance)   # directions are unit: t is the length
            a = max(a, fog.transmit)
            rr += wr * (1.0 - a) * fog.fog_r
            rg += wg * (1.0 - a) * fog.fog_g
            rb += wb * (1.0 - a) * fog.fog_b
            wr *= a * fog.k_r
            wg *= a * fog.k_g
            wb *= a * fog.k_b
        if obj < 0:
            if env is not None:   # the ray escapes: the environment's radiance (else black)
                er, eg, eb = env_radiance(env, dx, dy, dz)
                rr += wr * er
                rg += wg * eg
                rb += wb * eb
            continue
        px, py, pz, gx, gy, gz, nx, ny, nz, mat, err = surface(P, obj, part, b1, b2, ox, oy, oz, dx, dy, dz, t)
        entering = gx * dx + gy * dy + gz * dz < 0.0     # against the outward geometric normal
        # double-sided: each normal is turned to face the incoming ray on its own (POV-Ray turns the
        # interpolated normal itself, so a smooth normal can disagree with the geometric side)
        if gx * dx + gy * dy + gz * dz > 0.0:
            gx, gy, gz = -gx, -gy, -gz
        if nx * dx + ny * dy + nz * dz > 0.0:
            nx, ny, nz = -nx, -ny, -nz
        vx, vy, vz = -dx, -dy, -dz
        tri = part if P.obj_kind[obj] == MESH_OBJECT else -1
        lr, lg, lb, n_sh = local_shading(P, mat, px, py, pz, gx, gy, gz, nx, ny, nz, vx, vy, vz, err, stack,
                                         shadows, soft_shadows, env, textures, tri, b1, b2)
        counters[C_SHADOW] += n_sh
        rr += wr * lr
        rg += wg * lg
        rb += wb * lb
        if log is not None and row >= 0:
            log[row, L_G], log[row, L_G + 1], log[row, L_G + 2] = gx, gy, gz
            log[row, L_LOCAL], log[row, L_LOCAL + 1], log[row, L_LOCAL + 2] = lr, lg, lb
        if depth >= max_depth:
            continue
        ptag = 4 * row   # children's tag: parent row and kind
        cos_i = min(max(nx * vx + ny * vy + nz * vz, 0.0), 1.0)
        gloss = P.m_gloss[mat]
        ex, ey, ez = reflect(dx, dy, dz, nx, ny, nz, gx, gy, gz)
        qx, qy, qz = offset_point(px, py, pz, gx, gy, gz, err, 1.0)
        if refraction is None:
            opaque = True
        else:
            opaque = P.m_transparent[mat] == 0
        if opaque:
            if gloss > 0.0:
                fr = gloss * schlick(P.m_f0[mat, 0], P.m_f90[mat, 0], cos_i)
                fg = gloss * schlick(P.m_f0[mat, 1], P.m_f90[mat, 1], cos_i)
                fb = gloss * schlick(P.m_f0[mat, 2], P.m_f90[mat, 2], cos_i)
                if not (fr <= 1.0 + ENERGY_SLACK and fg <= 1.0 + ENERGY_SLACK and fb <= 1.0 + ENERGY_SLACK):
                    counters[C_ENERGY_GAIN] += 1
                if fr > 0.0 or fg > 0.0 or fb > 0.0:
                    sp0 = sp
                    sp = _push(st, sp, qx, qy, qz, ex, ey, ez, wr * fr, wg * fg, wb * fb, depth + 1,
                               media, mior, nmed, ptag + KIND_REFLECT, counters)
                    if spectral is not None:
                        _tag(st, sp0, sp, wave, mdisp)
            continue
        # transparent: the relative index from the IOR stack (POV-Ray's containment rules)
        ior = P.m_ior[mat]
        pos = -1
        for k in range(nmed):
            if media[k] == obj:
                pos = k
        new_media[:] = media
        new_mior[:] = mior
        new_n = nmed
        d_i = 1.0     # the dispersions D of the two sides (1: none, or dispersion off)
        d_t = 1.0
        if spectral is not None:
            new_mdisp[:] = mdisp
        if P.obj_kind[obj] != MESH_OBJECT and entering == (pos >= 0):
            # an analytic (closed, outward-normal) shape crossed against the stack: entered while
            # listed, or left while not listed (a coincident surface skipped by a spawn offset, the
            # shared boundary of two shapes). The medium does not change: straight on, no Fresnel.
            n_i = 1.0
            n_t = 1.0
        elif pos < 0:                     # entering obj (from outside, or from an enclosing object)
            n_i = 1.0 if nmed == 0 else mior[nmed - 1]
            n_t = ior
            if spectral is not None:
                d_i = 1.0 if nmed == 0 else mdisp[nmed - 1]
                d_t = spectral.m_disp[mat]
            if nmed < MAX_MEDIA:
                new_media[nmed] = obj
                new_mior[nmed] = ior
                if spectral is not None:
                    new_mdisp[nmed] = d_t
                new_n = nmed + 1
            else:
                counters[C_MEDIA_OVERFLOW] += 1
        elif pos == nmed - 1:             # leaving the innermost object
            new_n = nmed - 1
            n_i = mior[pos]
            n_t = 1.0 if new_n == 0 else mior[new_n - 1]
            if spectral is not None:
                d_i = mdisp[pos]
                d_t = 1.0 if new_n == 0 else mdisp[new_n - 1]
        else:                             # leaving an object that is not the innermost
            for k in range(pos, nmed - 1):
                new_media[k] = media[k + 1]
                new_mior[k] = mior[k + 1]
                if spectral is not None:
                    new_mdisp[k] = mdisp[k + 1]
            new_n = nmed - 1
            n_i = 1.0
            n_t = 1.0
        if spectral is not None:
            if wave >= 0:
                # a ray of band k: both sides' indices in that band, n_k = I D^x_k
                x = spectral.expo[wave]
                n_i = n_i * d_i ** x
                n_t = n_t * d_t ** x
            elif abs(d_i / d_t - 1.0) >= DISPERSION_EPSILON:
                sp = _split(P, st, sp, spectral, px, py, pz, gx, gy, gz, nx, ny, nz, dx, dy, dz, ex, ey, ez,
                            qx, qy, qz, err, cos_i, n_i, n_t, d_i, d_t, gloss, P.m_opacity[mat], wr, wg, wb,
                            depth + 1, media, mior, mdisp, nmed, new_media, new_mior, new_mdisp, new_n, ptag,
                            counters)
                continue
        eta = n_t / n_i
        fres, cos_t = fresnel_dielectric(cos_i, eta)
        if log is not None and row >= 0:
            log[row, L_ETA] = eta
            log[row, L_FRESNEL] = fres
        if fres >= 1.0:
            # total internal reflection: the whole weight follows the mirror ray, unfiltered (POV-Ray)
            sp0 = sp
            sp = _push(st, sp, qx, qy, qz, ex, ey, ez, wr, wg, wb, depth + 1, media, mior, nmed,
                       ptag + KIND_TIR, counters)
            if spectral is not None:
                _tag(st, sp0, sp, wave, mdisp)
            continue
        refl = gloss * fres
        tw = (1.0 - P.m_opacity[mat]) * (1.0 - refl)
        if not (refl >= 0.0 and tw >= 0.0 and refl + tw <= 1.0 + ENERGY_SLACK):
            counters[C_ENERGY_GAIN] += 1
        if refl > 0.0:
            sp0 = sp
            sp = _push(st, sp, qx, qy, qz, ex, ey, ez, wr * refl, wg * refl, wb * refl, depth + 1,
                       media, mior, nmed, ptag + KIND_REFLECT, counters)
            if spectral is not None:
                _tag(st, sp0, sp, wave, mdisp)
        if tw > 0.0:
            qx, qy, qz, ex, ey, ez = transmitted_ray(dx, dy, dz, nx, ny, nz, eta, cos_i, cos_t, px, py, pz,
                                                     gx, gy, gz, err)
            sp0 = sp
            sp = _push(st, sp, qx, qy, qz, ex, ey, ez, wr * tw, wg * tw, wb * tw, depth + 1,
                       new_media, new_mior, new_n, ptag + KIND_TRANSMIT, counters)
            if spectral is not None:
                _tag(st, sp0, sp, wave, new_mdisp)
    return rr, rg, rb


@njit(cache=True, error_model="numpy", nogil=True)
def _split(P, st, sp, spectral, px, py, pz, gx, gy, gz, nx, ny, nz, dx, dy, dz, ex, ey, ez, qx, qy, qz,
           err, cos_i, n_i, n_t, d_i, d_t, gloss, opacity, wr, wg, wb, depth, media, mior, mdisp, nmed,
           new_media, new_mior, new_mdisp, new_n, ptag, counters):
    """A white ray meets a dispersive interface: push one child per band k and the white reflection.

    Band k: eta_k = (n_t d_t^x_k) / (n_i d_i^x_k), exact Fresnel F_k. Beyond its critical angle the
    band's whole weight w c_k follows the mirror ray (unfiltered, as without dispersion), keeping
    band k; otherwise it is transmitted along its own Snell direction with weight
    w c_k (1 - opacity)(1 - g F_k). The reflected ray stays white (all bands leave along one
    direction) with per-channel weight w sum_k c_k g F_k over the bands that are not totally
    reflected. Since sum_k c_k = 1 per channel, the children never outweigh the parent
    (checked, C_ENERGY_GAIN). Returns the new stack pointer.
    """
    rr = 0.0
    rg = 0.0
    rb = 0.0
    er = 0.0
    eg = 0.0
    eb = 0.0
    for k in range(spectral.weights.shape[0]):
        x = spectral.expo[k]
        eta = (n_t * d_t ** x) / (n_i * d_i ** x)
        fres, cos_t = fresnel_dielectric(cos_i, eta)
        cr, cg, cb = spectral.weights[k, 0], spectral.weights[k, 1], spectral.weights[k, 2]
        if fres >= 1.0:
            er += cr
            eg += cg
            eb += cb
            sp0 = sp
            sp = _push(st, sp, qx, qy, qz, ex, ey, ez, wr * cr, wg * cg, wb * cb, depth, media, mior, nmed,
                       ptag + KIND_TIR, counters)
            _tag(st, sp0, sp, k, mdisp)
            continue
        refl = gloss * fres
        tw = (1.0 - opacity) * (1.0 - refl)
        rr += cr * refl
        rg += cg * refl
        rb += cb * refl
        er += cr * (refl + tw)
        eg += cg * (refl + tw)
        eb += cb * (refl + tw)
        if tw > 0.0:
            ox, oy, oz, tx, ty, tz = transmitted_ray(dx, dy, dz, nx, ny, nz, eta, cos_i, cos_t, px, py, pz,
                                                     gx, gy, gz, err)
            sp0 = sp
            sp = _push(st, sp, ox, oy, oz, tx, ty, tz, wr * cr * tw, wg * cg * tw, wb * cb * tw, depth,
                       new_media, new_mior, new_n, ptag + KIND_TRANSMIT, counters)
            _tag(st, sp0, sp, k, new_mdisp)
    if not (er <= 1.0 + ENERGY_SLACK and eg <= 1.0 + ENERGY_SLACK and eb <= 1.0 + ENERGY_SLACK):
        counters[C_ENERGY_GAIN] += 1
    if rr > 0.0 or rg > 0.0 or rb > 0.0:
        sp0 = sp
        sp = _push(st, sp, qx, qy, qz, ex, ey, ez, wr * rr, wg * rg, wb * rb, depth, media, mior, nmed,
                   ptag + KIND_REFLECT, counters)
        _tag(st, sp0, sp, -1, mdisp)
    return sp


@njit(cache=True, error_model="numpy", nogil=True)
def new_ray_stack(max_depth, n_split=0):
    """Per-thread ray stack and scratch for `trace_sample` (a Whitted tree of depth max_depth).

    Depth-first, each ray leaves at most one sibling waiting per level, except at a dispersive
    split, which leaves up to n_split (the number of bands; 0 without dispersion); a path splits
    at most once, so max_depth + n_split + 2 entries suffice; this allocates 2 max_depth + 4 + n_split.
    """
    depth_cap = 2 * max_depth + 4 + n_split
    st_o = np.empty((depth_cap, 3))
    st_d = np.empty((depth_cap, 3))
    st_w = np.empty((depth_cap, 3))
    st_depth = np.empty(depth_cap, dtype=np.int64)
    st_media = np.empty((depth_cap, MAX_MEDIA))   # object ids, exact in float64
    st_mior = np.empty((depth_cap, MAX_MEDIA))
    st_nmedia = np.empty(depth_cap, dtype=np.int64)
    st_tag = np.empty(depth_cap, dtype=np.int64)
    scratch = np.empty((6, MAX_MEDIA))
    st_wave = np.empty(depth_cap, dtype=np.int64)      # band of each ray (-1 white), dispersion only
    st_mdisp = np.ones((depth_cap, MAX_MEDIA))         # dispersion D of each medium, dispersion only
    return (st_o, st_d, st_w, st_depth, st_media, st_mior, st_nmedia, st_tag, scratch, new_stack(),
            st_wave, st_mdisp)


@njit(cache=True, error_model="numpy", parallel=True)
def render_rows(P, cm, shadows, refraction, fog, env, textures, lens, soft_shadows, spectral, width, height, n_sub,
                max_depth, row0, row1, image, counters):
    """Render rows [row0, row1) into image (H,W,3) float64; counters (H, N_COUNTERS) int64;
    cm: the camera rays' media (`tracer.pack.CameraMedia`); shadows, refraction...: the effect
    arguments in `tracer.effects.KERNEL_ARGS` order (None = the effect's code is not compiled in);
    fog: None or `tracer.fog.FogArg`; env: None or
    `tracer.environment.EnvKernel`;
    textures: None or `tracer.textures.TextureData`; lens: None (pinhole) or a
    `tracer.depth_of_field.Lens` (thin lens, perspective cameras only: one lens sample per camera sample);
    soft_shadows: None or `tracer.soft_shadows.SoftShadows` (`tracer.soft_shadows.kernel_soft_shadows`);
    spectral: None or the dispersion data (`tracer.dispersion.kernel_dispersion`)."""
    eye = P.cam_vecs[0]
    right = P.cam_vecs[1]
    up = P.cam_vecs[2]
    fwd = P.cam_vecs[3]
    focal, h_ap, v_ap, h_off, v_off, proj = (P.cam_params[0], P.cam_params[1], P.cam_params[2],
                                            P.cam_params[3], P.cam_params[4], P.cam_params[5])
    ortho = proj > 0.5
    inv_n2 = 1.0 / (n_sub * n_sub)
    # camera media: one set for every ray, or (orthographic film crossing a transparent object)
    # one per sample, indexed through cm.map (H*n, W*n)
    per_sample = cm.map.size > 1
    n_split = 0
    if spectral is not None:
        n_split = spectral.weights.shape[0]
    for y in prange(row0, row1):
        st = new_ray_stack(max_depth, n_split)
        cnt = counters[y]
        for x in range(width):
            ar = 0.0
            ag = 0.0
            ab = 0.0
            if lens is not None:
                lu0, lv0, lshift = pixel_lens_seed(x, y, n_sub * n_sub)
            for j in range(n_sub):
                y0 = 0.5 - (y + (j + 0.5) / n_sub) / height
                for i in range(n_sub):
                    x0 = (x + (i + 0.5) / n_sub) / width - 0.5
                    sx = h_off + x0 * h_ap
                    sy = v_off + y0 * v_ap
                    if ortho:
                        ox = eye[0] + right[0] * sx + up[0] * sy
                        oy = eye[1] + right[1] * sx + up[1] * sy
                        oz = eye[2] + right[2] * sx + up[2] * sy
                        dx, dy, dz = fwd[0], fwd[1], fwd[2]
                    else:
                        ox, oy, oz = eye[0], eye[1], eye[2]
                        dx, dy, dz = normalize3(fwd[0] * focal + right[0] * sx + up[0] * sy,
                                                fwd[1] * focal + right[1] * sx + up[1] * sy,
                                                fwd[2] * focal + right[2] * sx + up[2] * sy)
                        if lens is not None:
                            if lens.radius > 0.0:
                                # thin lens: from a pupil point L towards the focus-plane point
                                # P = eye + (fwd f + right sx + up sy) focus / f (tracer/depth_of_field.py)
                                lx, ly = lens_point(j * n_sub + i, n_sub * n_sub, lu0, lv0, lshift)
                                lx *= lens.radius
                                ly *= lens.radius
                                kf = lens.focus / focal
                                ox = eye[0] + right[0] * lx + up[0] * ly
                                oy = eye[1] + right[1] * lx + up[1] * ly
                                oz = eye[2] + right[2] * lx + up[2] * ly
                                dx, dy, dz = normalize3(
                                    (fwd[0] * focal + right[0] * sx + up[0] * sy) * kf - right[0] * lx - up[0] * ly,
                                    (fwd[1] * focal + right[1] * sx + up[1] * sy) * kf - right[1] * lx - up[1] * ly,
                                    (fwd[2] * focal + right[2] * sx + up[2] * sy) * kf - right[2] * lx - up[2] * ly)
                    ms = cm.map[y * n_sub + j, x * n_sub + i] if per_sample else 0
                    cnt[C_CAMERA] += 1
                    r, g, b = trace_sample(P, ox, oy, oz, dx, dy, dz, max_depth, st, cnt, shadows, refraction, fog,
                                           env, textures, soft_shadows, spectral, cm, ms,
                                           None)
                    if math.isfinite(r) and math.isfinite(g) and math.isfinite(b):
                        ar += r
                        ag += g
                        ab += b
                    else:
                        cnt[C_NONFINITE] += 1
            image[y, x, 0] = ar * inv_n2
            image[y, x, 1] = ag * inv_n2
            image[y, x, 2] = ab * inv_n2


def trace_ray(P, origin, direction, max_depth, media=(), max_rays=4096, fog=None, env=None, textures=None, soft_shadows=None,
              spectral=None):
    """Trace one ray through `trace_sample` (the render loop's own code) and log its ray tree.

    spectral: the dispersion data (`tracer.dispersion.kernel_dispersion`), None = off.

    media: the transparent objects containing `origin`, outermost first, as (object id, ior) pairs
    (`tracer.pack.containing(P, origin)` finds them). Returns (rgb (3,), log (n, LOG_FIELDS), counters (N_COUNTERS,)):
    one log row per ray popped, in the order traced; columns L_* above (weights as pushed, before
    the fog of their segment). fog: None or `tracer.fog.FogArg` (`tracer.fog.kernel_fog`); env: the
    environment (`tracer.environment.kernel_environment`) or None.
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
    o = np.asarray(origin, dtype=np.float64)
    d = np.asarray(direction, dtype=np.float64)
    st = new_ray_stack(max_depth, 0 if spectral is None else spectral.weights.shape[0])
    rgb = trace_sample(P, o[0], o[1], o[2], d[0], d[1], d[2], max_depth, st, counters, True, True, fog, env,
                       textures, soft_shadows, spectral, cm, 0, log)
    n = int(np.sum(~np.isnan(log[:, 0])))
    return np.array(rgb), log[:n], counters
