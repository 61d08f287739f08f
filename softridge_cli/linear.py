"""Linear theory of the moving wetting ridge (MODEL.md section 7, seed appendix B).

Small slopes, one constant solid tension Υ on both sides, an isolated contact
line pulled by the normal force f = γ sin θ. In natural units (lengths γ/G,
stresses G, speeds v* = γ/(Gτ), tensions γ) and the transform
f(x) = ∫ f̃(q) e^{iqx} dq/2π of MODEL.md section 4,

    h̃(q) = f k(q) / (k(q) Υ q² + μ(−qv)),
    Δθ = φ_rot = f ∫ dq/2π q k G''(qv) / |k Υ q² + μ(qv)|².

The integrals are done by adaptive Gauss–Kronrod quadrature (no FFT) on three
exact maps of the positive q axis: q = Q₀ t^{1/(1+n)} below Q₀ (the q^n
endpoint), ln q between Q₀ and Q₁, and q = Q₁ t^{−1/(1−n)} above Q₁, which
turns the slow q^{n−2} tail into a smooth integrand on (0, 1]. Each integrand
is written as ĝ(w) = g(q) q^{2−n} with w = 1/q so that no power overflows.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numpy as np

from .results import LineResult, PointResult, Profile, Status
from .rheology import PowerLawGel
from .substrate import HalfSpace, Layer

_QUAD_LIMIT = 200
_SCALE_CLAMP = (1e-150, 1e150)

EPS_UNDEFINED = (
    "the linear theory has no surface strain: with one constant tension the tangential "
    "traction is second order in the slope (MODEL.md section 5)"
)


@dataclass(frozen=True)
class LinearProblem:
    """Specification of a linear-theory solve, in natural units."""

    n: float                    # rheological exponent, 0 < n < 1
    upsilon: float              # solid surface tension Υ, units of γ
    theta_eq: float             # static liquid angle θ(0), rad
    substrate: HalfSpace | Layer = HalfSpace()
    rtol: float = 1e-10         # relative tolerance of the quadratures
    force: float | None = None  # normal pull f in units of γ; default γ sin θ_eq
    gel: object = None          # a tabulated μ(ω) (rheology.TabulatedGel, high-frequency exponent n); None: power law

    def __post_init__(self) -> None:
        PowerLawGel(self.n)  # validates n
        if self.gel is not None and self.gel.n != self.n:
            raise ValueError(f"n = {self.n} is not the tabulated gel's high-frequency exponent {self.gel.n}")
        if not self.upsilon > 0.0:
            raise ValueError(f"solid tension upsilon = {self.upsilon} must be positive")
        if not (0.0 < self.rtol < 1.0):
            raise ValueError(f"rtol = {self.rtol} must lie in (0, 1)")


@dataclass
class Quadrature:
    """Value of an integral with its absolute error estimate and the evaluations it cost."""

    value: float
    error: float
    nfev: int


def _integrate():
    """scipy.integrate, imported at the first quadrature rather than with this module: a sweep that
    needs none (the graded mesh on a half-space, whose small-speed law is closed-form) starts without
    it and scipy.optimize, which it imports (0.1–0.2 s)."""
    from scipy import integrate

    return integrate


def _quad(fun, a, b, epsrel):
    integrate = _integrate()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        value, error, info = integrate.quad(
            fun, a, b, epsabs=0.0, epsrel=epsrel, limit=_QUAD_LIMIT, full_output=True
        )[:3]
    return value, error, info["neval"]


def _pieces_above(ghat, n: float, q_cut: float, q1: float) -> list:
    """Quadrature pieces of ∫_{q_cut}^∞ g dq: ln q decades up to q1 ≥ q_cut, then q = q1 t^{−1/(1−n)}."""

    def middle(s):  # q = e^s:  g dq = ĝ w^{1−n} ds
        w = math.exp(-s)
        return ghat(w) * w ** (1.0 - n)

    def tail(t):  # q = q1 t^{−1/(1−n)}:  g dq = ĝ q1^{n−1}/(1−n) dt
        w = t ** (1.0 / (1.0 - n)) / q1
        return ghat(w) * q1 ** (n - 1.0) / (1.0 - n)

    pieces = [(tail, 0.0, 1.0)]
    if q1 > q_cut:
        s0, s1 = math.log(q_cut), math.log(q1)
        edges = np.linspace(s0, s1, max(1, math.ceil((s1 - s0) / math.log(10.0))) + 1)
        pieces += [(middle, a, b) for a, b in zip(edges[:-1], edges[1:])]
    return pieces


def _sum_pieces(pieces, epsrel: float) -> Quadrature:
    """Adaptive quadrature of every piece; the error adds the pieces' estimates and their rounding."""
    total, error, nfev = 0.0, 0.0, 0
    for fun, a, b in pieces:
        value, err, neval = _quad(fun, a, b, epsrel)
        total, error, nfev = total + value, error + err, nfev + neval
    error += 4.0 * np.finfo(float).eps * len(pieces) * abs(total)
    return Quadrature(total, error, nfev)


def integrate_positive_axis(ghat, n: float, scales, epsrel: float) -> Quadrature:
    """∫₀^∞ g(q) dq for g = ĝ(1/q) q^{n−2}, with g ~ q^n (or smoother) at 0.

    ``ghat(w)`` must be finite for w → 0 (q → ∞) and ĝ(w) w² finite for w → ∞.
    ``scales`` are the wavenumbers where g changes character; the middle piece
    is split into decades between 0.1 × min and 10 × max of them.
    """
    lo, hi = _SCALE_CLAMP
    scales = [min(max(float(s), lo), hi) for s in scales if s > 0.0 and math.isfinite(s)]
    q0, q1 = 0.1 * min(scales), 10.0 * max(scales)

    def head(t):  # q = q0 t^{1/(1+n)}:  g dq = ĝ w² q0^{1+n}/(1+n) dt
        if t <= 0.0:
            return 0.0
        w = 1.0 / (q0 * t ** (1.0 / (1.0 + n)))
        return ghat(w) * w * w * q0 ** (1.0 + n) / (1.0 + n)

    return _sum_pieces([(head, 0.0, 1.0)] + _pieces_above(ghat, n, q0, q1), epsrel)


def integrate_above(ghat, n: float, q_cut: float, scales, epsrel: float) -> Quadrature:
    """∫_{q_cut}^∞ g(q) dq for g = ĝ(1/q) q^{n−2}: decades up to 10 × the largest scale, then the tail map."""
    q1 = max(q_cut, 10.0 * max(s for s in scales if s > 0.0 and math.isfinite(s)))
    return _sum_pieces(_pieces_above(ghat, n, q_cut, q1), epsrel)


def _quad_decades(fun, b: float, scales, epsabs: float, weight_fn=None) -> tuple[float, float]:
    """∫₀^b fun(q) [× weight_fn(q)] dq by adaptive quadrature, split at decades above the smallest scale."""
    lo = min(0.1 * min(scales), b)
    edges = [0.0, lo]
    while edges[-1] < b:
        edges.append(min(10.0 * edges[-1], b))
    g = fun if weight_fn is None else (lambda q: fun(q) * weight_fn(q))
    total = err = 0.0
    integrate = _integrate()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        for a0, a1 in zip(edges[:-1], edges[1:]):
            if a1 > a0:
                val, e = integrate.quad(g, a0, a1, epsabs=epsabs / len(edges), epsrel=0.0, limit=_QUAD_LIMIT)
                total += val
                err += e
    return total, err


def _fourier(fun, w: float, kind: str, A: float, scales, epsabs: float) -> tuple[float, float]:
    """∫₀^∞ fun(q) K(qw) dq for K = sin, cos, or cos − 1 (w > 0): quadrature below A, QAWF above."""
    if kind == "sin":
        near, e0 = _quad_decades(fun, A, scales, epsabs, lambda q: math.sin(q * w))
    else:
        near, e0 = _quad_decades(fun, A, scales, epsabs,
                                 lambda q: math.cos(q * w) - (1.0 if kind == "cos-1" else 0.0))
    integrate = _integrate()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        far, e1 = integrate.quad(fun, A, math.inf, weight="sin" if kind == "sin" else "cos", wvar=w,
                                 epsabs=epsabs, limlst=200)
        total, err = near + far, e0 + e1
        if kind == "cos-1":
            mean, e2 = integrate.quad(fun, A, math.inf, epsabs=epsabs, epsrel=0.0, limit=_QUAD_LIMIT)
            total, err = total - mean, err + e2
    return total, err


class LinearTheory:
    """Closed-form-plus-quadrature solution of the linear problem; consumes a :class:`LinearProblem`."""

    def __init__(self, problem: LinearProblem):
        self.problem = problem
        self.tabulated = problem.gel is not None   # else the power-law gel's closed forms
        self.gel = problem.gel if self.tabulated else PowerLawGel(problem.n)
        self.force = math.sin(problem.theta_eq) if problem.force is None else problem.force  # units of γ
        self._sin = math.sin(0.5 * math.pi * problem.n)

    # -- spectra ---------------------------------------------------------
    def _factor(self, w: float) -> float:
        """K(q) = 2|q| k(q) at q = 1/w."""
        return self.problem.substrate.factor(1.0 / w) if w > 0 else 1.0

    def _denominator(self, w: float, v: float) -> tuple[complex, float]:
        """D̂ = (kΥq² + μ(−qv))/q = KΥ/2 + w + (−iv)ⁿ w^{1−n} and K, for q = 1/w > 0."""
        n = self.problem.n
        K = self._factor(w)
        if self.tabulated:   # w μ(−v/w)
            return 0.5 * K * self.problem.upsilon + w * self.gel.modulus_at(-v / w), K
        c = (-1j * v) ** n if v != 0.0 else 0.0
        return 0.5 * K * self.problem.upsilon + w + c * w ** (1.0 - n), K

    def height_spectrum(self, q, v: float):
        """h̃(q) of the front line for q > 0 (h̃(−q) = conj h̃(q)), units of (γ/G)²."""
        q = np.atleast_1d(np.asarray(q, dtype=float))
        return np.array([self._q_height(qi, v) / qi for qi in q])

    def _q_height(self, q: float, v: float) -> complex:
        """q h̃(q) = f K w / (2 D̂), finite at q = 0 (limit f K(0)/2)."""
        if q == 0.0:
            return complex(0.5 * self.force * self._factor(math.inf))
        w = 1.0 / q
        d, K = self._denominator(w, v)
        return self.force * K / (2.0 * q * d)

    def scales(self, v: float) -> list[float]:
        """Wavenumbers where the integrands change character: static ridge, speed, crossover, layer."""
        n, U = self.problem.n, self.problem.upsilon
        s = [2.0 / U, 1.0]
        if v != 0.0:
            av = abs(v)
            s.append(1.0 / av)
            s.append(math.exp(math.log(2.0 * av**n / U) / (1.0 - n)))
            if self.tabulated:   # where the table's interpolation meets its power laws
                s += [self.gel.omega[0] * self.gel.tau / av, self.gel.omega[-1] * self.gel.tau / av]
        h0 = self.problem.substrate.thickness
        if math.isfinite(h0):
            s.append(1.0 / h0)
        return s

    # -- angles ----------------------------------------------------------
    def _rotation_ghat(self, av: float):
        """ĝ(w) of the rotation integrand (1/π) q Im h̃ at speed |v| = av, Im D̂ = −sin(nπ/2) vⁿ w^{1−n} factored out."""
        if self.tabulated:   # −Im D̂ = w G″(v/w), w^{n−1} of the map g = ĝ q^{n−2} taken out
            n, f = self.problem.n, self.force

            def ghat(w):
                d, K = self._denominator(w, av)
                return f / (2.0 * math.pi) * w**n * self.gel.modulus_at(av / w).imag * K / (d.real * d.real + d.imag * d.imag)

            return ghat
        pref = self.force * self._sin * av**self.problem.n / (2.0 * math.pi)

        def ghat(w):
            d, K = self._denominator(w, av)
            return pref * K / (d.real * d.real + d.imag * d.imag)

        return ghat

    def delta_theta(self, v: float) -> Quadrature:
        """Front-line Δθ(v) = φ_rot(v) from the ridge rotation (odd in v)."""
        if v == 0.0 or self.force == 0.0:
            return Quadrature(0.0, 0.0, 0)
        av, sgn = abs(v), math.copysign(1.0, v)
        quad = integrate_positive_axis(self._rotation_ghat(av), self.problem.n, self.scales(av),
                                       0.1 * self.problem.rtol)
        return Quadrature(sgn * quad.value, quad.error, quad.nfev)

    def rotation_tail(self, v: float, q_cut: float) -> Quadrature:
        """The part of Δθ(v) carried by wavenumbers above q_cut: what a spectral solve cut at q_cut misses."""
        if v == 0.0 or self.force == 0.0:
            return Quadrature(0.0, 0.0, 0)
        av, sgn = abs(v), math.copysign(1.0, v)
        quad = integrate_above(self._rotation_ghat(av), self.problem.n, q_cut, self.scales(av),
                               0.1 * self.problem.rtol)
        return Quadrature(sgn * quad.value, quad.error, quad.nfev)

    def delta_theta_dissipation(self, v: float) -> Quadrature:
        """Δθ_P = P / (γ v sin θ) from the dissipated power P = v ∫ dq/2π q G''(qv)/k |h̃|²."""
        if v == 0.0 or self.force == 0.0:
            return Quadrature(0.0, 0.0, 0)
        av, sgn = abs(v), math.copysign(1.0, v)
        n, f = self.problem.n, self.force
        loss_coeff = self._sin * av**n  # G''(qv) = loss_coeff q^n

        def ghat(w):
            # (1/πf) q G'' (1/k) |h̃|² q^{2−n}, with q² h̃ = f K / (2 D̂) and 1/k = 2q/K
            d, K = self._denominator(w, av)
            q2h = f * K / (2.0 * d)
            loss = self.gel.modulus_at(av / w).imag * w**n if self.tabulated else loss_coeff
            return (2.0 * loss / K) * abs(q2h) ** 2 / (math.pi * f) if K > 0.0 else 0.0

        quad = integrate_positive_axis(ghat, n, self.scales(av), 0.1 * self.problem.rtol)
        return Quadrature(sgn * quad.value, quad.error, quad.nfev)

    @property
    def asymptote_exponent(self) -> float:
        """b of the small-speed law Δθ ≈ C sgn(v)|v|^b: n, or a table's low-frequency exponent."""
        return self.gel.low_frequency_law()[1] if self.tabulated else self.problem.n

    def asymptote_coefficient(self) -> Quadrature:
        """C in the small-speed law Δθ ≈ C sgn(v) |v|^b (closed form on a half-space). First order in
        μ − 1 ≈ s(iω)^b, so a table's law is the power-law gel's at exponent b, times s."""
        n, U, f = self.asymptote_exponent, self.problem.upsilon, self.force
        s = self.gel.low_frequency_law()[0] if self.tabulated else 1.0
        if isinstance(self.problem.substrate, HalfSpace):
            c = s * 2.0 ** (n - 1.0) * n * f / math.cos(0.5 * math.pi * n) / U ** (n + 1.0)
            return Quadrature(c, 4.0 * np.finfo(float).eps * abs(c), 0)
        pref = s * f * math.sin(0.5 * math.pi * n) / math.pi

        def ghat(w):  # (s/π) q^{1+n} k/(kΥq²+1)² q^{2−n} = (s/π)(K/2)/(KΥ/2 + w)²
            K = self._factor(w)
            return pref * 0.5 * K / (0.5 * K * U + w) ** 2

        return integrate_positive_axis(ghat, n, self.scales(0.0), 0.1 * self.problem.rtol)

    def delta_theta_asymptote(self, v: float) -> float:
        """Small-speed asymptote of the front-line Δθ at speed v."""
        return math.copysign(self.asymptote_coefficient().value * abs(v) ** self.asymptote_exponent, v) if v else 0.0

    @property
    def theta_s(self) -> float:
        """Static (and, in the linear theory, speed-independent) solid angle θ_S = π − f/Υ."""
        return math.pi - self.force / self.problem.upsilon

    # -- one speed -------------------------------------------------------
    def solve(self, v: float) -> PointResult:
        """Both contact lines of a drop moving at speed v (front advances for v > 0)."""
        t0 = time.perf_counter()
        p = self.problem
        point = PointResult(velocity=float(v))
        if not (0.0 < p.theta_eq < math.pi):
            point.wall_time = time.perf_counter() - t0
            return point.failed(
                Status.NO_SOLUTION,
                f"static liquid angle {math.degrees(p.theta_eq):.6g} deg is not in (0, 180): "
                "the liquid wets completely or not at all, there is no contact line",
            )
        dth = self.delta_theta(v)
        dthp = self.delta_theta_dissipation(v)
        point.nfev = dth.nfev + dthp.nfev
        point.delta_theta_asymptote = self.delta_theta_asymptote(v)
        half_kink = 0.5 * self.force / p.upsilon
        for name, sign in (("front", 1.0), ("rear", -1.0)):
            d = sign * dth.value
            line = LineResult(
                theta=p.theta_eq + d,
                delta_theta=d,
                delta_theta_error=dth.error,
                theta_s=self.theta_s,
                delta_theta_s=0.0,
                theta_s_error=0.0,
                rotation=d,
                delta_rotation=d,
                phi_minus=-dth.value + half_kink,
                phi_plus=-dth.value - half_kink,
                upsilon_minus=p.upsilon,
                upsilon_plus=p.upsilon,
                delta_theta_p=sign * dthp.value,
                delta_theta_p_error=dthp.error,
            )
            setattr(point, name, line)
        point.wall_time = time.perf_counter() - t0
        worst = max(dth.error, dthp.error)
        if worst > p.rtol * max(abs(dth.value), np.finfo(float).tiny):
            return point.failed(
                Status.NOT_CONVERGED,
                f"quadrature error {worst:.2e} exceeds rtol {p.rtol:.1e} of delta_theta {dth.value:.6e}",
            )
        for name in ("front", "rear"):
            theta = getattr(point, name).theta
            if not (0.0 < theta < math.pi):
                kind = "advancing" if (name == "front") == (v > 0) else "receding"
                return point.failed(
                    Status.NO_SOLUTION,
                    f"no travelling wave: the linear theory puts the {kind} ({name}) liquid angle at "
                    f"{math.degrees(theta):.6g} deg, outside (0, 180)",
                )
        return point

    # -- profiles --------------------------------------------------------
    def profile(self, v: float, x, epsabs: float = 1e-10) -> Profile:
        """Surface angle φ(x) and height h(x) − h(0) of the front line at speed v (liquid at x < 0).

        φ(x) = −(1/π) ∫₀^∞ Im[q h̃ e^{iqx}] dq and h(x) − h(0) = (1/π) ∫₀^∞ Re[h̃ (e^{iqx} − 1)] dq.
        The kink's 1/q tail of q h̃ is subtracted in closed form (f q / Υ(q² + a²) ↔ e^{−a|x|}).
        Below A = π/(2|x|) the integrands are not oscillatory and have the q^n endpoint of the
        rheology: adaptive quadrature split at decades; above A, QAWF for the Fourier tail.
        """
        x = np.asarray(x, dtype=float)
        phi = np.full_like(x, math.nan)
        h = np.zeros_like(x)
        phi_err = np.zeros_like(x)
        h_err = np.zeros_like(x)
        p = self.problem
        f, U = self.force, p.upsilon
        a = 2.0 / U  # regularisation wavenumber of the subtracted kink
        scales = self.scales(v)
        qh = self._q_height

        def r_sin(q):  # q Re h̃ minus the kink's f q / (Υ (q² + a²))
            return qh(q, v).real - f * q / (U * (q * q + a * a))

        def r_cos(q):
            return qh(q, v).imag

        def re_h(q):
            return qh(q, v).real / q

        def im_h(q):
            return qh(q, v).imag / q

        for i, xi in enumerate(x):
            if xi == 0.0:
                continue
            ax, sx = abs(xi), math.copysign(1.0, xi)
            A = 0.5 * math.pi / ax
            s1, e1 = _fourier(r_sin, ax, "sin", A, scales, epsabs)
            c1, e2 = _fourier(r_cos, ax, "cos", A, scales, epsabs)
            phi[i] = -(sx * s1 + c1) / math.pi - 0.5 * f / U * sx * math.exp(-a * ax)
            phi_err[i] = (e1 + e2) / math.pi
            c2, e3 = _fourier(re_h, ax, "cos-1", A, scales, epsabs)
            s2, e4 = _fourier(im_h, ax, "sin", A, scales, epsabs)
            h[i] = (c2 - sx * s2) / math.pi
            h_err[i] = (e3 + e4) / math.pi
        eps = np.full_like(x, math.nan)
        dth = self.delta_theta(v).value
        prof = Profile(float(v), x, phi, h, eps, phi_err, h_err,
                       phi_minus=-dth + 0.5 * f / U, phi_plus=-dth - 0.5 * f / U)
        worst = float(max(phi_err.max(initial=0.0), h_err.max(initial=0.0)))
        if not worst <= 1e3 * epsabs:
            prof.status = Status.NOT_CONVERGED
            prof.message = f"profile quadrature error {worst:.2e} exceeds {1e3 * epsabs:.1e}"
        return prof

    def ridge_size(self) -> float:
        """Width of the static ridge, max(Υ/2, 1/2) in units of γ/G."""
        return max(0.5 * self.problem.upsilon, 0.5)
