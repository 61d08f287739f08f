"""Power-law (Chasset–Thirion) rheology of the gel, μ(ω) = G [1 + (iωτ)ⁿ].

Everything here is in natural units: moduli in units of the static shear
modulus G, frequencies in units of 1/τ. The principal branch is used, so that
μ(−ω) = conj μ(ω) and the loss modulus is odd in ω.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PowerLawGel:
    """Chasset–Thirion gel with exponent n, 0 < n < 1 (natural units: G = τ = 1)."""

    n: float

    def __post_init__(self) -> None:
        if not (0.0 < self.n < 1.0):
            raise ValueError(
                f"rheological exponent n = {self.n} must lie in (0, 1): for n >= 1 the "
                "contact-line stress is not integrable and Neumann's law fails"
            )

    def modulus(self, omega):
        """Complex modulus μ(ω)/G = 1 + (iωτ)ⁿ on the principal branch."""
        omega = np.asarray(omega, dtype=float)
        return 1.0 + (1j * omega) ** self.n

    def storage(self, omega):
        """Storage modulus G'(ω)/G = 1 + |ωτ|ⁿ cos(nπ/2) (even in ω)."""
        omega = np.asarray(omega, dtype=float)
        return 1.0 + np.abs(omega) ** self.n * math.cos(0.5 * math.pi * self.n)

    def loss(self, omega):
        """Loss modulus G''(ω)/G = sgn(ω) |ωτ|ⁿ sin(nπ/2) (odd in ω)."""
        omega = np.asarray(omega, dtype=float)
        return np.sign(omega) * np.abs(omega) ** self.n * math.sin(0.5 * math.pi * self.n)
