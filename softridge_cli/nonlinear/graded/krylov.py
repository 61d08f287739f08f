"""GMRES for the graded mesh's Newton steps, left-preconditioned by kept LU factors."""

from __future__ import annotations

import math

import numpy as np
from scipy.linalg import solve_triangular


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
