"""What does numerical robustness cost? Trace time of the production kernel against a naive variant of
the very same kernel, on the demo scene and on a mesh scene, in one process on one machine.

    .venv/bin/python benchmarks/robustness_cost.py [--repeats 7] [--res 640 480] [--spp 1]

The naive variant is built here, not in the tracer: the kernel modules' source is compiled a second
time into private modules (no on-disk cache) in which the robust primitives are replaced by the
textbook ones, so the production kernel is untouched and the two differ only in these methods:

| robust (tracer)                                            | naive (here)                                  |
|------------------------------------------------------------|-----------------------------------------------|
| Haines discriminant + q-form sphere roots                  | b^2 - 4ac and (-b +- sqrt)/2a                 |
| watertight triangles (shear, edge functions, pbrt deltaT)  | Moller-Trumbore                               |
| conservative, NaN-safe BVH slab (1 + 2 gamma(3), plane skip)| plain min/max slab                            |
| spawn offset 2^-43 x the point's error scale               | fixed epsilon 1e-4 along the normal           |
| Fresnel cos_t in double-double                              | cos_t = sqrt(1 - sin^2) in float64            |

Prints a markdown table (medians over the repeats) and the machine it ran on.
"""

from __future__ import annotations

import argparse
import importlib
import math
import statistics
import sys
import time
import types
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numba  # noqa: E402  (before colour-science, per the project rule)
from numba import njit

from tracer.borrow import f32_bits  # noqa: E402

_NAIVE_JIT = dict(cache=False, error_model="numpy", nogil=True)
INF = np.inf
NAIVE_EPSILON = 1e-4


# -- the textbook primitives ---------------------------------------------------------------------

@njit(inline="always", **_NAIVE_JIT)
def naive_sphere_roots(ox, oy, oz, dx, dy, dz, r):
    a = dx * dx + dy * dy + dz * dz
    b = 2.0 * (ox * dx + oy * dy + oz * dz)
    c = ox * ox + oy * oy + oz * oz - r * r
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return INF, INF
    sq = math.sqrt(disc)
    return (-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)


@njit(inline="always", **_NAIVE_JIT)
def naive_ray_shear(dx, dy, dz):
    """Moller-Trumbore needs the direction itself: pass it through the shear's slots."""
    return 0, 1, 2, dx, dy, dz


@njit(inline="always", **_NAIVE_JIT)
def naive_hit_triangle(v, tri, ox, oy, oz, kx, ky, kz, dx, dy, dz, tmin, tmax):
    """Moller-Trumbore (1997), float64, on row `tri` of v (T, 9); (t, b1, b2) like the watertight test."""
    e1x, e1y, e1z = v[tri, 3] - v[tri, 0], v[tri, 4] - v[tri, 1], v[tri, 5] - v[tri, 2]
    e2x, e2y, e2z = v[tri, 6] - v[tri, 0], v[tri, 7] - v[tri, 1], v[tri, 8] - v[tri, 2]
    px, py, pz = dy * e2z - dz * e2y, dz * e2x - dx * e2z, dx * e2y - dy * e2x
    det = e1x * px + e1y * py + e1z * pz
    if det == 0.0:
        return INF, 0.0, 0.0
    inv = 1.0 / det
    sx, sy, sz = ox - v[tri, 0], oy - v[tri, 1], oz - v[tri, 2]
    u = (sx * px + sy * py + sz * pz) * inv
    if u < 0.0 or u > 1.0:
        return INF, 0.0, 0.0
    qx, qy, qz = sy * e1z - sz * e1y, sz * e1x - sx * e1z, sx * e1y - sy * e1x
    w = (dx * qx + dy * qy + dz * qz) * inv
    if w < 0.0 or u + w > 1.0:
        return INF, 0.0, 0.0
    t = (e2x * qx + e2y * qy + e2z * qz) * inv
    if not (t > tmin and t < tmax):
        return INF, 0.0, 0.0
    return t, u, w


@njit(inline="always", **_NAIVE_JIT)
def naive_node_entry(nodes, i, ox, oy, oz, ix, iy, iz, tmax):
    """The plain min/max slab test on the kernel's node table (float32 bounds as bits)."""
    tn = 0.0
    tf = tmax
    t1 = (f32_bits(nodes[i, 0]) - ox) * ix
    t2 = (f32_bits(nodes[i, 3]) - ox) * ix
    tn = max(tn, min(t1, t2))
    tf = min(tf, max(t1, t2))
    t1 = (f32_bits(nodes[i, 1]) - oy) * iy
    t2 = (f32_bits(nodes[i, 4]) - oy) * iy
    tn = max(tn, min(t1, t2))
    tf = min(tf, max(t1, t2))
    t1 = (f32_bits(nodes[i, 2]) - oz) * iz
    t2 = (f32_bits(nodes[i, 5]) - oz) * iz
    tn = max(tn, min(t1, t2))
    tf = min(tf, max(t1, t2))
    if tn <= tf:
        return tn
    return INF


@njit(inline="always", **_NAIVE_JIT)
def naive_offset_point(px, py, pz, gx, gy, gz, err, side):
    s = side * NAIVE_EPSILON
    return px + s * gx, py + s * gy, pz + s * gz


@njit(inline="always", **_NAIVE_JIT)
def naive_fresnel_dielectric(cos_i, eta):
    cos_i = min(max(cos_i, 0.0), 1.0)
    if abs(eta - 1.0) < 1e-10:
        return 0.0, cos_i
    sin2_t = (1.0 - cos_i * cos_i) / (eta * eta)
    if sin2_t >= 1.0:
        return 1.0, 0.0
    cos_t = math.sqrt(1.0 - sin2_t)
    if cos_i == 0.0:
        return 1.0, cos_t
    r_par = (eta * cos_i - cos_t) / (eta * cos_i + cos_t)
    r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t)
    return 0.5 * (r_par * r_par + r_perp * r_perp), cos_t


# -- the naive kernel: the tracer's source, compiled again with the textbook primitives ---------

def _copy(name: str, patches: dict) -> types.ModuleType:
    """A private copy of tracer.<name> (no on-disk cache), with `patches` overriding its globals
    before anything in it is compiled."""
    src = (ROOT / "tracer" / f"{name}.py").read_text()
    src = src.replace("**JIT", "**_NAIVE_JIT").replace("cache=True", "cache=False")
    mod = types.ModuleType(f"naive_{name}")
    mod.__dict__["_NAIVE_JIT"] = _NAIVE_JIT
    exec(compile(src, f"<naive tracer/{name}.py>", "exec"), mod.__dict__)
    mod.__dict__.update(patches)
    return mod


def naive_kernel():
    """The kernel's modules compiled again, their robust primitives replaced by the naive ones."""
    intersect = _copy("intersect", {"sphere_roots": naive_sphere_roots})
    accel = _copy("accel", {"hit_sphere": intersect.hit_sphere, "hit_box": intersect.hit_box,
                            "hit_frustum": intersect.hit_frustum, "hit_capsule": intersect.hit_capsule,
                            "shape_surface": intersect.shape_surface, "ray_shear": naive_ray_shear,
                            "hit_triangle_row": naive_hit_triangle, "node_entry": naive_node_entry,
                            "offset_point": naive_offset_point})
    shade = _copy("shade", {"shadow_transmittance": accel.shadow_transmittance,
                            "offset_point": naive_offset_point, "fresnel_dielectric": naive_fresnel_dielectric})
    scatter = _copy("scatter", {"offset_point": naive_offset_point, "fresnel_dielectric": naive_fresnel_dielectric,
                                "reflect": shade.reflect, "schlick": shade.schlick,
                                "transmitted_ray": shade.transmitted_ray})
    kernel = _copy("kernel", {"closest_hit": accel.closest_hit, "surface": accel.surface,
                              "local_shading": shade.local_shading, "scatter": scatter.scatter})
    # render_tiles, stratified_tile, adaptive_tile and trace_samples are looked up from the copy's own globals
    return kernel


# -- scenes ------------------------------------------------------------------------------------------

def demo_scene(w, h, spp):
    from usd_io import load_scene
    return load_scene(ROOT / "scenes" / "whitted.usda", width=w, height=h, spp=spp).scene


def mesh_scene(w, h, spp):
    """A 57,360-triangle UV sphere and a 20,480-triangle icosphere (glass) on a mesh floor, with a
    mirror ball, a point and a distant light: triangle-bound tracing with reflection and refraction."""
    sys.path.insert(0, str(ROOT / "tests" / "hard_cases"))
    from test_hc_properties import icosphere
    from test_hc_triangle import uv_sphere
    from tracer import scene as S
    from tracer.builder import SceneBuilder, look_at_camera, scale, translate
    b = SceneBuilder()
    floor = b.material("floor", diffuse=(0.6, 0.55, 0.5), roughness=0.6)
    red = b.material("red", diffuse=(0.7, 0.15, 0.1), roughness=0.3)
    glass = b.material("glass", diffuse=(0, 0, 0), opacity=0.0, roughness=0.0, ior=1.5)
    mirror = b.material("mirror", diffuse=(0.9, 0.9, 0.9), metallic=1.0, roughness=0.0)
    n = 40
    g = np.linspace(-10, 10, n + 1)
    xs, zs = np.meshgrid(g, g)
    pts = np.column_stack([xs.ravel(), np.zeros(xs.size), zs.ravel()])
    idx = np.arange(xs.size).reshape(n + 1, n + 1)
    quads = np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], -1).reshape(-1, 4)
    b.mesh(pts, np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]]), floor, name="/floor")
    p, t = uv_sphere(240, 120, 1.0, (1.0, 1.0), np.random.default_rng(80))
    b.mesh(p, t, red, xform=translate((-1.3, 1.0, 0.0)), name="/uvsphere")
    p, t = icosphere(5)
    b.mesh(p, t, glass, xform=translate((1.2, 1.0, 0.8)) @ scale(0.9), name="/icosphere")
    b.sphere((0.3, 0.6, -2.0), 0.6, mirror, "/mirror")
    b.point_light((-3, 6, 4), (300, 300, 300), fade_distance=1e-3)
    b.distant_light((0.3, -1.0, -0.4), (1.5, 1.5, 1.5))
    cam = look_at_camera((0.0, 2.5, 6.5), (0.0, 0.9, 0.0), focal_length=3.5, h_aperture=3.6, v_aperture=2.7)
    return b.build(cam, S.Settings(w, h, spp, 5))


# -- measurement -------------------------------------------------------------------------------------

def _runner(kernel_mod, packed, scene, depth):
    """A function that traces the whole image once with `kernel_mod` (one call over every tile, one
    thread) and returns (seconds, rays)."""
    from tracer.effects import analyse, kernel_args
    from tracer.pack import camera_media
    from tracer.records import kernel_records
    media = camera_media(packed, scene)
    fx = kernel_args(scene, packed, analyse(scene))
    records = kernel_records(packed)
    s = scene.settings
    image = np.zeros((s.height, s.width, 3))
    n_tiles = kernel_mod.tile_count(s.width, 0, s.height)
    counters = np.zeros((n_tiles, kernel_mod.N_COUNTERS), dtype=np.int64)

    def run():
        counters[:] = 0
        t0 = time.perf_counter()
        kernel_mod.render_tiles(*records, media, *fx, s.width, s.height, s.samples_per_axis, depth, 0, s.height,
                                0, n_tiles, image, counters, np.zeros(1, dtype=np.int64))
        seconds = time.perf_counter() - t0
        c = counters.sum(axis=0)
        return seconds, int(c[kernel_mod.C_CAMERA] + c[kernel_mod.C_SECONDARY] + c[kernel_mod.C_SHADOW])
    return run


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--res", nargs=2, type=int, default=(640, 480))
    ap.add_argument("--spp", type=int, default=1)
    a = ap.parse_args()

    import platform

    from ci.regress import machine as cpu
    from tracer import kernel as robust
    from tracer.effects import analyse
    from tracer.pack import pack

    naive = naive_kernel()
    w, h = a.res
    print(f"machine: {cpu()}, Python {platform.python_version()}, numba {numba.__version__}, one thread")
    print(f"{w}x{h}, spp {a.spp}; medians of {a.repeats} interleaved runs after one warm-up; same process\n")
    print("| scene | triangles | robust trace s | robust M rays/s | naive trace s | naive M rays/s | "
          "robust / naive |")
    print("|---|---|---|---|---|---|---|")
    for name, make in (("demo (scenes/whitted.usda)", demo_scene), ("mesh scene", mesh_scene)):
        scene = make(w, h, a.spp)
        packed = pack(scene)
        depth = analyse(scene).depth
        run_robust = _runner(robust, packed, scene, depth)
        run_naive = _runner(naive, packed, scene, depth)
        run_robust(), run_naive()                     # compile (or load) and warm up
        robust_runs, naive_runs = [], []
        for _ in range(a.repeats):                    # interleaved, so drifts of the machine hit both
            robust_runs.append(run_robust())
            naive_runs.append(run_naive())
        rt, rr = statistics.median(t for t, _ in robust_runs), robust_runs[0][1]
        nt, nr = statistics.median(t for t, _ in naive_runs), naive_runs[0][1]
        print(f"| {name} | {len(packed.tri_v):,} | {rt:.3f} | {rr / rt / 1e6:.2f} | {nt:.3f} | "
              f"{nr / nt / 1e6:.2f} | {rt / nt:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
