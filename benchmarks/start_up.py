"""Where a warm `whitted render` of a small frame spends its wall time, phase by phase.

    .venv/bin/python benchmarks/start_up.py [--repeats 5] [--scene scenes/whitted.usda] [--res 64 48]

Issue 12's bar: a warm render of a 64x48 frame (kernel cache filled by one
earlier run) in at most 1.0 s wall time, the whole process. This prints:
  - the whole `whitted render ... -q` process and a bare `python -c pass`, median wall seconds;
  - the same work done step by step in a fresh process (median of --repeats processes): each
    library's import, the project's modules, stage open, conversion, Numba's target registries
    (what the first call of any cached function sets up), packing and records with their
    dispatchers loading from the cache (the same calls again, work only, for the difference),
    the kernel's cache load, the trace and the image write;
  - which compiled functions each step loaded from the cache, and the size of the kernel cache;
  - with --against CHECKOUT, that checkout's whole render too, alternated with this one's.
Every child runs with the kernel cache of this tracer source (NUMBA_CACHE_DIR, default a
temporary directory filled first) and without PYTHONDONTWRITEBYTECODE, as an installed package
runs (its modules' bytecode cached).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# One fresh process: the render's steps, a wall-clock mark after each.
_STEPS = r"""
import gc, json, sys, time
marks, seen, collecting = [], set(), [0.0, 0.0]    # [start of the running collection, CPU in collections]
def watch(phase, info):     # the cyclic garbage collector's CPU time, per step
    if phase == "start":
        collecting[0] = time.process_time()
    else:
        collecting[1] += time.process_time() - collecting[0]
gc.callbacks.append(watch)
t, c = time.perf_counter(), time.process_time()
def loaded():      # the project's compiled functions that hold an overload now (loaded from the cache)
    import numba.core.dispatcher as nd
    return {f"{name}.{attr}" for name, mod in list(sys.modules.items())
            if name.split(".")[0] in ("tracer", "usd_io", "whitted")
            for attr, obj in vars(mod).items()
            if isinstance(obj, nd.Dispatcher) and obj.__module__ == name and obj.overloads}
def mark(name):
    global t, c
    now, cpu, in_gc = time.perf_counter(), time.process_time(), collecting[1]
    new = set()
    if "numba" in sys.modules:
        new = loaded() - seen
        seen.update(new)
    marks.append((name, now - t, cpu - c, in_gc, sorted(new)))
    t, c, collecting[1] = time.perf_counter(), time.process_time(), 0.0     # the scan is not the step's
scene_path, width, height = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
import numpy; mark("import numpy")
from pxr import Usd, UsdGeom, UsdShade, UsdLux, Sdf, Gf, Tf, Vt; mark("import pxr (usd-core)")
import numba; mark("import numba")
import OpenImageIO; mark("import OpenImageIO")
import whitted.cli, whitted.batch; mark("import whitted.cli, whitted.batch")
import usd_io, tracer.render, tracer.image; mark("import usd_io, tracer.render, tracer.image")
from usd_io.report import Report
from usd_io.stage import open_stage
stage = open_stage(scene_path, Report()); mark("open the stage")
conv = usd_io.load_scene(scene_path, width=width, height=height, stage=stage); mark("convert the frame")
from numba.core.registry import cpu_target
cpu_target.target_context.refresh(); mark("Numba's target registries (first dispatch)")
from tracer.effects import analyse, kernel_args
from tracer.pack import camera_media, pack
from tracer.records import kernel_records
from tracer.adaptive import kernel_aa
scene = conv.scene
effects = analyse(scene); mark("effects")
sources = []; packed = pack(scene, [], sources); mark("pack")
pack(scene, [], []); mark("pack again (work only)")
R = kernel_records(packed); mark("records")
kernel_records(packed); mark("records again (work only)")
media = camera_media(packed, scene); fx = kernel_args(scene, packed, effects, sources); aa = kernel_aa(scene.settings)
mark("camera media, effect arguments")
tracer.render.compile_kernel(scene, packed, effects, fx, R, aa); mark("kernel cache load")
s = scene.settings
image = numpy.zeros((s.height, s.width, 3))
tracer.render.run_kernel(R, media, fx, s.width, s.height, s.samples_per_axis, effects.depth, (0, s.height), image, aa=aa)
mark("trace")
import tempfile, os
with tempfile.TemporaryDirectory() as tmp:
    tracer.image.write_image(os.path.join(tmp, "f.exr"), image); mark("write the EXR")
print(json.dumps(marks))
"""


def child_env(cache: str, root: Path = ROOT) -> dict:
    """A child's environment: the kernel cache, `root`'s packages first, bytecode cached."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache, PYTHONPATH=str(root))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


#: Where the children run: not in a checkout, whose directory `python -m` and `-c` would put first on
#: sys.path, ahead of the PYTHONPATH that says which checkout a child runs.
NEUTRAL = tempfile.gettempdir()


def wall(cmd: list[str], env: dict) -> tuple[float, float]:
    """Wall and CPU (user + system) seconds of one process: on a shared machine its CPU time is
    the steadier figure, the wall time the one a user waits."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, capture_output=True, cwd=NEUTRAL)
    seconds = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return seconds, after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "whitted.usda"))
    ap.add_argument("--res", nargs=2, type=int, default=(64, 48), metavar=("W", "H"))
    ap.add_argument("--against", type=Path, default=None, metavar="CHECKOUT",
                    help="another checkout (e.g. a worktree of main) whose whole render is timed alternately")
    a = ap.parse_args()
    a.scene = str(Path(a.scene).resolve())      # the children run elsewhere (NEUTRAL)
    with tempfile.TemporaryDirectory() as tmp:
        env = child_env(os.environ.get("NUMBA_CACHE_DIR") or str(Path(tmp) / "numba"))
        # `python -m whitted.cli` runs what the console script runs (whitted.cli.run), from the checkout
        # on PYTHONPATH: an installed script may be older than its checkout's pyproject.toml
        cli = [sys.executable, "-m", "whitted.cli", "render", a.scene, "-o", str(Path(tmp) / "f.exr"),
               "--res", *map(str, a.res), "-q"]
        steps = [sys.executable, "-c", _STEPS, a.scene, *map(str, a.res)]
        other = None if a.against is None else child_env(env["NUMBA_CACHE_DIR"], a.against.resolve())
        for e in (env, other):
            if e is not None:
                wall(cli, e)                  # fills the kernel cache and the bytecode caches
        whole, bare, runs, against = [], [], [], []
        for _ in range(a.repeats):            # alternated, so that the machine's load meets each alike
            whole.append(wall(cli, env))
            if other is not None:
                against.append(wall(cli, other))
            bare.append(wall([sys.executable, "-c", "pass"], env))
            out = subprocess.run(steps, env=env, check=True, capture_output=True, text=True, cwd=NEUTRAL)
            runs.append(json.loads(out.stdout.splitlines()[-1]))
        os.environ["NUMBA_CACHE_DIR"] = env["NUMBA_CACHE_DIR"]
        sys.path.insert(0, str(ROOT))
        from tracer import kernel_cache_dir    # this tracer source's part of the cache
        sizes = {p.name: p.stat().st_size for p in kernel_cache_dir().rglob("*.nbc")}
    print(f"load average {os.getloadavg()[0]:.2f}; medians of {a.repeats} processes\n")
    print("| process | wall seconds | CPU seconds |\n|---|---|---|")
    for name, times in ((f"whole `whitted render`, {a.res[0]}x{a.res[1]}", whole),
                        (f"the same, {a.against}", against), ("`python -c pass`", bare)):
        if times:
            print(f"| {name} | {statistics.median(t[0] for t in times):.3f} "
                  f"| {statistics.median(t[1] for t in times):.3f} |")
    print("\n| step (one fresh process, in order) | wall seconds | CPU seconds | of which garbage collection "
          "| compiled functions loaded from the cache |\n|---|---|---|---|---|")
    total = [0.0, 0.0, 0.0]
    for k, (name, *_, new) in enumerate(runs[0]):
        m = [statistics.median(r[k][col] for r in runs) for col in (1, 2, 3)]
        total = [a + b for a, b in zip(total, m)]
        print(f"| {name} | {m[0]:.3f} | {m[1]:.3f} | {m[2]:.3f} | {', '.join(new)} |")
    print(f"| sum of the medians (after the interpreter's start) | {total[0]:.3f} | {total[1]:.3f} "
          f"| {total[2]:.3f} | |")
    big = sorted(sizes.items(), key=lambda kv: -kv[1])[:3]
    print(f"kernel cache: {len(sizes)} objects, {sum(sizes.values()) / 1e6:.1f} MB; largest "
          + ", ".join(f"{n} {s / 1e6:.2f} MB" for n, s in big))
    return 0


if __name__ == "__main__":
    sys.exit(main())
