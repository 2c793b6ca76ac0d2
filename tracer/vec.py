"""Small 3-vector helpers for the kernels (float64 tuples-free: arrays of length 3 in, scalars out)."""

import math

from numba import njit

JIT = dict(cache=True, error_model="numpy", nogil=True)
#: The options of the hot path's functions (everything `tracer.kernel.render_tiles` calls per ray):
#: compiled without Numba's reference counting (NRT), so no NRT_incref/NRT_decref call per array
#: argument, member and view. Invariant: such a function allocates nothing (Numba refuses to compile
#: an allocation without NRT) and every array it sees is owned by a caller that outlives the call
#: (`render_tiles` and `trace_ray` own theirs). Measured (1 thread, 320x240, 4 spp, alternated
#: processes, images bit-identical): demo 0.43-0.62 -> 0.31-0.33 s, light_distant 1.16-1.69 ->
#: 0.86-0.87 s, tex_transform_grid 0.23-0.29 -> 0.14-0.15 s.
HOT = dict(JIT, _nrt=False)



@njit(inline="always", **JIT)
def normalize3(x, y, z):
    """Unit vector of (x, y, z); the zero vector stays zero (never NaN)."""
    n = math.sqrt(x * x + y * y + z * z)
    if n > 0.0:
        return x / n, y / n, z / n
    return 0.0, 0.0, 0.0


@njit(inline="always", **JIT)
def xform_point(m, x, y, z):
    """Column-vector 4x4 matrix times the point (x, y, z, 1)."""
    return (m[0, 0] * x + m[0, 1] * y + m[0, 2] * z + m[0, 3],
            m[1, 0] * x + m[1, 1] * y + m[1, 2] * z + m[1, 3],
            m[2, 0] * x + m[2, 1] * y + m[2, 2] * z + m[2, 3])


@njit(inline="always", **JIT)
def xform_dir(m, x, y, z):
    """Column-vector 4x4 matrix times the direction (x, y, z, 0)."""
    return (m[0, 0] * x + m[0, 1] * y + m[0, 2] * z,
            m[1, 0] * x + m[1, 1] * y + m[1, 2] * z,
            m[2, 0] * x + m[2, 1] * y + m[2, 2] * z)
