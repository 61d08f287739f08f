"""Substrate Green's functions: the normal compliance k(q) of an incompressible
elastic half-space or of a layer of thickness h₀ bonded to a rigid base.

Surface displacement ũ(q) = k(q) σ̃(q) / μ. Natural units: lengths in γ/G.
Both substrates are described by the dimensionless factor K(q) = 2|q| k(q),
which is 1 on a half-space and tends to 1 on a layer for |q| h₀ ≫ 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

# below this value of x = |q| h₀ the layer factor uses its Taylor series
_SERIES_BELOW = 0.5


@dataclass(frozen=True)
class HalfSpace:
    """Incompressible elastic half-space, k(q) = 1/(2|q|)."""

    @property
    def thickness(self) -> float:
        """Layer thickness in units of γ/G (infinite)."""
        return math.inf

    def compliance_factor(self, q):
        """K(q) = 2|q| k(q) = 1."""
        return np.ones_like(np.asarray(q, dtype=float))

    def compliance(self, q):
        """k(q) = 1/(2|q|)."""
        return 0.5 / np.abs(np.asarray(q, dtype=float))

    def factor(self, q: float) -> float:
        """K(q) for one wavenumber (scalar fast path for quadratures)."""
        return 1.0


@dataclass(frozen=True)
class Layer:
    """Incompressible layer of thickness h₀ (units of γ/G) on a rigid base, no slip.

    k(q) = [sinh(2qh₀) − 2qh₀] / [cosh(2qh₀) + 2(qh₀)² + 1] / (2|q|);
    thick layers tend to the half-space, thin ones to k ≈ q² h₀³ / 3.
    """

    thickness: float

    def __post_init__(self) -> None:
        if not (self.thickness > 0.0 and math.isfinite(self.thickness)):
            raise ValueError(f"layer thickness must be positive and finite, got {self.thickness}")

    def compliance_factor(self, q):
        """K(q) = 2|q| k(q), evaluated without overflow or cancellation."""
        x = np.abs(np.asarray(q, dtype=float)) * self.thickness
        out = np.empty_like(x)
        small = x < _SERIES_BELOW
        xs = x[small]
        if xs.size:
            # sinh(2x) − 2x = Σ_{j≥1} (2x)^{2j+1}/(2j+1)!, summed to machine precision
            y = 2.0 * xs
            term = y**3 / 6.0
            num = term.copy()
            for j in range(2, 12):
                term = term * y * y / ((2 * j) * (2 * j + 1))
                num += term
            out[small] = num / (np.cosh(y) + 0.5 * y * y + 1.0)
        xl = x[~small]
        if xl.size:
            e2 = np.exp(-2.0 * xl)
            out[~small] = (1.0 - e2 * e2 - 4.0 * xl * e2) / (1.0 + e2 * e2 + (4.0 * xl * xl + 2.0) * e2)
        return out

    def factor(self, q: float) -> float:
        """K(q) for one wavenumber (scalar fast path for quadratures)."""
        x = abs(q) * self.thickness
        if x < _SERIES_BELOW:
            y = 2.0 * x
            term = y**3 / 6.0
            num = term
            for j in range(2, 12):
                term *= y * y / ((2 * j) * (2 * j + 1))
                num += term
            return num / (math.cosh(y) + 0.5 * y * y + 1.0)
        e2 = math.exp(-2.0 * x)
        return (1.0 - e2 * e2 - 4.0 * x * e2) / (1.0 + e2 * e2 + (4.0 * x * x + 2.0) * e2)

    def compliance(self, q):
        """k(q) in units of γ/G per unit stress."""
        q = np.abs(np.asarray(q, dtype=float))
        return self.compliance_factor(q) / (2.0 * q)


Substrate = HalfSpace | Layer
