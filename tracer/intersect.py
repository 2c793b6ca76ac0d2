"""Ray-primitive intersection in object space, and the surface at a hit.

Rays arrive in the primitive's object space with an *unnormalised* direction
(the world direction times the inverse transform), so the parameter t means the
same in both spaces and hits of different objects compare directly.

Methods (docs/robustness.md, "Methods in detail" and "Sources"): Haines' perpendicular-distance discriminant and
q-form roots for spheres; the same stable forms for the cylinder side; the
Woop-Benthin-Wald watertight test for triangles; inclusive slab tests for boxes.
Hit points on analytic shapes are reprojected onto the surface (not o + t*d) so the error bound the
spawned-ray offset assumes holds; on a triangle the point is either the barycentric one or o + t d
(`point_on_ray`), whichever has the smaller error bound (`tracer.accel.surface`). Every routine
returns `INF` for a miss and never divides by zero or takes the root of a negative number.

Each `hit_*` returns (t, part): part tells `surface` which face, cap or side was hit.
"""

import math

import numpy as np
from numba import njit

from tracer.scene import BOX, CAPSULE, FRUSTUM, SPHERE
from tracer.vec import JIT

INF = np.inf
_EPS = 2.0 ** -53


def _gamma(n):
    """pbrt's gamma(n) = n eps / (1 - n eps): bound of the relative error of n rounded operations."""
    return n * _EPS / (1.0 - n * _EPS)


GAMMA2, GAMMA3, GAMMA4, GAMMA5 = _gamma(2), _gamma(3), _gamma(4), _gamma(5)


@njit(inline="always", **JIT)
def sphere_roots(ox, oy, oz, dx, dy, dz, r):
    """Both roots (t0 <= t1) of |o + t d| = r, or (INF, INF): Haines et al., RTG ch. 7."""
    a = dx * dx + dy * dy + dz * dz
    b = ox * dx + oy * dy + oz * dz            # half of the usual b
    s = b / a
    lx, ly, lz = ox - s * dx, oy - s * dy, oz - s * dz
    ll = math.sqrt(lx * lx + ly * ly + lz * lz)
    disc = a * (r - ll) * (r + ll)              # = b^2 - a c without cancellation
    if not disc >= 0.0:
        return INF, INF
    sq = math.sqrt(disc)
    q = -(b + math.copysign(sq, b))
    fo = math.sqrt(ox * ox + oy * oy + oz * oz)
    c = (fo - r) * (fo + r)
    if q == 0.0:
        t = -b / a
        return t, t
    t0 = q / a
    t1 = c / q
    if t0 > t1:
        t0, t1 = t1, t0
    return t0, t1


@njit(**JIT)
def hit_sphere(ox, oy, oz, dx, dy, dz, r, tmin, tmax):
    t0, t1 = sphere_roots(ox, oy, oz, dx, dy, dz, r)
    if t0 > tmin and t0 < tmax:
        return t0, 0
    if t1 > tmin and t1 < tmax:
        return t1, 0
    return INF, -1


@njit(**JIT)
def hit_box(ox, oy, oz, dx, dy, dz, hx, hy, hz, tmin, tmax):
    """Slab test against [-h, h]^3; part = axis of the near face (0..2) or 3 + axis of the far face."""
    o = (ox, oy, oz)
    d = (dx, dy, dz)
    h = (hx, hy, hz)
    t_near = -INF
    t_far = INF
    a_near = -1
    a_far = -1
    for i in range(3):
        if d[i] == 0.0:
            if o[i] < -h[i] or o[i] > h[i]:
                return INF, -1
            continue
        inv = 1.0 / d[i]
        t1 = (-h[i] - o[i]) * inv
        t2 = (h[i] - o[i]) * inv
        if t1 > t2:
            t1, t2 = t2, t1
        if t1 > t_near:
            t_near = t1
            a_near = i
        if t2 < t_far:
            t_far = t2
            a_far = i
    if t_near > t_far or a_near < 0:
        return INF, -1
    if t_near > tmin and t_near < tmax:
        return t_near, a_near
    if t_far > tmin and t_far < tmax:
        return t_far, 3 + a_far
    return INF, -1


@njit(inline="always", **JIT)
def _closer(t, part, tc, pc, tmin, tmax):
    if tc > tmin and tc < tmax and tc < t:
        return tc, pc
    return t, part


@njit(**JIT)
def hit_frustum(ox, oy, oz, dx, dy, dz, rb, rt, h, tmin, tmax):
    """Closed cone frustum about +Z: radius rb at z=-h, rt at z=+h. part 0 side, 1 bottom cap, 2 top cap."""
    k = (rt - rb) / (2.0 * h)
    m = 0.5 * (rt + rb)
    best = INF
    part = -1
    # side: x^2 + y^2 = (k z + m)^2, as A t^2 + 2 B t + C = 0
    ro = k * oz + m
    A = dx * dx + dy * dy - k * k * dz * dz
    B = ox * dx + oy * dy - k * dz * ro
    if k == 0.0:
        rho = math.sqrt(ox * ox + oy * oy)
        C = (rho - m) * (rho + m)
    else:
        C = ox * ox + oy * oy - ro * ro
    t0 = INF
    t1 = INF
    if A != 0.0:
        if k == 0.0:
            s = B / A
            lx, ly = ox - s * dx, oy - s * dy
            ll = math.sqrt(lx * lx + ly * ly)
            disc = A * (m - ll) * (m + ll)
        else:
            disc = B * B - A * C
        if disc >= 0.0:
            q = -(B + math.copysign(math.sqrt(disc), B))
            if q != 0.0:
                t0 = q / A
                t1 = C / q
            else:
                t0 = -B / A
                t1 = t0
    elif B != 0.0:
        t0 = -C / (2.0 * B)
    for tc in (t0, t1):
        if tc > tmin and tc < tmax and tc < best:
            z = oz + tc * dz
            if z >= -h and z <= h and k * z + m >= 0.0:
                best = tc
                part = 0
    # caps
    if dz != 0.0:
        for cap in range(2):
            zc = -h if cap == 0 else h
            rc = rb if cap == 0 else rt
            if rc > 0.0:
                tc = (zc - oz) / dz
                if tc > tmin and tc < tmax and tc < best:
                    x = ox + tc * dx
                    y = oy + tc * dy
                    if x * x + y * y <= rc * rc:
                        best = tc
                        part = 1 + cap
    return best, part


@njit(**JIT)
def hit_capsule(ox, oy, oz, dx, dy, dz, r, h, tmin, tmax):
    """Cylinder |z| <= h of radius r with hemispherical caps. part 0 side, 1 bottom cap, 2 top cap."""
    best = INF
    part = -1
    A = dx * dx + dy * dy
    if A > 0.0:
        B = ox * dx + oy * dy
        s = B / A
        lx, ly = ox - s * dx, oy - s * dy
        ll = math.sqrt(lx * lx + ly * ly)
        disc = A * (r - ll) * (r + ll)
        if disc >= 0.0:
            rho = math.sqrt(ox * ox + oy * oy)
            C = (rho - r) * (rho + r)
            q = -(B + math.copysign(math.sqrt(disc), B))
            if q != 0.0:
                roots = (q / A, C / q)
            else:
                roots = (-B / A, -B / A)
            for tc in roots:
                if tc > tmin and tc < tmax and tc < best:
                    z = oz + tc * dz
                    if z >= -h and z <= h:
                        best = tc
                        part = 0
    for cap in range(2):
        zc = -h if cap == 0 else h
        s0, s1 = sphere_roots(ox, oy, oz - zc, dx, dy, dz, r)
        for tc in (s0, s1):
            if tc > tmin and tc < tmax and tc < best:
                z = oz + tc * dz
                if (cap == 0 and z <= -h) or (cap == 1 and z >= h):
                    best = tc
                    part = 1 + cap
    return best, part


@njit(**JIT)
def hit_shape(kind, params, ox, oy, oz, dx, dy, dz, tmin, tmax):
    """Dispatch on the analytic shape kind (tracer.scene constants)."""
    if kind == SPHERE:
        return hit_sphere(ox, oy, oz, dx, dy, dz, params[0], tmin, tmax)
    if kind == BOX:
        return hit_box(ox, oy, oz, dx, dy, dz, params[0], params[1], params[2], tmin, tmax)
    if kind == FRUSTUM:
        return hit_frustum(ox, oy, oz, dx, dy, dz, params[0], params[1], params[2], tmin, tmax)
    if kind == CAPSULE:
        return hit_capsule(ox, oy, oz, dx, dy, dz, params[0], params[1], tmin, tmax)
    return INF, -1


@njit(**JIT)
def shape_surface(kind, params, ox, oy, oz, dx, dy, dz, t, part):
    """Object-space hit point (reprojected onto the surface) and outward normal (not unit)."""
    return shape_surface_of(kind, params[0], params[1], params[2], ox, oy, oz, dx, dy, dz, t, part)


@njit(inline="always", **JIT)
def shape_surface_of(kind, p0, p1, p2, ox, oy, oz, dx, dy, dz, t, part):
    """`shape_surface` with the shape's first three params (all any kind has) as numbers: inlined into
    `tracer.accel.surface`, which reads them by index, so a hit on a shape costs the integrator no
    call (whose argument copies and spills cost more than the arithmetic) and no array view."""
    px, py, pz = ox + t * dx, oy + t * dy, oz + t * dz
    if kind == SPHERE:
        r = p0
        n = math.sqrt(px * px + py * py + pz * pz)
        if n > 0.0:
            px, py, pz = px * r / n, py * r / n, pz * r / n
        return px, py, pz, px, py, pz
    if kind == BOX:
        axis = part % 3
        sgn = -1.0 if component(dx, dy, dz, axis) > 0.0 else 1.0
        if part >= 3:
            sgn = -sgn
        nx = sgn if axis == 0 else 0.0
        ny = sgn if axis == 1 else 0.0
        nz = sgn if axis == 2 else 0.0
        hx, hy, hz = p0, p1, p2
        px = sgn * hx if axis == 0 else min(max(px, -hx), hx)
        py = sgn * hy if axis == 1 else min(max(py, -hy), hy)
        pz = sgn * hz if axis == 2 else min(max(pz, -hz), hz)
        return px, py, pz, nx, ny, nz
    if kind == FRUSTUM:
        rb, rt, h = p0, p1, p2
        if part == 1:
            return px, py, -h, 0.0, 0.0, -1.0
        if part == 2:
            return px, py, h, 0.0, 0.0, 1.0
        k = (rt - rb) / (2.0 * h)
        rz = k * pz + 0.5 * (rt + rb)
        rho = math.sqrt(px * px + py * py)
        if rho > 0.0:
            px, py = px * rz / rho, py * rz / rho
            return px, py, pz, px, py, -k * rz
        return px, py, pz, 0.0, 0.0, (1.0 if k < 0.0 else -1.0)
    if kind == CAPSULE:
        r, h = p0, p1
        if part == 0:
            rho = math.sqrt(px * px + py * py)
            if rho > 0.0:
                px, py = px * r / rho, py * r / rho
            return px, py, pz, px, py, 0.0
        zc = -h if part == 1 else h
        qz = pz - zc
        n = math.sqrt(px * px + py * py + qz * qz)
        if n > 0.0:
            px, py, qz = px * r / n, py * r / n, qz * r / n
        return px, py, qz + zc, px, py, qz
    return px, py, pz, 0.0, 0.0, 1.0


@njit(inline="always", **JIT)
def component(x, y, z, k):
    """Component k (0, 1, 2) of (x, y, z), without a tuple indexed at run time."""
    return x if k == 0 else (y if k == 1 else z)


@njit(inline="always", **JIT)
def ray_shear(dx, dy, dz):
    """Per-ray constants of the watertight test: permutation (kx, ky, kz) and shear (Sx, Sy, Sz)."""
    ax, ay, az = abs(dx), abs(dy), abs(dz)
    if ax >= ay and ax >= az:
        kz = 0
    elif ay >= az:
        kz = 1
    else:
        kz = 2
    kx = (kz + 1) % 3
    ky = (kx + 1) % 3
    dk = component(dx, dy, dz, kz)
    if dk < 0.0:
        kx, ky = ky, kx
    return kx, ky, kz, component(dx, dy, dz, kx) / dk, component(dx, dy, dz, ky) / dk, 1.0 / dk


@njit(**JIT)
def hit_triangle(ox, oy, oz, kx, ky, kz, sx, sy, sz, v, tmin, tmax):
    """`watertight_bounded` on the (3,3) vertices v: (t, b1, b2)."""
    t, b1, b2, _ = watertight_bounded(ox, oy, oz, kx, ky, kz, sx, sy, sz, v[0, 0], v[0, 1], v[0, 2], v[1, 0],
                                      v[1, 1], v[1, 2], v[2, 0], v[2, 1], v[2, 2], tmin, tmax)
    return t, b1, b2


@njit(inline="always", **JIT)
def watertight_bounded(ox, oy, oz, kx, ky, kz, sx, sy, sz, p0x, p0y, p0z, p1x, p1y, p1z, p2x, p2y, p2z, tmin, tmax):
    """Watertight ray-triangle test (Woop, Benthin, Wald 2013) on vertices p0, p1, p2, with the ray's
    `ray_shear` constants, and its error bound: (t, b1, b2, delta_t), b1 and b2 the barycentrics of
    vertices 1 and 2 (vertex 0 has 1 - b1 - b2), delta_t >= |t - exact t|; t = delta_t = INF for a
    miss. The one implementation: the kernel's triangle rows (`tracer.accel.hit_triangle_row`) and
    `hit_triangle` both call it.

    A hit is accepted only if t is conservatively positive: t > deltaT, pbrt-v4's bound on the
    rounding error of t (t is the barycentric mean of the vertices' sheared z, so far or long
    triangles carry an absolute error proportional to their extent; without the bound a ray spawned
    off a needle triangle 1e7 long re-hit it at t = 1e-3). The bound grows with the vertices' distance
    from the ray's origin *along* the ray and with how thin the triangle is, not with its size across
    the ray, so `point_on_ray` can place a hit on a huge triangle from it (docs/robustness.md).
    """
    okx, oky, okz = component(ox, oy, oz, kx), component(ox, oy, oz, ky), component(ox, oy, oz, kz)
    return watertight_sheared(component(p0x, p0y, p0z, kx) - okx, component(p0x, p0y, p0z, ky) - oky,
                              component(p0x, p0y, p0z, kz) - okz, component(p1x, p1y, p1z, kx) - okx,
                              component(p1x, p1y, p1z, ky) - oky, component(p1x, p1y, p1z, kz) - okz,
                              component(p2x, p2y, p2z, kx) - okx, component(p2x, p2y, p2z, ky) - oky,
                              component(p2x, p2y, p2z, kz) - okz, sx, sy, sz, tmin, tmax)


@njit(inline="always", **JIT)
def watertight_sheared(a0, a1, a2, b0, b1, b2, c0, c1, c2, sx, sy, sz, tmin, tmax):
    """The rest of `watertight_bounded`, from the vertices relative to the ray's origin with their axes
    permuted to (kx, ky, kz): a = p0 - o, b = p1 - o, c = p2 - o. Callers gather those as suits
    their storage (`tracer.accel.hit_triangle_row` loads them by column) and get the same bits."""
    ax, ay = a0 - sx * a2, a1 - sy * a2
    bx, by = b0 - sx * b2, b1 - sy * b2
    cx, cy = c0 - sx * c2, c1 - sy * c2
    u = cx * by - cy * bx
    w1 = ax * cy - ay * cx
    w2 = bx * ay - by * ax
    if (u < 0.0 or w1 < 0.0 or w2 < 0.0) and (u > 0.0 or w1 > 0.0 or w2 > 0.0):
        return INF, 0.0, 0.0, INF
    det = u + w1 + w2
    if det == 0.0:
        return INF, 0.0, 0.0, INF
    tt = (u * a2 + w1 * b2 + w2 * c2) * sz
    t = tt / det
    if not (t > tmin and t < tmax):
        return INF, 0.0, 0.0, INF
    # t must exceed its own error bound (pbrt-v4 IntersectTriangle, §6.8.7). pbrt bounds the error
    # of the sheared x, y with the *scaled* z, which assumes |d| ~ 1; object-space directions here are
    # unnormalised (1e-38 ... 1e38 under instance scales), so x and y take the unscaled z
    max_zr = max(abs(a2), abs(b2), abs(c2))
    max_z = max_zr * abs(sz)
    max_x = max(abs(ax), abs(bx), abs(cx))
    max_y = max(abs(ay), abs(by), abs(cy))
    delta_z = GAMMA3 * max_z
    delta_x = GAMMA5 * (max_x + max_zr)
    delta_y = GAMMA5 * (max_y + max_zr)
    delta_e = 2.0 * (GAMMA2 * max_x * max_y + delta_y * max_x + delta_x * max_y)
    max_e = max(abs(u), abs(w1), abs(w2))
    delta_t = 3.0 * (GAMMA3 * max_e * max_z + delta_e * max_z + delta_z * max_e) / abs(det)
    if not t > delta_t:
        return INF, 0.0, 0.0, INF
    return t, w1 / det, w2 / det, delta_t


@njit(inline="always", **JIT)
def point_on_ray(ox, oy, oz, dx, dy, dz, t, delta_t):
    """The hit o + t d and its error scale (ex, ey, ez): the point is within GAMMA4 * e of the exact
    hit, per axis (gamma(2) (|o| + |t d|) for the sum, |d| delta_t for t, delta_t the bound
    `watertight_bounded` returned with t). The scale follows the ray, not the vertices: on a
    triangle far larger than the distance to its hit, it is far smaller than the barycentric
    point's. e = INF for delta_t = INF (no bound known)."""
    px, py, pz = ox + t * dx, oy + t * dy, oz + t * dz
    if delta_t == INF:
        return px, py, pz, INF, INF, INF
    k = delta_t / GAMMA4
    return (px, py, pz, abs(ox) + abs(t * dx) + abs(dx) * k, abs(oy) + abs(t * dy) + abs(dy) * k,
            abs(oz) + abs(t * dz) + abs(dz) * k)
