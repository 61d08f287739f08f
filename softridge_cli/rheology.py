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


@dataclass
class RheologyFit:
    """A power-law gel fitted to rheometer data: G (Pa), τ (s), n with standard errors, their
    correlation, χ² of the log-moduli residuals and the fitted curves; OptimizeResult-like."""

    success: bool
    message: str
    value: np.ndarray        # (G, τ, n)
    error: np.ndarray
    correlation: np.ndarray
    chi2: float
    dof: int
    n_points: int
    residuals: np.ndarray    # ln G′ and ln G″ of the model less the data, stacked
    nfev: int


def power_law_moduli(omega, G: float, tau: float, n: float):
    """(G′, G″) of μ = G[1 + (iωτ)ⁿ] at ω > 0 (SI)."""
    x = (np.asarray(omega, dtype=float) * tau) ** n
    return G * (1.0 + x * math.cos(0.5 * math.pi * n)), G * x * math.sin(0.5 * math.pi * n)


def fit_power_law(omega, g1, g2) -> RheologyFit:
    """Fit μ = G[1 + (iωτ)ⁿ] to measured G′(ω), G″(ω) (ω in rad/s, moduli in Pa): least squares on
    the logarithms of both moduli (relative errors alike at every frequency), errors from the
    Jacobian scaled by χ²/dof. Start: G from the lowest-frequency G′, n from the slope of ln G″,
    τ from G″ at the middle frequency."""
    from scipy.optimize import least_squares

    omega, g1, g2 = (np.asarray(a, dtype=float) for a in (omega, g1, g2))
    order = np.argsort(omega)
    omega, g1, g2 = omega[order], g1[order], g2[order]
    n0 = float(np.clip(np.polyfit(np.log(omega), np.log(g2), 1)[0], 0.05, 0.95))
    G0 = float(g1[0])
    mid = omega.size // 2
    tau0 = float((g2[mid] / (G0 * math.sin(0.5 * math.pi * n0))) ** (1.0 / n0) / omega[mid])

    def residual(p):
        lg, lt, n = p
        a, b = power_law_moduli(omega, math.exp(lg), math.exp(lt), n)
        return np.concatenate([np.log(a) - np.log(g1), np.log(b) - np.log(g2)])

    x0 = np.array([math.log(G0), math.log(tau0), n0])
    res = least_squares(residual, x0, bounds=([-np.inf, -np.inf, 1e-6], [np.inf, np.inf, 1.0 - 1e-6]),
                        method="trf", x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12)
    r = residual(res.x)
    chi2, dof = float(r @ r), 2 * omega.size - 3
    _, s, vt = np.linalg.svd(res.jac, full_matrices=False)
    cov_log = (vt.T / s**2) @ vt * (chi2 / dof if dof > 0 else math.nan)
    G, tau = math.exp(res.x[0]), math.exp(res.x[1])
    d = np.diag([G, tau, 1.0])   # from (ln G, ln τ, n) to (G, τ, n)
    cov = d @ cov_log @ d
    err = np.sqrt(np.diag(cov))
    corr = cov / np.outer(err, err)
    np.fill_diagonal(corr, 1.0)
    return RheologyFit(bool(res.success), res.message, np.array([G, tau, res.x[2]]), err, corr, chi2, dof,
                       omega.size, r, int(res.nfev))
