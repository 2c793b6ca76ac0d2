"""How fast is the demo scene? Trace seconds and rays/s at 1 and 16 spp, JIT cold and warm,
whole-process wall time, and POV-Ray's own trace time on the same scene (same machine, same run).

    .venv/bin/python benchmarks/render_speed.py [--repeats 5] [--scene scenes/whitted.usda] [--no-pov]

Prints a markdown table (medians over the repeats) and the machine it ran on.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def machine() -> str:
    import numba

    from ci.regress import machine as cpu
    return f"{cpu()}, Python {platform.python_version()}, numba {numba.__version__}"


def whitted_cli() -> list[str]:
    exe = Path(sys.executable).with_name("whitted")
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "whitted.cli"]


def process_seconds(args: list[str], env: dict | None = None) -> float:
    t0 = time.perf_counter()
    subprocess.run(args, check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scene", default=str(ROOT / "scenes" / "whitted.usda"))
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--res", nargs=2, type=int, default=(640, 480))
    ap.add_argument("--no-pov", action="store_true", help="skip the POV-Ray comparison")
    a = ap.parse_args()

    import numba  # noqa: F401  (before colour-science, per the project rule)

    from tracer.render import render
    from usd_io import load_scene

    w, h = a.res
    print(f"machine: {machine()}")
    print(f"scene: {a.scene} at {w}x{h}, medians of {a.repeats} runs\n")
    rows = []
    pov_ok = not a.no_pov and shutil.which("povray")
    for spp in (1, 16):
        scene = load_scene(a.scene, width=w, height=h, spp=spp).scene
        render(scene)  # warm: compile or load the kernel once
        runs = [render(scene).stats for _ in range(a.repeats)]
        trace = statistics.median(r.trace_seconds for r in runs)
        rays = runs[0].rays
        row = {"spp": spp, "trace": trace, "rays": rays, "mrays": rays / trace / 1e6}
        if pov_ok:
            from pov_export.povray import render_povray
            pov = [render_povray(scene) for _ in range(max(1, a.repeats // 2))]
            traces = [p.trace_seconds for p in pov if p.trace_seconds is not None]
            row["pov_trace"] = statistics.median(traces) if traces else float("nan")
            row["pov_wall"] = statistics.median(p.wall_seconds for p in pov)
        rows.append(row)

    print("| spp | Whitted trace s | rays | M rays/s | POV-Ray trace s | POV-Ray process s | POV / Whitted trace |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        pov = (f"{r['pov_trace']:.2f} | {r['pov_wall']:.2f} | {r['pov_trace'] / r['trace']:.2f}"
               if "pov_trace" in r else "- | - | -")
        print(f"| {r['spp']} | {r['trace']:.3f} | {r['rays']:,} | {r['mrays']:.2f} | {pov} |")

    # JIT: cold (empty on-disk cache) and warm (cached), and the whole process, through the CLI
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "o.exr"
        cmd = whitted_cli() + ["render", a.scene, "-o", str(out), "--res", str(w), str(h), "-q"]
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "cache-jit"))
        jit_cold = _jit_seconds(a.scene, w, h, env)
        jit_warm = _jit_seconds(a.scene, w, h, env)
        env = dict(os.environ, NUMBA_CACHE_DIR=str(Path(tmp) / "cache-process"))
        cold = process_seconds(cmd, env)
        warm = statistics.median(process_seconds(cmd, env) for _ in range(a.repeats))
    print(f"\n| | seconds |\n|---|---|\n| JIT, cold cache | {jit_cold:.2f} |\n| JIT, warm cache | {jit_warm:.3f} |")
    print(f"| `whitted render` process, cold cache | {cold:.2f} |\n| `whitted render` process, warm cache | {warm:.2f} |")
    return 0


def _jit_seconds(scene: str, w: int, h: int, env: dict) -> float:
    """JIT seconds as the renderer reports them, in a fresh process with the given cache."""
    code = ("import numba, sys; from usd_io import load_scene; from tracer.render import render;"
            f"s = load_scene({scene!r}, width={w}, height={h}).scene; print(render(s).stats.jit_seconds)")
    out = subprocess.run([sys.executable, "-c", code], check=True, env=env, capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


if __name__ == "__main__":
    sys.exit(main())
