"""`--target DE`: pick the sampling before the first frame renders, and say how it was picked.

The setting comes from `ci.target`: a measured frontier (`--target-frontier accuracy.json`) or a pilot
of the plan's first frame. With more than one frame, the plan's last frame is held back from the
pilot and checked with the chosen setting: the run says whether it still meets the target there.
"""

from __future__ import annotations

import dataclasses

from whitted.errors import UsageError
from whitted.options import RenderOptions


def tune_to_target(options: RenderOptions, jobs, report) -> RenderOptions | None:
    """options with the chosen sampling (spp, aa, light samples), or None when nothing measured meets
    the target (reported as an error: the run then fails before rendering)."""
    from ci import target as tgt
    if not jobs:
        return options
    first, last = jobs[0], jobs[-1]
    if options.target_frontier:
        try:
            choice = tgt.from_frontier(options.target_frontier, options.target)
        except tgt.TargetError as exc:
            raise UsageError(str(exc)) from None
    else:
        report.info(f"target mean Delta E {options.target:g}: pilot of {first.scene.name} frame {first.label}")
        choice = tgt.pilot(first.scene, options.target, frame=first.frame, camera=first.camera,
                           size=(first.width, first.height), progress=report.detail)
    if choice.settings is None:
        report.error(choice.describe())
        return None
    report.info(choice.describe())
    if (last.scene, last.frame) != (first.scene, first.frame):
        de, ok = tgt.check(last.scene, choice, frame=last.frame, camera=last.camera, size=(last.width, last.height))
        verdict = "meets the target" if ok else "does NOT meet the target"
        line = (f"held-back {last.scene.name} frame {last.label} (not in the {choice.source}): mean Delta E "
                f"{de:.3f} at pilot size with this setting: {verdict}")
        (report.info if ok else report.warn)(line)
    s = choice.settings
    changes = dict(spp=s["spp"], aa=s["aa"], aa_threshold=s["aa_threshold"], aa_depth=s["aa_depth"],
                   light_adaptive=None if s.get("light_adaptive", -1) < 0 else s["light_adaptive"])
    if s.get("light_samples"):
        changes["light_samples"] = s["light_samples"]
    return dataclasses.replace(options, **changes)
