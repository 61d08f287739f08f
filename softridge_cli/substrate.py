"""Substrate Green's functions of an incompressible viscoelastic half-space or of a layer of
thickness h₀ bonded (no slip) to a rigid base, for the travelling wave.

Surface displacement ũ(q) = 𝒦(q) σ̃(q) / (2|q| μ), with the dimensionless 2×2 tensor

    𝒦 = [[K_xx, i sgn(q) K_c], [−i sgn(q) K_c, K_yy]]   (rows ũ_x, ũ_y; columns σ̃_x, σ̃_y),

K_yy = K(q) = 2|q| k(q) the normal factor of docs/model.md, "Linear theory". On a half-space 𝒦 = 1; on a
layer, with Q = |q| h₀ and D = cosh 2Q + 2Q² + 1,

    K_xx = (sinh 2Q + 2Q)/D,  K_yy = (sinh 2Q − 2Q)/D,  K_c = 2Q²/D,

which tend to 1, 1, 0 for Q → ∞ and to the thin-film laws 2Q, 2Q³/3, Q² for Q → 0 (docs/model.md,
"The layer's Green's tensor"). 𝒦 is Hermitian (reciprocity) and positive definite. Natural units:
lengths in γ/G.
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

    def tensor(self, q):
        """(K_xx, K_yy, K_c) of the surface Green's tensor: (1, 1, 0)."""
        one = np.ones_like(np.asarray(q, dtype=float))
        return one, one.copy(), np.zeros_like(one)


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

    def tensor(self, q):
        """(K_xx, K_yy, K_c) of the layer's surface Green's tensor (module docstring), without
        overflow: written in e = exp(−2Q) above Q = ½, K_yy by its series below."""
        x = np.abs(np.asarray(q, dtype=float)) * self.thickness
        kyy = self.compliance_factor(x / self.thickness)
        kxx, kc = np.empty_like(x), np.empty_like(x)
        small = x < _SERIES_BELOW
        xs = x[small]
        d = np.cosh(2.0 * xs) + 2.0 * xs * xs + 1.0
        kxx[small] = (np.sinh(2.0 * xs) + 2.0 * xs) / d
        kc[small] = 2.0 * xs * xs / d
        xl = x[~small]
        e = np.exp(-2.0 * xl)
        d = 1.0 + e * e + (4.0 * xl * xl + 2.0) * e
        kxx[~small] = (1.0 - e * e + 4.0 * xl * e) / d
        kc[~small] = 4.0 * xl * xl * e / d
        return kxx, kyy, kc


Substrate = HalfSpace | Layer
