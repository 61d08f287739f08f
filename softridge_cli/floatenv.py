"""Subnormal numbers flushed to zero in single-precision factorisations.

The graded mesh's single-precision Jacobian factors (GMRES's preconditioner) couple panels whose
weights span dozens of decades: elimination then makes numbers below float32's smallest normal
(1.2e-38), and each operation on one takes a microcode assist of ~100 cycles. On the working scene's
finer level (1811 unknowns) that doubles the factorisation, 95 ms against 42 ms (docs/method.md).
Read and written as zero they change the factors by 1e-29 of their largest entry, far below single
precision's 6e-8: the preconditioner is as good, the Newton steps it serves meet the same tolerances.

:func:`flush_subnormals` sets the calling thread's SSE/AVX control register (MXCSR: DAZ, FTZ) for the
duration of a ``with`` block and restores it after. Only on x86-64 Linux with glibc, where the
register is reached through ``fegetenv``/``fesetenv`` and a check at first use shows it works;
elsewhere it does nothing (the factors are then as before, only slower).
"""

from __future__ import annotations

import contextlib
import ctypes
import platform
import sys

_FENV_BYTES = 32     # glibc's fenv_t on x86-64: the x87 environment (28 bytes), then MXCSR
_MXCSR_AT = 28
_DAZ, _FTZ = 0x0040, 0x8000   # denormals are zero (inputs), flush to zero (results)

_libm = None   # set by _available(): the C maths library, or False where this cannot work


def _available() -> bool:
    """Whether MXCSR can be set here: x86-64 Linux, glibc's libm, and a subnormal product that is
    flushed while set and not after (checked once)."""
    global _libm
    if _libm is None:
        _libm = False
        if sys.platform.startswith("linux") and platform.machine() in ("x86_64", "AMD64"):
            try:
                libm = ctypes.CDLL("libm.so.6")
                libm.fegetenv, libm.fesetenv   # noqa: B018 - both must exist
            except (OSError, AttributeError):
                return False
            _libm = libm
            import numpy as np

            x = np.array([1e-38], np.float32)
            with flush_subnormals():
                flushed = float((x * np.float32(0.01))[0]) == 0.0
            kept = float((x * np.float32(0.01))[0]) != 0.0
            if not (flushed and kept):
                _libm = False
    return bool(_libm)


@contextlib.contextmanager
def flush_subnormals():
    """Within the block, this thread's SSE/AVX arithmetic reads and writes subnormal numbers as zero
    (where :func:`_available`; else unchanged); the previous mode is restored on leaving."""
    if _libm is None:
        _available()
    if not _libm:
        yield
        return
    saved = (ctypes.c_ubyte * _FENV_BYTES)()
    if _libm.fegetenv(saved) != 0:
        yield
        return
    flushed = (ctypes.c_ubyte * _FENV_BYTES)(*saved)
    mxcsr = int.from_bytes(bytes(saved[_MXCSR_AT:_MXCSR_AT + 4]), "little") | _DAZ | _FTZ
    flushed[_MXCSR_AT:_MXCSR_AT + 4] = list(mxcsr.to_bytes(4, "little"))
    _libm.fesetenv(flushed)
    try:
        yield
    finally:
        _libm.fesetenv(saved)


def flush_subnormals_for(dtype):
    """:func:`flush_subnormals` for work in single precision; nothing for any other (double precision's
    subnormals lie below 2e-308, where the solver's numbers do not go: their bits stay as they are)."""
    import numpy as np

    return flush_subnormals() if np.dtype(dtype) == np.float32 else contextlib.nullcontext()
