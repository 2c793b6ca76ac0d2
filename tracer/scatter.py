"""What a hit sends on: the mirror ray of an opaque surface, or the Fresnel-weighted reflection and
refraction of a dielectric interface, with the IOR stack crossed by POV-Ray's containment rules
(docs/shading.md), or at a dispersive interface one refracted ray per spectral band.

Invariants checked and counted: children never carry more weight than their parent (C_ENERGY_GAIN,
relative slack ENERGY_SLACK); a ray nested deeper than MAX_MEDIA transparent objects keeps the
outer ones (C_MEDIA_OVERFLOW). For analytic shapes (closed, with outward normals) the stack is kept
consistent with the geometry: a crossing that enters a listed shape or leaves an unlisted one
(coincident surfaces, one of them skipped by a spawn offset) does not change the medium, so the
stack stays balanced (docs/robustness.md, "Nested dielectrics"). Meshes, which may be open or wound
either way, keep POV-Ray's membership rule.

Dispersion (`spectral`, `tracer.dispersion`; None = pruned, or `on` False = off at run time): a ray carries white
light (band -1) until it crosses a transparent interface whose two sides have different dispersions
D (POV-Ray's rule); there it splits into one child per band k, with weight w c_k T_k and band k's
index on both sides (n_k = I D^x_k); the split's reflected ray stays white, with weight
w sum_k c_k g F_k per channel. Only a white ray splits, so a path splits at most once; with every
D = 1 no ray splits and the image equals the non-dispersive kernel's exactly.
"""

import math

from numba import njit

from tracer.accel import offset_point
from tracer.columns import M_F0, M_F90, M_GLOSS, M_IOR, M_OPACITY, M_TRANSPARENT
from tracer.dispersion import DISPERSION_EPSILON
from tracer.pack import MAX_MEDIA
from tracer.raystack import (C_ENERGY_GAIN, C_MEDIA_OVERFLOW, S_MDISP, S_MEDIA, S_MIOR, S_NEW_MDISP, S_NEW_MEDIA,
                             S_NEW_MIOR, push)
from tracer.shade import fresnel_dielectric, reflect, schlick, transmitted_ray
from tracer.vec import HOT, JIT

#: Relative slack when comparing the children's weights with their parent's (rounding of 1 - F etc.).
ENERGY_SLACK = 1e-12
#: How a ray was made (the low two bits of its tag).
KIND_CAMERA, KIND_REFLECT, KIND_TRANSMIT, KIND_TIR = 0, 1, 2, 3


@njit(**HOT)
def cross_interface(mats, spectral, scratch, counters, obj, is_mesh, mat, entering, nmed):
    """The indices (and dispersions) on the two sides of the interface of object `obj`, and the
    transmitted ray's media in the scratch rows S_NEW_*: (n_i, n_t, d_i, d_t, new_n)."""
    ior = mats[mat, M_IOR]
    pos = -1
    for k in range(nmed):
        if scratch[S_MEDIA, k] == obj:
            pos = k
    for k in range(nmed):
        scratch[S_NEW_MEDIA, k] = scratch[S_MEDIA, k]
        scratch[S_NEW_MIOR, k] = scratch[S_MIOR, k]
    if spectral is not None and spectral.on:
        for k in range(MAX_MEDIA):
            scratch[S_NEW_MDISP, k] = scratch[S_MDISP, k]
    new_n = nmed
    d_i = 1.0     # the dispersions D of the two sides (1: none, or dispersion off)
    d_t = 1.0
    if not is_mesh and entering == (pos >= 0):
        # an analytic shape crossed against the stack: the medium does not change (module docstring)
        return 1.0, 1.0, d_i, d_t, new_n
    if pos < 0:                       # entering obj (from outside, or from an enclosing object)
        n_i = 1.0 if nmed == 0 else scratch[S_MIOR, nmed - 1]
        n_t = ior
        if spectral is not None and spectral.on:
            d_i = 1.0 if nmed == 0 else scratch[S_MDISP, nmed - 1]
            d_t = spectral.m_disp[mat]
        if nmed < MAX_MEDIA:
            scratch[S_NEW_MEDIA, nmed] = obj
            scratch[S_NEW_MIOR, nmed] = ior
            if spectral is not None and spectral.on:
                scratch[S_NEW_MDISP, nmed] = d_t
            new_n = nmed + 1
        else:
            counters[C_MEDIA_OVERFLOW] += 1
        return n_i, n_t, d_i, d_t, new_n
    if pos == nmed - 1:               # leaving the innermost object
        new_n = nmed - 1
        n_i = scratch[S_MIOR, pos]
        n_t = 1.0 if new_n == 0 else scratch[S_MIOR, new_n - 1]
        if spectral is not None and spectral.on:
            d_i = scratch[S_MDISP, pos]
            d_t = 1.0 if new_n == 0 else scratch[S_MDISP, new_n - 1]
        return n_i, n_t, d_i, d_t, new_n
    for k in range(pos, nmed - 1):    # leaving an object that is not the innermost
        scratch[S_NEW_MEDIA, k] = scratch[S_MEDIA, k + 1]
        scratch[S_NEW_MIOR, k] = scratch[S_MIOR, k + 1]
        if spectral is not None and spectral.on:
            scratch[S_NEW_MDISP, k] = scratch[S_MDISP, k + 1]
    return 1.0, 1.0, d_i, d_t, nmed - 1


@njit(**HOT)
def scatter(mats, spectral, refraction, rays, sp, scratch, counters, obj, is_mesh, mat, entering,
            px, py, pz, gx, gy, gz, nx, ny, nz, dx, dy, dz, err, wr, wg, wb, depth, nmed, wave, ptag):
    """Push the children of a hit (normals facing the incoming ray d); returns (sp, eta, F), with
    eta and F NaN where no dielectric interface was crossed (for the ray log)."""
    disp = -1                 # the scratch rows of the rays' dispersions: -1 without dispersion
    new_disp = -1
    if spectral is not None and spectral.on:
        disp = S_MDISP
        new_disp = S_NEW_MDISP
    cos_i = min(max(-(nx * dx + ny * dy + nz * dz), 0.0), 1.0)
    gloss = mats[mat, M_GLOSS]
    ex, ey, ez = reflect(dx, dy, dz, nx, ny, nz, gx, gy, gz)
    qx, qy, qz = offset_point(px, py, pz, gx, gy, gz, err, 1.0)
    opaque = True
    if refraction is not None and refraction:
        opaque = mats[mat, M_TRANSPARENT] == 0.0
    if opaque:
        if gloss > 0.0:
            fr = gloss * schlick(mats[mat, M_F0], mats[mat, M_F90], cos_i)
            fg = gloss * schlick(mats[mat, M_F0 + 1], mats[mat, M_F90 + 1], cos_i)
            fb = gloss * schlick(mats[mat, M_F0 + 2], mats[mat, M_F90 + 2], cos_i)
            if not (fr <= 1.0 + ENERGY_SLACK and fg <= 1.0 + ENERGY_SLACK and fb <= 1.0 + ENERGY_SLACK):
                counters[C_ENERGY_GAIN] += 1
            if fr > 0.0 or fg > 0.0 or fb > 0.0:
                sp = push(rays, sp, qx, qy, qz, ex, ey, ez, wr * fr, wg * fg, wb * fb, depth + 1, scratch, S_MEDIA,
                          nmed, ptag + KIND_REFLECT, wave, disp, counters)
        return sp, math.nan, math.nan
    n_i, n_t, d_i, d_t, new_n = cross_interface(mats, spectral, scratch, counters, obj, is_mesh, mat, entering,
                                                nmed)
    opacity = mats[mat, M_OPACITY]
    if spectral is not None and spectral.on:
        if wave >= 0:
            # a ray of band k: both sides' indices in that band, n_k = I D^x_k
            x = spectral.expo[wave]
            n_i = n_i * d_i ** x
            n_t = n_t * d_t ** x
        elif abs(d_i / d_t - 1.0) >= DISPERSION_EPSILON:
            sp = split(spectral, rays, sp, scratch, counters, px, py, pz, gx, gy, gz, nx, ny, nz, dx, dy, dz,
                       ex, ey, ez, qx, qy, qz, err, cos_i, n_i, n_t, d_i, d_t, gloss, opacity, wr, wg, wb,
                       depth + 1, nmed, new_n, ptag)
            return sp, math.nan, math.nan
    eta = n_t / n_i
    fres, cos_t = fresnel_dielectric(cos_i, eta)
    if fres >= 1.0:
        # total internal reflection: the whole weight follows the mirror ray, unfiltered (POV-Ray)
        sp = push(rays, sp, qx, qy, qz, ex, ey, ez, wr, wg, wb, depth + 1, scratch, S_MEDIA, nmed,
                  ptag + KIND_TIR, wave, disp, counters)
        return sp, eta, fres
    refl = gloss * fres
    tw = (1.0 - opacity) * (1.0 - refl)
    if not (refl >= 0.0 and tw >= 0.0 and refl + tw <= 1.0 + ENERGY_SLACK):
        counters[C_ENERGY_GAIN] += 1
    if refl > 0.0:
        sp = push(rays, sp, qx, qy, qz, ex, ey, ez, wr * refl, wg * refl, wb * refl, depth + 1, scratch, S_MEDIA,
                  nmed, ptag + KIND_REFLECT, wave, disp, counters)
    if tw > 0.0:
        ox, oy, oz, tx, ty, tz = transmitted_ray(dx, dy, dz, nx, ny, nz, eta, cos_i, cos_t, px, py, pz,
                                                 gx, gy, gz, err)
        sp = push(rays, sp, ox, oy, oz, tx, ty, tz, wr * tw, wg * tw, wb * tw, depth + 1, scratch, S_NEW_MEDIA,
                  new_n, ptag + KIND_TRANSMIT, wave, new_disp, counters)
    return sp, eta, fres


@njit(**HOT)
def split(spectral, rays, sp, scratch, counters, px, py, pz, gx, gy, gz, nx, ny, nz, dx, dy, dz, ex, ey, ez,
          qx, qy, qz, err, cos_i, n_i, n_t, d_i, d_t, gloss, opacity, wr, wg, wb, depth, nmed, new_n, ptag):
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
            sp = push(rays, sp, qx, qy, qz, ex, ey, ez, wr * cr, wg * cg, wb * cb, depth, scratch, S_MEDIA, nmed,
                      ptag + KIND_TIR, k, S_MDISP, counters)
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
            sp = push(rays, sp, ox, oy, oz, tx, ty, tz, wr * cr * tw, wg * cg * tw, wb * cb * tw, depth, scratch,
                      S_NEW_MEDIA, new_n, ptag + KIND_TRANSMIT, k, S_NEW_MDISP, counters)
    if not (er <= 1.0 + ENERGY_SLACK and eg <= 1.0 + ENERGY_SLACK and eb <= 1.0 + ENERGY_SLACK):
        counters[C_ENERGY_GAIN] += 1
    if rr > 0.0 or rg > 0.0 or rb > 0.0:
        sp = push(rays, sp, qx, qy, qz, ex, ey, ez, wr * rr, wg * rg, wb * rb, depth, scratch, S_MEDIA, nmed,
                  ptag + KIND_REFLECT, -1, S_MDISP, counters)
    return sp
