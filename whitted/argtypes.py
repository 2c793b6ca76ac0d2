"""argparse value types shared by every subcommand: one message per kind of bad number."""

from __future__ import annotations

import argparse
import math


def positive(kind):
    """A parser of `kind` (int or float) values > 0; a float must be finite too (nan and inf are refused:
    a nan passes every comparison and would reach the renderer)."""
    def parse(text):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not {'an integer' if kind is int else 'a number'}: {text!r}")
        if not math.isfinite(value):
            raise argparse.ArgumentTypeError(f"must be a finite positive number: {text!r}")
        if value <= 0:
            raise argparse.ArgumentTypeError(f"must be positive: {text!r}")
        return value
    return parse


def frame_increment(text) -> float:
    """husk's -i: a finite non-zero number of frames (0 would render one frame again and again)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}")
    if value == 0 or not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"the frame increment must be a finite non-zero number, got {text!r}")
    return value


def prim_path(text: str) -> str:
    """A prim path option (--camera, --settings): not empty (an empty path would mean "not given" and
    silently pick the default)."""
    if not text.strip():
        raise argparse.ArgumentTypeError(f"an empty prim path ({text!r}): give a path such as /World/Cam, "
                                         "or leave the option out for the default")
    return text


def non_negative_int(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}")
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0: {text!r}")
    return value


def perfect_square(text) -> int:
    """Samples per pixel: a positive perfect square n*n (stratified n x n)."""
    n = positive(int)(text)
    root = int(round(n ** 0.5))
    if root * root != n:
        raise argparse.ArgumentTypeError(f"samples per pixel must be a perfect square (1, 4, 9, 16, ...), got {n}")
    return n


def level(text, maximum: int, what: str, why: str) -> int:
    """An integer in [0, maximum]; the message names `what` and says `why` the bound is there."""
    n = non_negative_int(text)
    if n > maximum:
        raise argparse.ArgumentTypeError(f"{what} must be in [0, {maximum}] ({why}), got {n}")
    return n


def subdiv_level(text) -> int:
    """Subdivision refinement level: 0 (the cage) to usd_io.subdiv_level.MAX_LEVEL."""
    from usd_io.subdiv_level import MAX_LEVEL
    return level(text, MAX_LEVEL, "subdivision level", "each level makes four times the faces")


def spectral_samples(text) -> int:
    """Wavelengths at dispersive glass: 2 to tracer.scene.MAX_SPECTRAL_SAMPLES."""
    from tracer.scene import MAX_SPECTRAL_SAMPLES
    n = positive(int)(text)
    if not 2 <= n <= MAX_SPECTRAL_SAMPLES:
        raise argparse.ArgumentTypeError(f"spectral samples must be in [2, {MAX_SPECTRAL_SAMPLES}], got {n}")
    return n


def aa_threshold(text) -> float:
    """Adaptive anti-aliasing threshold: a finite number >= 0 (0 splits every pixel to the full depth)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}")
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"the threshold must be a finite number >= 0, got {text!r}")
    return value


def aa_depth(text) -> int:
    """Adaptive anti-aliasing depth: 0 (pixel corners only) to tracer.scene.MAX_AA_DEPTH splits."""
    from tracer.scene import MAX_AA_DEPTH
    return level(text, MAX_AA_DEPTH, "the adaptive depth", "each level can take four times the samples")
