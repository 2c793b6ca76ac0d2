"""What does simulating only the effects a scene calls for save? For every scene of the suite:
trace seconds with the kernel specialised for the scene's effects against the kernel with every
effect on (`--effects all`), same process, same scene, interleaved runs; and what the
specialisations cost: how many distinct kernels the suite needs and how long a cold cache takes to
compile them all.

    .venv/bin/python benchmarks/effects.py [--res 160 120] [--spp 4] [--repeats 3] [--only NAME] [--no-cold]

Prints markdown tables (medians) and the machine they came from.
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


def _scenes(only, res, spp):
    from ci.manifest import load_manifest
    from usd_io import load_scene
    for case in load_manifest(ROOT / "scenes" / "manifest.toml"):
        if only and case.name not in only:
            continue
        yield case.name, load_scene(case.path, width=res[0], height=res[1], spp=spp,
                                    max_depth=case.settings["max_depth"]).scene


def cold_compile(res, spp) -> dict:
    """In a fresh process with an empty kernel cache: compile every specialisation the suite needs."""
    from tracer.effects import analyse
    from tracer.render import compile_kernel
    seen = {}
    t_all = time.perf_counter()
    for name, scene in _scenes(None, res, spp):
        for forced in (False, True):
            fx = analyse(scene, force_all=forced)
            if fx.signature not in seen:
                seen[fx.signature] = (name, compile_kernel(scene, effects=fx))
    return {"kernels": [[list(sig), name, secs] for sig, (name, secs) in seen.items()],
            "seconds": time.perf_counter() - t_all}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--res", nargs=2, type=int, default=(160, 120))
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--only", action="append")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold-cache compile measurement")
    ap.add_argument("--cold-child", action="store_true", help=argparse.SUPPRESS)
    a = ap.parse_args()

    import numba

    if a.cold_child:
        print(json.dumps(cold_compile(a.res, a.spp)))
        return 0

    from ci.regress import machine
    from tracer.effects import analyse
    from tracer.render import render

    print(f"machine: {machine()}, numba {numba.__version__}, {numba.get_num_threads()} threads")
    print(f"{a.res[0]}x{a.res[1]}, spp {a.spp}; medians of {a.repeats} interleaved runs after a warm-up\n")
    print("| scene | effects compiled in | specialised s | all effects s | saving |")
    print("|---|---|---|---|---|")
    ratios = []
    for name, scene in _scenes(a.only, a.res, a.spp):
        auto_fx, all_fx = analyse(scene), analyse(scene, force_all=True)
        render(scene, effects=auto_fx), render(scene, effects=all_fx)          # compile / load, warm up
        auto_t, all_t = [], []
        for _ in range(a.repeats):
            auto_t.append(render(scene, effects=auto_fx).stats.trace_seconds)
            all_t.append(render(scene, effects=all_fx).stats.trace_seconds)
        ta, tf = statistics.median(auto_t), statistics.median(all_t)
        ratios.append(ta / tf)
        print(f"| {name} | {', '.join(auto_fx.signature) or 'none'} | {ta:.3f} | {tf:.3f} | "
              f"{100 * (1 - ta / tf):+.0f} % |", flush=True)
    print(f"\nmedian specialised / all-effects trace time: {statistics.median(ratios):.3f}")

    if not a.no_cold:
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR": cache}
            out = subprocess.run([sys.executable, __file__, "--cold-child", "--res", *map(str, a.res),
                                  "--spp", str(a.spp)], env=env, capture_output=True, text=True)
        if out.returncode != 0:
            print(f"\nthe cold-cache child failed:\n{out.stderr}", file=sys.stderr)
            return 1
        cold = json.loads(out.stdout.strip().splitlines()[-1])
        print(f"\ncold kernel cache, the whole suite: {len(cold['kernels'])} specialisations, "
              f"{cold['seconds']:.1f} s in all (scene loading included)\n")
        print("| effects compiled in | first scene | compile s |\n|---|---|---|")
        for sig, name, secs in cold["kernels"]:
            print(f"| {', '.join(sig) or 'none'} | {name} | {secs:.1f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
