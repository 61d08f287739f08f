"""The graded mesh's linear solvers: GMRES for Newton's steps, left-preconditioned by kept LU
factors; and a direct solve to double precision from single-precision factors, refined."""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import lu_factor, lu_solve, solve_triangular

from ...floatenv import flush_subnormals_for

REFINE_MAX = 30        # refinement steps of :func:`refined_solve` before it gives up on its single-precision factors
REFINE_RTOL = 1e-10    # the largest last correction (of the solution's largest entry) it accepts from them: below any estimate


def _gmres(A, b, precondition, rtol: float, cap: int) -> np.ndarray | None:
    """x with ‖P⁻¹(b − Ax)‖ ≤ rtol ‖P⁻¹b‖ by GMRES on the left-preconditioned system, or None where
    ``cap`` iterations do not reach it. The preconditioned residual is the error of x in the units of
    the unknowns (P ≈ A): the graded mesh's Jacobian spans panels from 1e-14 to 1e10, its condition
    number is ~1e11, and its plain residual says little about the step."""
    c = precondition(b)
    beta = float(np.linalg.norm(c))
    if not beta > 0.0:
        return np.zeros_like(b) if beta == 0.0 else None
    V = np.empty((cap + 1, b.size))
    R = np.zeros((cap, cap))   # the Hessenberg matrix, turned upper triangular by Givens rotations
    cs, sn = np.zeros(cap), np.zeros(cap)
    g = np.zeros(cap + 1)      # βe₁ under the same rotations: |g[k + 1]| is the least-squares residual
    g[0] = beta
    V[0] = c / beta
    for k in range(cap):
        w = precondition(A @ V[k])
        basis = V[: k + 1]
        h = np.zeros(k + 1)
        for _ in range(2):   # classical Gram–Schmidt, twice (CGS2: orthogonal to rounding, as MGS2)
            d = basis @ w
            h += d
            w -= d @ basis
        below = float(np.linalg.norm(w))
        for i in range(k):   # the earlier rotations, then a new one that zeroes the subdiagonal
            h[i], h[i + 1] = cs[i] * h[i] + sn[i] * h[i + 1], cs[i] * h[i + 1] - sn[i] * h[i]
        r = math.hypot(h[k], below)
        cs[k], sn[k] = (h[k] / r, below / r) if r > 0.0 else (1.0, 0.0)
        h[k] = r
        R[: k + 1, k] = h
        g[k + 1], g[k] = -sn[k] * g[k], cs[k] * g[k]
        if abs(g[k + 1]) <= rtol * beta or not below > 0.0:
            y = solve_triangular(R[: k + 1, : k + 1], g[: k + 1], check_finite=False)
            return V[: k + 1].T @ y
        V[k + 1] = w / below
    return None


def refined_solve(matrix, b: np.ndarray) -> np.ndarray:
    """x with matrix @ x = b to double precision, ``matrix`` in double precision (its rows
    equilibrated; it is not changed), or an operator that gives its product in double precision
    (``@``) and a copy in a precision (``astype(dtype)``): LU factors in single precision (1.7× as
    fast as double ones, their subnormals flushed), then iterative refinement with residuals in
    double precision until a correction, or the next one at its contraction, falls below rounding,
    or it no longer halves (its size then the residual's rounding). Each correction solves the
    residual scaled to a largest entry of 1, so that single precision neither underflows nor
    overflows. The refined solution's residual is double precision's rounding, componentwise as
    well as normwise (Skeel): on the passive strain's systems it is
    closer to a solution refined in extended precision than a plain double-precision LU solve
    (docs/method.md). Where the factors are too coarse for that (the matrix's condition number
    ≳ 1e7: a last correction above REFINE_RTOL of the solution), double-precision factors, refined
    the same way. A row-major matrix is factored as its transpose (no copy to column-major)."""
    for dtype in (np.float32, np.float64):
        lapack = matrix.astype(dtype)   # (an array keeps its order)
        rowwise = not lapack.flags.f_contiguous
        with flush_subnormals_for(dtype):
            lu = lu_factor(lapack.T if rowwise else lapack, overwrite_a=True, check_finite=False)
        x, last = _corrected(lu, b, rowwise), math.inf
        for _ in range(REFINE_MAX):
            d = _corrected(lu, b - matrix @ x, rowwise)
            size = float(np.max(np.abs(d)))
            x += d
            nxt = size if last == math.inf else min(size, size * size / last)   # or the next at this contraction
            if nxt <= 2.0**-53 * float(np.max(np.abs(x))) or size > 0.5 * last:   # rounding, or no longer halving
                break
            last = size
        if size <= REFINE_RTOL * float(np.max(np.abs(x))) and np.all(np.isfinite(x)):
            return x
    return x


def _corrected(lu, r: np.ndarray, transposed: bool) -> np.ndarray:
    """The factors' solve for r (of their matrix's transpose where ``transposed``): r scaled to a
    largest entry of 1 and solved in the factors' precision, the result in double and scaled back
    (0 where r is 0)."""
    scale = float(np.max(np.abs(r)))
    if not scale > 0.0:
        return np.zeros_like(r)
    dtype = lu[0].dtype
    with flush_subnormals_for(dtype):
        d = lu_solve(lu, (r / scale).astype(dtype), trans=int(transposed), check_finite=False)
    return d.astype(float) * scale
