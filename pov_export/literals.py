"""Numbers, vectors, colours and matrices as SDL text: exact and locale-independent.

Floats are written with Python's shortest round-trip repr, so POV-Ray (which
parses numbers as C doubles) reads back exactly the float64 the tracer uses;
the same scene always gives the same bytes. Mesh-sized arrays go through
`vector_rows`/`index_rows`, which write the same text a whole array at a time
(a few bytes passes; `pov_export.rowtext` has a compiled twin for very large meshes).

POV-Ray keeps colours in single precision (measured on 3.7.0.10: a light of ``rgb 1e39``
renders infinite whatever it lights, ``rgb 1e37`` does not), so `emitted` refuses a
colour beyond the largest 32-bit float with a `PovrayExportError` naming its source.
"""

from __future__ import annotations

import math

import numpy as np
import orjson

#: Separator between rows of a mesh2 block (rows of `vector_rows` / `index_rows`).
ROW_SEP = b",\n    "
#: Below this magnitude orjson's notation is not repr's (``0.00001``, ``1e-7``; repr ``1e-05``, ``1e-07``):
#: `vector_rows` writes those values with `num`.
_REPR_BELOW = 1e-4
#: Share of a chunk's values up to which the integral ones are written by `num` too (one orjson
#: pass), rather than by stripping orjson's ".0" from the whole text (two more passes).
_MARK_AT_MOST = 0.02

from pov_export.errors import PovrayExportError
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


def require_finite(values: np.ndarray) -> None:
    """ValueError naming the first non-finite value, as `num` refuses it."""
    bad = ~np.isfinite(values)
    if np.any(bad):
        raise ValueError(f"cannot write a non-finite number to SDL: {float(values[bad].flat[0])}")


_BRACKETS = bytes.maketrans(b"[]", b"<>")


def _rows(values: np.ndarray, per_line: int) -> bytes:
    """``<a, b, c>`` items, `per_line` to a row, rows joined by ROW_SEP, as orjson writes each number.

    orjson writes the (N, d) array as ``[[a,b,c],[d,e,f]]``: brackets become angle brackets, every
    comma gains its space, and the space before every `per_line`-th ``<`` becomes the row break."""
    if len(values) == 0:
        return b""
    text = orjson.dumps(np.ascontiguousarray(values), option=orjson.OPT_SERIALIZE_NUMPY)[1:-1]
    text = text.translate(_BRACKETS).replace(b",", b", ")
    starts = np.flatnonzero(np.frombuffer(text, dtype=np.uint8) == ord("<"))
    breaks = (starts[per_line::per_line] - 1).tolist()      # the space before each row's first item
    return ROW_SEP[1:].join([text[a + 1:b] for a, b in zip([-1, *breaks], [*breaks, len(text)])])


def vector_rows(vectors, per_line: int = 4) -> bytes:
    """(N, d) floats as ``<a, b, c>, <d, e, f>, ...``, `per_line` vectors a row, rows joined by ROW_SEP:
    the text `vec` gives each vector, written a whole array at once.

    orjson writes each float as its shortest round-trip decimal, the digits repr writes. Where the
    notations differ the text is mended to repr's: values below 1e-4 are written by `num`, integral
    values lose orjson's ``.0`` (or, when they are few, are written by `num` as well); -0 is written
    as 0, as `num` does."""
    v = np.asarray(vectors, dtype=np.float64)
    require_finite(v)
    v = v + 0.0                                   # -0.0 + 0.0 is +0.0: `num` writes both as 0
    small = (v != 0.0) & (np.abs(v) < _REPR_BELOW)
    integral = v == np.trunc(v)                   # orjson writes these "3.0", num "3"
    if np.count_nonzero(small | integral) <= _MARK_AT_MOST * v.size:
        return _rows_marking(v, small | integral, per_line)   # few: one pass, each written by num
    text = _rows_marking(v, small, per_line)
    if np.any(integral[..., :-1]):
        text = text.replace(b".0,", b",")
    if np.any(integral[..., -1:]):
        text = text.replace(b".0>", b">")
    return text


def _rows_marking(v: np.ndarray, marked: np.ndarray, per_line: int) -> bytes:
    """`_rows` with the `marked` values written by `num`: they go through orjson as NaN, whose
    ``null`` marks their place in the text."""
    if not np.any(marked):
        return _rows(v, per_line)
    nans = v.copy()
    nans[marked] = np.nan
    pieces = _rows(nans, per_line).split(b"null")
    return pieces[0] + b"".join(num(x).encode() + piece for x, piece in zip(v[marked].tolist(), pieces[1:]))


def index_rows(triples, tags=None, per_line: int = 4) -> bytes:
    """(T, 3) integers as ``<a, b, c>, ...`` rows (as `vector_rows`), or with `tags` (T,) each item
    ``<a, b, c>, k`` (a mesh2 face with its texture index), or with `tags` (T, 3) ``<a, b, c>, k0, k1, k2``
    (a face whose three corners' textures POV-Ray interpolates)."""
    t = np.asarray(triples, dtype=np.int64)
    if tags is None or len(t) == 0:
        return _rows(t.reshape(-1, 3), per_line)
    tags = np.asarray(tags, dtype=np.int64).reshape(len(t), -1)
    flat = np.column_stack([t, tags]).ravel().tolist()
    n = len(t)
    item = "<%d, %d, %d>" + ", %d" * tags.shape[1]
    line = ", ".join([item] * per_line)
    rows = ROW_SEP.decode().join([line] * (n // per_line) + ([", ".join([item] * (n % per_line))]
                                                             if n % per_line else []))
    return (rows % tuple(flat)).encode()
