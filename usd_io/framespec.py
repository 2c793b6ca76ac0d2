"""Frame lists for a batch render: usdrecord's frame specs and husk's start/count/increment.

A frame spec is usdrecord's syntax, parsed by OpenUSD's own
`UsdUtils.TimeCodeRange.CreateFromFrameSpec`: `START[:END[xSTRIDE]]`, both ends
inclusive, several specs joined by commas (`101`, `101:105`, `105:101`,
`101:109x2`, `1:2x0.5`, `1:10,20,30:40x5`). Each part is checked against that
grammar before USD sees it (usd-core 26.11 crashes on `1:`). `husk_frames` is
husk's `-f START -n COUNT -i INC`. Both raise FrameSpecError (a usage error)
with the offending text and an example of what is expected.
"""

from __future__ import annotations

import math
import re

_NUMBER = r"[-+]?(?:\d+(?:\.\d*)?|\.\d+)(?:[eE][-+]?\d+)?"
_PART = re.compile(rf"\s*({_NUMBER})(?::({_NUMBER})(?:x({_NUMBER}))?)?\s*")
MAX_FRAMES = 100_000   # a spec asking for more is a typo (1:1e9), not a render
EXPECTED = "expected START[:END[xSTRIDE]][,...], e.g. 101, 101:105, 101:109x2, 1:2x0.5, 1:10,20"


class FrameSpecError(ValueError):
    """A frame spec or frame range that cannot be used (a usage error)."""


def parse_frame_spec(spec: str) -> list[float]:
    """The frames of a usdrecord frame spec, in order (repeats kept, as usdrecord does)."""
    from pxr import Tf, UsdUtils
    frames: list[float] = []
    for part in spec.split(","):
        if not _PART.fullmatch(part):
            raise FrameSpecError(f"bad frame spec {part.strip() or spec!r}: {EXPECTED}")
        if any(not math.isfinite(float(v)) for v in _PART.fullmatch(part).groups() if v is not None):
            raise FrameSpecError(f"bad frame spec {part.strip()!r}: frames must be finite numbers")
        try:
            codes = UsdUtils.TimeCodeRange.CreateFromFrameSpec(part.strip())
        except Tf.ErrorException as exc:
            reason = str(exc).strip().splitlines()[-1].rsplit(": ", 1)[-1].strip(" '")
            raise FrameSpecError(f"bad frame spec {part.strip()!r}: {reason}") from None
        if not codes.IsValid():
            raise FrameSpecError(f"bad frame spec {part.strip()!r}: {EXPECTED}")
        count = math.floor((codes.endTimeCode.GetValue() - codes.startTimeCode.GetValue()) / codes.stride) + 1
        if len(frames) + count > MAX_FRAMES:
            raise FrameSpecError(f"frame spec {spec!r} asks for more than {MAX_FRAMES:,} frames")
        frames.extend(float(t.GetValue()) for t in codes)
    return frames


def husk_frames(start: float, count: int, increment: float = 1.0) -> list[float]:
    """husk's -f START -n COUNT -i INC: COUNT frames from START, INC apart."""
    if count < 1:
        raise FrameSpecError(f"--frame-count must be at least 1, got {count}")
    if count > MAX_FRAMES:
        raise FrameSpecError(f"--frame-count {count:,} is more than {MAX_FRAMES:,} frames")
    if increment == 0 or not math.isfinite(increment):
        raise FrameSpecError(f"--frame-inc must be a finite non-zero number, got {increment:g}")
    return [start + k * increment for k in range(count)]

