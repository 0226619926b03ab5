"""Cache keys for compiled kernels that follow the code they inline from other files.

numba's on-disk cache (``cache=True``) keys a kernel by its own file, its bytecode
and the values of its closure variables; it is NOT invalidated when a function it
calls or inlines from another file changes.  After such an edit a stale kernel
would run the old rule while the API door runs the new one, and the two doors
would silently disagree.  So every kernel that uses compiled code from another
file is built by a factory whose closure holds :func:`source_salt` of those
files: a changed file gives a new key, hence a recompile; nothing else changes.
"""
from __future__ import annotations

import importlib.util
import zlib


def source_salt(*module_names: str) -> int:
    """CRC-32 over the source files of the named modules (an int in [0, 2**32))."""
    crc = 0
    for name in module_names:
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None:
            raise ImportError(f"cannot find the source of module {name!r}")
        with open(spec.origin, "rb") as f:
            crc = zlib.crc32(f.read(), crc)
    return crc & 0xFFFFFFFF


def _no_refcount_options() -> dict:
    from numba.core import options

    return {"_nrt": False} if hasattr(options.DefaultOptions, "_nrt") else {}


NO_REFCOUNT = _no_refcount_options()
"""``@njit`` options for a loop that allocates nothing: numba's runtime (NRT) off.

With NRT on, every array that flows through the inlined kernels is reference
counted with atomic operations, which cost ~50 ns a step for N7: more than the
update of all 49 learners.  ``_nrt`` is numba's own (underscored) option; where a
numba lacks it this is empty and the loop is merely slower, never different.
"""
