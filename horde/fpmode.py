"""Flushing subnormal floats to zero while an agent's learners update, for the maps that ask.

A float32 below 1.18e-38 (``np.finfo(np.float32).tiny``) is *subnormal*; x86 CPUs
compute with such operands or results through a microcode assist, about a hundred
times slower than normal arithmetic. Learner values get there when the body stays
put: with the state unchanged step after step, a learner whose target is far keeps
being updated towards gamma times its own value and decays geometrically. A place map
rarely sees that (N3+N7+N23 holds 24 subnormal values after a 150,000-step run), but
an object-vector map's arbiter often pins the body to a wall, and then a place map
beside it fills with them (N23+O11: 18,020 after 150,000 steps) and runs at 0.9 M
instead of 1.4 M steps/s.

So a modality may ask (``Modality.flush_subnormals``; object-vector cells do, place
cells do not, so that every place-map result stays what it was): the learners of an
agent with such a map update with the CPU's flush-to-zero (FTZ: a subnormal result
becomes 0) and denormals-are-zero (DAZ: a subnormal operand reads as 0) modes on, and
the previous mode is restored after each update. Since nothing subnormal is then ever
written, every other kernel reading the tables (the arbiter's superposition, views,
checkpoints) sees the same values with or without the modes: only the learners'
updates need them, and every door runs the same update kernels
(``horde.learners.learn_streams``, ``learn_learners``), so the doors still agree bit
for bit. Values that small carry nothing for navigation: they are 10^-38 of a visit.

The modes are the MXCSR register's bits 15 (FTZ) and 6 (DAZ), read and written with
LLVM's ``llvm.x86.sse.stmxcsr`` / ``ldmxcsr``. On a CPU that is not x86-64 the kernels
compile to nothing: the arithmetic is then IEEE throughout (slower for such agents,
and their tables may differ from an x86-64 machine's in those tiny values).
"""
from __future__ import annotations

import platform

from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from horde.modalities.base import MI_FLUSH

FTZ_DAZ = 0x8040
"""MXCSR bits 15 (flush to zero) and 6 (denormals are zero)."""
SUPPORTED = platform.machine().lower() in ("x86_64", "amd64")
"""Whether this CPU has the modes (x86-64); elsewhere :func:`flush_begin` does nothing."""


def _mxcsr_call(builder, name, ptr):
    i8p = ir.IntType(8).as_pointer()
    fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), [i8p]), name)
    builder.call(fn, [builder.bitcast(ptr, i8p)])


@intrinsic
def _read_mode(typingctx):
    """The MXCSR register as an int64 (0 where unsupported)."""
    def codegen(context, builder, signature, args):
        i32 = ir.IntType(32)
        if not SUPPORTED:
            return ir.Constant(ir.IntType(64), 0)
        ptr = cgutils.alloca_once(builder, i32)
        _mxcsr_call(builder, "llvm.x86.sse.stmxcsr", ptr)
        return builder.zext(builder.load(ptr), ir.IntType(64))

    return types.int64(), codegen


@intrinsic
def _write_mode(typingctx, value):
    """Load MXCSR from the low 32 bits of ``value`` (nothing where unsupported)."""
    def codegen(context, builder, signature, args):
        if SUPPORTED:
            ptr = cgutils.alloca_once(builder, ir.IntType(32))
            builder.store(builder.trunc(args[0], ir.IntType(32)), ptr)
            _mxcsr_call(builder, "llvm.x86.sse.ldmxcsr", ptr)
        return context.get_dummy_value()

    return types.void(value), codegen


@njit(cache=True, inline="always")
def read_mode():
    """The floating-point control word (MXCSR; 0 where unsupported)."""
    return _read_mode()


@njit(cache=True, inline="always")
def flush_begin_if(flush):
    """If ``flush``: switch FTZ and DAZ on and return the previous mode; else return -1."""
    if flush and SUPPORTED:
        old = _read_mode()
        _write_mode(old | FTZ_DAZ)
        return old
    return -1


@njit(cache=True, inline="always")
def flush_begin(mi):
    """:func:`flush_begin_if` for an agent whose maps are ``mi`` (horde.maps): on if any map asks."""
    for m in range(mi.shape[0]):
        if mi[m, MI_FLUSH] != 0:
            return flush_begin_if(True)
    return -1


@njit(cache=True, inline="always")
def flush_end(old):
    """Restore the mode :func:`flush_begin` returned (nothing if it returned -1)."""
    if old >= 0:
        _write_mode(old)
