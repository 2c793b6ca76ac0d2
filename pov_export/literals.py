"""Numbers, vectors, colours and matrices as SDL text: exact and locale-independent.

Floats are written with Python's shortest round-trip repr, so POV-Ray (which
parses numbers as C doubles) reads back exactly the float64 the tracer uses;
the same scene always gives the same bytes.
"""

from __future__ import annotations

import math

import numpy as np


def num(x) -> str:
    """A finite float as its shortest exact decimal (``0.1``, ``1e-05``, ``-2.5``); ``-0`` becomes ``0``."""
    f = float(x)
    if not math.isfinite(f):
        raise ValueError(f"cannot write a non-finite number to SDL: {f}")
    if f == 0.0:
        return "0"
    text = repr(f)
    return text[:-2] if text.endswith(".0") else text


def vec(v) -> str:
    """``<a, b, c>`` (any length)."""
    return "<" + ", ".join(num(c) for c in np.asarray(v, dtype=np.float64).ravel()) + ">"


def rgb(c) -> str:
    """``rgb <r, g, b>``."""
    return "rgb " + vec(c)


def matrix(m) -> str:
    """POV-Ray's ``matrix <12 numbers>`` for a column-vector 4x4 object-to-world matrix M.

    POV-Ray multiplies row vectors (p' = p * A, A 4x3), so its rows are the images
    of x, y, z and the translation: the first three columns of M, then its last column.
    """
    m = np.asarray(m, dtype=np.float64)
    values = [m[r, c] for c in range(4) for r in range(3)]
    return "matrix <" + ", ".join(num(v) for v in values) + ">"
