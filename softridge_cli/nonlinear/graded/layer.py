"""The real-space kernels of a layer on the graded mesh: the half-space's closed forms plus smooth
corrections, one table per exponent n for every thickness and speed.

On a layer of thickness h bonded to a rigid base the normal balance is, as on the periodic grid
(docs/method.md, "Layers on the periodic grid"), (m/K_yy) ⋆ φ = σ_y + (𝒦_yx/K_yy) ⋆ σ_x: the graded
mesh's kernel K̃ = μ(−qv)/|q| becomes μ(−qv)/(|q| K_yy(|q|h)), and the tangential traction σ_x enters
through c(q) = −i sgn(q) K_c/K_yy. With ξ = x/h, Q = |q|h and f = 1/K_yy − 1,

    K(x) = K_half(x) + F₀(ξ) + |v|ⁿ h⁻ⁿ F_n(±ξ),   C(x) = F_c(ξ)/h,

    F_β(ξ) = (1/π) ∫₀^∞ Q^{β−1} f(Q) [cos(βπ/2) cos Qξ + sin(βπ/2) sin Qξ] dQ   (β = 0, n),
    F_c(ξ) = (1/π) ∫₀^∞ (K_c/K_yy)(Q) sin Qξ dQ

(v < 0: F_n(−ξ), the mirror image). f decays as e^{−2Q}, so the F are analytic in |Im ξ| < 2: panels
no wider than h integrate them to rounding with Gauss's rule, while the half-space's exact moments
keep the tip's singularities. At Q → 0 the film is stiff: Q³/K_yy = Σ g_k Q^{2k} (SERIES), 1/K_yy =
1.5 Q⁻³ + 2.7 Q⁻¹ + …, K_c/K_yy = 1.5 Q⁻¹ + …; the F grow like |ξ|³ (the regularised transforms,
defined up to a constant, which the assembly cancels, and an even quadratic, which pairs with
∫φ = 0). Each F is closed-form transforms of e^{−Q} times the Laurent terms (Γ(β)(1 − iξ)^{−β} for
β ∉ ℤ, their integer limits in ln(1 + ξ²) and arctan ξ) plus a remainder whose integrand is O(Qⁿ)
at 0 and decays as e^{−Q}: Gauss–Legendre on Q ≤ Q_MAX, all knots at once, and a cubic spline in ξ
through the knots, its error measured at their midpoints (:attr:`LayerKernels.error`).
"""

from __future__ import annotations

import functools
import math

import numpy as np
from scipy import special
from scipy.interpolate import CubicSpline, make_interp_spline

from ...substrate import Layer

# Q³/K_yy = Σ_k SERIES[k] Q^{2k} (the series of sinh 2Q − 2Q and cosh 2Q + 2Q² + 1 divided; radius ≈ 4):
# the remainders' integrands below SERIES_BELOW, where the Laurent terms would cancel to rounding
SERIES = (1.5, 2.7, -0.068571428571428571429, 0.027365079365079365079, -0.0023198515769944341373,
          0.00012155717298574441432, -2.7217636650743226707e-6)
SERIES_BELOW = 0.25
COUPLING = 1.5          # K_c/K_yy = 1.5 Q⁻¹ + O(Q)
Q_MAX = 44.0            # the remainders' integrands are below e^{−Q_MAX} ≈ 1e-19 beyond
XI_MAX = 32.0           # the spline's knots: uniform in ξ up to here, spacing UNIFORM_STEP; beyond, each
UNIFORM_STEP = 1.0 / 32.0   # remainder is its asymptotic series (from its integrand's series at Q = 0)
CHECKS = (32.0, 40.0, 64.0)  # where the series is checked against the quadrature
PANEL = 0.25            # Gauss–Legendre panels in Q (16 nodes), narrower where ξ needs it
NODES = 16


def _inv_kyy_less_one(Q) -> np.ndarray:
    """f(Q) = 1/K_yy(Q) − 1 for Q > 0, without cancellation at large Q (it decays as −4Q e^{−2Q})."""
    Q = np.asarray(Q, dtype=float)
    out = np.empty_like(Q)
    big = Q > 2.0
    x = Q[big]
    e = np.exp(-2.0 * x)
    s = 1.0 - e * e - 4.0 * x * e          # (sinh 2Q − 2Q) 2e^{−2Q}
    d = 1.0 + e * e + (4.0 * x * x + 2.0) * e   # (cosh 2Q + 2Q² + 1) 2e^{−2Q}
    out[big] = (d - s) / s
    out[~big] = 1.0 / Layer(1.0).compliance_factor(Q[~big]) - 1.0
    return out


def _laurent(beta: float) -> list[float]:
    """c_k of e^{−Q} Σ_{k<4} c_k Q^{β−4+k}, which matches Q^{β−1} f(Q) to O(Q^β) at Q → 0."""
    target = [SERIES[0], 0.0, SERIES[1], -1.0]   # Q^{β−1} f = 1.5 Q^{β−4} + 2.7 Q^{β−2} − Q^{β−1} + O(Q^β)
    c: list[float] = []
    for j in range(4):
        c.append(target[j] - sum(c[k] * (-1.0) ** (j - k) / math.factorial(j - k) for k in range(j)))
    return c


def _integer_transforms(xi: np.ndarray) -> list[np.ndarray]:
    """π × the regularised cosine transforms of e^{−Q} Q^{m−4}, m = 0 … 3 (module docstring: even in ξ,
    up to a constant and a ξ² term): the fourfold, threefold, twofold and onefold antiderivatives of
    the transform of e^{−Q}, 1/(1 + ξ²), with the signs of −d²/dξ² ↔ Q²."""
    a = np.abs(xi)
    at, lg = np.arctan(a), np.log1p(a * a)
    a4 = (a**3 / 6.0 - a / 2.0) * at + (1.0 / 12.0 - a * a / 4.0) * lg + 5.0 * a * a / 12.0
    a3 = 0.5 * (0.5 * (a * a - 1.0) * lg + 2.0 * a * at - 1.5 * a * a)
    a2 = -(a * at - 0.5 * lg)
    a1 = -0.5 * lg
    return [a4, a3, a2, a1]


class LayerKernels:
    """F₀, F_n (v > 0) and F_c of the module docstring for exponent n, as functions of ξ = x/h."""

    def __init__(self, n: float):
        self.n = float(n)
        self._c = {0.0: _laurent(0.0), self.n: _laurent(self.n)}
        # Q³ f − e^{−Q} Σ c_k Q^k = Σ_j d_j Q^j, d_0 … d_3 = 0 by the choice of c (β = 0 and n alike)
        self._d = {b: [(SERIES[j // 2] if j % 2 == 0 and j // 2 < len(SERIES) else 0.0) - (1.0 if j == 3 else 0.0)
                       - sum(c[k] * (-1.0) ** (j - k) / math.factorial(j - k) for k in range(min(j, 3) + 1))
                       for j in range(14)] for b, c in self._c.items()}
        # K_c/K_yy − 1.5 e^{−Q}/Q = Σ_j e_j Q^{j−1}: 2Q²/(sinh 2Q − 2Q) = (3/2Q)/s(Q), s = Σ_k s_k Q^{2k}
        s_series = [0.75 * 2.0 ** (2 * k + 1) / math.factorial(2 * k + 1) for k in range(1, 9)]
        inverse = [1.0 / s_series[0]]
        for k in range(1, 8):
            inverse.append(-sum(s_series[i] * inverse[k - i] for i in range(1, k + 1)) / s_series[0])
        self._e = [COUPLING * (inverse[j // 2] if j % 2 == 0 else 0.0) - COUPLING * (-1.0) ** j / math.factorial(j)
                   for j in range(15)]   # (Q^{j−1}: the ratio's even-j terms less 1.5 e^{−Q}/Q's)
        knots = np.arange(0.0, XI_MAX + 0.5 * UNIFORM_STEP, UNIFORM_STEP)
        self.knots = knots
        values = self._transforms(knots)                      # (4, knots): β = 0 cos, β = n cos, sin, coupling
        # even remainders (cosine transforms) have R′(0) = 0, odd ones (sine) R″(0) = 0
        ends = [((1, 0.0), "not-a-knot"), ((1, 0.0), "not-a-knot"), ((2, 0.0), "not-a-knot"), ((2, 0.0), "not-a-knot")]
        self._splines = [CubicSpline(knots, row, bc_type=bc) for row, bc in zip(values, ends)]
        mid = 0.5 * (knots[1:] + knots[:-1])
        checks = np.array(CHECKS)
        series = np.stack([self._series(i, checks) for i in range(4)])
        self.error = max(float(np.max(np.abs(np.stack([s(mid) for s in self._splines]) - self._transforms(mid)))),
                         float(np.max(np.abs(series - self._transforms(checks)))))

    # -- the remainders ------------------------------------------------------------------------
    def _rem(self, beta: float, Q: np.ndarray) -> np.ndarray:
        """Q^{β−1} f(Q) − e^{−Q} Σ c_k Q^{β−4+k}: O(Q^β) at 0, e^{−Q} at ∞."""
        c, d = self._c[beta], self._d[beta]
        out = np.empty_like(Q)
        small = Q < SERIES_BELOW
        q = Q[small]
        out[small] = q ** (beta - 4.0) * sum(dj * q**j for j, dj in enumerate(d) if j >= 4)
        q = Q[~small]
        closed = np.exp(-q) * sum(ck * q ** (beta - 4.0 + k) for k, ck in enumerate(c))
        out[~small] = q ** (beta - 1.0) * _inv_kyy_less_one(q) - closed
        return out

    def _sine_remainder(self, Q: np.ndarray) -> np.ndarray:
        """The integrand of the sine transform in :meth:`_transforms`: the coupling's remainder."""
        return self._rem_coupling(Q)

    def _rem_coupling(self, Q: np.ndarray) -> np.ndarray:
        """K_c/K_yy − 1.5 e^{−Q}/Q: 1.5 + O(Q) at 0, e^{−Q} at ∞."""
        _, kyy, kc = Layer(1.0).tensor(Q)
        return kc / kyy - COUPLING * np.exp(-Q) / Q

    @staticmethod
    def _rule(xi_max: float) -> tuple[np.ndarray, np.ndarray]:
        """Nodes and weights on (0, Q_MAX]: geometric panels from 1e-12 to 1 (the Qⁿ endpoint), then
        panels of at most PANEL and at most 8 rad of phase at ξ = xi_max, 16 Gauss points each (exact
        to ~1e-15 for e^{iQξ} on such a panel)."""
        t, w = np.polynomial.legendre.leggauss(NODES)
        width = min(PANEL, 8.0 / max(xi_max, 1e-300))
        start = min(1.0, width / (10.0 ** 0.25 - 1.0))   # the geometric panels' end: their width reaches the cap
        geometric = np.geomspace(1e-12, start, int(math.ceil(4.0 * math.log10(start / 1e-12))) + 1)
        edges = np.concatenate([geometric[:-1], np.linspace(start, Q_MAX, int(math.ceil((Q_MAX - start) / width)) + 1)])
        lo, hi = edges[:-1], edges[1:]
        nodes = (0.5 * (lo + hi))[:, None] + (0.5 * (hi - lo))[:, None] * t[None, :]
        weights = (0.5 * (hi - lo))[:, None] * w[None, :]
        return nodes.ravel(), weights.ravel()

    def _transforms(self, xi: np.ndarray) -> np.ndarray:
        """(R₀ cos, R_n cos, R_n sin, R_c sin) at ξ ≥ 0, each (1/π) × its integral, in blocks of ξ
        whose largest value sets the rule."""
        out = np.empty((4, xi.size))
        edges = [0.0, 4.0, 16.0, 80.0]
        for lo, hi in zip(edges[:-1], edges[1:]):
            sel = (xi >= lo) & (xi < hi)
            if not sel.any():
                continue
            Q, w = LayerKernels._rule(float(xi[sel].max()))
            rows = [w * self._rem(0.0, Q), w * self._rem(self.n, Q), w * self._sine_remainder(Q)]
            index = np.flatnonzero(sel)
            step = max(1, 2**21 // Q.size)   # rows of cos(ξQ) at once (16 MiB)
            for start in range(0, index.size, step):
                block = index[start:start + step]
                phase = np.outer(xi[block], Q)
                cos, sin = np.cos(phase), np.sin(phase)
                out[0, block] = cos @ rows[0]
                out[1, block] = cos @ rows[1]
                out[2, block] = sin @ rows[1]
                out[3, block] = sin @ rows[2]
        return out / math.pi

    def _series(self, i: int, a: np.ndarray) -> np.ndarray:
        """Remainder i at large |ξ| = a, from its integrand's series at Q = 0 (the integrand is smooth and
        decays elsewhere): Σ_j c_j Γ(p_j) cos or sin(p_j π/2)/a^{p_j} for its terms c_j Q^{p_j − 1}; the
        terms fall like p!/(4a)^p (the series' radius is about 4), so a few suffice beyond XI_MAX."""
        total = np.zeros_like(a)
        if i == 3:
            terms = [(e, float(j)) for j, e in enumerate(self._e) if j >= 1]
        else:
            beta = 0.0 if i == 0 else self.n
            terms = [(d, beta - 3.0 + j) for j, d in enumerate(self._d[beta]) if j >= 4]
        for c, p in terms:
            trig = math.cos(0.5 * math.pi * p) if i in (0, 1) else math.sin(0.5 * math.pi * p)
            if c != 0.0 and abs(trig) > 1e-15:
                total += c * special.gamma(p) * trig / a**p
        return total / math.pi

    def _remainder(self, i: int, a: np.ndarray) -> np.ndarray:
        """Remainder i at |ξ| = a: the spline up to XI_MAX, the series beyond."""
        out = np.empty_like(a)
        inside = a <= XI_MAX
        out[inside] = self._splines[i](a[inside])
        out[~inside] = self._series(i, a[~inside])
        return out

    # -- the kernels ------------------------------------------------------------------------------
    def elastic(self, xi) -> np.ndarray:
        """F₀(ξ): the layer's elastic kernel less the half-space's −ln|x|/π."""
        xi = np.asarray(xi, dtype=float)
        closed = sum(ck * tk for ck, tk in zip(self._c[0.0], _integer_transforms(xi))) / math.pi
        return closed + self._remainder(0, np.abs(xi))

    def viscous(self, xi) -> np.ndarray:
        """F_n(ξ) at v > 0 (the side ahead of the line's motion at ξ > 0): the layer's viscous kernel at
        |v| = h = 1 less the half-space's."""
        xi = np.asarray(xi, dtype=float)
        n = self.n
        z = 1.0 - 1j * xi
        phase = complex(math.cos(0.5 * math.pi * n), -math.sin(0.5 * math.pi * n))
        power, inverse = phase * z ** (3.0 - n), 1.0 / z   # z^{−(n−3+k)} by one power and k divisions
        closed = np.zeros(xi.shape)
        for k, ck in enumerate(self._c[n]):
            closed += ck * special.gamma(n - 3.0 + k) * power.real
            power = power * inverse
        a = np.abs(xi)
        rest = (math.cos(0.5 * math.pi * n) * self._remainder(1, a)
                + math.sin(0.5 * math.pi * n) * np.sign(xi) * self._remainder(2, a))
        return closed / math.pi + rest

    def coupling(self, xi) -> np.ndarray:
        """F_c(ξ): h × the kernel C(x) through which the tangential traction moves the surface normally."""
        xi = np.asarray(xi, dtype=float)
        return COUPLING * np.arctan(xi) / math.pi + np.sign(xi) * self._remainder(3, np.abs(xi))


def _tangential_series(terms: int) -> list[float]:
    """t_k of Q/K_xx = Σ_k t_k Q^{2k} = (cosh 2Q + 2Q² + 1)/((sinh 2Q + 2Q)/Q), by exact series division
    (t₀ = ½, t₁ = 5/6; radius ≈ 2.4, the first complex zero of sinh 2Q + 2Q)."""
    from fractions import Fraction

    num = [Fraction(2), Fraction(4)] + [Fraction(2 ** (2 * k), math.factorial(2 * k)) for k in range(2, terms)]
    den = [Fraction(4)] + [Fraction(2 ** (2 * k + 1), math.factorial(2 * k + 1)) for k in range(1, terms)]
    out: list[Fraction] = []
    for k in range(terms):
        out.append((num[k] - sum(den[k - i] * out[i] for i in range(k))) / den[0])
    return [float(t) for t in out]


def _inv_kxx_less_one(Q) -> np.ndarray:
    """1/K_xx(Q) − 1 for Q > 0, without cancellation at large Q (it decays as 4Q² e^{−2Q})."""
    Q = np.asarray(Q, dtype=float)
    out = np.empty_like(Q)
    big = Q > 2.0
    x = Q[big]
    e = np.exp(-2.0 * x)
    s = 1.0 - e * e + 4.0 * x * e              # (sinh 2Q + 2Q) 2e^{−2Q}
    out[big] = (2.0 * e * e + (4.0 * x * x - 4.0 * x + 2.0) * e) / s
    x = Q[~big]
    out[~big] = (np.cosh(2.0 * x) + 2.0 * x * x + 1.0) / (np.sinh(2.0 * x) + 2.0 * x) - 1.0
    return out


class TangentialKernels:
    """The kernels of a layer's tangential balance for exponent n, as functions of ξ = x/h: the strain's
    stiffness m/K_xx and the normal traction's share of it, c_ε = i sgn(q) K_c/K_xx (docs/method.md,
    "Layers on the graded mesh"). With f_x = 1/K_xx − 1, which decays as 4Q² e^{−2Q} and is
    ½Q⁻¹ − 1 + (5/6)Q + … at Q → 0 (the film's simple shear),

        K_X(x) = K_half(x) + G₀(ξ) + |v|ⁿ h⁻ⁿ G_n(±ξ),   E(x) = −F_ε(ξ)/h,

        G_β(ξ) = (1/π) ∫₀^∞ Q^{β−1} f_x(Q) [cos(βπ/2) cos Qξ + sin(βπ/2) sin Qξ] dQ   (β = 0, n),
        F_ε(ξ) = (1/π) ∫₀^∞ (K_c/K_xx)(Q) sin Qξ dQ.

    G_β is the closed-form transforms of e^{−Q}(½Q^{β−2} − ½Q^{β−1}) (the Laurent part, which makes G
    grow like |ξ|) plus a remainder that is O(Q^β) at 0 and decays as e^{−Q}, tabulated as
    :class:`LayerKernels` tabulates its own (but by splines of degree 7 through the same knots); K_c/K_xx = Q/2 + O(Q³) is odd and analytic within 2.1 of the
    real axis, so F_ε needs no closed part and decays as e^{−2.1ξ} (0 beyond XI_MAX, checked there)."""

    TERMS = 16   # of Q/K_xx's series: the remainders' series beyond XI_MAX to ~1e-16
    SPLINE_DEGREE = 7

    def __init__(self, n: float):
        self.n = float(n)
        self._c = (0.5, -0.5)   # e^{−Q}(½ Q^{β−2} − ½ Q^{β−1}) matches Q^{β−1} f_x to O(Q^β)
        t = _tangential_series(self.TERMS)
        # Q/K_xx − Q − e^{−Q}(½ − ½Q) = Σ_j d_j Q^j, d₀ = d₁ = 0, d₂ = 1/12
        self._d = [(t[j // 2] if j % 2 == 0 else 0.0) - (1.0 if j == 1 else 0.0)
                   - 0.5 * (-1.0) ** j / math.factorial(j) + (0.5 * (-1.0) ** (j - 1) / math.factorial(j - 1) if j else 0.0)
                   for j in range(2 * self.TERMS)]
        knots = np.arange(0.0, XI_MAX + 0.5 * UNIFORM_STEP, UNIFORM_STEP)
        self.knots = knots
        values = self._transforms(knots)     # (4, knots): β = 0 cos, β = n cos, β = n sin, coupling sin
        # splines of degree SPLINE_DEGREE: at the knots' midpoints 1e-11 of the kernels (cubic ones: 8e-8)
        self._splines = [make_interp_spline(knots, row, k=self.SPLINE_DEGREE) for row in values]
        mid = 0.5 * (knots[1:] + knots[:-1])
        checks = np.array(CHECKS)
        series = np.stack([self._series(i, checks) for i in range(4)])
        self.error = max(float(np.max(np.abs(np.stack([s(mid) for s in self._splines]) - self._transforms(mid)))),
                         float(np.max(np.abs(series - self._transforms(checks)))))

    def _rem(self, beta: float, Q: np.ndarray) -> np.ndarray:
        """Q^{β−1} f_x(Q) − e^{−Q}(½ Q^{β−2} − ½ Q^{β−1}): O(Q^β) at 0, e^{−Q} at ∞."""
        out = np.empty_like(Q)
        small = Q < SERIES_BELOW
        q = Q[small]
        out[small] = q ** (beta - 2.0) * sum(dj * q**j for j, dj in enumerate(self._d) if j >= 2)
        q = Q[~small]
        out[~small] = q ** (beta - 1.0) * _inv_kxx_less_one(q) - np.exp(-q) * (0.5 * q ** (beta - 2.0) - 0.5 * q ** (beta - 1.0))
        return out

    @staticmethod
    def _ratio(Q: np.ndarray) -> np.ndarray:
        """K_c/K_xx = 2Q²/(sinh 2Q + 2Q), without overflow."""
        out = np.empty_like(Q)
        big = Q > 2.0
        x = Q[big]
        e = np.exp(-2.0 * x)
        out[big] = 4.0 * x * x * e / (1.0 - e * e + 4.0 * x * e)
        x = Q[~big]
        out[~big] = 2.0 * x * x / (np.sinh(2.0 * x) + 2.0 * x)
        return out

    _transforms = LayerKernels._transforms   # (R₀ cos, R_n cos, R_n sin, F_ε sin) at ξ ≥ 0, (1/π) × each integral

    def _sine_remainder(self, Q: np.ndarray) -> np.ndarray:
        """The integrand of the sine transform in :meth:`_transforms`: F_ε's ratio."""
        return self._ratio(Q)

    def _series(self, i: int, a: np.ndarray) -> np.ndarray:
        """Remainder i at large |ξ| = a from its integrand's series at Q = 0 (LayerKernels._series): the
        terms d_j Q^{β−2+j} = d_j Q^{p−1}, p = β − 1 + j; F_ε's series (odd powers, sine) vanishes term by
        term: it decays exponentially."""
        total = np.zeros_like(a)
        if i == 3:
            return total
        beta = 0.0 if i == 0 else self.n
        for j, d in enumerate(self._d):
            p = beta - 1.0 + j
            if j < 2 or d == 0.0:
                continue
            trig = math.cos(0.5 * math.pi * p) if i in (0, 1) else math.sin(0.5 * math.pi * p)
            if abs(trig) > 1e-15:
                total += d * special.gamma(p) * trig / a**p
        return total / math.pi

    _remainder = LayerKernels._remainder   # the spline up to XI_MAX, the series beyond

    def elastic(self, xi) -> np.ndarray:
        """G₀(ξ): the layer's tangential elastic kernel less the half-space's −ln|x|/π."""
        xi = np.asarray(xi, dtype=float)
        a2, a1 = _integer_transforms(xi)[2:]
        return (self._c[0] * a2 + self._c[1] * a1) / math.pi + self._remainder(0, np.abs(xi))

    def viscous(self, xi) -> np.ndarray:
        """G_n(ξ) at v > 0 (LayerKernels.viscous): the tangential viscous kernel at |v| = h = 1 less the
        half-space's."""
        xi = np.asarray(xi, dtype=float)
        n = self.n
        z = 1.0 - 1j * xi
        phase = complex(math.cos(0.5 * math.pi * n), -math.sin(0.5 * math.pi * n))
        closed = (self._c[0] * special.gamma(n - 1.0) * (phase * z ** (1.0 - n)).real
                  + self._c[1] * special.gamma(n) * (phase * z ** (-n)).real)
        a = np.abs(xi)
        rest = (math.cos(0.5 * math.pi * n) * self._remainder(1, a)
                + math.sin(0.5 * math.pi * n) * np.sign(xi) * self._remainder(2, a))
        return closed / math.pi + rest

    def coupling(self, xi) -> np.ndarray:
        """F_ε(ξ): −h × the kernel E(x) through which the normal traction strains the surface."""
        xi = np.asarray(xi, dtype=float)
        return np.sign(xi) * self._remainder(3, np.abs(xi))


@functools.lru_cache(maxsize=4)
def tangential_kernels(n: float) -> TangentialKernels:
    """The tangential kernels of exponent n, tabulated once per process where a layer's passive strain is
    solved."""
    return TangentialKernels(n)


@functools.lru_cache(maxsize=4)
def layer_kernels(n: float) -> LayerKernels:
    """The kernels of exponent n, tabulated once per process (every thickness and speed uses them)."""
    return LayerKernels(n)
