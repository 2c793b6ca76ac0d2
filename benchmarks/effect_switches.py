"""Which effects pay for a kernel specialisation of their own? For each effect, on scenes where it
is off: the CPU time of the kernel tracing the whole frame with the effect passed as None (its code
pruned, the effect specialised) against the kernel with the effect compiled in and switched off at
run time (its switched-off value), every other effect specialised; and with every switch of
`tracer.effects.SPECIALISED`'s choice together. One thread, alternated runs after a warm-up
(which compiles each kernel: its seconds are listed); the minimum is what to read on a loaded
machine (noise only adds), the median is listed beside it.

    .venv/bin/python benchmarks/effect_switches.py [--res 320 240] [--spp 4] [--repeats 5]
        [--scenes whitted prim_mesh textured] [--effects fog textures ... | --choice]

Prints a markdown table: effect, scene, specialised s, switched off s, off-cost %.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numba  # noqa: E402  (before colour-science, the project's rule)


def prepared(scene, effects):
    """A callable that traces the whole frame once on one thread (records and arguments made
    once, the kernel compiled), so that only the kernel is timed; and the kernel's jit seconds."""
    import numpy as np
    from tracer.adaptive import kernel_aa
    from tracer.effects import kernel_args
    from tracer.pack import camera_media, pack
    from tracer.records import kernel_records
    from tracer.render import compile_kernel, run_kernel
    s = scene.settings
    sources = []
    packed = pack(scene, None, sources)
    fx = kernel_args(scene, packed, effects, sources)
    R = kernel_records(packed)
    media = camera_media(packed, scene)
    jit = compile_kernel(scene, packed, effects, fx, R, kernel_aa(s))
    image = np.zeros((s.height, s.width, 3))
    return (lambda: run_kernel(R, media, fx, s.width, s.height, s.samples_per_axis, effects.depth,
                               (0, s.height), image, threads=1, aa=kernel_aa(s))), jit


def cpu(trace) -> float:
    t0 = time.process_time()
    trace()
    return time.process_time() - t0


def compare(scene, a, b, repeats: int) -> tuple[float, float, float, float, float]:
    """Alternated CPU seconds of tracing with effect sets a and b: (min a, min b, median a, median b,
    b's jit seconds)."""
    ta_run, _ = prepared(scene, a)
    tb_run, jit = prepared(scene, b)
    ta_run(), tb_run()
    ta, tb = [], []
    for _ in range(repeats):
        ta.append(cpu(ta_run))
        tb.append(cpu(tb_run))
    return min(ta), min(tb), statistics.median(ta), statistics.median(tb), jit


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--res", nargs=2, type=int, default=(320, 240))
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--scenes", nargs="+", default=["whitted", "prim_mesh", "textured"])
    ap.add_argument("--effects", nargs="+", default=None, help="effects to switch (default: all, then the choice)")
    ap.add_argument("--choice", action="store_true", help="only every switch of the choice together")
    a = ap.parse_args()

    from ci.regress import machine
    from tracer.effects import KERNEL_ARGS, SPECIALISED, analyse
    from usd_io import load_scene

    numba.set_num_threads(1)
    print(f"machine: {machine()}, numba {numba.__version__}, 1 thread")
    print(f"{a.res[0]}x{a.res[1]}, spp {a.spp}; CPU s of the kernel's whole frame, {a.repeats} alternated runs\n")
    print("| effect switched off at run time | scene | specialised s (min) | switched s (min) | off-cost (min) "
          "| off-cost (median) | its kernel's jit s |")
    print("|---|---|---|---|---|---|---|")
    scenes = {name: load_scene(ROOT / "scenes" / f"{name}.usda", width=a.res[0], height=a.res[1],
                               spp=a.spp).scene for name in a.scenes}
    choice = tuple(n for n in KERNEL_ARGS if n not in SPECIALISED)
    trials = [] if a.choice else [(name,) for name in (a.effects or KERNEL_ARGS)]
    trials += [] if a.effects else [choice]
    for switched in trials:
        for name, scene in scenes.items():
            auto = analyse(scene)
            if all(getattr(auto, e) for e in switched):
                continue                      # on in this scene: nothing to switch off
            spec = dataclasses.replace(auto, specialised=KERNEL_ARGS)
            run = dataclasses.replace(auto, specialised=tuple(n for n in KERNEL_ARGS if n not in switched))
            ts, tr, ms, mr, jit = compare(scene, spec, run, a.repeats)
            label = ", ".join(switched) if len(switched) == 1 else f"all of {', '.join(switched)}"
            print(f"| {label} | {name} | {ts:.3f} | {tr:.3f} | {100 * (tr / ts - 1):+.1f} % | "
                  f"{100 * (mr / ms - 1):+.1f} % | {jit:.1f} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
