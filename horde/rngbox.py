"""A numpy Generator in a box that compiled kernels unbox cheaply, for per-step calls.

Passing a ``np.random.Generator`` to a numba kernel costs about 7 µs per call here:
numba types it in Python and unboxes it through ctypes (its bit generator's state
and three function pointers) every time. The per-step doors (``env.step()`` of both
envs, the API door's ``act``, the PettingZoo policy) make one such call per step, so
that was most of a Gymnasium step. A :class:`RngBox` is a numba structref holding the
Generator, unboxed once when the box is made; passing the box costs about 0.6 µs, and
a kernel draws from ``box.rng``: the same bit generator, so draws in compiled code and
in Python interleave exactly as before (same stream, same results).

:class:`BoxedRng` keeps the box of the Generator it was last given and makes a new one
when the Generator object changes (a reseeding ``reset`` replaces it). It pickles and
copies as empty: the box is remade from the Generator on the next call.
"""
from __future__ import annotations

from numba import types
from numba.experimental import structref


@structref.register
class RngBoxType(types.StructRef):
    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(typ)) for name, typ in fields)


class RngBox(structref.StructRefProxy):
    """``RngBox(generator)``: the Generator, boxed for compiled kernels (field ``rng``)."""

    def __new__(cls, rng):
        return structref.StructRefProxy.__new__(cls, rng)


structref.define_proxy(RngBox, RngBoxType, ["rng"])


class BoxedRng:
    """``boxed(generator)`` -> the RngBox of that Generator object, made once per object."""

    __slots__ = ("_gen", "_box")

    def __init__(self):
        self._gen = None
        self._box = None

    def __reduce__(self):  # a box is not picklable; it is remade on first use
        return (BoxedRng, ())

    def __call__(self, gen) -> RngBox:
        if gen is not self._gen:
            self._box = RngBox(gen)
            self._gen = gen
        return self._box
