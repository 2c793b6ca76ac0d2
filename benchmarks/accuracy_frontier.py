"""What does accuracy cost in time? Regenerate docs/accuracy.md's figures and tables.

    .venv/bin/python benchmarks/accuracy_frontier.py [--only whitted] [--out docs] [--no-pov]
    .venv/bin/python benchmarks/accuracy_frontier.py --replot     # figures again from the stored data

For each scene (the classic Whitted scene; a soft-shadow scene; a textured mesh; the dispersive prism) it
runs the `whitted accuracy` sweep (`ci.accuracy.run`) at a modest resolution, writes
docs/figures/accuracy_<scene>.png and docs/accuracy_data/<scene>/accuracy.{json,csv}, and prints
each scene's table (what docs/accuracy.md quotes). The soft-shadow and prism scenes run smaller and
with fewer levels, since their references (spp 4x the top, light/spectral samples 2x) multiply: see
CASES. Timings are only comparable within one run on one machine.
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

#: name -> (scene, run() keyword arguments)
CASES = {
    # reference 1024 spp (scale 4): at scale 2 (256 spp) its convergence figure was 0.14, the 64-spp error
    "whitted": ("scenes/whitted.usda", dict(width=160, height=120, repeats=3, reference_scale=4)),
    "soft_sphere_light": ("scenes/soft_sphere_light.usda",
                          dict(width=96, height=72, repeats=2,
                               levels={"spp": (1, 4, 9, 16, 36), "light-samples": (1, 2, 4, 8)})),
    # every glass ray splits into bands and every band casts N x N shadow rays: the manifest's spp 4
    # and light samples held at 2 (not swept) keep the reference (spp 64, spectral 32) to minutes
    # a textured mesh: texture detail below the adaptive threshold is where corner sampling pays
    "textured": ("scenes/textured.usda", dict(width=128, height=96, repeats=2,
                                               levels={"spp": (1, 4, 9, 16, 36)})),
    "prism": ("scenes/prism.usda",
              dict(width=80, height=60, repeats=2, base={"spp": 4, "light_samples": 2},
                   knobs=("spp", "max-depth", "spectral-samples"),
                   levels={"spp": (1, 4, 9, 16)})),
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--only", action="append", choices=tuple(CASES))
    ap.add_argument("--out", default=str(ROOT / "docs"), help="docs directory (default docs/)")
    ap.add_argument("--no-pov", action="store_true")
    ap.add_argument("--replot", action="store_true",
                    help="render nothing: redraw docs/figures/accuracy_<scene>.png from accuracy_data/")
    a = ap.parse_args()

    from ci.accuracy import run
    from ci.accuracy_report import target_line, to_markdown, write_plots, write_report
    out = Path(a.out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    data = out / "accuracy_data"
    data.mkdir(exist_ok=True)
    if a.replot:
        import json
        import tempfile
        for name in a.only or CASES:
            with tempfile.TemporaryDirectory() as tmp:
                write_plots(json.loads((data / name / "accuracy.json").read_text()),
                            out / "figures" / f"accuracy_{name}.png", Path(tmp) / "accuracy.svg")
            print(f"{name}: docs/figures/accuracy_{name}.png")
        return 0
    for name in a.only or CASES:
        path, kw = CASES[name]
        t0 = time.perf_counter()
        result = run(ROOT / path, pov=not a.no_pov and shutil.which("povray") is not None, target=1.0,
                     progress=lambda line: print(f"  {name}: {line}", file=sys.stderr, flush=True), **kw)
        result.scene = path
        d = data / name
        paths = write_report(result, d)
        # the figure goes with the docs' others; the data keeps accuracy.json and accuracy.csv
        paths["png"].replace(out / "figures" / f"accuracy_{name}.png")
        paths["svg"].unlink()
        paths["md"].unlink()
        doc = result.as_dict()
        print(to_markdown(doc, image=f"figures/accuracy_{name}.png", heading=2))
        print(target_line(doc["target"]))
        print(f"{name}: {time.perf_counter() - t0:.0f} s, load average at the end "
              f"{' '.join(f'{x:.1f}' for x in os.getloadavg())}\n", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
