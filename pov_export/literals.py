"""Numbers, vectors, colours and matrices as SDL text: exact and locale-independent.

Floats are written with Python's shortest round-trip repr, so POV-Ray (which
parses numbers as C doubles) reads back exactly the float64 the tracer uses;
the same scene always gives the same bytes. Mesh-sized arrays go through
`vector_rows`/`index_rows`, which write the same text a whole array at a time
(orjson, then one compiled pass: `pov_export.rowtext`).

POV-Ray keeps colours in single precision (measured on 3.7.0.10: a light of ``rgb 1e39``
renders infinite whatever it lights, ``rgb 1e37`` does not), so `emitted` refuses a
colour beyond the largest 32-bit float with a `PovrayExportError` naming its source.
"""

from __future__ import annotations

import math

import numpy as np
import orjson

from pov_export.errors import PovrayExportError
from pov_export.rowtext import ROW_SEP, Items, sdl_text
from tracer.printable import printable

#: Largest colour channel POV-Ray holds (its colours are 32-bit floats).
POV_COLOUR_MAX = float(np.finfo(np.float32).max)


def num(x) -> str:
    """A finite float as its shortest exact decimal (``0.1``, ``1e-05``, ``-2.5``); ``-0`` becomes ``0``."""
    f = float(x)
    if not math.isfinite(f):
        raise PovrayExportError(f"cannot write a non-finite number to SDL: {f}")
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


def emitted(c, what: str, file: str = "") -> str:
    """``rgb <r, g, b>`` of an emitted colour; PovrayExportError naming the scene `file` and `what`
    (say ``light /Sun``) when a channel is beyond POV_COLOUR_MAX, where POV-Ray would hold infinity."""
    c = np.asarray(c, dtype=np.float64)
    peak = float(np.max(np.abs(c)))
    if not peak <= POV_COLOUR_MAX:
        where = printable(f"{file}: {what}" if file else what)
        raise PovrayExportError(f"{where}: its POV-Ray colour reaches {peak:.3g}, beyond the largest 32-bit "
                                f"float ({POV_COLOUR_MAX:.3g}) POV-Ray's colours hold: not exported (is its "
                                "intensity or exposure far too high?)")
    return rgb(c)


def _require_finite(values: np.ndarray) -> None:
    bad = ~np.isfinite(values)
    if np.any(bad):
        raise ValueError(f"cannot write a non-finite number to SDL: {float(values[bad].flat[0])}")


def vector_rows(vectors, per_line: int = 4) -> bytes:
    """(N, d) floats as ``<a, b, c>, <d, e, f>, ...``, `per_line` vectors a row, rows joined by ROW_SEP:
    the text `vec` gives each vector, written a whole array at once (orjson's shortest round-trip
    digits, the digits repr writes, put in repr's notation by `pov_export.rowtext`)."""
    v = np.asarray(vectors, dtype=np.float64)
    _require_finite(v)
    if v.size == 0:
        return b""
    v = v.reshape(len(v), -1)
    return sdl_text(_json(v), len(v), v.shape[1], per_line)


def vector_items(vectors) -> Items:
    """(N, d) floats formatted once, each the text `vec` gives it, to be written as rows in any order
    (`pov_export.rowtext.Items.rows`)."""
    v = np.asarray(vectors, dtype=np.float64)
    _require_finite(v)
    v = v.reshape(len(v), -1)
    return Items(_json(v), len(v), v.shape[1])


def _json(values: np.ndarray) -> bytes:
    """orjson's text of `values` as one flat array."""
    return orjson.dumps(np.ascontiguousarray(values).ravel(), option=orjson.OPT_SERIALIZE_NUMPY)


def index_rows(triples, tags=None, per_line: int = 4) -> bytes:
    """(T, 3) integers as ``<a, b, c>, ...`` rows (as `vector_rows`), or with `tags` (T,) each item
    ``<a, b, c>, k`` (a mesh2 face with its texture index)."""
    t = np.asarray(triples, dtype=np.int64)
    if len(t) == 0:
        return b""
    if tags is not None:
        t = np.column_stack([t, np.asarray(tags, dtype=np.int64)])
    return sdl_text(_json(t), len(t), t.shape[1], per_line, tagged=tags is not None, integers=True)
