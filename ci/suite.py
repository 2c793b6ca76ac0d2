"""Run scene cases: render with Whitted and POV-Ray, compare, gate, write the artifacts.

One case = one scene of the manifest. The cross tier compares Whitted against
POV-Ray; the self tier compares Whitted against its stored baseline EXR
(`scenes/baselines/NAME.exr`). Results are plain dicts in the shape of the
report's summary (see ci.report), so they cross process boundaries for -j N.
"""

from __future__ import annotations

import os
import shlex
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ci import heatmap, metrics
from ci.heatmap import DE_SCALE, FLIP_SCALE
from ci.gates import FAIL, MISSING, judge, worst
from ci.manifest import SceneCase
from ci.povcache import render_cached
from tracer.image import ImageError, read_image, write_display, write_image



@dataclass(frozen=True)
class Renders:
    """The two images of a case and what it took to make them."""

    whitted: np.ndarray
    povray: np.ndarray | None
    times: dict
    problems: tuple
    warnings: tuple


#: Sampling settings an override may give, passed to `usd_io.load_scene` as they are; POV-Ray gets
#: the anti-aliasing that matches them (`ci.povcache.render_cached`).
SAMPLING_KEYS = ("spectral_samples", "light_samples", "light_adaptive", "aa", "aa_threshold", "aa_depth")


def load_case_scene(case: SceneCase, **overrides):
    """Convert the case's stage with its settings; overrides may also give camera and frame."""
    from usd_io import load_scene
    s = {**case.settings, **overrides}
    extra = {k: s[k] for k in SAMPLING_KEYS if k in s}
    return load_scene(case.path, width=s["width"], height=s["height"], spp=s["spp"], max_depth=s["max_depth"],
                      camera=s.get("camera"), frame=s.get("frame"), **extra)


def render_both(case: SceneCase, *, pov_threads=None, pov_cache=None, mutate=None, **overrides) -> Renders:
    """Render the case with both engines. `mutate(scene) -> scene` alters only Whitted's copy
    (used by the tests that inject faults)."""
    from tracer.render import render
    problems, times = [], {}
    conv = load_case_scene(case, **overrides)
    scene = conv.scene
    wscene = mutate(scene) if mutate else scene
    t0 = time.perf_counter()
    result = render(wscene)
    times["whitted_trace"] = result.stats.trace_seconds
    times["whitted_total"] = time.perf_counter() - t0
    if result.stats.nonfinite_samples:
        problems.append(f"{result.stats.nonfinite_samples} NaN/inf samples in the Whitted render")
    povray = None
    try:
        pov = render_cached(scene, threads=pov_threads, directory=pov_cache)
        povray = pov.image
        times.update(povray_trace=pov.trace_seconds, povray_wall=pov.wall_seconds, povray_cached=pov.cached)
    except Exception as exc:   # a POV-Ray failure is this case's failure, not the suite's
        problems.append(f"POV-Ray failed: {exc}")
    return Renders(result.image.astype(np.float32), povray, times, tuple(problems),
                   tuple(conv.warnings) + tuple(result.warnings))


def tier_result(reference: np.ndarray, test: np.ndarray, gates: dict, extra_problems=()) -> tuple[dict, object]:
    """Compare and judge one tier; returns (summary entry, Comparison)."""
    cmp = metrics.compare(reference, test)
    verdict = judge(cmp.stats, gates, tuple(cmp.problems) + tuple(extra_problems))
    entry = {"status": verdict.status, "stats": _plain(cmp.stats), "gates": dict(gates),
             "broken": list(verdict.broken), "warned": list(verdict.warned)}
    return entry, cmp


def _plain(stats: dict) -> dict:
    return {k: (None if v is None else float(v)) for k, v in stats.items()}


def run_case(case: SceneCase, report_dir: Path, *, baselines: Path, update_baselines: bool = False,
             pov_threads=None, pov_cache=None, command_prefix: str = "whitted") -> dict:
    """Run one case and write its artifacts under report_dir/NAME/; returns its summary entry."""
    t_start = time.perf_counter()
    out = Path(report_dir) / case.name
    out.mkdir(parents=True, exist_ok=True)
    entry = {"name": case.name, "file": _display_path(case.path), "description": case.description,
             "effects": list(case.effects), "settings": dict(case.settings), "reasons": dict(case.reasons),
             "images": {}, "problems": [], "warnings": [], "tiers": {}}
    s = case.settings
    entry["commands"] = {
        "reproduce": f"{command_prefix} compare {shlex.quote(_display_path(case.path))} --res {s['width']} "
                     f"{s['height']} --spp {s['spp']} --max-depth {s['max_depth']}",
        "update": f"{command_prefix} regress {shlex.quote(_display_path(case.path.parent))} "
                  f"--update-baselines --only {shlex.quote(case.name)}",
    }
    try:
        r = render_both(case, pov_threads=pov_threads, pov_cache=pov_cache)
    except Exception as exc:
        entry["problems"].append(f"could not render: {exc}")
        entry["status"] = FAIL
        entry["tiers"] = {"cross": {"status": FAIL, "broken": [str(exc)], "warned": [], "stats": {}, "gates": {}}}
        entry["times"] = {"total": time.perf_counter() - t_start}
        return entry
    entry["problems"].extend(r.problems)
    entry["warnings"].extend(r.warnings)
    entry["times"] = dict(r.times)
    images = entry["images"]
    write_image(out / "whitted.png", r.whitted)
    images["whitted"] = f"{case.name}/whitted.png"
    statuses = []
    if r.povray is not None:
        t0 = time.perf_counter()
        cross, cmp = tier_result(r.povray, r.whitted, case.gates["cross"], r.problems)
        entry["times"]["compare"] = time.perf_counter() - t0
        entry["tiers"]["cross"] = cross
        statuses.append(cross["status"])
        write_image(out / "povray.png", r.povray)
        write_display(out / "de2000.png", heatmap.heatmap(cmp.de2000, DE_SCALE, "inferno"))
        write_display(out / "flip.png", heatmap.heatmap(cmp.flip, FLIP_SCALE, "magma"))
        panels = [heatmap.encode_srgb(r.whitted), heatmap.encode_srgb(r.povray),
                  heatmap.heatmap(cmp.de2000, DE_SCALE, "inferno"), heatmap.heatmap(cmp.flip, FLIP_SCALE, "magma")]
        write_display(out / "strip.png", heatmap.strip(panels, ["Whitted", "POV-Ray", "Delta E 0-10", "FLIP 0-1"]))
        images.update(povray=f"{case.name}/povray.png", de_heatmap=f"{case.name}/de2000.png",
                      flip_heatmap=f"{case.name}/flip.png", strip=f"{case.name}/strip.png")
        if cross["status"] == FAIL:   # keep the linear pair for whoever investigates
            write_image(out / "whitted.exr", r.whitted, half=False)
            write_image(out / "povray.exr", r.povray, half=False)
    else:
        entry["tiers"]["cross"] = {"status": FAIL, "broken": list(r.problems), "warned": [], "stats": {},
                                   "gates": case.gates["cross"]}
        statuses.append(FAIL)
    # self tier against the stored baseline
    base = Path(baselines) / f"{case.name}.exr"
    if update_baselines:
        entry["baseline_update"] = _update_baseline(base, r.whitted)
    if base.is_file():
        try:
            reference = read_image(base)
            selfr, scmp = tier_result(reference, r.whitted, case.gates["self"])
            write_image(out / "baseline.png", reference)
            write_display(out / "self_de2000.png", heatmap.heatmap(scmp.de2000, DE_SCALE, "inferno"))
            images.update(baseline=f"{case.name}/baseline.png", self_heatmap=f"{case.name}/self_de2000.png")
        except (ImageError, ValueError) as exc:
            selfr = {"status": FAIL, "broken": [f"baseline {base}: {exc}"], "warned": [], "stats": {},
                     "gates": case.gates["self"]}
        entry["tiers"]["self"] = selfr
        statuses.append(selfr["status"])
    else:
        entry["tiers"]["self"] = {"status": MISSING,
                                  "note": f"no baseline: run `{entry['commands']['update']}`"}
    entry["status"] = worst(*statuses, FAIL if entry["problems"] else "PASS")
    entry["times"]["total"] = time.perf_counter() - t_start
    return entry


def _update_baseline(path: Path, image: np.ndarray) -> str:
    """Write the new baseline; say whether it changed (and by how much)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.is_file():
        old = read_image(path)
        new16 = image.astype(np.float16).astype(np.float32)
        if old.shape == new16.shape and np.array_equal(old, new16):
            return "unchanged"
        change = metrics.compare(old, image).stats["mean"] if old.shape == image.shape else float("nan")
        write_image(path, image)
        return f"changed (mean Delta E {change:.4f} from the old baseline)"
    write_image(path, image)
    return "new"


def _display_path(path: Path) -> str:
    """A path relative to the working directory when it is inside it (for commands people copy)."""
    try:
        return os.path.relpath(path)
    except ValueError:
        return str(path)
