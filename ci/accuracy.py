"""What accuracy costs in time: sweep the quality knobs of one scene and score every point.

One scene, one base setting (the manifest's defaults: spp 16, max depth 5, light samples 4,
spectral samples 8). Each knob the scene actually uses is swept on its own around the base, plus
a joint spp x light-samples grid when both apply; every point is rendered ``repeats`` times and
scored against a reference:

- time: the median of the repeats' trace seconds (the two engines' points are measured in
  alternation, so both see the same load on a shared machine; the kernel is compiled, or loaded from the disk
  cache, once per specialisation before its first timed render; that JIT time is reported apart);
- rays traced (camera + secondary + shadow);
- error: mean and p99 Delta E 2000, HDR-FLIP mean (``ci.metrics.compare``) and RMSE in linear light.

The reference is either an EXR of the same size, or ``auto``: a Whitted render well past the
sweep's top in every swept knob (spp 4x the top level, light samples 2x, spectral samples 2x, depth
top + 3; a knob not swept stays at the base), checked to
have stopped changing by rendering the level below it too (the sweep's top) and reporting the mean
Delta E between the two: the "convergence" figure. Errors below it are not resolved.

Adaptive points, beside the uniform ones (with the knob they belong to):

- spp: Whitted's adaptive anti-aliasing (``aa`` adaptive) over a ladder of thresholds x depths;
- light-samples: adaptive area lights (``light_adaptive`` L) at POV-Ray's usual 2^k + 1 grid sizes.

With ``pov=True`` the same scene goes through POV-Ray at the project's spp-matched supersampling
(1/4/9/16 spp), with +AM2 at the same thresholds x depths as Whitted's adaptive points (the same
rule, `tracer.adaptive.povray_options`), with +AM1 (POV-Ray's other method: a pixel that differs from
its neighbours is supersampled R x R) over thresholds x R, and, for soft-shadow scenes, across
area_light grids (the light-samples levels) and the same ``adaptive L`` points; timed by POV-Ray's
own Trace Time and scored against the same reference. Every point records the camera rays it
traced (POV-Ray's: its Pixels + Samples statistic).

``ci.accuracy_report`` writes the json/csv/markdown/plot; ``whitted accuracy`` is the command line.
"""

from __future__ import annotations

import math
import statistics as stats_mod
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

#: /2: settings carry aa, aa_threshold, aa_depth and light_adaptive; points carry antialias (POV-Ray's
#: options) and camera_rays; the adaptive series
SCHEMA = "whitted-accuracy/2"

#: knob name on the command line -> tracer.scene.Settings field
KNOB_FIELDS = {"spp": "spp", "max-depth": "max_depth", "light-samples": "light_samples",
               "spectral-samples": "spectral_samples"}
KNOBS = tuple(KNOB_FIELDS)
#: the base setting every one-knob sweep varies around (the manifest-like defaults)
BASE = {"spp": 16, "max_depth": 5, "light_samples": 4, "spectral_samples": 8, "aa": "stratified",
        "aa_threshold": 0.1, "aa_depth": 3, "light_adaptive": -1}
#: the levels each knob is swept over
LEVELS = {"spp": (1, 4, 9, 16, 36, 64), "max-depth": tuple(range(9)), "light-samples": (1, 2, 4, 8),
          "spectral-samples": (2, 4, 8, 16)}
#: POV-Ray's anti-aliasing points: the spp-matched supersampling (render n x larger with -A, box
#: downsample), and area_light grids for soft-shadow scenes
POV_SPP = (1, 4, 9, 16)
#: the adaptive ladders: Whitted's adaptive AA and POV-Ray's +AM2 over thresholds x depths, POV-Ray's
#: +AM1 over thresholds x R (R x R samples in a pixel it supersamples), and adaptive area lights: the
#: levels L at POV-Ray's usual 2^k + 1 grid sizes
ADAPTIVE = {"thresholds": (0.3, 0.1, 0.03), "depths": (1, 2, 3), "am1_r": (2, 3, 4),
            "light_levels": (0, 1), "light_sizes": (5, 9, 17)}
#: a reference whose last two levels differ by more than this mean Delta E is "not converged"
CONVERGED_DE = 0.1
#: error may rise by this much (mean Delta E) between spp levels and still count as monotone
NOISE_DE = 0.02


class AccuracyError(ValueError):
    """Bad input to the sweep (unknown knob, unusable reference): a usage error."""


def parse_knobs(text: str | None) -> tuple[str, ...]:
    """'spp,max-depth' -> ('spp', 'max-depth'); None or '' -> every knob. Raises AccuracyError."""
    if not text:
        return KNOBS
    names = tuple(k.strip() for k in text.split(",") if k.strip())
    unknown = [k for k in names if k not in KNOB_FIELDS]
    if unknown:
        raise AccuracyError(f"unknown knob {unknown[0]!r} in --knobs; choose from {', '.join(KNOBS)}")
    if not names:
        raise AccuracyError("--knobs names no knob; choose from " + ", ".join(KNOBS))
    return tuple(dict.fromkeys(names))


def knob_use(scene) -> dict[str, tuple[bool, str]]:
    """Which knobs change this scene's pixels: {knob: (used, why)} from `tracer.effects.analyse`."""
    from tracer.effects import analyse
    fx = analyse(scene.with_settings(max_depth=max(scene.settings.max_depth, 1)))
    bounce = fx.reflection or fx.refraction
    return {
        "spp": (True, "every scene: stratified sub-pixel samples, box filter"),
        "max-depth": (bounce, "mirror or glass materials: reflection/refraction rays" if bounce else
                      "no mirror or glass material: no ray bounces, depth changes nothing"),
        "light-samples": (fx.soft_shadows, "area lights: soft shadows sampled N x N" if fx.soft_shadows else
                          "no soft shadows (no area light): light samples change nothing"),
        "spectral-samples": (fx.dispersion, "dispersive glass: white light splits into bands" if fx.dispersion
                             else "no dispersion: spectral samples change nothing"),
    }


def _key(settings: dict, antialias=()) -> tuple:
    return tuple(settings[f] for f in BASE) + tuple(antialias)


def settings_label(s: dict, antialias=()) -> str:
    """One line naming a point's settings; the adaptive ones and POV-Ray's +AM1 options when used."""
    label = (f"spp={s['spp']} depth={s['max_depth']} light={s['light_samples']} "
             f"spectral={s['spectral_samples']}")
    if s.get("aa") == "adaptive":
        label += f" aa=adaptive T={s['aa_threshold']:g} D={s['aa_depth']}"
    if s.get("light_adaptive", -1) >= 0:
        label += f" light-adaptive={s['light_adaptive']}"
    if antialias and s.get("aa") != "adaptive":
        label += " " + " ".join(o for o in antialias if o.startswith(("+AM", "+A", "+R")))
    return label


def am1_options(threshold: float, r: int) -> tuple:
    """POV-Ray's +AM1 (non-recursive supersampling: R x R rays in a pixel that differs from its
    neighbours by the threshold), without jitter and with +AM2's contrast gamma."""
    from tracer.adaptive import AA_GAMMA
    return ("+AM1", f"+A{threshold:.9g}", f"+R{r}", "-J", f"Antialias_Gamma={AA_GAMMA:g}")


def adaptive_plan(base: dict, swept, pov: bool, adaptive: dict) -> tuple[list, list]:
    """The adaptive points (Whitted's, POV-Ray's) of the swept knobs: (series, knob, level, settings,
    antialias) each; POV-Ray's +AM2 and adaptive-light points get their options from the settings."""
    whitted, povray = [], []
    if "spp" in swept:
        for t in adaptive["thresholds"]:
            for d in adaptive["depths"]:
                s = {**base, "aa": "adaptive", "aa_threshold": float(t), "aa_depth": int(d)}
                whitted.append(("adaptive aa", "spp", f"T={t:g} D={d}", s, ()))
                if pov:
                    povray.append(("povray +AM2", "spp", f"T={t:g} D={d}", s, None))
        if pov:
            povray += [("povray +AM1", "spp", f"T={t:g} R={r}", dict(base), am1_options(t, r))
                       for t in adaptive["thresholds"] for r in adaptive["am1_r"]]
    if "light-samples" in swept:
        for lv in adaptive["light_levels"]:
            for n in adaptive["light_sizes"]:
                s = {**base, "light_samples": int(n), "light_adaptive": int(lv)}
                whitted.append((f"light-adaptive {lv}", "light-samples", f"N={n} L={lv}", s, ()))
                if pov:
                    povray.append((f"povray light-adaptive {lv}", "light-samples", f"N={n} L={lv}", s, None))
    return whitted, povray


def reference_settings(levels: dict, base: dict, swept, factor: int = 2) -> dict:
    """Settings well past the sweep's top for every swept knob (factor 2: spp 4x the top, light 2x,
    spectral 2x, depth + 3); factor 1 is the level below (the sweep's top, depth + 2). A knob not
    swept stays at the base in the reference too, so the error measures the swept knobs."""
    from tracer.scene import MAX_SPECTRAL_SAMPLES
    s = dict(base)
    if "spp" in swept:
        n = int(round(max(levels["spp"]) ** 0.5))
        s["spp"] = (n * factor) ** 2
    if "max-depth" in swept:
        s["max_depth"] = max(levels["max-depth"]) + 1 + factor
    if "light-samples" in swept:
        s["light_samples"] = max(levels["light-samples"]) * factor
    if "spectral-samples" in swept:
        s["spectral_samples"] = min(MAX_SPECTRAL_SAMPLES, max(levels["spectral-samples"]) * factor)
    return s


@dataclass
class Measurement:
    engine: str                  # "whitted" or "povray"
    settings: dict
    trace_seconds: float         # median over the repeats
    trace_all: list
    jit_seconds: float | None    # compile/cache-load time paid before this point (None: none needed)
    rays: int | None
    mean_de: float
    p99_de: float
    flip_mean: float
    rmse: float
    wall_seconds: float | None = None
    camera_rays: int | None = None   # Whitted's camera rays; POV-Ray's Pixels + Samples statistic
    antialias: tuple = ()            # POV-Ray's anti-aliasing options (none: -A, the spp supersample)

    def as_dict(self) -> dict:
        return {"engine": self.engine, "settings": dict(self.settings),
                "label": settings_label(self.settings, self.antialias),
                "trace_seconds": self.trace_seconds, "trace_seconds_all": list(self.trace_all),
                "jit_seconds": self.jit_seconds, "rays": self.rays, "camera_rays": self.camera_rays,
                "mean_de": self.mean_de, "p99_de": self.p99_de, "flip_mean": self.flip_mean, "rmse": self.rmse,
                "wall_seconds": self.wall_seconds, "antialias": list(self.antialias)}


@dataclass
class Result:
    """Everything the report writes (``as_dict`` is the accuracy.json document)."""

    scene: str
    width: int
    height: int
    repeats: int
    base: dict
    levels: dict
    knobs: list                  # [{"knob", "swept", "used", "reason", "levels"}]
    reference: dict
    points: list                 # [{"series", "knob", "level", **Measurement.as_dict(), "pareto"}]
    pareto: list                 # labels of the Whitted points on the time/error frontier, cheapest first
    target: dict | None = None
    machine: str = ""
    seconds: float = 0.0
    warnings: list = field(default_factory=list)

    def as_dict(self) -> dict:
        return {"schema": SCHEMA, "software": f"whitted {_version()}", "scene": self.scene,
                "resolution": [self.width, self.height], "repeats": self.repeats, "base": dict(self.base),
                "levels": {k: list(v) for k, v in self.levels.items()}, "knobs": self.knobs,
                "reference": self.reference, "points": self.points, "pareto": self.pareto,
                "target": self.target, "machine": self.machine, "seconds": self.seconds,
                "warnings": list(self.warnings)}


def _version() -> str:
    """The installed distribution's version (ci does not import the command line's package)."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version("whitted")
    except PackageNotFoundError:
        return "unknown"


def score(reference: np.ndarray, image: np.ndarray) -> dict:
    """mean / p99 Delta E 2000, HDR-FLIP mean and linear RMSE of `image` against `reference`."""
    from ci import metrics
    cmp = metrics.compare(reference, image)
    diff = np.asarray(image, np.float64) - np.asarray(reference, np.float64)
    return {"mean_de": float(cmp.stats["mean"]), "p99_de": float(cmp.stats["p99"]),
            "flip_mean": float(cmp.stats["flip_mean"]), "rmse": float(np.sqrt(np.mean(diff * diff)))}


def pareto_front(points: list[tuple[float, float, object]]) -> list:
    """The (time, error, tag) points no other point beats on both (cheapest first): their tags."""
    front, best = [], math.inf
    for t, e, tag in sorted(points, key=lambda p: (p[0], p[1])):
        if e < best:
            front.append(tag)
            best = e
    return front


def cheapest(points: list[dict], target_de: float) -> dict | None:
    """The Whitted point of least trace time with mean Delta E <= target_de (None if none)."""
    ok = [p for p in points if p["engine"] == "whitted" and p["mean_de"] <= target_de]
    return min(ok, key=lambda p: (p["trace_seconds"], p["mean_de"])) if ok else None


class Sweep:
    """Renders and scores points of one scene, each distinct setting once."""

    def __init__(self, scene, reference: np.ndarray, repeats: int, progress):
        self.scene, self.reference, self.repeats, self.progress = scene, reference, repeats, progress
        self.cache: dict = {}
        self.signatures: set = set()
        self.total = 0
        self.done = 0

    def whitted(self, settings: dict) -> Measurement:
        key = ("whitted",) + _key(settings)
        if key in self.cache:
            return self.cache[key]
        from tracer.effects import analyse
        from tracer.render import compile_kernel, render
        scene = self.scene.with_settings(**settings)
        fx = analyse(scene)
        jit = None
        # adaptive anti-aliasing is a specialisation of its own (its `aa` kernel argument)
        signature = (fx.signature, settings["aa"])
        if signature not in self.signatures:     # warm up once per specialisation, untimed
            from tracer.effects import kernel_args
            from tracer.pack import pack
            sources: list = []
            packed = pack(scene, [], sources)
            jit = compile_kernel(scene, packed, fx, kernel_args(scene, packed, fx, sources, []))
            self.signatures.add(signature)
        times, image, rays, camera = [], None, 0, 0
        for _ in range(self.repeats):
            r = render(scene, effects=fx)
            times.append(r.stats.trace_seconds)
            if image is None:
                image, rays, camera = r.image, r.stats.rays, r.stats.camera_rays
        m = Measurement("whitted", dict(settings), float(stats_mod.median(times)), times, jit, int(rays),
                        **score(self.reference, image), camera_rays=int(camera))
        self.cache[key] = m
        self._report(m)
        return m

    def povray(self, settings: dict, antialias: tuple | None = None) -> Measurement:
        """POV-Ray's point; antialias: its anti-aliasing options (None: those matching the settings,
        `tracer.adaptive.povray_options`: +AM2 for adaptive settings, else -A and the spp supersample)."""
        from pov_export.povray import render_povray, sample_counts
        from tracer.adaptive import povray_options
        scene = self.scene.with_settings(**settings)
        antialias = tuple(povray_options(scene.settings) if antialias is None else antialias)
        key = ("povray",) + _key(settings, antialias)
        if key in self.cache:
            return self.cache[key]
        times, walls, image, camera = [], [], None, None
        for _ in range(self.repeats):
            r = render_povray(scene, antialias=antialias)
            times.append(r.trace_seconds if r.trace_seconds is not None else r.wall_seconds)
            walls.append(r.wall_seconds)
            if image is None:
                image, counts = r.image, sample_counts(r.log)
                camera = None if counts is None else sum(counts)
        m = Measurement("povray", dict(settings), float(stats_mod.median(times)), times, None, None,
                        **score(self.reference, image), wall_seconds=float(stats_mod.median(walls)),
                        camera_rays=camera, antialias=antialias)
        self.cache[key] = m
        self._report(m)
        return m

    def _report(self, m: Measurement) -> None:
        self.done += 1
        rays = "" if m.rays is None else f", {m.rays / 1e6:.2f} M rays"
        jit = "" if not m.jit_seconds else f" (+{m.jit_seconds:.2f}s JIT)"
        self.progress(f"[{self.done}/{self.total}] {m.engine} {settings_label(m.settings, m.antialias)}: "
                      f"trace {m.trace_seconds:.3f}s{jit}{rays}, mean dE {m.mean_de:.3f}, p99 {m.p99_de:.2f}, "
                      f"FLIP {m.flip_mean:.4f}")


def check_reference_file(path, width: int, height: int) -> np.ndarray:
    """Read a reference image and check its size; AccuracyError with one message otherwise."""
    from tracer.image import ImageError, read_image
    p = Path(path)
    if not p.is_file():
        raise AccuracyError(f"{p}: reference image not found")
    try:
        image = read_image(p)
    except ImageError as exc:
        raise AccuracyError(str(exc)) from None
    if image.shape[:2] != (height, width):
        raise AccuracyError(f"{p}: reference is {image.shape[1]}x{image.shape[0]}, the sweep renders "
                            f"{width}x{height} (give --res {image.shape[1]} {image.shape[0]})")
    return image


def run(scene_path, *, knobs=KNOBS, reference="auto", pov: bool = False, width: int = 160,
        height: int = 120, repeats: int = 3, target: float | None = None, base: dict | None = None,
        levels: dict | None = None, pov_spp=POV_SPP, camera=None, frame=None, progress=None,
        converged_de: float = CONVERGED_DE, reference_image: np.ndarray | None = None,
        reference_scale: int = 2, adaptive: dict | None = None) -> Result:
    """Run the sweep of `scene_path` (see the module docstring) and return its Result.

    knobs: the knobs asked for (a knob the scene does not use is skipped with its reason);
    reference: "auto" or the path of an EXR of width x height (`reference_image`: its pixels, already
    read and checked by `check_reference_file`); base/levels: override BASE/LEVELS entries;
    reference_scale: how far past the top the auto reference goes (2: spp 4x, light and spectral 2x,
    depth + 3; 4: spp 16x, 4x, depth + 5), its convergence check renders the level at half that scale.
    adaptive: override ADAPTIVE entries (an empty tuple leaves that ladder out).
    """
    from usd_io import load_scene

    from ci.regress import machine
    t_start = time.perf_counter()
    progress = progress or (lambda line: None)
    unknown = [k for k in knobs if k not in KNOB_FIELDS]
    if unknown:
        raise AccuracyError(f"unknown knob {unknown[0]!r}; choose from {', '.join(KNOBS)}")
    base = {**BASE, **(base or {})}
    adaptive = {k: tuple(v) for k, v in {**ADAPTIVE, **(adaptive or {})}.items()}
    levels = {k: tuple(v) for k, v in {**LEVELS, **(levels or {})}.items()}
    for s in levels["spp"]:
        if int(round(s ** 0.5)) ** 2 != s:
            raise AccuracyError(f"spp level {s} is not a perfect square")
    if int(reference_scale) != reference_scale or reference_scale < 2:
        raise AccuracyError(f"reference scale must be an integer >= 2, got {reference_scale!r}")
    if reference != "auto" and reference_image is None:
        reference_image = check_reference_file(reference, width, height)

    conv = load_scene(scene_path, width=width, height=height, camera=camera, frame=frame,
                      spp=base["spp"], max_depth=base["max_depth"], light_samples=base["light_samples"],
                      spectral_samples=base["spectral_samples"])
    scene = conv.scene
    warnings = list(conv.warnings)
    used = knob_use(scene)
    knob_rows, swept = [], []
    for k in KNOBS:
        on, why = used[k]
        asked = k in knobs
        row = {"knob": k, "used": on, "swept": on and asked, "levels": list(levels[k]),
               "reason": why if asked or not on else "not asked for (--knobs): held at the base, in the reference too"}
        knob_rows.append(row)
        if row["swept"]:
            swept.append(k)
        else:
            progress(f"skip {k}: {row['reason']}")

    grid = "spp" in swept and "light-samples" in swept
    pov_points = []    # (series, knob, level, settings, antialias: None = from the settings)
    if pov:
        pov_points = [("povray spp", "spp", s, {**base, "spp": s}, None) for s in pov_spp]
        if "light-samples" in swept:
            pov_points += [("povray light-samples", "light-samples", n, {**base, "light_samples": n}, None)
                           for n in levels["light-samples"]]

    plan = []          # (series, knob, level, settings, antialias)
    for k in swept:
        f = KNOB_FIELDS[k]
        plan += [(k, k, v, {**base, f: v}, ()) for v in levels[k]]
    if grid:
        plan += [("grid spp x light-samples", "spp x light-samples", f"{s}x{n}",
                  {**base, "spp": s, "light_samples": n}, ())
                 for s in levels["spp"] for n in levels["light-samples"]]
    more_whitted, more_pov = adaptive_plan(base, swept, pov, adaptive)
    plan += more_whitted
    pov_points += more_pov

    # the reference
    ref_doc = {"kind": "auto" if reference_image is None else "file"}
    sweep = Sweep(scene, None, repeats, progress)
    sweep.total = len({_key(p[3]) for p in plan}) + len({_key(p[3], p[4] or ()) for p in pov_points})
    if reference_image is None:
        from tracer.render import render
        ref_s = reference_settings(levels, base, swept, reference_scale)
        prev_s = reference_settings(levels, base, swept, reference_scale // 2)
        t0 = time.perf_counter()
        progress(f"reference: {settings_label(ref_s)}")
        ref_r = render(scene.with_settings(**ref_s))
        progress(f"reference: done in {ref_r.stats.trace_seconds:.2f}s; convergence check against "
                 f"{settings_label(prev_s)}")
        prev_r = render(scene.with_settings(**prev_s))
        reference_image = ref_r.image
        conv_de = score(reference_image, prev_r.image)
        ref_doc.update(scale=reference_scale, settings=ref_s, previous_settings=prev_s, convergence_mean_de=conv_de["mean_de"],
                       convergence_p99_de=conv_de["p99_de"], converged=conv_de["mean_de"] <= converged_de,
                       tolerance_de=converged_de, trace_seconds=ref_r.stats.trace_seconds,
                       previous_trace_seconds=prev_r.stats.trace_seconds, rays=ref_r.stats.rays,
                       seconds=time.perf_counter() - t0)
        verdict = "converged" if ref_doc["converged"] else "NOT converged"
        progress(f"reference: {verdict}, mean dE {conv_de['mean_de']:.4f} between its last two levels "
                 f"(tolerance {converged_de:g})")
        if not ref_doc["converged"]:
            warnings.append(f"the reference is not converged: its last two levels differ by mean Delta E "
                            f"{conv_de['mean_de']:.3f} > {converged_de:g}; errors below that are not resolved")
    else:
        ref_doc.update(scale=None, path=str(reference), settings=None, convergence_mean_de=None, converged=None)
    sweep.reference = np.asarray(reference_image, np.float64)

    # measure the two engines' points in alternation, so that both see the same load on a shared
    # machine; the rows then come from the sweep's cache in the plan's order
    for k in range(max(len(plan), len(pov_points))):
        if k < len(plan):
            sweep.whitted(plan[k][3])
        if k < len(pov_points):
            sweep.povray(pov_points[k][3], pov_points[k][4])
    rows = []
    for series, knob, level, s, _ in plan:
        m = sweep.whitted(s)
        rows.append({"series": series, "knob": knob, "level": level, **m.as_dict()})
    for series, knob, level, s, antialias in pov_points:
        m = sweep.povray(s, antialias)
        rows.append({"series": series, "knob": knob, "level": level, **m.as_dict()})

    uniq = {r["label"]: r for r in rows if r["engine"] == "whitted"}
    front = pareto_front([(r["trace_seconds"], r["mean_de"], lbl) for lbl, r in uniq.items()])
    for r in rows:
        r["pareto"] = r["engine"] == "whitted" and r["label"] in front
    target_doc = None
    if target is not None:
        best = cheapest(rows, target)
        target_doc = {"mean_de": target, "point": None if best is None else
                      {k: best[k] for k in ("label", "settings", "trace_seconds", "mean_de", "p99_de")}}
    return Result(scene=str(scene_path), width=width, height=height, repeats=repeats, base=base,
                  levels={k: list(v) for k, v in levels.items()}, knobs=knob_rows, reference=ref_doc,
                  points=rows, pareto=front, target=target_doc, machine=machine(),
                  seconds=time.perf_counter() - t_start, warnings=warnings)
