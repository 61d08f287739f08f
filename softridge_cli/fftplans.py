"""FFT plans: real-to-complex transforms built once per grid and reused.

pyfftw (FFTW) is the default backend; numpy's pocketfft is the fallback and the
reference. Plans are cached per (size, backend, threads), so a solver that calls
``plan(n)`` in its inner loop pays for planning once.
"""

from __future__ import annotations

import functools
import os
import sys

import numpy as np

BACKENDS = ("pyfftw", "numpy")


class RealFFT:
    """rfft/irfft of one size with preallocated, aligned buffers.

    ``forward`` and ``backward`` return views of internal buffers that the next
    call overwrites: copy what must be kept.
    """

    def __init__(self, n: int, backend: str = "pyfftw", threads: int = 1):
        if backend not in BACKENDS:
            raise ValueError(f"FFT backend {backend!r}; allowed: {', '.join(BACKENDS)}")
        if n < 2 or n % 2:
            raise ValueError(f"FFT size must be even and >= 2, got {n}")
        self.n, self.backend, self.threads = n, backend, threads
        if backend == "pyfftw":
            pyfftw = _pyfftw()
            pyfftw.interfaces.cache.enable()
            self._real = pyfftw.empty_aligned(n, dtype="float64")
            self._spec = pyfftw.empty_aligned(n // 2 + 1, dtype="complex128")
            flags = ("FFTW_ESTIMATE", "FFTW_DESTROY_INPUT")  # MEASURE plans cost seconds per size
            self._fwd = pyfftw.FFTW(self._real, self._spec, direction="FFTW_FORWARD", flags=flags, threads=threads)
            self._bwd = pyfftw.FFTW(self._spec, self._real, direction="FFTW_BACKWARD", flags=flags, threads=threads)

    def forward(self, x: np.ndarray) -> np.ndarray:
        """Unnormalised rfft of a real array of length n."""
        if self.backend == "numpy":
            return np.fft.rfft(x)
        self._real[:] = x
        self._fwd.execute()
        return self._spec

    def backward(self, c: np.ndarray) -> np.ndarray:
        """irfft (normalised by 1/n) of n//2 + 1 coefficients."""
        if self.backend == "numpy":
            return np.fft.irfft(c, self.n)
        self._spec[:] = c
        self._bwd.execute()
        self._real *= 1.0 / self.n
        return self._real


def _pyfftw():
    """The pyfftw module. Where dask is installed but not loaded, pyfftw's package __init__ would import
    dask.array for an interface this tool does not use (0.1 s at every process start): dask is hidden
    while pyfftw loads, and visible again after."""
    if "pyfftw" in sys.modules or "dask" in sys.modules:
        import pyfftw

        return pyfftw
    sys.modules["dask"] = None   # makes `import dask…` raise ImportError, which pyfftw expects
    try:
        import pyfftw
    finally:
        del sys.modules["dask"]
    return pyfftw


def import_backend(backend: str = "pyfftw") -> None:
    """Import the FFT library now rather than at the first plan (a process about to fork workers)."""
    if backend == "pyfftw":
        try:
            _pyfftw()
        except ImportError:
            pass


@functools.lru_cache(maxsize=32)
def plan(n: int, backend: str = "pyfftw", threads: int | None = None) -> RealFFT:
    """The cached plan for size n (threads default: SOFTRIDGE_FFT_THREADS or 1)."""
    if threads is None:
        threads = int(os.environ.get("SOFTRIDGE_FFT_THREADS", "1"))
    return RealFFT(n, backend, threads)
