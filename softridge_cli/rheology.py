"""Power-law (Chasset–Thirion) rheology of the gel, μ(ω) = G [1 + (iωτ)ⁿ].

Everything here is in natural units: moduli in units of the static shear
modulus G, frequencies in units of 1/τ. The principal branch is used, so that
μ(−ω) = conj μ(ω) and the loss modulus is odd in ω.
"""

from __future__ import annotations

import bisect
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


TABLE_MIN_DECADES = 1.0        # a table must span at least this many decades of frequency
PLATEAU_SLOPE = 0.1            # d ln G′/d ln ω over the lowest decade above this: no plateau reached


class TableError(ValueError):
    """Rheometer data that cannot define a gel's μ(ω): the message says what and what is allowed."""


def _end_slope(x, y, lowest: bool) -> float:
    """Least-squares slope of y(x) over the decade (of x = ln ω) at one end of the table."""
    sel = (x <= x[0] + math.log(10.0)) if lowest else (x >= x[-1] - math.log(10.0))
    if sel.sum() < 2:
        sel = np.zeros_like(x, dtype=bool)
        sel[[0, 1] if lowest else [-2, -1]] = True
    return float(np.polyfit(x[sel], y[sel], 1)[0])


@dataclass(frozen=True, eq=False)
class TabulatedGel:
    """μ(ω) of a gel from rheometer data G′(ω), G″(ω) (SI): monotone cubic (PCHIP) interpolation of
    ln G′ and ln G″ in ln ω; below the data μ = G[1 + s(iω)^b] with b from the lowest decade of G″
    (causal, so G = G′ − G″ cot(bπ/2) at ω_min is the static modulus, exact for a power-law gel);
    above them μ = μ(ω_max) + C[(iω)ⁿ − (iω_max)ⁿ] with n from the top decade of G″, so that the
    high-frequency law is the power-law gel's, whose n sets the solvers' tails and convergence
    orders. Natural units: moduli in G, frequencies in 1/τ with τ = (C/G)^{1/n}, so that
    μ/G → (iωτ)ⁿ at high frequency as for the power-law gel. Behaves as :class:`PowerLawGel`
    (modulus, storage, loss in natural units)."""

    omega: np.ndarray   # rad/s, increasing
    g1: np.ndarray      # G′, Pa
    g2: np.ndarray      # G″, Pa
    source: str = ""

    def __post_init__(self) -> None:
        from scipy.interpolate import PchipInterpolator

        w, a, b = (np.asarray(x, dtype=float) for x in (self.omega, self.g1, self.g2))
        order = np.argsort(w)
        w, a, b = w[order], a[order], b[order]
        where = self.source or "rheology.table"
        if w.size < 4 or not np.all(np.diff(w) > 0.0):
            raise TableError(f"{where}: {w.size} frequencies; allowed: at least 4 distinct, increasing omega")
        if math.log10(w[-1] / w[0]) < TABLE_MIN_DECADES:
            raise TableError(f"{where}: omega spans {math.log10(w[-1] / w[0]):.2g} decades; allowed: at least "
                             f"{TABLE_MIN_DECADES:g} (the end decades set the power laws beyond the data)")
        if not (np.all(a > 0.0) and np.all(b > 0.0)):
            raise TableError(f"{where}: G1 and G2 must be positive at every frequency")
        x = np.log(w)
        plateau = _end_slope(x, np.log(a), lowest=True)
        if plateau > PLATEAU_SLOPE:
            raise TableError(f"{where}: G1 still grows as omega^{plateau:.3g} over the lowest decade: the data do not "
                             f"reach the gel's static plateau; allowed: a lowest decade with slope below {PLATEAU_SLOPE}")
        n = _end_slope(x, np.log(b), lowest=False)
        low = _end_slope(x, np.log(b), lowest=True)
        if not 0.0 < n < 1.0:
            raise TableError(f"{where}: G2 grows as omega^{n:.3g} over the top decade; allowed: an exponent in (0, 1) "
                             "(for n >= 1 the contact-line stress is not integrable)")
        if not low > 0.0:
            raise TableError(f"{where}: G2 falls as omega^{low:.3g} over the lowest decade; allowed: a loss modulus "
                             "that vanishes at zero frequency (exponent > 0)")
        G = float(a[0] - b[0] / math.tan(0.5 * math.pi * low))
        if not G > 0.0:
            raise TableError(f"{where}: G1 - G2 cot(b pi/2) = {G:.4g} Pa at the lowest frequency (b = {low:.3g}): no "
                             "positive static modulus; allowed: data that reach the gel's low-frequency plateau")
        C = float(b[-1] / (w[-1] ** n * math.sin(0.5 * math.pi * n)))
        tau = (C / G) ** (1.0 / n)
        s = object.__setattr__
        s(self, "omega", w)
        s(self, "g1", a)
        s(self, "g2", b)
        s(self, "n", n)
        s(self, "n_low", low)
        s(self, "G", G)
        s(self, "tau", tau)
        # natural units from here on: ω̂ = ωτ, μ̂ = μ/G
        knots = x + math.log(tau)
        s(self, "_ln1", PchipInterpolator(knots, np.log(a / G)))
        s(self, "_ln2", PchipInterpolator(knots, np.log(b / G)))
        s(self, "_top", complex(a[-1], b[-1]) / G - (1j * w[-1] * tau) ** n)
        s(self, "_knots", knots.tolist())   # the cubics as lists, for scalar calls
        s(self, "_c1", self._ln1.c.T.tolist())
        s(self, "_c2", self._ln2.c.T.tolist())
        s(self, "_ends", (math.exp(knots[0]), math.exp(knots[-1])))   # ω̂ where the data end
        lo = w[0] * tau
        s(self, "_low", float(b[0] / G / (math.sin(0.5 * math.pi * low) * lo**low)))   # μ̂ − 1 ≈ s (iω̂)^b

    def _positive(self, omega: np.ndarray) -> np.ndarray:
        """μ̂ at ω̂ ≥ 0."""
        out = np.empty(omega.shape, dtype=complex)
        lo, hi = self._ends
        a = omega < lo
        out[a] = 1.0 + self._low * (1j * omega[a]) ** self.n_low
        c = omega > hi
        out[c] = self._top + (1j * omega[c]) ** self.n
        b = ~(a | c)
        lx = np.log(omega[b])
        out[b] = np.exp(self._ln1(lx)) + 1j * np.exp(self._ln2(lx))
        return out

    def modulus_at(self, omega: float) -> complex:
        """μ(ω)/G at one ω̂ (the quadratures' scalar fast path; the same numbers as :meth:`modulus`)."""
        a = abs(omega)
        lo, hi = self._ends
        if a < lo:
            m = 1.0 + self._low * (1j * a) ** self.n_low
        elif a > hi:
            m = self._top + (1j * a) ** self.n
        else:
            lx = math.log(a)
            i = min(max(bisect.bisect_right(self._knots, lx) - 1, 0), len(self._knots) - 2)
            d = lx - self._knots[i]
            c1, c2 = self._c1[i], self._c2[i]
            m = complex(math.exp(((c1[0] * d + c1[1]) * d + c1[2]) * d + c1[3]),
                        math.exp(((c2[0] * d + c2[1]) * d + c2[2]) * d + c2[3]))
        return m.conjugate() if omega < 0.0 else m

    def modulus(self, omega):
        """Complex modulus μ(ω)/G at ω̂ = ωτ; μ(−ω) = conj μ(ω)."""
        omega = np.asarray(omega, dtype=float)
        flat = np.atleast_1d(omega).ravel()
        out = self._positive(np.abs(flat))
        out = np.where(flat < 0.0, np.conj(out), out)
        return out.reshape(omega.shape) if omega.ndim else complex(out[0])

    def storage(self, omega):
        """Storage modulus G′/G (even in ω)."""
        return np.real(self.modulus(omega))

    def loss(self, omega):
        """Loss modulus G″/G (odd in ω)."""
        return np.imag(self.modulus(omega))

    def low_frequency_law(self) -> tuple[float, float]:
        """(s, b) of μ̂ − 1 ≈ s (iω̂)^b as ω̂ → 0, which sets the small-speed law (s = 1, b = n for the
        power-law gel)."""
        return self._low, self.n_low

    def describe(self) -> str:
        """One line of what the table became: the moduli's range and the laws beyond it."""
        return (f"{self.omega.size} frequencies {self.omega[0]:.3g} ... {self.omega[-1]:.3g} rad/s; G = {self.G:.4g} Pa "
                f"(plateau), n = {self.n:.4g} (top decade of G''), tau = {self.tau:.4g} s, low-frequency G'' ~ "
                f"omega^{self.n_low:.3g}")
