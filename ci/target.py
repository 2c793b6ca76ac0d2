"""Target-error mode: the cheapest sampling setting whose mean Delta E meets a target.

Two sources, and the choice says which it used:

- a measured frontier: the accuracy.json of `whitted accuracy` for the scene (its Whitted points,
  uniform and adaptive, each with its trace time and mean Delta E), the cheapest point under the
  target;
- a pilot: the frame rendered small (PILOT_WIDTH wide, the frame's aspect) with every candidate
  setting (`candidates`: stratified spp, adaptive anti-aliasing thresholds and depths, and for
  scenes with area lights the light-sample grids, uniform and adaptive), each scored against a
  pilot reference (stratified REFERENCE_SPP, a REFERENCE_LIGHT_SAMPLES grid for area lights).
  The cheapest is the one that traced the fewest rays (camera, secondary and shadow): a count, so
  the same pilot makes the same choice on any machine and under any load, where a pilot's trace
  times of a few milliseconds are noise. A small image has more of its pixels on edges than the
  full frame, so its anti-aliasing error is the larger of the two: the pilot errs on the safe side,
  which `check` measures.

`check` renders another frame (one the pilot never saw: a held-back frame of an animation) with
the chosen setting and its own pilot reference and says whether it still meets the target.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

#: pilot image width (the height follows the frame's aspect)
PILOT_WIDTH = 96
#: the pilot reference: stratified spp and, with area lights, a uniform light grid past every candidate's
REFERENCE_SPP = 64
REFERENCE_LIGHT_SAMPLES = 16
#: the candidate settings of a pilot
UNIFORM_SPP = (1, 4, 9, 16, 36)
ADAPTIVE = tuple((t, d) for t in (0.3, 0.1, 0.03) for d in (1, 2, 3))
LIGHT = ((4, -1), (8, -1), (9, 0), (17, 0))      # (light samples, light_adaptive)
#: the sampling fields a choice sets (tracer.scene.Settings)
FIELDS = ("spp", "aa", "aa_threshold", "aa_depth", "light_samples", "light_adaptive")


class TargetError(ValueError):
    """A target that cannot be used (a bad frontier file): a usage error."""


@dataclass(frozen=True)
class Choice:
    """The setting picked for a target, how it was picked, and what it measured."""

    target: float
    settings: dict | None        # FIELDS -> value; None: nothing measured meets the target
    source: str                  # "pilot" or "frontier"
    detail: str                  # one line: what was measured, where
    mean_de: float | None        # the chosen point's mean Delta E (pilot or frontier)
    trace_seconds: float | None

    def describe(self) -> str:
        if self.settings is None:
            return f"target mean Delta E {self.target:g}: no {self.source} setting meets it ({self.detail})"
        return (f"target mean Delta E {self.target:g}: {flags(self.settings)} from the {self.source} ({self.detail}; "
                f"mean Delta E {self.mean_de:.3f}, trace {self.trace_seconds:.3f}s there)")

    @property
    def sampling(self) -> dict:
        """The Settings fields of the choice (light samples None: the scene keeps its own)."""
        return _scene_settings(self.settings or {})


def flags(s: dict) -> str:
    """The command-line options of a setting."""
    aa = (f"--aa adaptive --aa-threshold {s['aa_threshold']:g} --aa-depth {s['aa_depth']}" if s["aa"] == "adaptive"
          else f"--spp {s['spp']}")
    light = f" --light-samples {s['light_samples']}" if s.get("light_samples") else ""
    if s.get("light_adaptive", -1) >= 0:
        light += f" --light-adaptive {s['light_adaptive']}"
    return aa + light


def candidates(soft_shadows: bool) -> list[dict]:
    """Every setting a pilot tries: stratified and adaptive anti-aliasing, times the light grids."""
    aa = [dict(spp=n, aa="stratified", aa_threshold=0.1, aa_depth=3) for n in UNIFORM_SPP]
    aa += [dict(spp=1, aa="adaptive", aa_threshold=t, aa_depth=d) for t, d in ADAPTIVE]
    if not soft_shadows:
        return [{**a, "light_samples": None, "light_adaptive": -1} for a in aa]
    return [{**a, "light_samples": n, "light_adaptive": la} for a in aa for n, la in LIGHT]


def _scene_settings(s: dict) -> dict:
    """The Settings fields of a choice (light samples None: the scene keeps its own)."""
    return {k: v for k, v in s.items() if k in FIELDS and v is not None}


def _pilot_scene(scene_path, frame, camera, aspect_of):
    from usd_io import load_scene
    w0, h0 = aspect_of
    width = min(PILOT_WIDTH, w0)
    height = max(1, round(width * h0 / w0))
    conv = load_scene(scene_path, frame=frame, camera=camera, width=width, height=height)
    return conv.scene


def _reference(scene, soft: bool):
    from tracer.render import render
    extra = {"light_samples": REFERENCE_LIGHT_SAMPLES, "light_adaptive": -1} if soft else {}
    return render(scene.with_settings(spp=REFERENCE_SPP, aa="stratified", **extra)).image


def _measure(scene, s: dict, reference):
    """(mean Delta E, rays traced, trace seconds) of setting s."""
    from ci.accuracy import score
    from tracer.render import render
    r = render(scene.with_settings(**_scene_settings(s)))     # trace time: the kernel's JIT is apart
    return score(reference, r.image)["mean_de"], r.stats.rays, r.stats.trace_seconds


def pilot(scene_path, target: float, *, frame=None, camera=None, size=(640, 480), progress=None) -> Choice:
    """The cheapest candidate whose mean Delta E at pilot size is <= target (see the module docstring)."""
    from tracer.effects import analyse
    progress = progress or (lambda line: None)
    t0 = time.perf_counter()
    scene = _pilot_scene(scene_path, frame, camera, size)
    soft = analyse(scene).soft_shadows
    reference = _reference(scene, soft)
    best = None
    tried = candidates(soft)
    for s in tried:
        de, rays, seconds = _measure(scene, s, reference)
        progress(f"pilot {flags(s)}: mean dE {de:.3f}, {rays:,} rays, trace {seconds:.3f}s")
        if de <= target and (best is None or rays < best[3]):
            best = (s, de, seconds, rays)
    w, h = scene.settings.width, scene.settings.height
    detail = (f"{len(tried)} settings at {w}x{h}, frame {'default' if frame is None else frame:}, "
              f"reference spp {REFERENCE_SPP}, {time.perf_counter() - t0:.1f}s")
    if best is None:
        return Choice(target, None, "pilot", detail, None, None)
    return Choice(target, best[0], "pilot", detail, best[1], best[2])


def from_frontier(path, target: float) -> Choice:
    """The cheapest Whitted point of an accuracy.json (`whitted accuracy --report`) with mean Delta E <= target."""
    from ci.accuracy import cheapest
    p = Path(path)
    try:
        doc = json.loads(p.read_text())
    except OSError as exc:
        raise TargetError(f"{p}: cannot read the frontier ({exc.strerror or exc})") from None
    except json.JSONDecodeError as exc:
        raise TargetError(f"{p}: not an accuracy.json (invalid JSON at line {exc.lineno})") from None
    if not isinstance(doc, dict) or not str(doc.get("schema", "")).startswith("whitted-accuracy/"):
        raise TargetError(f"{p}: not an accuracy.json of `whitted accuracy` (no whitted-accuracy schema)")
    points = [q for q in doc.get("points", []) if isinstance(q, dict) and "mean_de" in q and "settings" in q]
    w, h = doc.get("resolution", ["?", "?"])
    detail = f"{p.name}: {len(points)} points at {w}x{h} on {doc.get('machine') or 'an unnamed machine'}"
    best = cheapest(points, target)
    if best is None:
        return Choice(target, None, "frontier", detail, None, None)
    s = best["settings"]
    settings = {"spp": s.get("spp", 1), "aa": s.get("aa", "stratified"), "aa_threshold": s.get("aa_threshold", 0.1),
                "aa_depth": s.get("aa_depth", 3), "light_samples": s.get("light_samples"),
                "light_adaptive": s.get("light_adaptive", -1)}
    return Choice(target, settings, "frontier", detail, best["mean_de"], best["trace_seconds"])


def check(scene_path, choice: Choice, *, frame=None, camera=None, size=(640, 480)) -> tuple[float, bool]:
    """(mean Delta E, meets the target) of the chosen setting on `frame` at pilot size, against that
    frame's own pilot reference."""
    from tracer.effects import analyse
    scene = _pilot_scene(scene_path, frame, camera, size)
    reference = _reference(scene, analyse(scene).soft_shadows)
    de, _, _ = _measure(scene, choice.settings, reference)
    return de, de <= choice.target
