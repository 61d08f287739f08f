"""Linear theory of the moving wetting ridge (docs/model.md, "Linear theory"; the seed paper's appendix B).

Small slopes, one constant solid tension Υ on both sides, an isolated contact
line pulled by the normal force f = γ sin θ. In natural units (lengths γ/G,
stresses G, speeds v* = γ/(Gτ), tensions γ) and the transform
f(x) = ∫ f̃(q) e^{iqx} dq/2π of docs/model.md ("Field equations"),

    h̃(q) = f k(q) / (k(q) Υ q² + μ(−qv)),
    Δθ = φ_rot = f ∫ dq/2π q k G''(qv) / |k Υ q² + μ(qv)|².

The angles' integrals are done by adaptive Gauss–Kronrod quadrature (no FFT) on
three exact maps of the positive q axis: q = Q₀ t^{1/(1+n)} below Q₀ (the q^n
endpoint), ln q between Q₀ and Q₁, and q = Q₁ t^{−1/(1−n)} above Q₁, which
turns the slow q^{n−2} tail into a smooth integrand on (0, 1]. Each integrand
is written as ĝ(w) = g(q) q^{2−n} with w = 1/q so that no power overflows.
A profile's Fourier integrals use fixed composite Gauss–Legendre and Filon rules
instead, the spectrum evaluated once for all x (:meth:`LinearTheory.profile`).
"""

from __future__ import annotations

import functools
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
    "traction is second order in the slope (docs/model.md, decision 4)"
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


# -- profiles: fixed composite rules, all x at once ---------------------------
_PANEL_NODES = 16          # Gauss–Legendre nodes per panel
_PROFILE_LEVELS = 4        # most halvings of every panel
_LOG_RATIO = 10.0          # panels in ln q below A: at most a decade
_FILON_RATIO = 2.0         # panels in q above A: at most an octave
_FILON_FROM = 0.5 * _PANEL_NODES   # ω = |x| × half-width from which a panel takes Filon weights
_TAIL_QX = 1e4             # Q_end |x| at least this: the integration-by-parts tail is then asymptotic
_TAIL_TERMS = 4            # terms of that tail: r, r′, r″, r‴ at Q_end
_HEAD_DECADES = 12         # the rule starts this many decades below the smallest scale
_MEAN_DECADES = 24         # ∫_{Q_end}^∞ of the non-oscillatory part, over this many decades


@functools.lru_cache(maxsize=None)
def _legendre_rule(m: int):
    """Gauss–Legendre nodes t and weights w on [−1, 1]; the matrix F with ∫₋₁¹ p(t) e^{iωt} dt =
    Σ_kj j_k(ω) F_kj p(t_j) for p of degree < m (Legendre expansion, ∫ P_k e^{iωt} = 2 i^k j_k(ω));
    and the rows giving p(1), p′(1), p″(1), p‴(1) from the node values."""
    t, w = np.polynomial.legendre.leggauss(m)
    k = np.arange(m)
    vander = np.polynomial.legendre.legvander(t, m - 1)          # P_k(t_j), (j, k)
    coeff = (k + 0.5)[:, None] * vander.T * w[None, :]            # a_k = Σ_j coeff_kj p(t_j)
    filon = 2.0 * (1j ** k)[:, None] * coeff
    # P_k^{(j)}(1) = (k + j)!/((k − j)! 2^j j!), j = 0 … 3
    ends = np.stack([np.prod([(k + i) * (k - i + 1) for i in range(1, j + 1)], axis=0) / (2**j * math.factorial(j))
                     if j else np.ones(m) for j in range(_TAIL_TERMS)]) @ coeff
    return t, w, filon, ends


def _spherical_bessels(omega: np.ndarray, m: int) -> np.ndarray:
    """j_0 … j_{m−1} at ω ≥ m/2 by upward recurrence, shape omega.shape + (m,). Stable enough there:
    for m = 16 within 5e-14 of scipy.special.spherical_jn, which puts the Filon weights within
    1.6e-13 of the Gauss weights' size (measured over 8 ≤ ω ≤ 1e9)."""
    out = np.empty(omega.shape + (m,))
    s, c = np.sin(omega), np.cos(omega)
    out[..., 0] = s / omega
    out[..., 1] = (out[..., 0] - c) / omega
    for k in range(1, m - 1):
        out[..., k + 1] = (2 * k + 1) / omega * out[..., k] - out[..., k - 1]
    return out


def _edges(lo: float, hi: float, ratio: float, breaks) -> np.ndarray:
    """Panel edges from lo to hi, at every break point inside, each span cut geometrically into
    pieces of at most ``ratio``."""
    inner = sorted({b for b in breaks if lo * (1.0 + 1e-9) < b < hi / (1.0 + 1e-9)})
    pts = [lo, *inner, hi]
    edges = [lo]
    for a, b in zip(pts[:-1], pts[1:]):
        k = max(1, math.ceil(math.log(b / a) / math.log(ratio) - 1e-9))
        edges += [a * (b / a) ** (j / k) for j in range(1, k + 1)]
    return np.array(edges)


def _split(edges: np.ndarray, level: int) -> np.ndarray:
    """Each panel halved ``level`` times (equal parts)."""
    parts = 2**level
    if parts == 1:
        return edges
    f = np.arange(parts) / parts
    inner = edges[:-1, None] + (edges[1:] - edges[:-1])[:, None] * f[None, :]
    return np.append(inner.ravel(), edges[-1])


def _gauss_nodes(edges: np.ndarray, m: int):
    """Nodes (panel, node) and weights of the composite m-point rule on the panels, centres, half-widths."""
    t, w, _, _ = _legendre_rule(m)
    c, hw = 0.5 * (edges[1:] + edges[:-1]), 0.5 * (edges[1:] - edges[:-1])
    return c[:, None] + hw[:, None] * t[None, :], hw[:, None] * w[None, :], c, hw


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
        return self._q_heights(q, v) / q

    def _q_heights(self, q: np.ndarray, v: float) -> np.ndarray:
        """q h̃(q) = f K/(KΥq + 2μ(−qv)) at wavenumbers q ≥ 0 (an array; f K(0)/2 at q = 0)."""
        K = self.problem.substrate.compliance_factor(q)
        if self.tabulated:
            mu = self.gel.modulus(-q * v)
        else:
            mu = 1.0 + ((-1j * v) ** self.problem.n) * q**self.problem.n if v != 0.0 else 1.0
        return self.force * K / (K * self.problem.upsilon * q + 2.0 * mu)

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
    def _profile_integrands(self, q: np.ndarray, v: float) -> np.ndarray:
        """The four real integrands of a profile at wavenumbers q > 0, columns: q Re h̃ less the
        kink's f q/Υ(q² + a²) (× sin qx), q Im h̃ (× cos qx), Re h̃ less f/Υ(q² + a²) (× (cos qx − 1)),
        Im h̃ (× sin qx)."""
        f, U = self.force, self.problem.upsilon
        a = 2.0 / U
        qh = self._q_heights(q, v)
        kink = f / (U * (q * q + a * a))
        return np.stack([qh.real - q * kink, qh.imag, qh.real / q - kink, qh.imag / q], axis=-1)

    def _profile_plan(self, v: float, ax: np.ndarray) -> dict:
        """Panels of the profile's rules for the distances ax = |x| > 0: decades in ln q from
        10⁻¹² of the smallest scale up to A = 1/max|x| (below which no kernel turns by more than a
        radian), octaves in q from A to Q_end ≥ 10⁴/min|x| (and 4 × the largest scale) with Filon
        weights, the integration-by-parts tail beyond; all split at every scale and, for a table, at
        every tabulated ω τ/|v| (where its interpolating cubics join: the spectrum is smooth on
        every panel). ``mean``: decades above Q_end for h's non-oscillatory ∫ (Re h̃ − f/Υ(q² + a²)) dq."""
        lo, hi = _SCALE_CLAMP
        breaks = [min(max(float(s), lo), hi) for s in self.scales(v) if s > 0.0 and math.isfinite(s)]
        if self.tabulated and v != 0.0:
            breaks += [float(w) for w in self.gel.omega * self.gel.tau / abs(v)]
        A = 1.0 / float(ax.max())
        q_min = 10.0 ** -_HEAD_DECADES * min(min(breaks), A)
        q_end = max(_TAIL_QX / float(ax.min()), 4.0 * max(breaks), 4.0 * A)
        return dict(log=np.log(_edges(q_min, A, _LOG_RATIO, breaks)), filon=_edges(A, q_end, _FILON_RATIO, breaks),
                    mean=np.log(_edges(q_end, q_end * 10.0**_MEAN_DECADES, _LOG_RATIO, ())), q_min=q_min)

    def _profile_sums(self, v: float, ax: np.ndarray, plan: dict, level: int):
        """The four Fourier integrals of :meth:`_profile_integrands` at the distances ax (columns as
        there), every panel of ``plan`` halved ``level`` times, and the part of their error that no
        halving changes (the head below q_min, the asymptotic tail, rounding)."""
        m = _PANEL_NODES
        t, w, filon, ends = _legendre_rule(m)
        sl, wsl, _, _ = _gauss_nodes(_split(plan["log"], level), m)
        qf, wf, cf, hf = _gauss_nodes(_split(plan["filon"], level), m)
        sm, wsm, _, _ = _gauss_nodes(_split(plan["mean"], level), m)
        ql, qm = np.exp(sl.ravel()), np.exp(sm.ravel())
        wl, wm, wf = wsl.ravel() * ql, wsm.ravel() * qm, wf.ravel()
        q_min = plan["q_min"]
        R = self._profile_integrands(np.concatenate([ql, qf.ravel(), qm, [q_min]]), v)
        Rl, Rf, Rm, Rh = R[: ql.size], R[ql.size: ql.size + qf.size], R[ql.size + qf.size: -1], R[-1]
        mean = wf @ Rf[:, 2] + wm @ Rm[:, 2]   # ∫_A^∞ of the third integrand: the −1 of cos qx − 1 above A
        # the tail beyond Q_end: ∫ r e^{iqx} = −e^{iQx} Σ_j (−1)^j r^{(j)}(Q)/(ix)^{j+1}, r and its
        # derivatives from the last panel's interpolant; its error is put at the last term's size
        r = (ends @ Rf[-m:]) / (hf[-1] ** np.arange(_TAIL_TERMS))[:, None]
        q_end = cf[-1] + hf[-1]
        sums = np.empty((ax.size, 4))
        chunk = max(1, (1 << 21) // max(qf.size, ql.size))
        for i in range(0, ax.size, chunk):
            x = ax[i: i + chunk, None]
            qx = x * ql[None, :]
            sin_l, cos_l = np.sin(qx) * wl, np.cos(qx) * wl
            cos1_l = -2.0 * np.sin(0.5 * qx) ** 2 * wl
            om = x * hf[None, :]                       # (x, panel)
            small = om < _FILON_FROM
            W = np.empty(om.shape + (m,), dtype=complex)
            W[small] = w * np.exp(1j * om[small][:, None] * t)   # few turns on a panel: Gauss with the kernel
            W[~small] = _spherical_bessels(om[~small], m) @ filon
            W *= (hf * np.exp(1j * x * cf))[:, :, None]
            W = W.reshape(x.shape[0], -1)
            tail = -np.exp(1j * q_end * x) * sum((-1) ** j * r[j] / (1j * x) ** (j + 1) for j in range(_TAIL_TERMS))
            sums[i: i + chunk, 0] = sin_l @ Rl[:, 0] + W.imag @ Rf[:, 0] + tail[:, 0].imag
            sums[i: i + chunk, 1] = cos_l @ Rl[:, 1] + W.real @ Rf[:, 1] + tail[:, 1].real
            sums[i: i + chunk, 2] = cos1_l @ Rl[:, 2] + W.real @ Rf[:, 2] - mean + tail[:, 2].real
            sums[i: i + chunk, 3] = sin_l @ Rl[:, 3] + W.imag @ Rf[:, 3] + tail[:, 3].imag
        x = ax[:, None]
        qx = q_min * x
        head = q_min * np.abs(Rh) * np.concatenate([np.minimum(1.0, qx), np.ones_like(qx),
                                                    np.minimum(2.0, 0.5 * qx * qx), np.minimum(1.0, qx)], axis=1)
        # rounding, and the Filon weights' recurrence error (_spherical_bessels)
        rounding = 16.0 * np.finfo(float).eps * (wl @ np.abs(Rl) + wm @ np.abs(Rm)) + 2e-13 * (wf @ np.abs(Rf))
        fixed = head + np.abs(r[-1]) / x**_TAIL_TERMS + rounding + np.array([0.0, 0.0, abs(Rm[-1, 2]) * qm[-1], 0.0])
        return sums, fixed

    def profile(self, v: float, x, epsabs: float = 1e-10) -> Profile:
        """Surface angle φ(x) and height h(x) − h(0) of the front line at speed v (liquid at x < 0).

        φ(x) = −(1/π) ∫₀^∞ Im[q h̃ e^{iqx}] dq and h(x) − h(0) = (1/π) ∫₀^∞ Re[h̃ (e^{iqx} − 1)] dq.
        The kink's 1/q tail of q h̃ is subtracted in closed form (f q / Υ(q² + a²) ↔ e^{−a|x|}). The
        spectrum is evaluated once on fixed composite Gauss–Legendre rules (:meth:`_profile_plan`)
        and the integrals for all x are matrix products: the kernels at the nodes below A = 1/max|x|,
        Filon weights (exact for the spectrum's interpolating polynomial on each panel, at any x)
        above, the asymptotic tail beyond. Every panel is halved until two successive rules agree to
        epsabs; the error is their difference plus the head's, the tail's and rounding's bounds.
        """
        x = np.asarray(x, dtype=float)
        phi = np.full_like(x, math.nan)
        h = np.zeros_like(x)
        phi_err = np.zeros_like(x)
        h_err = np.zeros_like(x)
        f, U = self.force, self.problem.upsilon
        a = 2.0 / U  # regularisation wavenumber of the subtracted kink
        on = x != 0.0
        if on.any():
            ax, sx = np.abs(x[on]), np.sign(x[on])
            plan = self._profile_plan(v, ax)
            kink = np.exp(-a * ax)
            prev = None
            for level in range(_PROFILE_LEVELS + 1):
                sums, fixed = self._profile_sums(v, ax, plan, level)
                s1, c1, c2, s2 = sums.T
                ph = -(sx * s1 + c1) / math.pi - 0.5 * f / U * sx * kink
                hh = (c2 - sx * s2) / math.pi + 0.5 * f / (U * a) * (kink - 1.0)
                if prev is not None:   # halving does not change the fixed part: stop when it dominates
                    dp, dh = np.abs(ph - prev[0]), np.abs(hh - prev[1])
                    pe = dp + (fixed[:, 0] + fixed[:, 1]) / math.pi
                    he = dh + (fixed[:, 2] + fixed[:, 3]) / math.pi
                    if not (max(pe.max(), he.max()) > epsabs and max(dp.max(), dh.max()) > 0.1 * epsabs):
                        break
                prev = ph, hh
            phi[on], h[on], phi_err[on], h_err[on] = ph, hh, pe, he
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
