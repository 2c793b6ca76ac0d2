"""Two code-generation helpers for the kernel: borrowed arrays, and float32 bits in an int32 table.

`borrowed(x)`: Numba counts references to every array it passes or aliases (NRT_incref/NRT_decref,
atomic operations on the array's meminfo). Its pruning pass removes most pairs, but not those around
loops: the traversal kept 19 increfs and 19 decrefs per call, about half of a camera ray's cost,
and two threads touching one counter bounce its cache line between cores. `borrowed(x)` returns x
with the meminfo (and parent) of every array member set to NULL, and NRT_incref/NRT_decref of NULL
return at once. Invariant, kept by the caller: the owner of the data outlives every borrowed copy.
The kernel borrows its arguments (owned by the Python caller for the whole call) and each tile's
scratch (owned by the tile's own loop iteration). The functions below `render_tiles` go further:
they are compiled without reference counting at all (`tracer.vec.HOT`), since even a call of
NRT_incref on NULL per array argument and per view was a quarter to a third of the trace time.

`f32_bits(i)`: the float32 whose bit pattern is the int32 i, as float64; BVH nodes keep their
float32 bounds and int32 links in one int32 row of 32 bytes (`tracer.accel`).
"""

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


def _borrow_array(context, builder, aryty, value):
    src = context.make_array(aryty)(context, builder, value=value)
    dst = context.make_array(aryty)(context, builder)
    cgutils.copy_struct(dst, src)
    dst.meminfo = cgutils.get_null_value(dst.meminfo.type)
    dst.parent = cgutils.get_null_value(dst.parent.type)
    return dst._getvalue()


@intrinsic
def borrowed(typingctx, value):
    """`value` (an array, or a tuple/namedtuple whose members may be arrays; anything else is
    returned as it is) with every array member unreferenced: see the module docstring."""
    def codegen(context, builder, sig, args):
        ty = sig.args[0]
        val = args[0]
        if isinstance(ty, types.Array):
            return _borrow_array(context, builder, ty, val)
        if isinstance(ty, types.BaseTuple):
            for i, member in enumerate(ty.types):
                if isinstance(member, types.Array):
                    item = builder.extract_value(val, i)
                    val = builder.insert_value(val, _borrow_array(context, builder, member, item), i)
            return val
        return val
    return value(value), codegen


@intrinsic
def keep_alive(typingctx, owners):
    """Use `owners` (an array, or a tuple of the owners) here: Numba frees an array right after its
    last use, so the owner of borrowed data must be used after the last use of every borrowed copy.
    Generates no code of its own."""
    def codegen(context, builder, sig, args):
        return context.get_dummy_value()
    return types.none(owners), codegen


@intrinsic
def f32_bits(typingctx, bits):
    """The float32 with the bit pattern of the int32 `bits`, widened to float64 (exactly)."""
    if bits != types.int32:
        return None

    def codegen(context, builder, sig, args):
        f = builder.bitcast(args[0], ir.FloatType())
        return builder.fpext(f, ir.DoubleType())
    return types.float64(types.int32), codegen
