"""Which effects pay for a kernel specialisation of their own? For each effect, on scenes where it
is off: the CPU time of `tracer.render.render` with the effect passed as None (its code pruned,
the effect specialised) against the same kernel with the effect compiled in and switched off at
run time (its switched-off value), every other effect specialised; and with every switch of
`tracer.effects.SPECIALISED`'s choice together. One thread, alternated runs after a warm-up
(which compiles each kernel: its seconds are listed), medians.

    .venv/bin/python benchmarks/effect_switches.py [--res 320 240] [--spp 4] [--repeats 5]
        [--scenes whitted prim_mesh textured] [--effects fog textures ...]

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


def cpu_render(scene, effects) -> tuple[float, float]:
    """(CPU seconds of one whole render, its jit seconds)."""
    from tracer.render import render
    t0 = time.process_time()
    res = render(scene, effects=effects)
    return time.process_time() - t0, res.stats.jit_seconds


def compare(scene, a, b, repeats: int) -> tuple[float, float, float]:
    """Medians of alternated CPU times of effect sets a and b, and b's first (compiling) jit seconds."""
    cpu_render(scene, a)
    _, jit = cpu_render(scene, b)
    ta, tb = [], []
    for _ in range(repeats):
        ta.append(cpu_render(scene, a)[0])
        tb.append(cpu_render(scene, b)[0])
    return statistics.median(ta), statistics.median(tb), jit


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--res", nargs=2, type=int, default=(320, 240))
    ap.add_argument("--spp", type=int, default=4)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--scenes", nargs="+", default=["whitted", "prim_mesh", "textured"])
    ap.add_argument("--effects", nargs="+", default=None, help="effects to switch (default: all, then the choice)")
    a = ap.parse_args()

    from ci.regress import machine
    from tracer.effects import KERNEL_ARGS, SPECIALISED, analyse
    from usd_io import load_scene

    numba.set_num_threads(1)
    print(f"machine: {machine()}, numba {numba.__version__}, 1 thread")
    print(f"{a.res[0]}x{a.res[1]}, spp {a.spp}; CPU s of render, medians of {a.repeats} alternated runs\n")
    print("| effect switched off at run time | scene | specialised s | switched s | off-cost | its kernel's jit s |")
    print("|---|---|---|---|---|---|")
    scenes = {name: load_scene(ROOT / "scenes" / f"{name}.usda", width=a.res[0], height=a.res[1],
                               spp=a.spp).scene for name in a.scenes}
    choice = tuple(n for n in KERNEL_ARGS if n not in SPECIALISED)
    trials = [(name,) for name in (a.effects or KERNEL_ARGS)] + ([] if a.effects else [choice])
    for switched in trials:
        for name, scene in scenes.items():
            auto = analyse(scene)
            if all(getattr(auto, e) for e in switched):
                continue                      # on in this scene: nothing to switch off
            spec = dataclasses.replace(auto, specialised=KERNEL_ARGS)
            run = dataclasses.replace(auto, specialised=tuple(n for n in KERNEL_ARGS if n not in switched))
            ts, tr, jit = compare(scene, spec, run, a.repeats)
            label = ", ".join(switched) if len(switched) == 1 else f"all of {', '.join(switched)}"
            print(f"| {label} | {name} | {ts:.3f} | {tr:.3f} | {100 * (tr / ts - 1):+.1f} % | {jit:.1f} |",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
