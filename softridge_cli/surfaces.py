"""Strain-dependent solid surface energies γ_α(ε), surface stresses Υ_α(ε) and
the chemical potential of surface material (the Shuttleworth effect).

Tensions are in units of the liquid–vapour tension γ; ε is the surface strain,
ds = (1 + ε) dS.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SurfaceEnergy:
    """γ(ε) = γ⁰ + γ¹ ε + ½ γ² ε² for one solid interface (SV or SL), in units of γ."""

    g0: float
    g1: float = 0.0
    g2: float = 0.0

    @property
    def has_shuttleworth(self) -> bool:
        """True when the surface stress depends on strain (γ¹ or γ² non-zero)."""
        return self.g1 != 0.0 or self.g2 != 0.0

    def energy(self, eps):
        """Surface energy γ(ε) per unit deformed area."""
        eps = np.asarray(eps, dtype=float)
        return self.g0 + self.g1 * eps + 0.5 * self.g2 * eps**2

    def energy_derivative(self, eps):
        """γ'(ε) = γ¹ + γ² ε."""
        eps = np.asarray(eps, dtype=float)
        return self.g1 + self.g2 * eps

    def stress(self, eps):
        """Shuttleworth surface stress Υ(ε) = γ + (1+ε) γ' = (γ⁰+γ¹) + (2γ¹+γ²) ε + (3/2) γ² ε²."""
        eps = np.asarray(eps, dtype=float)
        return (self.g0 + self.g1) + (2.0 * self.g1 + self.g2) * eps + 1.5 * self.g2 * eps**2

    def stress_derivative(self, eps):
        """dΥ/dε = (2γ¹+γ²) + 3γ² ε."""
        eps = np.asarray(eps, dtype=float)
        return (2.0 * self.g1 + self.g2) + 3.0 * self.g2 * eps

    def chemical_potential(self, eps):
        """Chemical potential of surface material μ(ε) = (1+ε)² γ'(ε); equal on both sides of a line."""
        eps = np.asarray(eps, dtype=float)
        return (1.0 + eps) ** 2 * self.energy_derivative(eps)

    def chemical_potential_derivative(self, eps):
        """dμ/dε = 2(1+ε) γ'(ε) + (1+ε)² γ²: how the line condition μ₊(ε⁺) = μ₋(ε⁻) responds to the strain."""
        eps = np.asarray(eps, dtype=float)
        return 2 * (1 + eps) * self.energy_derivative(eps) + (1 + eps) ** 2 * self.g2

    def strains_at_potential(self, mu: float) -> np.ndarray:
        """Every strain with 1 + ε > 0 at which μ(ε) = mu: the real roots of the cubic
        γ² ε³ + (γ¹ + 2γ²) ε² + (2γ¹ + γ²) ε + γ¹ − mu (none without a Shuttleworth effect)."""
        if not self.has_shuttleworth:
            return np.empty(0)
        roots = np.roots([self.g2, self.g1 + 2.0 * self.g2, 2.0 * self.g1 + self.g2, self.g1 - mu])
        real = roots[np.abs(roots.imag) <= 1e-7 * (1.0 + np.abs(roots.real))].real
        return np.sort(real[1.0 + real > 1e-6])   # (1 + ε)² makes ε = −1 a double root of μ = 0


    def instability(self, eps) -> tuple[str, int] | None:
        """Why the surface wrinkles at one of the strains eps, or None: ("stress", i) where Υ(ε_i) ≤ 0 (no
        tension, or compression), else ("stiffness", i) where a Shuttleworth surface has dΥ/dε(ε_i) ≤ 0
        (a stress that falls with stretching). Either gives the linearised force balance a zero mode,
        at |q| ≈ 2|μ|/|Υ| or 2|μ|/|Υ_ε| (docs/model.md, decision 13)."""
        eps = np.atleast_1d(np.asarray(eps, dtype=float))
        if eps.size == 0:
            return None
        ups = self.stress(eps)
        if not ups.min() > 0.0:
            return "stress", int(np.argmin(ups))
        if self.has_shuttleworth:
            stiffness = self.stress_derivative(eps)
            if not stiffness.min() > 0.0:
                return "stiffness", int(np.argmin(stiffness))
        return None


def young_angle(sv: SurfaceEnergy, sl: SurfaceEnergy) -> float | None:
    """Young's angle from the zero-strain energies, cos θ_Y = γ_SV⁰ − γ_SL⁰ (units of γ).

    Returns None when |γ_SV⁰ − γ_SL⁰| > γ: the liquid wets completely or not at all.
    """
    c = sv.g0 - sl.g0
    if abs(c) > 1.0:
        return None
    return math.acos(c)


def no_young_angle(c: float) -> str | None:
    """Why a line with cos θ_Y = c = γ_SV⁰ − γ_SL⁰ (units of γ) has no travelling wave when |c| ≥ 1, or
    None: its static angle is 0 or π, and one of the two moving lines would need θ outside (0, π)."""
    if abs(c) < 1.0:
        return None
    kind = "0" if c > 0 else "180 deg"
    return (f"no travelling wave: Young's angle is {kind} (gamma_SV0 - gamma_SL0 = {c:.6g} gamma): "
            "the static line has theta -> " + ("0" if c > 0 else "pi") + ", and a "
            + ("receding" if c > 0 else "advancing") + " line would need theta outside (0, pi)")


def neumann_triangle_closes(a: float, b: float, c: float = 1.0) -> bool:
    """Whether three tensions (all > 0) can balance as a closed vector triangle."""
    if min(a, b, c) <= 0.0:
        return False
    return a <= b + c and b <= a + c and c <= a + b
