"""The compiled twin of `pov_export.literals.vector_rows`/`index_rows`, for very large meshes: the
same text, from orjson's and one compiled pass over its bytes.

orjson writes each float's shortest round-trip digits (the digits Python's repr writes) fast, but in
its own notation and as JSON. `_rows` reads those digits back and writes each number as
`pov_export.literals.num` would (repr's notation: scientific below 1e-4 and from 1e16 on, ``.0``
dropped, ``-0`` as ``0``) and the JSON structure as ``<a, b, c>, <d, e, f>,\\n    ...`` rows.
`Items` formats values once to write them many times (a smooth mesh's corners).

The first compiled call in a process costs Numba's start (its target registries and the cached
functions, 0.65 s of CPU on the benchmark machine), so `pov_export.meshes` takes this path only for
a scene whose meshes make millions of rows, where it is repaid.
"""

from __future__ import annotations

import numpy as np
import orjson
from numba import njit

from pov_export.literals import ROW_SEP, require_finite
from tracer.vec import JIT

#: Longest text of one item's number and separators: a 17-digit float in scientific notation
#: (``-1.2345678901234567e-308``, 24) plus ``,\n    `` (6), ``<``, and ``>, `` of a tagged face (3).
ITEM_BOUND = 34
#: Items formatted at a time into an `Items` table.
TABLE_CHUNK = 1 << 16

_COMMA, _POINT, _MINUS, _PLUS, _ZERO = 44, 46, 45, 43, 48
_ROW_BREAK = np.frombuffer(ROW_SEP, dtype=np.uint8)


@njit(**JIT)
def _number(src, i, j, out, n):
    """Write the orjson number src[i:j] at out[n:] in repr's notation (see the module docstring);
    return the new end of out."""
    if src[i] == _MINUS:
        negative = True
        i += 1
    else:
        negative = False
    point = j                        # index in src of the decimal point, j when there is none
    first = -1                       # digit index of the first and last nonzero digits
    last = -1
    count = 0                        # mantissa digits, leading zeros included
    k = i
    while k < j and src[k] != 101 and src[k] != 69:      # up to 'e' / 'E'
        c = src[k]
        if c == _POINT:
            point = k
        else:
            if c != _ZERO:
                if first < 0:
                    first = count
                last = count
            count += 1
        k += 1
    before = count if point == j else point - i          # digits before the point
    exponent = 0
    if k < j:                                            # orjson's exponent
        k += 1
        exp_negative = src[k] == _MINUS
        if src[k] == _MINUS or src[k] == _PLUS:
            k += 1
        while k < j:
            exponent = 10 * exponent + (src[k] - _ZERO)
            k += 1
        if exp_negative:
            exponent = -exponent
    if first < 0:                                        # zero, either sign: "0"
        out[n] = _ZERO
        return n + 1
    if negative:
        out[n] = _MINUS
        n += 1
    e = before - 1 - first + exponent                    # decimal exponent of the first digit
    digits = last - first + 1
    start = i + first                                    # src index of digit t: start + t (+1 past the point)
    positional = -4 <= e <= 15                           # repr's positional range
    point_at = 1                                         # the point goes before this digit
    if positional:
        point_at = e + 1 if e >= 0 else -1
        if e < 0:                                        # 0.000ddd
            out[n] = _ZERO
            out[n + 1] = _POINT
            n += 2
            for _ in range(-e - 1):
                out[n] = _ZERO
                n += 1
    for t in range(digits):
        if t == point_at:
            out[n] = _POINT
            n += 1
        s = start + t
        if s >= point:
            s += 1
        out[n] = src[s]
        n += 1
    if positional:
        for _ in range(e - digits + 1):                  # an integral value's zeros (no ".0", as num)
            out[n] = _ZERO
            n += 1
        return n
    out[n] = 101                                         # 'e', a sign, at least two digits
    out[n + 1] = _MINUS if e < 0 else _PLUS
    n += 2
    e = abs(e)
    width = 3 if e >= 100 else 2
    for p in range(width - 1, -1, -1):
        out[n + p] = _ZERO + e % 10
        e //= 10
    return n + width


@njit(**JIT)
def _rows(src, width, per_line, tagged, integers, out, ends):
    """The flat JSON array `src` (orjson's bytes) as items of `width` numbers, `per_line` items a row,
    into `out`; a tagged item's last number follows its ``>`` (``<a, b, c>, k``). Return the length;
    ends[k] is where item k's text ends.

    Each number is copied as orjson wrote it, which is repr's text but for two notations mended here:
    an integral value's ``.0`` is dropped (``-0.0`` becomes ``0``), and a number with an exponent or
    below 1e-4 (``0.00001``, ``1.5e-7``; rare in a mesh) is rewritten by `_number`."""
    n = 0
    item = 0
    i = 1                                                # past '['
    end = len(src) - 1                                   # the ']'
    column = 0
    in_row = 0
    while i < end:
        if column == 0:
            if in_row == per_line:
                for b in range(len(_ROW_BREAK)):
                    out[n + b] = _ROW_BREAK[b]
                n += len(_ROW_BREAK)
                in_row = 0
            elif n > 0:
                out[n] = _COMMA
                out[n + 1] = 32
                n += 2
            out[n] = 60                                  # '<'
            n += 1
        elif tagged and column == width - 1:
            out[n] = 62                                  # '>, '
            out[n + 1] = _COMMA
            out[n + 2] = 32
            n += 3
        else:
            out[n] = _COMMA
            out[n + 1] = 32
            n += 2
        start = n
        letters = 0                                      # OR of the bytes: bit 64 set by an 'e' only
        while i < end:
            c = src[i]
            if c == _COMMA:
                break
            out[n] = c
            letters |= c
            n += 1
            i += 1
        if not integers:
            first = start + 1 if out[start] == _MINUS else start
            if letters & 64 or (n - first > 5 and out[first + 2] == _ZERO and out[first + 3] == _ZERO
                                and out[first + 4] == _ZERO and out[first + 5] == _ZERO and out[first] == _ZERO):
                n = _number(src, i - (n - start), i, out, start)
            elif out[n - 1] == _ZERO and out[n - 2] == _POINT:
                n -= 2                                   # integral: no ".0"
                if n - first == 1 and out[first] == _ZERO:
                    out[start] = _ZERO                   # -0 and 0: "0"
                    n = start + 1
        i += 1                                           # past the ','
        column += 1
        if column == width:
            if not tagged:
                out[n] = 62                              # '>'
                n += 1
            ends[item] = n
            item += 1
            column = 0
            in_row += 1
    return n


@njit(**JIT)
def _slots(text, ends, table, lengths):
    """Copy the items of `text` (joined by ", ", item k ending at ends[k]) each to the start of its row
    of `table`, its length to `lengths`."""
    a = 0
    for k in range(len(ends)):
        lengths[k] = ends[k] - a
        for i in range(lengths[k]):
            table[k, i] = text[a + i]
        a = ends[k] + 2


@njit(**JIT)
def _gather(table, lengths, order, per_line, out):
    """Items order[0], order[1]... of `table` (`_slots`) as rows of `per_line` items joined by ROW_SEP,
    into `out` (a row of slack at its end); return the length. Each item is copied as its whole
    slot, a fixed number of bytes, and the next one written over the slot's unused tail."""
    n = 0
    stride = table.shape[1]
    for k in range(len(order)):
        if k > 0:
            if k % per_line == 0:
                for b in range(len(_ROW_BREAK)):
                    out[n + b] = _ROW_BREAK[b]
                n += len(_ROW_BREAK)
            else:
                out[n] = _COMMA
                out[n + 1] = 32
                n += 2
        item = order[k]
        for b in range(stride):
            out[n + b] = table[item, b]
        n += lengths[item]
    return n


def vector_rows(vectors, per_line: int = 4) -> bytes:
    """`pov_export.literals.vector_rows`: the same text."""
    v = _floats(vectors)
    out, n, _ = _text(_json(v), len(v), v.shape[1] if v.ndim == 2 else 0, per_line, False, False)
    return out[:n].tobytes()


def index_rows(triples, tags=None, per_line: int = 4) -> bytes:
    """`pov_export.literals.index_rows`: the same text."""
    t = np.asarray(triples, dtype=np.int64)
    if tags is not None:
        t = np.column_stack([t, np.asarray(tags, dtype=np.int64)])
    out, n, _ = _text(_json(t), len(t), t.shape[1] if len(t) else 0, per_line, tags is not None, True)
    return out[:n].tobytes()


def distinct_corner_rows(values: np.ndarray, corner_points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(rows, order) with values[rows][order] == values: per-corner values (3T, d) with each point's
    corners that agree with its first corner (a smooth normal, a uv away from seams) sharing that
    corner's row, so that it is formatted once (`Items`). Equal floats have one text (0 and -0 both write "0")."""
    order = np.empty(len(values), dtype=np.int64)
    first = np.full(int(corner_points.max()) + 1 if len(values) else 0, -1, dtype=np.int64)
    return _distinct(np.ascontiguousarray(values, dtype=np.float64), corner_points, first, order), order


@njit(**JIT)
def _distinct(values, corner_points, first, order):
    """`distinct_corner_rows` in one pass: first[p] becomes point p's first corner, order[c] corner c's
    row; returns the rows."""
    rows = np.empty(len(values), dtype=np.int64)
    count = 0
    for c in range(len(values)):
        f = first[corner_points[c]]
        if f >= 0:
            same = True
            for k in range(values.shape[1]):
                if values[c, k] != values[f, k]:
                    same = False
                    break
            if same:
                order[c] = order[f]
                continue
        else:
            first[corner_points[c]] = c
        rows[count] = c
        order[c] = count
        count += 1
    return rows[:count].copy()                           # not a view holding every corner's slot


def _floats(vectors) -> np.ndarray:
    v = np.asarray(vectors, dtype=np.float64)
    require_finite(v)
    return v.reshape(len(v), -1) if v.size else v


def _json(values: np.ndarray) -> bytes:
    """orjson's text of `values` as one flat array."""
    return orjson.dumps(np.ascontiguousarray(values).ravel(), option=orjson.OPT_SERIALIZE_NUMPY)


def _text(json: bytes, count: int, width: int, per_line: int, tagged: bool, integers: bool):
    """(buffer, length, item ends) of the rows of orjson's `json` of `count` * `width` numbers (finite):
    `width` numbers an item, `per_line` items a row; `tagged`: each item's last number follows its
    ``>`` (a face and its texture index); `integers`: the numbers are integers, copied as they are."""
    out = np.empty(ITEM_BOUND * count * width + 1, dtype=np.uint8)
    ends = np.empty(count, dtype=np.int64)
    n = _rows(np.frombuffer(json, dtype=np.uint8), width, per_line, tagged, integers, out, ends)
    return out, n, ends


class Items:
    """(N, d) floats formatted once, each as `pov_export.literals.vec` writes it, to be written as rows
    in any order and any number of times (`rows`): a mesh's distinct corner values, however many
    corners each has. Each item sits in a slot of the longest item's size (rounded up to 8 bytes),
    formatted TABLE_CHUNK items at a time, so only the slots and the items' text are held at once."""

    def __init__(self, vectors):
        v = _floats(vectors)
        width = v.shape[1] if v.ndim == 2 else 0
        pieces = []
        for k in range(0, len(v), TABLE_CHUNK):
            chunk = v[k:k + TABLE_CHUNK]
            out, n, ends = _text(_json(chunk), len(chunk), width, len(chunk) + 1, False, False)
            pieces.append((out[:n].copy(), ends))
        longest = max((int(np.max(np.diff(ends, prepend=-2))) - 2 for _, ends in pieces), default=0)
        # a slot's unused tail is copied with its item, then written over: no need to clear it
        self.table = np.empty((len(v), -(-longest // 8) * 8), dtype=np.uint8)
        self.lengths = np.empty(len(v), dtype=np.int64)
        for k, (text, ends) in zip(range(0, len(v), TABLE_CHUNK), pieces):
            _slots(text, ends, self.table[k:k + len(ends)], self.lengths[k:k + len(ends)])

    def rows(self, order: np.ndarray, per_line: int) -> bytes:
        """Items order[0], order[1]... as `vector_rows` writes rows."""
        if len(order) == 0:
            return b""
        out = np.empty((self.table.shape[1] + len(ROW_SEP)) * (len(order) + 1), dtype=np.uint8)
        n = _gather(self.table, self.lengths, np.asarray(order, dtype=np.int64), per_line, out)
        return out[:n].tobytes()
