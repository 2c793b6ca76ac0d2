"""How fast is `whitted export` on a large mesh? Seconds, M triangles/s and MB/s to write the SDL.

    .venv/bin/python benchmarks/export_speed.py [--triangles 200000 2000000] [--repeats 3]
                                                 [--kinds per-corner faceted]

Each scene is built in memory (no USD load): one wavy grid mesh, faceted (no normals, no uvs) or
with per-corner normals and uvs, as a USD Mesh with faceVarying normals and st becomes, its values
float32 widened to float64 as USD's point3f/normal3f/texCoord2f give them. The timed part is what
`whitted export` does after loading: `export_warnings`, then `write_sdl` (streamed into a temporary
file, fsynced, renamed). Every run writes a new file (the last one deleted and the page cache
synced first, untimed), as an export to a new path does; --dir /dev/shm times it without the
disk (fsync on a shared virtual disk of ~180 MB/s can take longer than the formatting). Prints the
machine, the load average
(the machine may be shared: figures taken at a load above its cores are pessimistic) and, per
mesh, the median over the repeats.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def machine() -> str:
    from ci.regress import machine as cpu
    return f"{cpu()}, Python {platform.python_version()}, numpy {np.__version__}"


def grid_scene(triangles: int, normals: bool = True, uvs: bool = True):
    """A square grid of about `triangles` triangles over a wave, one material, one light, one camera."""
    from tracer.builder import SceneBuilder, look_at_camera
    n = max(1, int(round(np.sqrt(triangles / 2))))             # n x n quads, 2 triangles each
    u, v = np.meshgrid(np.linspace(0.0, 1.0, n + 1), np.linspace(0.0, 1.0, n + 1))
    height = 0.05 * np.sin(12.0 * u) * np.cos(9.0 * v)
    points = np.stack([u * 10.0 - 5.0, height, v * 10.0 - 5.0], axis=-1).reshape(-1, 3)
    idx = np.arange((n + 1) * (n + 1)).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    tri = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    widen = lambda x: x.astype(np.float32).astype(np.float64)  # noqa: E731  (USD's 32-bit attributes)
    kw = {}
    if normals:
        du = 0.05 * 12.0 * np.cos(12.0 * u) * np.cos(9.0 * v) / 10.0
        dv = -0.05 * 9.0 * np.sin(12.0 * u) * np.sin(9.0 * v) / 10.0
        nrm = np.stack([-du, np.ones_like(du), -dv], axis=-1).reshape(-1, 3)
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        kw["corner_normals"] = widen(nrm[tri])
    if uvs:
        kw["corner_uvs"] = widen(np.stack([u, v], axis=-1).reshape(-1, 2)[tri])
    builder = SceneBuilder()
    clay = builder.material("/Looks/Clay", diffuse=(0.7, 0.3, 0.2), roughness=0.6)
    builder.mesh(widen(points), tri, material=clay, name="/World/Grid", **kw)
    builder.distant_light((-1.0, -2.0, -1.0), radiance=(3.0, 3.0, 3.0), name="/Sun")
    return builder.build(look_at_camera((0.0, 6.0, 9.0), (0.0, 0.0, 0.0)), source="(benchmark grid)")


def export_once(scene, out: Path) -> tuple[float, float, float]:
    """(seconds for export_warnings, seconds for write_sdl, CPU seconds of both, every thread's):
    `whitted export` after its load."""
    from pov_export.sdl import export_warnings, write_sdl
    c0 = time.process_time()
    t0 = time.perf_counter()
    export_warnings(scene)
    t1 = time.perf_counter()
    write_sdl(scene, out)
    return t1 - t0, time.perf_counter() - t1, time.process_time() - c0


def warm_up(tmp: Path) -> float:
    """Export a small grid by the compiled path, whatever its size (Numba's start, the cached functions
    loaded): CPU seconds beyond the same export by the interpreted path."""
    from pov_export import meshes
    small = grid_scene(1000)
    interpreted = export_once(small, tmp / "warm.pov")[2]
    kept, meshes.COMPILED_FROM = meshes.COMPILED_FROM, 0
    try:
        return export_once(small, tmp / "warm.pov")[2] - interpreted
    finally:
        meshes.COMPILED_FROM = kept


KINDS = {"per-corner": dict(normals=True, uvs=True), "faceted": dict(normals=False, uvs=False)}


def time_kind(triangles: int, kind: str, repeats: int, tmp: Path) -> dict:
    """Median seconds (export_warnings, write_sdl, total, CPU) over `repeats` exports of one grid."""
    scene = grid_scene(triangles, **KINDS[kind])
    out = tmp / "grid.pov"
    runs = []
    for _ in range(repeats):
        out.unlink(missing_ok=True)
        os.sync()
        runs.append(export_once(scene, out))
    warn_s = statistics.median(r[0] for r in runs)
    write_s = statistics.median(r[1] for r in runs)
    total = statistics.median(r[0] + r[1] for r in runs)
    return dict(kind=kind, triangles=len(scene.meshes.prototypes[0].triangles), mb=out.stat().st_size / 1e6,
                warn=warn_s, write=write_s, total=total, cpu=statistics.median(r[2] for r in runs))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--triangles", type=int, nargs="+", default=[200_000, 2_000_000])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--kinds", nargs="+", choices=sorted(KINDS), default=["per-corner", "faceted"])
    ap.add_argument("--dir", default=None, help="where the SDL is written (default: the system's temporary "
                    "directory); /dev/shm (memory) leaves the disk, whose fsync may dominate, out")
    a = ap.parse_args()
    from pov_export import meshes
    print(f"machine: {machine()}")
    print(f"load average at the start: {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory(dir=a.dir) as tmp:
        print(f"SDL written under {Path(tmp).parent}")
        print(f"start of the compiled path (pov_export.rowtext, for {meshes.COMPILED_FROM:,} mesh rows and "
              f"more): {warm_up(Path(tmp)):.2f} s of CPU, once a process, not in the figures below\n")
        print("| mesh | triangles | SDL | export_warnings | write_sdl | total | M triangles/s | MB/s | CPU | load |\n"
              "|---|---|---|---|---|---|---|---|---|---|")
        for triangles in a.triangles:
            for kind in a.kinds:
                r = time_kind(triangles, kind, a.repeats, Path(tmp))
                print(f"| {r['kind']} | {r['triangles']:,} | {r['mb']:.0f} MB | {r['warn']:.2f} s | "
                      f"{r['write']:.2f} s | {r['total']:.2f} s | {r['triangles'] / r['total'] / 1e6:.2f} | "
                      f"{r['mb'] / r['total']:.0f} | {r['cpu']:.2f} s | {os.getloadavg()[0]:.1f} |", flush=True)
    print(f"\nmedians of {a.repeats} run(s); CPU: seconds of CPU of every thread (the load does not inflate "
          "them as it does the wall clock); load: the 1-minute load average after the runs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
