"""Adaptive anti-aliasing: the kernel argument `aa` and the contrast that decides where to split.

What (docs/shading.md, "Adaptive anti-aliasing"): POV-Ray's `+AM2` method, deterministic. A tile
first traces the corners of all its pixels. A pixel is then a square with four known corners; a
square whose corners all agree (every pair's contrast below the threshold) is the mean of its
corners; one where any pair differs by the threshold or more is split into four squares by
tracing its centre and edge midpoints, down to `depth` splits (2^depth + 1 samples per pixel
edge). The pixel is the mean of its squares. Samples lie on a lattice of spacing 2^-depth pixels,
so a sample's value depends only on its position: the image does not depend on the thread count,
the tile order or the frame's tiling (a tile traces its own corners, so the corners on a seam
between two tiles are traced by both).

The contrast is POV-Ray's: the sum over r, g, b of the absolute differences of the colours
encoded with gamma 2.5 (tracetask.cpp, `ColourDistanceRGBT` of `GammaCurve::Encode(aaGamma, c)`,
`Antialias_Gamma` 2.5). So `--aa-threshold T --aa-depth D` is POV-Ray's `+AM2 +A T +R D+1`
(SubdivideOnePixel starts at level +R - 1), and the two renderers split the same pixels. Gamma
encoding makes a step in a dark region count as much as a step a viewer sees as equal in a bright
one, which a linear difference would not.

Why a kernel argument: stratified sampling (`aa` None) keeps its kernel exactly as it was (the
branch is pruned); adaptive runs are a specialisation of their own.
"""

from __future__ import annotations

from collections import namedtuple

from numba import njit

from tracer.scene import AA_ADAPTIVE, Settings
from tracer.vec import JIT

#: POV-Ray's default Antialias_Gamma: the contrast is measured on colours raised to 1 / AA_GAMMA.
AA_GAMMA = 2.5

AdaptiveAA = namedtuple("AdaptiveAA", [
    "threshold",  # float: split a square where two corners' contrast is >= this
    "depth",      # int: at most this many splits (lattice spacing 2^-depth pixels)
])


def kernel_aa(settings: Settings):
    """The `aa` kernel argument: None for stratified sampling, else the adaptive settings."""
    if settings.aa != AA_ADAPTIVE:
        return None
    return AdaptiveAA(threshold=float(settings.aa_threshold), depth=int(settings.aa_depth))


def povray_options(settings: Settings) -> list[str]:
    """POV-Ray's command-line options for the same anti-aliasing (no jitter, gamma 2.5)."""
    if settings.aa != AA_ADAPTIVE:
        return []
    return ["+AM2", f"+A{settings.aa_threshold:.9g}", f"+R{settings.aa_depth + 1}", "-J",
            f"Antialias_Gamma={AA_GAMMA:g}"]


@njit(inline="always", **JIT)
def encode(c):
    """A linear channel value encoded for the contrast (negative values count as 0)."""
    return max(c, 0.0) ** (1.0 / AA_GAMMA)


@njit(inline="always", **JIT)
def contrast(buf, a, b):
    """POV-Ray's contrast of samples a and b: rows of buf whose columns 4:7 hold encoded colours."""
    return abs(buf[a, 4] - buf[b, 4]) + abs(buf[a, 5] - buf[b, 5]) + abs(buf[a, 6] - buf[b, 6])
