"""Every speed figure of the README's Speed section, in one run, with the machine it ran on.

    .venv/bin/python benchmarks/speed.py [--repeats 3] [--only demo,suite,triangles,threads,compile]
                                         [--scenes NAME ...] [--json out.json]

Sections (each prints a markdown table; medians over --repeats, POV-Ray run in the same process):
  demo       the demo scene at 640x480, 1 and 16 spp, on 1 and 2 threads: Whitted's trace time
             against POV-Ray's own "Trace Time" at the same samples and threads
  suite      every scene of scenes/manifest.toml at its manifest settings, 2 threads: the ratio
             Whitted trace / POV-Ray trace, and its median over the suite
  triangles  a height field (camera 35 degrees down, one distant light, angle 0) of 20 k, 200 k and
             2 M triangles: camera rays and one shadow ray per hit, one thread, rays per second
             against Embree 4 (`embreex`, the optional `bench` extra) on the same rays; the BVH
             build rate (pack: BVH build plus the kernel's records) and the trace-time growth per
             10x triangles
  threads    two threads against one on the demo and on the 2 M-triangle field (the frame's trace, in
             wall and in thread CPU seconds, and how long the threads wait at its start and end)
  compile    a cold Numba cache compiling every kernel the suite needs (one fresh process), and the
             wall time of a warm `whitted render` of a 64x48 frame
Ratios are what to read on a shared machine: both renderers meet the same load in one run.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numba  # noqa: E402  (before colour-science, the project's rule)
import numpy as np  # noqa: E402


def machine() -> str:
    from ci.regress import machine as cpu
    import platform
    return f"{cpu()}, Python {platform.python_version()}, numba {numba.__version__}"


def median_trace(scene, repeats: int, threads: int) -> tuple[float, object]:
    """Median Whitted trace seconds over `repeats` renders (after one warm-up) on `threads` threads."""
    from tracer.render import render
    numba.set_num_threads(threads)
    try:
        render(scene)
        runs = [render(scene) for _ in range(repeats)]
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return statistics.median(r.stats.trace_seconds for r in runs), runs[0]


def median_pov(scene, repeats: int, threads: int) -> float:
    from pov_export.povray import render_povray
    traces = [render_povray(scene, threads=threads).trace_seconds for _ in range(repeats)]
    traces = [t for t in traces if t is not None]
    return statistics.median(traces) if traces else float("nan")


def section_demo(a, out: dict) -> None:
    from usd_io import load_scene
    print("\n## Demo (scenes/whitted.usda, 640x480)\n")
    print("| spp | threads | Whitted trace s | POV-Ray trace s | Whitted / POV-Ray | M rays/s |")
    print("|---|---|---|---|---|---|")
    rows = []
    for spp in (1, 16):
        scene = load_scene(ROOT / "scenes" / "whitted.usda", width=640, height=480, spp=spp).scene
        for threads in (1, 2):
            w, res = median_trace(scene, a.repeats, threads)
            p = median_pov(scene, a.repeats, threads)
            rows.append(dict(spp=spp, threads=threads, whitted=w, povray=p, ratio=w / p, rays=res.stats.rays))
            print(f"| {spp} | {threads} | {w:.3f} | {p:.3f} | {w / p:.2f} | {res.stats.rays / w / 1e6:.2f} |",
                  flush=True)
    out["demo"] = rows


def section_suite(a, out: dict) -> None:
    from ci.manifest import load_manifest
    from ci.suite import load_case_scene
    cases = load_manifest(ROOT / "scenes" / "manifest.toml")
    if a.scenes:
        cases = [c for c in cases if c.name in a.scenes]
    print("\n## Suite (each scene at its manifest settings, 2 threads)\n")
    print("| scene | size | spp | Whitted trace s | POV-Ray trace s | Whitted / POV-Ray |")
    print("|---|---|---|---|---|---|")
    rows = []
    for case in cases:
        scene = load_case_scene(case).scene
        w, _ = median_trace(scene, a.repeats, 2)
        p = median_pov(scene, a.repeats, 2)
        s = case.settings
        rows.append(dict(scene=case.name, whitted=w, povray=p, ratio=w / p))
        print(f"| {case.name} | {s['width']}x{s['height']} | {s['spp']} | {w:.3f} | {p:.3f} | {w / p:.2f} |",
              flush=True)
    ratios = [r["ratio"] for r in rows if np.isfinite(r["ratio"])]
    worst = max(rows, key=lambda r: r["ratio"])
    print(f"\nsuite median Whitted / POV-Ray: **{statistics.median(ratios):.2f}**; slowest relative: "
          f"{worst['scene']} {worst['ratio']:.2f}")
    out["suite"] = dict(rows=rows, median=statistics.median(ratios), worst=worst)


# -- the triangle benchmark ---------------------------------------------------------------------

def height_field(n: int):
    """An n x n grid of quads (2 n^2 triangles) over [-1, 1]^2, heights a smooth bumpy function."""
    x = np.linspace(-1.0, 1.0, n + 1)
    X, Y = np.meshgrid(x, x, indexing="ij")
    Z = 0.08 * np.sin(7.0 * X) * np.cos(5.0 * Y) + 0.03 * np.sin(23.0 * X + 11.0 * Y)
    points = np.stack([X, Z, Y], axis=-1).reshape(-1, 3)      # y up
    i = np.arange(n)
    a = (i[:, None] * (n + 1) + i[None, :]).ravel()
    tris = np.concatenate([np.stack([a, a + n + 1, a + 1], 1), np.stack([a + 1, a + n + 1, a + n + 2], 1)])
    return points, tris


def field_scene(n: int, width: int = 640, height: int = 480):
    from tracer.builder import SceneBuilder, look_at_camera
    from tracer.scene import Settings
    b = SceneBuilder()
    m = b.material("ground", diffuse=(0.6, 0.6, 0.6))
    points, tris = height_field(n)
    b.mesh(points, tris, m, name="/Field")
    b.distant_light((0.3, -0.8, 0.5), radiance=(1, 1, 1))
    eye = np.array([0.0, 1.2 * np.tan(np.radians(35.0)) * 1.0 + 0.4, 1.7])
    target = eye + np.array([0.0, -np.sin(np.radians(35.0)), -np.cos(np.radians(35.0))])
    cam = look_at_camera(eye, target, focal_length=1.0, h_aperture=1.2, v_aperture=0.9)
    return b.build(cam, Settings(width, height, 1, 0)), points, tris


def camera_rays(scene):
    """(origins, directions) of the scene's camera rays, one per pixel centre, as the kernel makes them."""
    s, c = scene.settings, scene.camera
    x0 = (np.arange(s.width) + 0.5) / s.width - 0.5
    y0 = 0.5 - (np.arange(s.height) + 0.5) / s.height
    sx = (c.h_offset + x0 * c.h_aperture)[None, :, None]
    sy = (c.v_offset + y0 * c.v_aperture)[:, None, None]
    d = c.forward * c.focal_length + c.right * sx + c.up * sy
    d = (d / np.linalg.norm(d, axis=-1, keepdims=True)).reshape(-1, 3)
    return np.ascontiguousarray(np.broadcast_to(c.eye, d.shape)), np.ascontiguousarray(d)


def section_triangles(a, out: dict) -> None:
    from tracer.accel import closest_hits, occlusions
    from tracer.pack import pack
    from tracer.records import kernel_records
    try:
        from embreex import rtcore_scene as rtcs
        from embreex.mesh_construction import TriangleMesh
    except ImportError:
        rtcs = None
        print("\n(embreex not installed: `pip install -e '.[bench]'` for the Embree columns)")
    print("\n## Triangles (height field, camera 35 degrees down, one thread; M rays/s)\n")
    print("| triangles | pack s | build M tri/s | Whitted primary | Embree primary | ratio | "
          "Whitted shadow | Embree shadow | ratio |")
    print("|---|---|---|---|---|---|---|---|---|")
    rows = []
    light = -np.array([0.3, -0.8, 0.5]) / np.linalg.norm([0.3, -0.8, 0.5])
    kernel_records(pack(field_scene(4)[0]))       # compile or load the builder first: time builds only
    for n in a.field_sizes:
        scene, points, tris = field_scene(n)
        t0 = time.perf_counter()
        P = pack(scene)
        R = kernel_records(P)
        t_pack = time.perf_counter() - t0
        o, d = camera_rays(scene)
        closest_hits(R.geometry, o[:8], d[:8], 0.0, np.inf)
        ts = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            t, obj, *_ = closest_hits(R.geometry, o, d, 0.0, np.inf)
            ts.append(time.perf_counter() - t0)
        w_primary = len(o) / statistics.median(ts)
        hit = obj >= 0
        so = o[hit] + t[hit, None] * d[hit] + 1e-6 * light        # shadow rays from the hit points
        sd = np.ascontiguousarray(np.broadcast_to(light, so.shape))
        tmax = np.full(len(so), np.inf)
        occlusions(R.geometry, R.mats, so[:8], sd[:8], tmax[:8])
        ts = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            occlusions(R.geometry, R.mats, so, sd, tmax)
            ts.append(time.perf_counter() - t0)
        w_shadow = len(so) / statistics.median(ts)
        row = dict(triangles=len(tris), pack_seconds=t_pack, build_rate=len(tris) / t_pack,
                   whitted_primary=w_primary, whitted_shadow=w_shadow, primary_seconds=len(o) / w_primary)
        if rtcs is not None:
            es = rtcs.EmbreeScene()
            TriangleMesh(es, points.astype(np.float32), tris.astype(np.int32))
            o32, d32 = o.astype(np.float32), d.astype(np.float32)
            es.run(o32[:8], d32[:8])
            ts = []
            for _ in range(a.repeats):
                t0 = time.perf_counter()
                es.run(o32, d32)
                ts.append(time.perf_counter() - t0)
            row["embree_primary"] = len(o) / statistics.median(ts)
            so32, sd32 = so.astype(np.float32), sd.astype(np.float32)
            ts = []
            for _ in range(a.repeats):
                t0 = time.perf_counter()
                es.run(so32, sd32, query="OCCLUDED")
                ts.append(time.perf_counter() - t0)
            row["embree_shadow"] = len(so) / statistics.median(ts)
        rows.append(row)
        e_p, e_s = row.get("embree_primary", np.nan), row.get("embree_shadow", np.nan)
        print(f"| {len(tris):,} | {t_pack:.2f} | {len(tris) / t_pack / 1e6:.2f} | {w_primary / 1e6:.2f} | "
              f"{e_p / 1e6:.2f} | {w_primary / e_p:.2f} | {w_shadow / 1e6:.2f} | {e_s / 1e6:.2f} | "
              f"{w_shadow / e_s:.2f} |", flush=True)
    if len(rows) > 1:
        growth = (rows[-1]["primary_seconds"] / rows[0]["primary_seconds"]) ** (
            1.0 / np.log10(rows[-1]["triangles"] / rows[0]["triangles"]))
        print(f"\nprimary trace time grows {growth:.2f}x per 10x triangles")
        out["triangle_growth_per_10x"] = growth
    out["triangles"] = rows


def frame_runs(scene, repeats: int, threads: int) -> list[tuple[float, list]]:
    """(trace seconds, `tracer.render.run_kernel`'s timeline) of `repeats` renders (after one warm-up) on
    `threads` threads."""
    from tracer.render import render
    numba.set_num_threads(threads)
    try:
        runs = []
        for _ in range(repeats + 1):
            timeline = []
            runs.append((render(scene, timeline=timeline).stats.trace_seconds, timeline))
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    return runs[1:]


def waits(wall: float, timeline: list, threads: int) -> tuple[float, float, float]:
    """(busiest thread's CPU seconds, latest first batch start, longest wait after a thread's last
    batch) of one frame's timeline."""
    cpu = max(sum(b.cpu for b in timeline if b.worker == w) for w in range(threads))
    start = max(min(b.start for b in timeline if b.worker == w) for w in range(threads))
    idle = max(wall - max(b.end for b in timeline if b.worker == w) for w in range(threads))
    return cpu, start, idle


def section_threads(a, out: dict) -> None:
    from usd_io import load_scene
    print("\n## Thread scaling (trace time 1 thread / 2 threads; CPU: one thread's CPU seconds / the busiest "
          "of two's, which other processes on the machine do not shorten)\n")
    print("| scene | 1 thread s | 2 threads s | speed-up | CPU 1 thread s | busiest of 2, CPU s | CPU speed-up "
          "| 2 threads: last start ms | longest end wait ms |")
    print("|---|---|---|---|---|---|---|---|---|")
    demo = load_scene(ROOT / "scenes" / "whitted.usda", width=640, height=480, spp=4).scene
    field = field_scene(a.field_sizes[-1])[0]
    rows = []
    for name, scene in (("demo 640x480 4 spp", demo), (f"field {2 * a.field_sizes[-1] ** 2:,} triangles", field)):
        fig = {}
        for threads in (1, 2):
            runs = frame_runs(scene, a.repeats, threads)
            fig[threads] = [statistics.median(x) for x in zip(*(waits(w, tl, threads) for w, tl in runs))]
            fig[threads].insert(0, statistics.median(w for w, _ in runs))
        (t1, c1, *_), (t2, c2, start, idle) = fig[1], fig[2]
        rows.append(dict(scene=name, one=t1, two=t2, speedup=t1 / t2, cpu_one=c1, cpu_two=c2, cpu_speedup=c1 / c2,
                         last_start=start, end_wait=idle))
        print(f"| {name} | {t1:.3f} | {t2:.3f} | {t1 / t2:.2f} | {c1:.3f} | {c2:.3f} | {c1 / c2:.2f} | "
              f"{1e3 * start:.1f} | {1e3 * idle:.1f} |", flush=True)
    out["threads"] = rows


_COMPILE_ALL = """
import sys, time
import numba
from ci.manifest import load_manifest
from ci.suite import load_case_scene
from tracer.effects import analyse
from tracer.render import compile_kernel
t0 = time.perf_counter()
seen = set()
for case in load_manifest(sys.argv[1]):
    scene = load_case_scene(case).scene
    compile_kernel(scene)
    seen.add(analyse(scene).signature)
print(len(seen), time.perf_counter() - t0)
"""


def section_compile(a, out: dict) -> None:
    print("\n## Compiling and starting\n")
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "numba"), PYTHONPATH=str(ROOT))
        # bytecode cached, as an installed package has it: without, every process compiles the modules
        # whose .pyc is missing or stale from source (0.1-0.2 s of a warm start; benchmarks/start_up.py)
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        t0 = time.perf_counter()
        res = subprocess.run([sys.executable, "-c", _COMPILE_ALL, str(ROOT / "scenes" / "manifest.toml")],
                             env=env, capture_output=True, text=True, check=True, cwd=str(ROOT))
        wall = time.perf_counter() - t0
        kinds, seconds = res.stdout.split()[-2:]
        exe = Path(sys.executable).with_name("whitted")
        cmd = [str(exe) if exe.exists() else sys.executable] + ([] if exe.exists() else ["-m", "whitted.cli"])
        frame = Path(tmp) / "f.exr"
        cmd += ["render", str(ROOT / "scenes" / "whitted.usda"), "-o", str(frame), "--res", "64", "48", "-q"]
        subprocess.run(cmd, env=env, check=True, capture_output=True)          # warm the cache for this one
        warm = []
        for _ in range(max(3, a.repeats)):
            t0 = time.perf_counter()
            subprocess.run(cmd, env=env, check=True, capture_output=True)
            warm.append(time.perf_counter() - t0)
    print("| | seconds |\n|---|---|")
    print(f"| cold cache: every kernel the suite needs ({kinds} effect sets), compile and load, one process "
          f"| {float(seconds):.1f} (process {wall:.1f}) |")
    print(f"| warm `whitted render` of a 64x48 frame, whole process | {statistics.median(warm):.2f} |")
    out["compile"] = dict(effect_sets=int(kinds), cold_seconds=float(seconds), cold_process=wall,
                          warm_render=statistics.median(warm))


SECTIONS = {"demo": section_demo, "suite": section_suite, "triangles": section_triangles,
            "threads": section_threads, "compile": section_compile}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", default=",".join(SECTIONS), help="comma-separated sections: " + ", ".join(SECTIONS))
    ap.add_argument("--scenes", nargs="*", help="suite: only these scenes")
    ap.add_argument("--field-sizes", type=int, nargs="*", default=[100, 316, 1000],
                    help="height-field grid sizes n (2 n^2 triangles)")
    ap.add_argument("--json", help="also write every figure to this JSON file")
    a = ap.parse_args()
    print(f"machine: {machine()}")
    out = {"machine": machine()}
    for name in a.only.split(","):
        SECTIONS[name.strip()](a, out)
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=1, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
