"""Local shading, shadow transmission, Fresnel and Snell: the formulas of docs/shading.md.

Spawned rays start at the hit point moved along the geometric normal, to the side
the new ray leaves on, by OFFSET times the point's rounding-error scale
(`tracer.accel.surface`: the magnitudes the point was computed from, through its
transform): a relative offset that follows the magnitude of the coordinates and
of the primitive, never a fixed epsilon (docs/robustness.md, "Spawn offsets").
Shadow rays are `tracer.accel.shadow_transmittance` (any hit, then the transparent crossings).
Functions take the records they read (`tracer.records`): the material and light tables, and the
geometry G (`tracer.accel.Geometry`) for shadow rays; both tables' columns are `tracer.columns`.
"""

import math

from numba import njit, types
from numba.extending import overload

from tracer.accel import OFFSET, offset_point, shadow_transmittance  # noqa: F401  (OFFSET: re-exported)
from tracer.columns import (L_DIR, L_FADE, L_INTENSITY, L_IRRADIANCE, L_KIND, L_POS, M_ALBEDO, M_EMISSION, M_EXP,
                            M_KS, M_OPACITY)
#: The one-sided emitters' cut-off and the area-light modes are the exporter's too: tracer.lightfacts.
from tracer.lightfacts import AREA_DISK, AREA_DISTANT, AREA_RECT, AREA_SPHERE, COS_ONE_SIDED  # noqa: F401
from tracer.textures import hit_terms
from tracer.vec import HOT, JIT, normalize3

#: POV-Ray's test for a light on the far side of the surface.
NDL_MIN = 1.0e-10


@njit(inline="always", **JIT)
def blinn(nx, ny, nz, hx, hy, hz, n_exp):
    """The Blinn highlight (N.H)^n of the half vector h = l + v, unnormalised; 0 where N.h <= 0
    (and where h is too short to normalise, as `normalize3` makes it the zero vector).

    Evaluated as 2^(n/2 log2((N.h)^2 / h.h)): no square root and one division instead of h's
    normalisation and a pow, 40 % less time, within 4 n ulps of the exact (N.H)^n
    (tests/tracer/test_shade.py)."""
    nh = nx * hx + ny * hy + nz * hz
    if nh <= 0.0:
        return 0.0
    c2 = nh * nh / (hx * hx + hy * hy + hz * hz)
    if not c2 > 0.0:        # (N.h)^2 underflowed, or 0 / 0 where h.h did too: no highlight, never NaN
        return 0.0
    return math.exp2(0.5 * n_exp * math.log2(c2))


@njit(inline="always", **JIT)
def grid_offset(k, n, circular):
    """POV-Ray's area_light grid coordinate of sample k of n along one axis, in [-0.5, 0.5]
    (samples on the edges), before the circular mapping; 0 for n = 1 (the light's centre)."""
    if n == 1:
        return 0.0
    u = k / (n - 1) - 0.5
    if circular:
        u += 0.001
    return u


@njit(inline="always", **JIT)
def shaping_factor(area, li, cos_a):
    """UsdLux ShapingAPI attenuation at cos_a = cosine of the angle off the light's axis:
    0 beyond the cone, 1 - smoothstep(angle; cone (1 - softness), cone), times cos_a^focus."""
    c = min(max(cos_a, -1.0), 1.0)
    theta = math.acos(c)
    cone = area.cone[li]
    if theta > cone:
        return 0.0
    f = 1.0
    soft = area.softness[li]
    if soft > 0.0:
        lo = cone * (1.0 - soft)
        if theta > lo:
            t = (theta - lo) / (cone - lo)
            f = 1.0 - t * t * (3.0 - 2.0 * t)
    focus = area.focus[li]
    if focus > 0.0:
        f *= abs(c) ** focus
    return f


@njit(inline="always", **JIT)
def _area_sample(lights, area, li, mode, u, v, circular, a1x, a1y, a1z, a2x, a2y, a2z, px, py, pz):
    """Sample (u, v) of light li seen from p: (unit l, distance, colour factor on the light's C)."""
    if circular:
        sf = max(abs(u), abs(v)) / math.sqrt(u * u + v * v)
        u *= sf
        v *= sf
    if mode == AREA_DISTANT:
        lx, ly, lz = normalize3(-lights[li, L_DIR + 0] + u * a1x + v * a2x, -lights[li, L_DIR + 1] + u * a1y + v * a2y,
                                -lights[li, L_DIR + 2] + u * a1z + v * a2z)
        return lx, ly, lz, math.inf, 1.0
    sx = lights[li, L_POS + 0] + u * a1x + v * a2x
    sy = lights[li, L_POS + 1] + u * a1y + v * a2y
    sz = lights[li, L_POS + 2] + u * a1z + v * a2z
    lx, ly, lz = sx - px, sy - py, sz - pz
    dist = math.sqrt(lx * lx + ly * ly + lz * lz)
    if dist == 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0
    lx, ly, lz = lx / dist, ly / dist, lz / dist
    fd = lights[li, L_FADE]
    fac = 1.0 / (math.pi * (fd * fd + dist * dist))
    # cosine off the light's axis (the way it emits), seen from the sample toward p
    cos_a = -(lx * area.emit[li, 0] + ly * area.emit[li, 1] + lz * area.emit[li, 2])
    if area.one_sided[li]:
        if cos_a < COS_ONE_SIDED:
            return lx, ly, lz, dist, 0.0
        fac *= cos_a
    if area.shaped[li]:
        fac *= shaping_factor(area, li, cos_a)
    return lx, ly, lz, dist, fac


@njit(**HOT)
def area_light(G, mats, lights, area, li, px, py, pz, gx, gy, gz, nx, ny, nz, vx, vy, vz, err, ks, n_exp, stack,
               lgrid):
    """Light li sampled on its N x N grid (POV-Ray's area_light with area_illumination on).

    Returns (C N.L summed, 3 values; highlight summed, 3 values; shadow rays traced), both already
    multiplied by vis / N^2: every sample's direction and distance drive its diffuse and highlight
    terms, and vis, the mean transmittance of the N^2 shadow rays, scales the light as a whole, as
    POV-Ray's full area lighting does (trace.cpp ComputeFullAreaDiffuseLight). With
    area.adaptive[li] >= 0 the transmittance is POV-Ray's adaptive quad-tree (`quadtree_visibility`)
    instead. lgrid: the light-grid scratch, which keeps each sample's direction and distance from
    the shading loop for its shadow ray (`sample_rows`), and the quad-tree's cache and stack.
    """
    mode = area.mode[li]
    n = area.n[li]
    circular = mode != AREA_RECT and n > 1   # n = 1: the centre itself, no mapping
    if mode == AREA_SPHERE or mode == AREA_DISTANT:
        # `orient`: axes perpendicular to the direction to the light's centre, POV-Ray's construction
        if mode == AREA_DISTANT:
            dx, dy, dz = -lights[li, L_DIR + 0], -lights[li, L_DIR + 1], -lights[li, L_DIR + 2]
        else:
            dx, dy, dz = normalize3(lights[li, L_POS + 0] - px, lights[li, L_POS + 1] - py, lights[li, L_POS + 2] - pz)
        if abs(abs(dz) - 1.0) < 0.01:
            tx, ty, tz = 0.0, 1.0, 0.0
        else:
            tx, ty, tz = 0.0, 0.0, 1.0
        a1x, a1y, a1z = normalize3(dy * tz - dz * ty, dz * tx - dx * tz, dx * ty - dy * tx)
        a2x, a2y, a2z = normalize3(dy * a1z - dz * a1y, dz * a1x - dx * a1z, dx * a1y - dy * a1x)
        size = area.size[li]
        a1x, a1y, a1z = a1x * size, a1y * size, a1z * size
        a2x, a2y, a2z = a2x * size, a2y * size, a2z * size
    else:
        a1x, a1y, a1z = area.axis1[li, 0], area.axis1[li, 1], area.axis1[li, 2]
        a2x, a2y, a2z = area.axis2[li, 0], area.axis2[li, 1], area.axis2[li, 2]
    if mode == AREA_DISTANT:
        cr, cg, cb = lights[li, L_IRRADIANCE + 0] / math.pi, lights[li, L_IRRADIANCE + 1] / math.pi, lights[li, L_IRRADIANCE + 2] / math.pi
    else:
        cr, cg, cb = lights[li, L_INTENSITY + 0], lights[li, L_INTENSITY + 1], lights[li, L_INTENSITY + 2]
    dsum = 0.0
    sr = 0.0
    sg = 0.0
    sb = 0.0
    dirs = sample_rows(n)
    for j in range(n):
        for i in range(n):
            u = grid_offset(i, n, circular)
            v = grid_offset(j, n, circular)
            lx, ly, lz, dist, fac = _area_sample(lights, area, li, mode, u, v, circular, a1x, a1y, a1z,
                                                 a2x, a2y, a2z, px, py, pz)
            k = dirs + 4 * (j * n + i)          # kept for the shadow rays below
            lgrid[k], lgrid[k + 1], lgrid[k + 2], lgrid[k + 3] = lx, ly, lz, dist
            if fac <= 0.0:
                continue
            ndl = nx * lx + ny * ly + nz * lz
            if ndl <= NDL_MIN:
                continue
            dsum += fac * ndl
            if ks > 0.0:
                s = ks * blinn(nx, ny, nz, lx + vx, ly + vy, lz + vz, n_exp) * fac
                sr += s
                sg += s
                sb += s
    if dsum <= 0.0 and sr <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0
    if area.adaptive[li] >= 0:
        # POV-Ray's `adaptive L`: the quad-tree over the grid, split where its corners disagree. It
        # compares the light's colour times each corner's transmittance: POV-Ray's light colour is
        # J / (2 pi fd^2) for a faded light (pov_export.lights), E / pi for a distant one
        csum = cr + cg + cb
        if mode != AREA_DISTANT:
            fd = lights[li, L_FADE]
            csum /= 2.0 * math.pi * fd * fd
        vis_mean, n_rays = quadtree_visibility(G, mats, area, li, n, px, py, pz, gx, gy, gz, err, stack, lgrid,
                                               csum)
        w = vis_mean / (n * n)
        return cr * dsum * w, cg * dsum * w, cb * dsum * w, cr * sr * w, cg * sg * w, cb * sb * w, n_rays
    # the shadow: every sample of the grid, whatever its shading (POV-Ray's quad-tree average,
    # uniform for N a power of two)
    vis = 0.0
    for k in range(n * n):
        vis += _sample_visibility(G, mats, lgrid, dirs + 4 * k, px, py, pz, gx, gy, gz, err, stack)
    w = vis / (n * n) / (n * n)
    return cr * dsum * w, cg * dsum * w, cb * dsum * w, cr * sr * w, cg * sg * w, cb * sb * w, n * n


@njit(inline="always", **JIT)
def sample_rows(n):
    """Where, in the light-grid scratch, the unit directions and distances (4 values each) of an
    N x N grid's samples begin: after the N^2 cached transmittances and the quad-tree's stack.
    `area_light` computes them once for the shading and reads them back for the shadow rays."""
    return n * n + 6 * QUAD_STACK


@njit(inline="always", **JIT)
def light_grid_size(n):
    """Floats of light-grid scratch an N x N grid needs (`tracer.raystack.new_ray_stack`)."""
    return sample_rows(n) + 4 * n * n


@njit(inline="always", **JIT)
def _sample_visibility(G, mats, lgrid, k, px, py, pz, gx, gy, gz, err, stack):
    """Transmittance of the shadow ray from p along the grid sample kept at lgrid[k:k + 4] (unit
    direction, distance; 0 where p is on the light)."""
    lx, ly, lz, dist = lgrid[k], lgrid[k + 1], lgrid[k + 2], lgrid[k + 3]
    if dist == 0.0:
        return 0.0
    side = 1.0 if gx * lx + gy * ly + gz * lz >= 0.0 else -1.0
    ox, oy, oz = offset_point(px, py, pz, gx, gy, gz, err, side)
    return shadow_transmittance(G, mats, ox, oy, oz, lx, ly, lz, dist, stack)


#: The light-grid scratch (`lgrid`, `tracer.raystack.new_ray_stack`): N^2 cached transmittances, then
#: the quad-tree's explicit stack of (u1, v1, u2, v2, level, weight) rows. Depth-first, a split leaves
#: three siblings waiting per level, and N <= 2^QUAD_LEVELS keeps levels <= QUAD_LEVELS.
QUAD_LEVELS = 12
QUAD_STACK = 3 * QUAD_LEVELS + 4
#: POV-Ray's fixed colour distance that splits a region of an adaptive area light (trace.cpp).
LIGHT_ADAPTIVE_THRESHOLD = 0.1


@njit(**HOT)
def quadtree_visibility(G, mats, area, li, n, px, py, pz, gx, gy, gz, err, stack, lgrid, csum):
    """POV-Ray's adaptive area-light shadow (trace.cpp TraceAreaLightSubsetShadowRay): the region
    [u1, u2] x [v1, v2] of grid indices, from the whole grid at level 0, takes its four corners'
    transmittances (each traced once, cached in lgrid); it is split at floor / ceil of its midpoints
    into four where it is wider than one cell and either level < area.adaptive[li] or two adjacent
    corners differ by more than LIGHT_ADAPTIVE_THRESHOLD in light (csum times the difference), and
    is otherwise the mean of its corners. The samples' directions are those `area_light` kept in
    lgrid (`sample_rows`). Returns (the weighted mean transmittance, rays traced)."""
    nn = n * n
    for k in range(nn):
        lgrid[k] = -1.0
    top = nn                 # the stack's rows start after the cache, 6 values each
    lgrid[top + 0], lgrid[top + 1], lgrid[top + 2], lgrid[top + 3] = 0.0, 0.0, n - 1.0, n - 1.0
    lgrid[top + 4], lgrid[top + 5] = 0.0, 1.0
    sp = 1
    total = 0.0
    rays = 0
    min_level = area.adaptive[li]
    while sp > 0:
        sp -= 1
        r = nn + 6 * sp
        u1, v1, u2, v2 = int(lgrid[r]), int(lgrid[r + 1]), int(lgrid[r + 2]), int(lgrid[r + 3])
        level, weight = int(lgrid[r + 4]), lgrid[r + 5]
        c0 = c1 = c2 = c3 = 0.0
        for c in range(4):
            u = u1 if c == 0 or c == 2 else u2
            v = v1 if c < 2 else v2
            t = lgrid[u * n + v]
            if t < 0.0:
                t = _sample_visibility(G, mats, lgrid, sample_rows(n) + 4 * (v * n + u), px, py, pz, gx, gy, gz,
                                       err, stack)
                lgrid[u * n + v] = t
                rays += 1
            if c == 0:
                c0 = t
            elif c == 1:
                c1 = t
            elif c == 2:
                c2 = t
            else:
                c3 = t
        if (u2 - u1 > 1 or v2 - v1 > 1) and sp + 4 <= QUAD_STACK and (
                level < min_level or csum * max(abs(c0 - c1), abs(c1 - c3), abs(c3 - c2), abs(c2 - c0))
                > LIGHT_ADAPTIVE_THRESHOLD):
            mu0 = (u1 + u2) // 2            # floor((u1 + u2) / 2) for non-negative indices
            mu1 = (u1 + u2 + 1) // 2        # ceil
            mv0 = (v1 + v2) // 2
            mv1 = (v1 + v2 + 1) // 2
            for q in range(4):
                r = nn + 6 * sp
                lgrid[r + 0] = u1 if q == 0 or q == 2 else mu1
                lgrid[r + 1] = v1 if q < 2 else mv1
                lgrid[r + 2] = mu0 if q == 0 or q == 2 else u2
                lgrid[r + 3] = mv0 if q < 2 else v2
                lgrid[r + 4] = level + 1
                lgrid[r + 5] = 0.25 * weight
                sp += 1
        else:
            total += weight * 0.25 * (c0 + c1 + c2 + c3)
    return total, rays


@njit(inline="always", **JIT)
def hit_material(mats, mat, env, textures, colours, tri, b1, b2, nx, ny, nz):
    """The shading inputs at a hit on material `mat`: albedo, highlight ks and exponent, emission
    plus the environment's ambient term, shading normal (11 values). colours
    (`tracer.vertex_colours.VertexColours`): the albedo interpolated from packed triangle `tri`'s
    corners at barycentrics (b1, b2) (tri -1: an analytic shape); textures
    (`tracer.texture_data.TextureData`): the mapped inputs, which win (`tracer.textures.hit_terms`);
    env (`tracer.environment.EnvKernel`): the unshadowed ambient term rho * Lbar, so it is weighted
    by opacity as POV-Ray's ambient is by 1 - transmit. Inlined into the integrator with the three
    steps below, so an effect switched off at run time is a test, not a call."""
    dr = mats[mat, M_EMISSION + 0]
    dg = mats[mat, M_EMISSION + 1]
    db = mats[mat, M_EMISSION + 2]
    ks = mats[mat, M_KS]
    n_exp = mats[mat, M_EXP]
    ar, ag, ab = vertex_albedo(colours, tri, b1, b2, mats[mat, M_ALBEDO + 0], mats[mat, M_ALBEDO + 1],
                               mats[mat, M_ALBEDO + 2])
    ar, ag, ab, ks, n_exp, dr, dg, db, nx, ny, nz = mapped_terms(textures, mat, tri, b1, b2, ar, ag, ab, ks, n_exp,
                                                                 dr, dg, db, nx, ny, nz)
    dr, dg, db = ambient(env, ar, ag, ab, dr, dg, db)
    return ar, ag, ab, ks, n_exp, dr, dg, db, nx, ny, nz


# The three steps of `hit_material`, one per effect argument, each compiled from the argument's
# type: nothing for None (the effect is specialised and off), else the effect behind its run-time
# switch. Overloads because Numba does not prune `is not None` branches of an inlined function.

def vertex_albedo(colours, tri, b1, b2, ar, ag, ab):
    """The albedo interpolated from triangle `tri`'s corner colours, else (ar, ag, ab) (compiled only)."""
    raise NotImplementedError("vertex_albedo runs compiled, inside the kernel")


def mapped_terms(textures, mat, tri, b1, b2, ar, ag, ab, ks, n_exp, dr, dg, db, nx, ny, nz):
    """The texture-mapped terms of `tracer.textures.hit_terms` where material `mat` has maps, else the
    terms given (compiled only)."""
    raise NotImplementedError("mapped_terms runs compiled, inside the kernel")


def ambient(env, ar, ag, ab, dr, dg, db):
    """(dr, dg, db) plus the environment's ambient term rho * Lbar (compiled only)."""
    raise NotImplementedError("ambient runs compiled, inside the kernel")


@overload(vertex_albedo, inline="always")
def _vertex_albedo(colours, tri, b1, b2, ar, ag, ab):
    if isinstance(colours, types.NoneType):
        return lambda colours, tri, b1, b2, ar, ag, ab: (ar, ag, ab)

    def impl(colours, tri, b1, b2, ar, ag, ab):
        if colours.on and tri >= 0 and colours.has[tri] != 0:
            c = colours.rho[tri]
            b0 = 1.0 - b1 - b2
            return (b0 * c[0, 0] + b1 * c[1, 0] + b2 * c[2, 0], b0 * c[0, 1] + b1 * c[1, 1] + b2 * c[2, 1],
                    b0 * c[0, 2] + b1 * c[1, 2] + b2 * c[2, 2])
        return ar, ag, ab
    return impl


@overload(mapped_terms, inline="always")
def _mapped_terms(textures, mat, tri, b1, b2, ar, ag, ab, ks, n_exp, dr, dg, db, nx, ny, nz):
    if isinstance(textures, types.NoneType):
        return lambda textures, mat, tri, b1, b2, ar, ag, ab, ks, n_exp, dr, dg, db, nx, ny, nz: (
            ar, ag, ab, ks, n_exp, dr, dg, db, nx, ny, nz)

    def impl(textures, mat, tri, b1, b2, ar, ag, ab, ks, n_exp, dr, dg, db, nx, ny, nz):
        if tri >= 0 and textures.m_any[mat] != 0:     # hit_terms' own first test, before the call
            return hit_terms(textures, mat, tri, b1, b2, ar, ag, ab, ks, n_exp, dr, dg, db, nx, ny, nz)
        return ar, ag, ab, ks, n_exp, dr, dg, db, nx, ny, nz
    return impl


@overload(ambient, inline="always")
def _ambient(env, ar, ag, ab, dr, dg, db):
    if isinstance(env, types.NoneType):
        return lambda env, ar, ag, ab, dr, dg, db: (dr, dg, db)

    def impl(env, ar, ag, ab, dr, dg, db):
        if env.on:
            return dr + ar * env.mean[0], dg + ag * env.mean[1], db + ab * env.mean[2]
        return dr, dg, db
    return impl


@njit(inline="always", **JIT)
def local_shading(G, mats, lights, mat, px, py, pz, gx, gy, gz, nx, ny, nz, vx, vy, vz, err, stack, lgrid, shadows,
                  soft_shadows, ar, ag, ab, ks, n_exp, dr, dg, db):
    """Emission + diffuse + highlight at a hit, lights and shadows included.

    n is the shading normal and g the geometric normal, both facing the viewer; v points to the
    viewer; (ar, ag, ab) the albedo, ks and n_exp the highlight, (dr, dg, db) the emission and
    ambient term (`hit_material`). shadows: False or None when no light can be occluded (no
    shadow rays). lgrid: the area lights' grid scratch (`tracer.raystack.new_ray_stack`).
    soft_shadows: None (every light a point or a direction, one shadow ray each: Numba prunes the
    branch) or `tracer.soft_shadows.SoftShadows`, whose lights with mode > 0 are sampled by
    `area_light`. Returns (r, g, b, shadow rays traced).
    """
    opacity = mats[mat, M_OPACITY]
    spec_r = 0.0
    spec_g = 0.0
    spec_b = 0.0
    n_shadow = 0
    for li in range(lights.shape[0]):
        if soft_shadows is not None:
            if soft_shadows.mode[li] > 0:
                cr, cg, cb, s_r, s_g, s_b, n_sh = area_light(G, mats, lights, soft_shadows, li, px, py, pz, gx, gy, gz,
                                                             nx, ny, nz, vx, vy, vz, err, ks, n_exp, stack, lgrid)
                n_shadow += n_sh
                dr += ar * cr
                dg += ag * cg
                db += ab * cb
                spec_r += s_r
                spec_g += s_g
                spec_b += s_b
                continue
        if lights[li, L_KIND] == 0.0:
            lx, ly, lz = lights[li, L_POS + 0] - px, lights[li, L_POS + 1] - py, lights[li, L_POS + 2] - pz
            dist = math.sqrt(lx * lx + ly * ly + lz * lz)
            if dist == 0.0:
                continue
            lx, ly, lz = lx / dist, ly / dist, lz / dist
            fd = lights[li, L_FADE]
            k = 1.0 / (math.pi * (fd * fd + dist * dist))
            cr, cg, cb = lights[li, L_INTENSITY + 0] * k, lights[li, L_INTENSITY + 1] * k, lights[li, L_INTENSITY + 2] * k
            tmax = dist
        else:
            lx, ly, lz = -lights[li, L_DIR + 0], -lights[li, L_DIR + 1], -lights[li, L_DIR + 2]
            k = 1.0 / math.pi
            cr, cg, cb = lights[li, L_IRRADIANCE + 0] * k, lights[li, L_IRRADIANCE + 1] * k, lights[li, L_IRRADIANCE + 2] * k
            tmax = math.inf
        ndl = nx * lx + ny * ly + nz * lz
        if ndl <= NDL_MIN:
            continue
        if shadows is not None and shadows:
            side = 1.0 if gx * lx + gy * ly + gz * lz >= 0.0 else -1.0
            ox, oy, oz = offset_point(px, py, pz, gx, gy, gz, err, side)
            n_shadow += 1
            tr = shadow_transmittance(G, mats, ox, oy, oz, lx, ly, lz, tmax, stack)
            if tr <= 0.0:
                continue
            cr *= tr
            cg *= tr
            cb *= tr
        dr += ar * cr * ndl
        dg += ag * cg * ndl
        db += ab * cb * ndl
        if ks > 0.0:
            s = ks * blinn(nx, ny, nz, lx + vx, ly + vy, lz + vz, n_exp)
            spec_r += s * cr
            spec_g += s * cg
            spec_b += s * cb
    return (opacity * dr + spec_r, opacity * dg + spec_g, opacity * db + spec_b, n_shadow)


@njit(inline="always", **JIT)
def _two_sum(a, b):
    """a + b = s + e exactly (Knuth)."""
    s = a + b
    bb = s - a
    return s, (a - (s - bb)) + (b - bb)


@njit(inline="always", **JIT)
def _two_prod(a, b):
    """a * b = p + e exactly (Dekker's split; no FMA, which the kernels do not contract)."""
    p = a * b
    c = 134217729.0 * a
    ah = c - (c - a)
    al = a - ah
    c = 134217729.0 * b
    bh = c - (c - b)
    bl = b - bh
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


@njit(inline="always", **JIT)
def fresnel_dielectric(cos_i, eta):
    """Exact unpolarised Fresnel reflectance (pbrt-v4 FrDielectric, Mitsuba's special cases).

    cos_i is the incident cosine on the side the normal faces, eta = n_t / n_i across it; a negative
    cos_i means the ray arrives from the other side (eta is inverted, pbrt's convention); |cos_i| is
    clamped to 1 (a dot product of unit vectors can be 1 + 2e-16). Returns (F, cos_t), cos_t >= 0:
    F = 1 and cos_t = 0 beyond the critical angle (tested before cos_t is formed), F = 0 and
    cos_t = cos_i when index-matched (|eta - 1| < 1e-10), F = 1 at cos_i = 0 (grazing; never 0/0).
    """
    cos_i = min(max(cos_i, -1.0), 1.0)
    if cos_i < 0.0:
        cos_i = -cos_i
        eta = 1.0 / eta
    if abs(eta - 1.0) < 1e-10:
        return 0.0, cos_i
    # cos_t^2 = (eta^2 + cos_i^2 - 1) / eta^2, the numerator in double-double: near the critical angle
    # 1 - sin^2_t cancels (1e-8 from it, 1 - sin2_t in plain float64 left F 2e-12 off)
    a1, a2 = _two_prod(eta, eta)
    b1, b2 = _two_prod(cos_i, cos_i)
    s, e = _two_sum(a1, b1)
    num = (s - 1.0) + (e + a2 + b2)
    if num <= 0.0:
        return 1.0, 0.0                  # total internal reflection (sin^2_t >= 1)
    cos_t = math.sqrt(num) / eta
    if cos_i == 0.0:
        return 1.0, cos_t
    r_par = (eta * cos_i - cos_t) / (eta * cos_i + cos_t)
    r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t)
    return 0.5 * (r_par * r_par + r_perp * r_perp), cos_t


@njit(inline="always", **JIT)
def schlick(f0, f90, cos):
    c = 1.0 - min(max(cos, 0.0), 1.0)
    c2 = c * c
    return f0 + (f90 - f0) * (c2 * c2 * c)


@njit(inline="always", **JIT)
def reflect(dx, dy, dz, nx, ny, nz, gx, gy, gz):
    """Mirror direction about n; if it dips below the geometric surface, mirror about g instead
    (POV-Ray's reflection fix for interpolated normals)."""
    k = 2.0 * (dx * nx + dy * ny + dz * nz)
    rx, ry, rz = dx - k * nx, dy - k * ny, dz - k * nz
    if rx * gx + ry * gy + rz * gz < 0.0:
        k = 2.0 * (dx * gx + dy * gy + dz * gz)
        rx, ry, rz = dx - k * gx, dy - k * gy, dz - k * gz
    return normalize3(rx, ry, rz)


@njit(inline="always", **JIT)
def refract(dx, dy, dz, nx, ny, nz, eta, cos_i, cos_t):
    """Snell direction for incident d, normal n facing the incident side, eta = n_t / n_i."""
    k = cos_i / eta - cos_t
    return normalize3(dx / eta + k * nx, dy / eta + k * ny, dz / eta + k * nz)


@njit(inline="always", **JIT)
def transmitted_ray(dx, dy, dz, nx, ny, nz, eta, cos_i, cos_t, px, py, pz, gx, gy, gz, err):
    """The refracted ray (straight on when index-matched) and its origin, spawned on the side it leaves:
    (ox, oy, oz, tx, ty, tz)."""
    if abs(eta - 1.0) < 1e-10:
        tx, ty, tz = dx, dy, dz
    else:
        tx, ty, tz = refract(dx, dy, dz, nx, ny, nz, eta, cos_i, cos_t)
    side = 1.0 if tx * gx + ty * gy + tz * gz >= 0.0 else -1.0
    ox, oy, oz = offset_point(px, py, pz, gx, gy, gz, err, side)
    return ox, oy, oz, tx, ty, tz
