"""Subnormal numbers flushed to zero around single-precision factorisations (softridge_cli.floatenv):
the mode holds inside the block only, survives no exception, and changes a wide-range matrix's LU
factors by no more than the subnormal entries it flushes."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import lu_factor, lu_solve

from softridge_cli import floatenv
from softridge_cli.floatenv import flush_subnormals

TINY = np.finfo(np.float32).tiny   # float32's smallest normal number

needs_mxcsr = pytest.mark.skipif(not floatenv._available(), reason="MXCSR not reachable here (x86-64 glibc only)")


def _subnormal_product() -> float:
    return float((np.array([1e-38], np.float32) * np.float32(0.01))[0])   # 1e-40: subnormal in float32


@needs_mxcsr
def test_subnormals_are_zero_inside_the_block_only():
    before = _subnormal_product()
    with flush_subnormals():
        inside = _subnormal_product()
    after = _subnormal_product()
    assert 0.0 < before < TINY and after == before
    assert inside == 0.0
    assert (np.array([1e-300]) * 1e-10)[0] > 0.0   # double precision's own subnormals: untouched after


@needs_mxcsr
def test_mode_restored_when_the_block_raises():
    with pytest.raises(RuntimeError):
        with flush_subnormals():
            raise RuntimeError("inside")
    assert _subnormal_product() > 0.0


def _wide_range_matrix(n: int = 300) -> np.ndarray:
    """Diagonally dominant, rows equilibrated to 1, off-diagonal couplings falling over 40 decades
    across the matrix (as the graded mesh's couple panels of very different widths): its float32
    elimination makes subnormal numbers."""
    rng = np.random.default_rng(3)
    scale = np.logspace(0, -40, n)
    a = rng.standard_normal((n, n)) * np.sqrt(np.outer(scale, scale)) * 0.1
    a[np.diag_indices(n)] = 1.0
    return np.asfortranarray(a / np.abs(a).max(axis=1, keepdims=True))


@needs_mxcsr
def test_flushed_factors_differ_by_no_more_than_a_few_smallest_normals():
    a = _wide_range_matrix().astype(np.float32)
    plain = lu_factor(a.copy(order="F"), check_finite=False)
    with flush_subnormals():
        flushed = lu_factor(a.copy(order="F"), check_finite=False)
    subnormal = (np.abs(plain[0]) < TINY) & (plain[0] != 0.0)
    assert subnormal.any()   # the case is one that makes them
    assert np.array_equal(plain[1], flushed[1])   # the same pivots
    assert not np.any((np.abs(flushed[0]) < TINY) & (flushed[0] != 0.0))   # none made
    # what the flushed numbers fed into: absolute changes of a few smallest normals, factors of order 1
    assert np.max(np.abs(plain[0] - flushed[0])) <= 16 * TINY * np.max(np.abs(plain[0]))
    # as a preconditioner: the same solves to single precision's rounding
    b = np.random.default_rng(4).standard_normal(a.shape[0]).astype(np.float32)
    x, y = lu_solve(plain, b, check_finite=False), lu_solve(flushed, b, check_finite=False)
    assert np.max(np.abs(x - y)) <= 4 * np.finfo(np.float32).eps * np.max(np.abs(x))
