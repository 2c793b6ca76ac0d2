"""What does a frame cost in a batch? One process rendering a chunk of frames against one process
per frame, cold and warm kernel cache, and POV-Ray's own animation loop on the same frames.

    .venv/bin/python benchmarks/batch.py [--frames 1:24] [--res 320 240] [--spp 1] [--no-pov]
    .venv/bin/python benchmarks/batch.py --against /tmp/old-checkout [--repeats 5]

The scene is benchmarks/data/anim_orbit.usda (the demo scene with an orbiting camera, a moving
ball and a dimming light). Times are wall clock around whole processes; "first frame" is from
launching the process to the first frame's file being complete (its mtime), "per frame" the
steady-state spacing of the later frames' files: (mtime(last) - mtime(first)) / (frames - 1).

POV-Ray: Whitted's SDL writer emits numbers, not clock expressions, so the animation loop
(+KFI1 +KFFn) renders a master file that #includes one exported SDL per frame
(`frame_<frame_number>.pov`): one povray process, POV's animation loop, the same frames.
Both engines run on all cores, 1 spp (POV-Ray -A), EXR output.

What a batch adds per frame on top of the trace (the bar: at most 10 %), from the warm chunk: the
steady spacing of frames 2..n, (mtime(n) - mtime(2)) / (n - 2), minus the mean trace time (`--stats`
trace_seconds: the kernel's threads, start to join) of frames 3..n, the frames whose work fills those
intervals; the ratio is that over the trace time. `--against CHECKOUT` runs only the warm chunk,
alternating this checkout and another one (each with its own warm kernel cache, after one run to warm
it), `--repeats` times each, and prints both medians.

Prints a markdown table and the machine it ran on.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))   # this checkout's packages, even if another one is installed
SCENE = ROOT / "benchmarks" / "data" / "anim_orbit.usda"


def machine() -> str:
    import platform

    import numba

    from ci.regress import machine as cpu
    return f"{cpu()}, Python {platform.python_version()}, numba {numba.__version__}"


def whitted_cmd() -> list[str]:
    return [sys.executable, "-m", "whitted.cli"]


def overhead(outputs: list[Path], stats: Path) -> dict:
    """Steady frame spacing (frames 2..n, from the files' mtimes), mean trace seconds of frames 3..n, the
    overhead per frame (spacing - trace) and its ratio to the trace."""
    import json
    times = [p.stat().st_mtime for p in outputs]
    trace = [f["trace_seconds"] for f in json.loads(stats.read_text())["frames"]][2:]
    spacing = (times[-1] - times[1]) / (len(times) - 2)
    mean = sum(trace) / len(trace)
    return {"spacing": spacing, "trace": mean, "overhead": spacing - mean, "ratio": (spacing - mean) / mean}


def chunk_run(root: Path, out: Path, frames: str, n_frames: list, common: list[str], env=None) -> dict:
    """One warm chunk of `root`'s checkout into `out`: run()'s numbers and overhead()'s."""
    out.mkdir()
    outs = [out / f"f.{int(f):04d}.exr" for f in n_frames]
    r = run([sys.executable, "-m", "whitted.cli", "render", str(SCENE), "-o", str(out / "f.####.exr"), "--frames",
             frames, *common, "--stats", str(out / "stats.json")], outs, dict(env or os.environ, PYTHONPATH=str(root)),
            cwd=root)
    return {**r, **overhead(outs, out / "stats.json")} if len(outs) > 2 else r


def against(other: Path, frames: str, n_frames: list, common: list[str], repeats: int, tmp: Path) -> None:
    """This checkout and `other`, warm chunks alternated; medians of the overhead figures."""
    runs = {ROOT: [], other: []}
    for k in range(repeats + 1):
        for i, root in enumerate(runs):
            r = chunk_run(root, tmp / f"{k}-{i}", frames, n_frames, common)
            if k:   # the first round warms each checkout's kernel cache
                runs[root].append(r)
    print("| checkout | runs | per frame s | trace s | overhead ms/frame | overhead / trace |")
    print("|---|---|---|---|---|---|")
    for root, rs in runs.items():
        med = {key: statistics.median(r[key] for r in rs) for key in ("spacing", "trace", "overhead", "ratio")}
        print(f"| {root} | {len(rs)} | {med['spacing']:.4f} | {med['trace']:.4f} | {med['overhead'] * 1e3:.1f} | "
              f"{med['ratio']:.1%} |")


def run(cmd: list[str], outputs: list[Path], env: dict | None = None, cwd=None) -> dict:
    """Run `cmd`; wall seconds, first-output latency and steady per-output spacing (from mtimes)."""
    t0 = time.time()
    subprocess.run(cmd, check=True, env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.time() - t0
    times = sorted(p.stat().st_mtime for p in outputs)
    first = times[0] - t0
    per = (times[-1] - times[0]) / (len(times) - 1) if len(times) > 1 else float("nan")
    return {"wall": wall, "first": first, "per": per}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--frames", default="1:24")
    ap.add_argument("--res", nargs=2, type=int, default=(320, 240))
    ap.add_argument("--spp", type=int, default=1)
    ap.add_argument("--no-pov", action="store_true")
    ap.add_argument("--against", type=Path, help="another checkout: alternate warm chunks of both")
    ap.add_argument("--repeats", type=int, default=5, help="warm chunks of each checkout with --against")
    a = ap.parse_args()
    from usd_io.framespec import parse_frame_spec
    frames = parse_frame_spec(a.frames)
    n = len(frames)
    w, h = a.res
    common = ["--res", str(w), str(h), "--spp", str(a.spp), "-q", "--progress", "none"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        if a.against is not None:
            print(f"machine: {machine()}")
            print(f"scene: {SCENE.relative_to(ROOT)}, frames {a.frames} ({n}), {w}x{h}, {a.spp} spp\n")
            against(a.against.resolve(), a.frames, frames, common, a.repeats, tmp)
            return 0
        env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp / "numba-cache"))   # empty: the first run compiles

        def chunk(name):
            return chunk_run(ROOT, tmp / name, a.frames, frames, common, env)

        cold = chunk("cold")
        rows.append(("Whitted, 1 process, cold kernel cache", 1, cold))
        warm = chunk("warm")
        rows.append(("Whitted, 1 process, warm kernel cache", 1, warm))
        each = tmp / "each"
        each.mkdir()
        t0 = time.time()
        starts = []
        for f in frames:
            starts.append(run(whitted_cmd() + ["render", str(SCENE), "-o", str(each / "f.####.exr"), "--frames",
                                               f"{f:g}", *common], [each / f"f.{int(f):04d}.exr"], env, cwd=ROOT))
        total = time.time() - t0
        rows.append(("Whitted, 1 process per frame, warm cache", n,
                     {"wall": total, "first": starts[0]["first"], "per": total / n}))
        if not a.no_pov and shutil.which("povray"):
            rows.extend(pov_rows(frames, w, h, tmp))
    print(f"machine: {machine()}")
    print(f"scene: {SCENE.relative_to(ROOT)}, frames {a.frames} ({n}), {w}x{h}, {a.spp} spp\n")
    print("| run | processes | total s | first frame s | per frame s (steady) | frames/s |")
    print("|---|---|---|---|---|---|")
    for name, procs, r in rows:
        print(f"| {name} | {procs} | {r['wall']:.2f} | {r['first']:.2f} | {r['per']:.3f} | {n / r['wall']:.2f} |")
    print(f"\nWarm process start to the first frame: {warm['first']:.2f} s; the same with a cold kernel cache "
          f"(compiling): {cold['first']:.2f} s; chunked vs one process per frame: "
          f"{rows[2][2]['wall'] / warm['wall']:.1f}x faster.")
    if "overhead" in warm:
        print(f"\nA batch adds {warm['overhead'] * 1e3:.1f} ms per frame on top of the trace ({warm['ratio']:.1%} of "
              f"its {warm['trace']:.3f} s; warm chunk, steady frames 2..{n}: spacing {warm['spacing']:.3f} s).")
    return 0


def pov_rows(frames, w, h, tmp: Path):
    """POV-Ray's animation loop over per-frame SDL (one process), and one povray process per frame."""
    from pov_export.sdl import scene_to_sdl
    from usd_io import load_scene
    from usd_io.report import Report
    from usd_io.stage import open_stage
    pov = tmp / "pov"
    pov.mkdir()
    stage = open_stage(SCENE, Report())
    for k, f in enumerate(frames, start=1):
        scene = load_scene(SCENE, frame=f, width=w, height=h, stage=stage).scene
        (pov / f"frame_{k}.pov").write_text(scene_to_sdl(scene))
    (pov / "master.pov").write_text('#include concat("frame_", str(frame_number, 0, 0), ".pov")\n')
    (pov / "empty.ini").write_text("")
    env = dict(os.environ, POVINI=str(pov / "empty.ini"), HOME=str(pov))
    threads = f"+WT{os.cpu_count()}"
    n = len(frames)
    digits = len(str(n))
    loop = run(["povray", "+Imaster.pov", "+Oloop.exr", "+FE", f"+W{w}", f"+H{h}", "-D", "-P", "-A", "-GA",
                threads, "+KFI1", f"+KFF{n}"], [pov / f"loop{k:0{digits}d}.exr" for k in range(1, n + 1)],
               env, cwd=pov)
    t0 = time.time()
    first = None
    for k in range(1, n + 1):
        r = run(["povray", f"+Iframe_{k}.pov", f"+Oeach{k}.exr", "+FE", f"+W{w}", f"+H{h}", "-D", "-P", "-A", "-GA",
                 threads], [pov / f"each{k}.exr"], env, cwd=pov)
        first = r["first"] if first is None else first
    total = time.time() - t0
    return [(f"POV-Ray +KFI1 +KFF{n}, 1 process (per-frame SDL, #include)", 1, loop),
            ("POV-Ray, 1 process per frame", n, {"wall": total, "first": first, "per": total / n})]


if __name__ == "__main__":
    sys.exit(main())
